//! `nurse-ctl ui --clinic URL`: the clinic's view over a throwaway PostgreSQL cluster (see
//! `tests/cluster`), filled as devices fill it (`nurse_clinic::push`, as each device's role).
//! The view's figures against what was pushed, prescriptions written under the therapist's own
//! name only (migration V3), the device's endpoints refused, only a therapist's login served,
//! and a database that goes away answered with a 503, not a hang.

mod clinic_fill;
mod cluster;
mod common;
mod ui_common;

use std::process::Stdio;
use std::time::{Duration, Instant};

use clinic_fill::Figures;
use serde_json::{Value, json};
use ui_common::UiServer;
use uuid::Uuid;

const LOOPBACK: &str = "127.0.0.1:0";

/// A test's clinic database, initialised.
fn clinic(name: &str) -> (std::sync::Arc<cluster::Cluster>, String) {
    let cluster = cluster::shared();
    let db = cluster.new_database(&format!("view_{name}"));
    clinic_fill::init(&cluster, &db);
    (cluster, db)
}

fn completed(seq: i64, days_ago: f64, rms_mm: f64, range_deg: [f64; 2]) -> Figures {
    Figures {
        seq,
        days_ago,
        stopped: "completed",
        rms_mm,
        range_deg,
        repetitions: 2,
        assist: None,
        varone: None,
        hand: None,
    }
}

fn refused(status: u16, doc: &Value, needle: &str) {
    assert_eq!(status, 400, "{doc}");
    let line = doc["error"].as_str().expect("an error line");
    assert!(!line.contains('\n'), "one line: {line}");
    assert!(line.contains(needle), "{needle:?} in {line}");
}

/// Blocking database work (the sync client) inside an async test.
fn db<T>(f: impl FnOnce() -> T) -> T {
    tokio::task::block_in_place(f)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_view_shows_what_the_devices_pushed_and_prescribes_for_home() {
    let (_cluster, _db, mut a, mut b, a1, a2, b1, a1_sessions, pushed, therapist) =
        self::db(|| {
            let (cluster, db) = clinic("figures");
            let mut a = clinic_fill::device(&cluster, &db, "view-a");
            let mut b = clinic_fill::device(&cluster, &db, "view-b");
            // The same pseudonym on two devices is two patients.
            let a1 = clinic_fill::patient(&mut a, "P-001", "right");
            let a2 = clinic_fill::patient(&mut a, "P-002", "left");
            let b1 = clinic_fill::patient(&mut b, "P-001", "right");
            let a1_sessions = [
                completed(1, 30.0, 2.0, [20.0, 15.0]),
                completed(2, 16.0, 1.8, [24.0, 18.0]),
                completed(3, 9.0, 1.5, [30.0, 22.0]),
                Figures {
                    stopped: "estop",
                    ..completed(4, 2.5, 4.0, [5.0, 5.0])
                },
                Figures {
                    assist: Some((50, 0.8)),
                    ..completed(5, 1.0, 1.2, [34.0, 25.0])
                },
                // The device's clock was set back: its newest session has an earlier start. The
                // history follows the device's numbers.
                completed(6, 3.0, 1.1, [36.0, 26.0]),
            ];
            let pushed: Vec<_> = a1_sessions
                .iter()
                .map(|f| clinic_fill::session(&mut a, a1, f))
                .collect();
            clinic_fill::session(&mut b, b1, &completed(1, 0.5, 0.9, [40.0, 30.0]));
            let therapist = clinic_fill::therapist(&cluster, &db, "view_therapist");
            (
                cluster,
                db,
                a,
                b,
                a1,
                a2,
                b1,
                a1_sessions,
                pushed,
                therapist,
            )
        });

    let s = UiServer::start_with("clinic", LOOPBACK, &[("NURSE_UI_CLINIC", &therapist)]);
    let (status, doc) = s.call("GET", "/api/clinic/status", None).await;
    assert_eq!(status, 200, "{doc}");
    assert_eq!(
        (doc["role"].as_str(), doc["reachable"].as_bool()),
        (Some("view_therapist"), Some(true))
    );

    // The dashboard: every patient of both devices, by device then pseudonym.
    let (status, board) = s.call("GET", "/api/clinic/patients?weeks=6", None).await;
    assert_eq!(status, 200, "{board}");
    assert_eq!(board["weeks"], 6);
    let rows = board["patients"].as_array().unwrap();
    let who: Vec<(&str, &str)> = rows
        .iter()
        .map(|r| {
            (
                r["device"].as_str().unwrap(),
                r["pseudonym"].as_str().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        who,
        [
            ("view-a", "P-001"),
            ("view-a", "P-002"),
            ("view-b", "P-001")
        ]
    );
    let row = |id: Uuid| {
        rows.iter()
            .find(|r| r["id"] == id.to_string())
            .unwrap()
            .clone()
    };
    let r1 = row(a1);
    assert_eq!(r1["sessions"], 6);
    // Weeks oldest first; the last counts the last 7 days (days 1, 2.5, 3), the one before
    // days 7 to 14 (day 9), then day 16; day 30 is in the fifth week back.
    assert_eq!(r1["per_week"], json!([0, 1, 0, 1, 1, 3]));
    assert_eq!(r1["last_session"]["device_seq"], 6, "{r1}");
    assert!(close(
        r1["last_session"]["rms_error_mm"].as_f64().unwrap(),
        1.1
    ));
    let r2 = row(a2);
    assert_eq!(
        (r2["sessions"].as_i64(), &r2["last_session"]),
        (Some(0), &Value::Null)
    );
    assert_eq!(r2["per_week"], json!([0, 0, 0, 0, 0, 0]));
    assert_eq!(r2["arm"], "left");
    assert_eq!(row(b1)["per_week"], json!([0, 0, 0, 0, 0, 1]));

    // The trend: the completed sessions in the device's order, figures from their summaries.
    let (status, trend) = s
        .call("GET", &format!("/api/clinic/patients/{a1}/progress"), None)
        .await;
    assert_eq!(status, 200, "{trend}");
    let points = trend["sessions"].as_array().unwrap();
    let seqs: Vec<i64> = points
        .iter()
        .map(|p| p["device_seq"].as_i64().unwrap())
        .collect();
    assert_eq!(seqs, [1, 2, 3, 5, 6], "the estop is not progress");
    // Assist as needed in the trend: the level and the patient's share where it was played.
    let assisted: Vec<&Value> = points.iter().map(|p| &p["assist"]).collect();
    assert_eq!(assisted[..3], [&Value::Null; 3], "{trend}");
    assert_eq!(assisted[3]["level"], 50, "{trend}");
    assert_eq!(assisted[3]["next_level"], 40, "{trend}");
    assert!(close(
        assisted[3]["patient_work_share"].as_f64().unwrap(),
        0.8
    ));
    assert_eq!(assisted[4], &Value::Null, "{trend}");
    for point in points {
        let f = a1_sessions
            .iter()
            .find(|f| f.seq == point["device_seq"].as_i64().unwrap())
            .unwrap();
        assert!(close(point["rms_error_mm"].as_f64().unwrap(), f.rms_mm));
        assert!(close(
            point["max_error_mm"].as_f64().unwrap(),
            3.0 * f.rms_mm
        ));
        for k in 0..2 {
            let joint = &point["joints"][k];
            assert!(
                close(joint["range_deg"].as_f64().unwrap(), f.range_deg[k]),
                "{point}"
            );
            assert!(close(
                joint["peak_speed_deg_s"].as_f64().unwrap(),
                20.0 + f.range_deg[k]
            ));
        }
    }

    // The latest session in detail, with its repetitions.
    let (status, latest) = s
        .call("GET", &format!("/api/clinic/patients/{a1}/latest"), None)
        .await;
    assert_eq!(status, 200, "{latest}");
    let last = &pushed[5];
    assert_eq!(latest["id"], last.id.to_string());
    assert_eq!(latest["stopped"], "completed");
    assert!(close(latest["duration_s"].as_f64().unwrap(), 24.0));
    let reps = latest["repetitions"].as_array().unwrap();
    assert_eq!(reps.len(), 2);
    for (got, sent) in reps.iter().zip(&last.repetitions) {
        assert_eq!(got["repetition"], sent.repetition);
        assert!(close(
            got["rms_error_mm"].as_f64().unwrap(),
            sent.rms_error_mm.unwrap()
        ));
    }
    assert_eq!(latest["log_bytes"], Value::Null);
    let (status, none) = s
        .call("GET", &format!("/api/clinic/patients/{a2}/latest"), None)
        .await;
    assert_eq!((status, none), (200, Value::Null));

    // Bad input: a 400 with the one line.
    let (status, doc) = s.call("GET", "/api/clinic/patients?weeks=0", None).await;
    refused(status, &doc, "outside 1 to");
    let (status, doc) = s.call("GET", "/api/clinic/patients?weeks=two", None).await;
    refused(status, &doc, "whole number");
    let (status, doc) = s
        .call("GET", "/api/clinic/patients/P-001/progress", None)
        .await;
    refused(status, &doc, "not a record id");
    let nobody = Uuid::new_v4();
    let (status, doc) = s
        .call(
            "GET",
            &format!("/api/clinic/patients/{nobody}/latest"),
            None,
        )
        .await;
    refused(status, &doc, &nobody.to_string());

    // A prescription for the next session at home: written under the therapist's name, read
    // by the patient's device, and not by the other.
    let rx_path = format!("/api/clinic/patients/{a1}/prescriptions");
    let (status, rx) = s
        .call(
            "POST",
            &rx_path,
            Some(&json!({ "exercise": "circle", "scale": 0.8, "repeat": 3 })),
        )
        .await;
    assert_eq!(status, 201, "{rx}");
    assert_eq!(rx["prescribed_by"], "view_therapist");
    assert_eq!(rx["repetitions"], 3);
    let seen: Vec<(String, String, f64)> = self::db(|| {
        a.query(
            "SELECT exercise, prescribed_by::text, scale FROM clinic.prescriptions
             WHERE patient_id = $1",
            &[&a1],
        )
        .unwrap()
        .iter()
        .map(|r| (r.get(0), r.get(1), r.get(2)))
        .collect()
    });
    assert_eq!(seen, [("circle".into(), "view_therapist".into(), 0.8)]);
    let other: i64 = self::db(|| {
        b.query_one("SELECT count(*) FROM clinic.prescriptions", &[])
            .unwrap()
            .get(0)
    });
    assert_eq!(other, 0, "device b reads none of device a's prescriptions");
    // Refused, nothing written: a dose the device could not play for this patient, a name
    // given by the page, an unknown exercise, too many repetitions.
    for (body, needle) in [
        (
            json!({ "exercise": "circle", "scale": 5.0 }),
            "leaves the workspace",
        ),
        (
            json!({ "exercise": "circle", "prescribed_by": "someone_else" }),
            "unknown field",
        ),
        (json!({ "exercise": "juggling" }), "unknown exercise"),
        (json!({ "exercise": "circle", "repeat": 5000 }), "1000"),
    ] {
        let (status, doc) = s.call("POST", &rx_path, Some(&body)).await;
        refused(status, &doc, needle);
    }
    let (status, list) = s.call("GET", &rx_path, None).await;
    assert_eq!(
        (status, list.as_array().map(Vec::len)),
        (200, Some(1)),
        "{list}"
    );
    let (status, p) = s
        .call("GET", &format!("/api/clinic/patients/{a1}"), None)
        .await;
    assert_eq!(status, 200);
    assert_eq!(p["prescriptions"][0]["exercise"], "circle");

    // No device here: its endpoints are refused and its pages are not served.
    for (method, path, body) in [
        ("POST", "/api/runs", Some(json!({ "exercise": "circle" }))),
        ("POST", "/api/stop", None),
        ("GET", "/api/run", None),
        ("GET", "/api/device", None),
        ("GET", "/api/live", None),
        ("GET", "/api/patients", None),
        (
            "POST",
            "/api/patients/P-001/prescriptions",
            Some(json!({ "exercise": "circle" })),
        ),
        ("GET", "/api/sessions/1/log", None),
    ] {
        let (status, doc) = s.call(method, path, body.as_ref()).await;
        assert_eq!(status, 403, "{method} {path}: {doc}");
        assert!(
            doc["error"].as_str().unwrap().contains("no device"),
            "{doc}"
        );
    }
    assert!(
        !s.data.join("ESTOP").exists(),
        "no emergency-stop file was written"
    );
    let (status, page) = s.get_bytes("/").await;
    assert_eq!(status, 200);
    assert!(String::from_utf8_lossy(&page).contains("clinic.js"));
    for page in ["/index.html", "/patient.html", "/app.js"] {
        assert_eq!(s.get_bytes(page).await.0, 404, "{page}");
    }
    // The same access rule as a device's interface: another site's page, another host name.
    let (status, _) = s
        .call_with(
            "POST",
            &rx_path,
            Some(&json!({ "exercise": "circle" })),
            &[("origin", "http://evil.example")],
        )
        .await;
    assert_eq!(status, 403, "a page from another site");
    let (status, _) = s
        .call_with(
            "GET",
            "/api/clinic/patients",
            None,
            &[("host", "evil.example")],
        )
        .await;
    assert_eq!(status, 403, "DNS rebinding");
    let (status, list) = s.call("GET", &rx_path, None).await;
    assert_eq!(
        list.as_array().map(Vec::len),
        Some(1),
        "{status}: nothing written"
    );
    let (status, library) = s.call("GET", "/api/exercises", None).await;
    assert_eq!((status, library.as_array().is_some()), (200, true));
    // The sync clients end off the test's runtime.
    self::db(|| drop((a, b)));
}

/// The V3 fix: a therapist writes prescriptions under its own name only, and amends or
/// withdraws only its own, whatever client it uses.
#[test]
fn a_prescription_under_another_therapists_name_is_refused() {
    let (cluster, db) = clinic("spoof");
    let mut device = clinic_fill::device(&cluster, &db, "spoof-a");
    let patient = clinic_fill::patient(&mut device, "P-001", "right");
    clinic_fill::therapist(&cluster, &db, "spoof_alice");
    clinic_fill::therapist(&cluster, &db, "spoof_bob");
    let mut alice = cluster.connect("spoof_alice", clinic_fill::THERAPIST_PASSWORD, &db);
    let mut bob = cluster.connect("spoof_bob", clinic_fill::THERAPIST_PASSWORD, &db);
    let err = alice
        .execute(
            "INSERT INTO clinic.prescriptions (patient_id, exercise, prescribed_by)
             VALUES ($1, 'circle', 'spoof_bob')",
            &[&patient],
        )
        .unwrap_err();
    let message = err.as_db_error().unwrap().message().to_owned();
    assert!(message.contains("row-level security"), "{message}");
    // Her own name (given or left to the default) is written.
    let id: Uuid = alice
        .query_one(
            "INSERT INTO clinic.prescriptions (patient_id, exercise) VALUES ($1, 'circle')
             RETURNING id",
            &[&patient],
        )
        .unwrap()
        .get(0);
    alice
        .execute(
            "INSERT INTO clinic.prescriptions (patient_id, exercise, prescribed_by)
             VALUES ($1, 'line', 'spoof_alice')",
            &[&patient],
        )
        .unwrap();
    // Nor can she rename hers to his.
    let err = alice
        .execute(
            "UPDATE clinic.prescriptions SET prescribed_by = 'spoof_bob' WHERE id = $1",
            &[&id],
        )
        .unwrap_err();
    assert!(
        err.as_db_error()
            .unwrap()
            .message()
            .contains("row-level security")
    );
    // He reads hers but can neither change nor withdraw them.
    let seen: i64 = bob
        .query_one("SELECT count(*) FROM clinic.prescriptions", &[])
        .unwrap()
        .get(0);
    assert_eq!(seen, 2);
    assert_eq!(
        bob.execute(
            "UPDATE clinic.prescriptions SET scale = 2 WHERE id = $1",
            &[&id]
        )
        .unwrap(),
        0
    );
    assert_eq!(
        bob.execute("DELETE FROM clinic.prescriptions WHERE id = $1", &[&id])
            .unwrap(),
        0
    );
    let authors: Vec<(String, f64)> = cluster
        .admin(&db)
        .query(
            "SELECT prescribed_by::text, scale FROM clinic.prescriptions ORDER BY exercise",
            &[],
        )
        .unwrap()
        .iter()
        .map(|r| (r.get(0), r.get(1)))
        .collect();
    assert_eq!(
        authors,
        [("spoof_alice".into(), 1.0), ("spoof_alice".into(), 1.0)]
    );
    // She may still amend and withdraw her own.
    assert_eq!(
        alice
            .execute(
                "UPDATE clinic.prescriptions SET scale = 0.9 WHERE id = $1",
                &[&id]
            )
            .unwrap(),
        1
    );
    assert_eq!(
        alice
            .execute("DELETE FROM clinic.prescriptions WHERE id = $1", &[&id])
            .unwrap(),
        1
    );
}

/// `nurse-ctl ui --clinic URL` that must be refused: exit 2, one line, nothing served (the
/// process is killed after 30 s if it serves, and the test fails).
fn ui_refused(url: &str, needle: &str) {
    let data = common::Scratch::new("ui-clinic-refused");
    let mut child = data
        .command(&["ui", "--listen", LOOPBACK])
        .env("NURSE_UI_CLINIC", url)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let since = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if since.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "still serving with {needle:?} expected: {}",
                String::from_utf8_lossy(&out.stdout)
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    common::refused(&out, needle);
    assert!(out.stdout.is_empty(), "nothing served");
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("secret-pw"),
        "the password is never repeated"
    );
}

/// Only a therapist's login serves the view: a device's credential (which would see its own
/// rows only), the schema's owner (which row-level security does not hold), a role of no
/// clinic group, a schema of another version, no server, a wrong password, a malformed URL.
#[test]
fn only_a_therapists_login_serves_the_view() {
    let (cluster, db) = clinic("roles");
    let credential =
        nurse_clinic::devices::add(&mut cluster.admin(&db), "roles-a").expect("add-device");
    let mut a = cluster.connect(&credential.role, &credential.password, &db);
    let mut b = clinic_fill::device(&cluster, &db, "roles-b");
    let own = clinic_fill::patient(&mut a, "P-001", "right");
    clinic_fill::patient(&mut b, "P-002", "right");
    // A device's credential reads only its own patients, and not even its own device's name
    // (migration V4), so the view's queries fail for it.
    let ids: Vec<Uuid> = a
        .query("SELECT id FROM clinic.patients", &[])
        .unwrap()
        .iter()
        .map(|r| r.get(0))
        .collect();
    assert_eq!(ids, [own]);
    let err = nurse_clinic::view::dashboard(&mut a, 4).unwrap_err();
    assert!(
        err.to_string()
            .contains("permission denied for table devices"),
        "{err}"
    );
    assert!(nurse_clinic::view::require_therapist(&mut a).is_err());
    // And the interface refuses to serve it.
    ui_refused(
        &cluster.url(&credential.role, &credential.password, &db),
        "is a device's",
    );
    ui_refused(&cluster.admin_url(&db), "owns the clinic schema");
    cluster
        .admin(&db)
        .batch_execute("CREATE ROLE roles_nobody LOGIN PASSWORD 'nobody-test'; GRANT CONNECT ON DATABASE view_roles TO roles_nobody")
        .unwrap();
    ui_refused(
        &cluster.url("roles_nobody", "nobody-test", &db),
        "is not a member of nurse_therapist",
    );
    let therapist = clinic_fill::therapist(&cluster, &db, "roles_therapist");
    ui_refused(
        &therapist.replace(clinic_fill::THERAPIST_PASSWORD, "secret-pw"),
        "cannot connect",
    );
    ui_refused(
        "postgresql://roles_therapist@host:notaport/x",
        "--clinic: not a PostgreSQL connection URL",
    );
    // Nobody there: a port no server listens on.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    ui_refused(
        &format!("postgresql://roles_therapist:x@127.0.0.1:{port}/x?sslmode=disable"),
        "cannot connect",
    );
    // A schema of an older nurse-ctl.
    let old = cluster.new_database("view_roles_old");
    nurse_clinic::schema::init_up_to(&mut cluster.admin(&old), 2).unwrap();
    ui_refused(
        &cluster.url("roles_therapist", clinic_fill::THERAPIST_PASSWORD, &old),
        "run nurse-ctl clinic init first",
    );
}

/// A database that goes away mid-use: each request answers 503 with the reason (no hang), and
/// the view picks up again by itself once the database is back.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_lost_clinic_database_is_a_503_and_the_view_recovers() {
    let (cluster, db, url) = self::db(|| {
        let (cluster, db) = clinic("lost");
        let mut a = clinic_fill::device(&cluster, &db, "lost-a");
        clinic_fill::patient(&mut a, "P-001", "right");
        let url = clinic_fill::therapist(&cluster, &db, "lost_therapist");
        (cluster, db, url)
    });
    let s = UiServer::start_with("clinic-lost", LOOPBACK, &[("NURSE_UI_CLINIC", &url)]);
    let (status, _) = s.call("GET", "/api/clinic/patients", None).await;
    assert_eq!(status, 200);
    // The login is refused and its connections ended, as when the server restarts or the
    // clinic locks the account.
    let mut admin = self::db(|| cluster.admin(&db));
    self::db(|| {
        admin
            .batch_execute(
                "GRANT lost_therapist TO CURRENT_USER;
                 ALTER ROLE lost_therapist NOLOGIN;
                 SELECT pg_terminate_backend(pid) FROM pg_stat_activity
                 WHERE usename = 'lost_therapist';",
            )
            .unwrap();
    });
    for _ in 0..3 {
        let (status, doc) = s.call("GET", "/api/clinic/patients", None).await;
        assert_eq!(status, 503, "{doc}");
        let line = doc["error"].as_str().unwrap();
        assert!(
            line.contains("clinic database") && !line.contains('\n'),
            "{line}"
        );
    }
    let (status, doc) = s.call("GET", "/api/clinic/status", None).await;
    assert_eq!(status, 503, "{doc}");
    self::db(|| {
        admin
            .batch_execute("ALTER ROLE lost_therapist LOGIN")
            .unwrap()
    });
    let (status, board) = s.call("GET", "/api/clinic/patients", None).await;
    assert_eq!(status, 200, "{board}");
    assert_eq!(board["patients"].as_array().unwrap().len(), 1);
    self::db(|| drop(admin));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_from_the_device_interface_reaches_the_clinic_after_it_ends() {
    // As after `exercise run`: the configuration names the clinic, so a session ended in the
    // interface is synced on its own, with no `nurse-ctl sync`.
    let (cluster, db) = self::db(|| clinic("ui_auto_sync"));
    let credential = self::db(|| {
        nurse_clinic::devices::add(&mut cluster.admin(&db), "ui-auto").expect("add-device")
    });
    let config =
        std::env::temp_dir().join(format!("nurse-ui-auto-sync-{}.toml", std::process::id()));
    let url = cluster.url(&credential.role, &credential.password, &db);
    std::fs::write(&config, format!("[clinic]\nurl = \"{url}\"\n")).unwrap();
    let s = UiServer::start_args(
        "auto-sync",
        LOOPBACK,
        &[],
        &["--config".as_ref(), config.as_os_str()],
    );
    let mut page = s.live().await;
    let (status, started) = s
        .call(
            "POST",
            "/api/runs",
            Some(&json!({ "exercise": "circle", "duration_s": 2, "repeat": 2 })),
        )
        .await;
    assert_eq!(status, 202, "{started}");
    // A page that reads the live samples answers them (the dead man).
    let (_, ended) = page.until("ended", Duration::from_secs(40)).await;
    let ended = ended.expect("the run ends")["result"].clone();
    assert_eq!(ended["stopped"], "completed", "{ended}");
    page.close().await;
    // The sync runs after the end is announced: wait for the clinic to have the session.
    let deadline = Instant::now() + Duration::from_secs(20);
    let (sessions, repetitions) = loop {
        let counts = self::db(|| {
            let mut admin = cluster.admin(&db);
            let mut count = |sql: &str| admin.query_one(sql, &[]).unwrap().get::<_, i64>(0);
            (
                count("SELECT count(*) FROM clinic.sessions WHERE stopped = 'completed'"),
                count("SELECT count(*) FROM clinic.session_repetitions"),
            )
        });
        if counts.0 > 0 || Instant::now() > deadline {
            break counts;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    assert_eq!(sessions, 1, "the interface's session is at the clinic");
    assert_eq!(repetitions, 2);
    let _ = std::fs::remove_file(&config);
}

/// Issue 29: while a device held `LOCK TABLE clinic.sessions IN ACCESS EXCLUSIVE MODE`, the
/// therapists' view answered 500 after 10 s (the docs say 503). A device can no longer take
/// that lock (`tests/cli_clinic.rs`); a lock held by anyone else (the administrator here) is a
/// 503 within the view's lock timeout, and the view answers again once it is released.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_held_lock_is_a_503_within_the_lock_timeout() {
    let (cluster, db, url) = self::db(|| {
        let (cluster, db) = clinic("locked");
        let mut a = clinic_fill::device(&cluster, &db, "locked-a");
        let p = clinic_fill::patient(&mut a, "P-001", "right");
        clinic_fill::session(&mut a, p, &completed(1, 1.0, 0.5, [40.0, 30.0]));
        let url = clinic_fill::therapist(&cluster, &db, "locked_therapist");
        (cluster, db, url)
    });
    let s = UiServer::start_with("clinic-locked", LOOPBACK, &[("NURSE_UI_CLINIC", &url)]);
    let (status, _) = s.call("GET", "/api/clinic/patients", None).await;
    assert_eq!(status, 200);
    let mut admin = self::db(|| cluster.admin(&db));
    self::db(|| {
        admin
            .batch_execute("BEGIN; LOCK TABLE clinic.sessions IN ACCESS EXCLUSIVE MODE")
            .unwrap();
    });
    let since = Instant::now();
    let (status, doc) = s.call("GET", "/api/clinic/patients", None).await;
    let took = since.elapsed();
    assert_eq!(status, 503, "{doc}");
    let line = doc["error"].as_str().unwrap();
    assert!(
        line.contains("lock timeout") && !line.contains('\n'),
        "{line}"
    );
    let bound = Duration::from_millis(u64::from(nurse_clinic::view::LOCK_TIMEOUT_MS))
        + Duration::from_secs(3);
    assert!(took < bound, "answered after {took:?}");
    self::db(|| admin.batch_execute("ROLLBACK").unwrap());
    let (status, _) = s.call("GET", "/api/clinic/patients", None).await;
    assert_eq!(status, 200);
    self::db(|| drop(admin));
}

/// Issue 29: a clinic schema with row-level security switched off, or a policy changed, was
/// served as if nothing had happened. The view checks before it starts (exit 2) and before
/// each request (503), naming what differs.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_view_refuses_a_clinic_whose_row_level_security_was_changed() {
    let (cluster, db, url) = self::db(|| {
        let (cluster, db) = clinic("rls_changed");
        let mut a = clinic_fill::device(&cluster, &db, "rls-changed-a");
        clinic_fill::patient(&mut a, "P-001", "right");
        let url = clinic_fill::therapist(&cluster, &db, "rls_changed_therapist");
        (cluster, db, url)
    });
    let mut admin = self::db(|| cluster.admin(&db));
    self::db(|| {
        admin
            .batch_execute("ALTER TABLE clinic.patients DISABLE ROW LEVEL SECURITY")
            .unwrap();
        ui_refused(&url, "row-level security is off on clinic.patients");
        admin
            .batch_execute("ALTER TABLE clinic.patients ENABLE ROW LEVEL SECURITY")
            .unwrap();
    });
    let s = UiServer::start_with("clinic-rls", LOOPBACK, &[("NURSE_UI_CLINIC", &url)]);
    let (status, _) = s.call("GET", "/api/clinic/patients", None).await;
    assert_eq!(status, 200);
    self::db(|| {
        admin
            .batch_execute("ALTER POLICY device_own ON clinic.sessions USING (true)")
            .unwrap();
    });
    let (status, doc) = s.call("GET", "/api/clinic/patients", None).await;
    assert_eq!(status, 503, "{doc}");
    let line = doc["error"].as_str().unwrap();
    assert!(
        line.contains("the policy device_own on clinic.sessions was changed"),
        "{line}"
    );
    self::db(|| {
        admin
            .batch_execute(
                "ALTER POLICY device_own ON clinic.sessions
                     USING (device_id = (SELECT clinic.current_device()))",
            )
            .unwrap();
    });
    let (status, _) = s.call("GET", "/api/clinic/patients", None).await;
    assert_eq!(status, 200);
    self::db(|| drop(admin));
}

/// Issue 29: a session of 1,000,000 repetitions was taken and its latest-session answer (78 MB)
/// froze the therapist's tab. The clinic takes at most the device's 1000, and the answer holds
/// a page of them (100 unless asked, 200 at most) with their total.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_latest_session_is_answered_a_page_of_repetitions_at_a_time() {
    let (patient, url) = self::db(|| {
        let (cluster, db) = clinic("paged");
        let mut a = clinic_fill::device(&cluster, &db, "paged-a");
        let p = clinic_fill::patient(&mut a, "P-001", "right");
        let mut f = completed(1, 1.0, 0.5, [40.0, 30.0]);
        f.repetitions = 1000;
        clinic_fill::session(&mut a, p, &f);
        let url = clinic_fill::therapist(&cluster, &db, "paged_therapist");
        (p, url)
    });
    let s = UiServer::start_with("clinic-paged", LOOPBACK, &[("NURSE_UI_CLINIC", &url)]);
    let latest = format!("/api/clinic/patients/{patient}/latest");
    let (status, doc) = s.call("GET", &latest, None).await;
    assert_eq!(status, 200, "{doc}");
    assert_eq!(doc["repetitions_total"], 1000);
    assert_eq!(doc["repetitions_offset"], 0);
    let reps = doc["repetitions"].as_array().unwrap();
    assert_eq!(
        reps.len(),
        nurse_clinic::view::DEFAULT_REPETITIONS_PAGE as usize
    );
    assert_eq!(reps[0]["repetition"], 1);
    let (status, doc) = s
        .call("GET", &format!("{latest}?offset=900&limit=200"), None)
        .await;
    assert_eq!(status, 200, "{doc}");
    let reps = doc["repetitions"].as_array().unwrap();
    assert_eq!(reps.len(), 100);
    assert_eq!(reps[0]["repetition"], 901);
    assert_eq!(reps[99]["repetition"], 1000);
    for bad in ["limit=201", "limit=0", "offset=-1", "limit=many"] {
        let (status, doc) = s.call("GET", &format!("{latest}?{bad}"), None).await;
        assert_eq!(status, 400, "{bad}: {doc}");
        let line = doc["error"].as_str().unwrap();
        assert!(!line.contains('\n'), "{line}");
    }
}

/// Issue 28: the view's VARONE and hand figures in the JSON API (the trend, the latest session,
/// the dashboard), VARONE prescriptions written under the therapist's name and refused off the
/// scale, and a session's log: as a download of its size, 404 for a session without one, 400
/// for an id that is not one (the bytes themselves: `ui_browser.rs`).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn varone_figures_prescriptions_and_the_log_through_the_api() {
    use nurse_store::{HandFigures, VaroneFigures};
    let log = vec![7u8; 3000];
    let (_cluster, patient, first, latest, url) = self::db(|| {
        let (cluster, db) = clinic("varone");
        let mut a = clinic_fill::device(&cluster, &db, "varone-a");
        let p = clinic_fill::patient(&mut a, "P-001", "right");
        let first = clinic_fill::session(&mut a, p, &completed(1, 2.0, 1.0, [30.0, 20.0]));
        let wrist = Figures {
            varone: Some(VaroneFigures {
                motion: "deviation".into(),
                levels: [0, 6, 1],
                rms_error_deg: Some(1.25),
                range_of_motion_deg: Some([3.0, 17.5, 2.0]),
                sparc: Some(-1.5),
            }),
            hand: Some(HandFigures {
                mean_speed_mm_s: 52.0,
                peak_speed_mm_s: 130.0,
                sparc: None,
            }),
            ..completed(2, 1.0, 0.9, [31.0, 21.0])
        };
        let mut record = clinic_fill::session_record(p, &wrist);
        record.log = Some((record.id, log.clone()));
        nurse_clinic::push::push_session(&mut a, &record, 1 << 20).unwrap();
        let url = clinic_fill::therapist(&cluster, &db, "varone_therapist");
        (cluster, p, first.id, record.id, url)
    });
    let s = UiServer::start_with("clinic-varone", LOOPBACK, &[("NURSE_UI_CLINIC", &url)]);
    let base = format!("/api/clinic/patients/{patient}");
    let (status, trend) = s.call("GET", &format!("{base}/progress"), None).await;
    assert_eq!(status, 200, "{trend}");
    let sessions = trend["sessions"].as_array().unwrap();
    assert_eq!(
        (sessions[0]["varone"].clone(), sessions[0]["hand"].clone()),
        (Value::Null, Value::Null)
    );
    let v = &sessions[1]["varone"];
    assert_eq!(
        (v["motion"].as_str(), v["levels"].clone()),
        (Some("deviation"), json!([0, 6, 1]))
    );
    assert_eq!(v["range_of_motion_deg"], json!([3.0, 17.5, 2.0]));
    assert!(close(v["rms_error_deg"].as_f64().unwrap(), 1.25));
    assert_eq!(
        sessions[1]["hand"],
        json!({"mean_speed_mm_s": 52.0, "peak_speed_mm_s": 130.0, "sparc": null})
    );
    let (_, detail) = s.call("GET", &format!("{base}/latest"), None).await;
    assert_eq!(detail["varone"], *v);
    assert_eq!(detail["log_bytes"], 3000);
    let (_, board) = s.call("GET", "/api/clinic/patients", None).await;
    assert_eq!(
        board["patients"][0]["last_session"]["varone_rms_error_deg"],
        1.25
    );

    // VARONE levels: written under the therapist's name, listed newest first; off the scale
    // or not three of them, refused with nothing written.
    let rx_path = format!("{base}/varone-prescriptions");
    let (status, rx) = s
        .call("POST", &rx_path, Some(&json!({"levels": [2, 3, 4]})))
        .await;
    assert_eq!(status, 201, "{rx}");
    assert_eq!(
        (rx["levels"].clone(), rx["prescribed_by"].as_str()),
        (json!([2, 3, 4]), Some("varone_therapist"))
    );
    let (status, doc) = s
        .call("POST", &rx_path, Some(&json!({"levels": [2, 11, 4]})))
        .await;
    refused(status, &doc, "VARONE level 11 is outside 0 to 10");
    let (status, doc) = s
        .call("POST", &rx_path, Some(&json!({"levels": [2, 3]})))
        .await;
    assert_eq!(status, 400, "{doc}");
    let (_, shown) = s.call("GET", &base, None).await;
    assert_eq!(
        shown["varone_prescriptions"].as_array().unwrap().len(),
        1,
        "{shown}"
    );

    // The log, as a download.
    let log_path = format!("{base}/sessions/{latest}/log");
    let bearer = format!("Bearer {}", s.token.as_deref().unwrap_or_default());
    let headers: Vec<(&str, &str)> = if s.token.is_some() {
        vec![("authorization", &bearer)]
    } else {
        Vec::new()
    };
    let (status, answer, _) = s.call_headers("GET", &log_path, None, &headers).await;
    assert_eq!(status, 200);
    assert!(
        answer["content-disposition"]
            .to_str()
            .unwrap()
            .contains(&format!("nurse-session-{latest}.mcap"))
    );
    assert_eq!(
        answer["content-length"].to_str().unwrap(),
        log.len().to_string()
    );
    let (status, doc) = s
        .call("GET", &format!("{base}/sessions/{first}/log"), None)
        .await;
    assert_eq!(status, 404, "{doc}");
    let (status, doc) = s
        .call("GET", &format!("{base}/sessions/not-a-uuid/log"), None)
        .await;
    refused(status, &doc, "not a record id");
}
