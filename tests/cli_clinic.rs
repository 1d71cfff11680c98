//! `nurse-ctl clinic`: the clinic's PostgreSQL database on a throwaway cluster (see
//! `tests/cluster`): init and upgrade, devices registered and revoked, and row-level security
//! as the database enforces it, whatever client a credential is used with.

mod cluster;
mod common;

use std::process::Output;

use cluster::Cluster;
use common::{Scratch, refused};
use postgres::Client;
use serde_json::Value;
use uuid::Uuid;

/// A test's own database on the shared cluster, and a data folder for nurse-ctl.
struct Clinic {
    cluster: std::sync::Arc<Cluster>,
    db: String,
    scratch: Scratch,
}

impl Clinic {
    fn new(name: &str) -> Self {
        let cluster = cluster::shared();
        let db = cluster.new_database(&format!("clinic_{name}"));
        Self {
            cluster,
            db,
            scratch: Scratch::new(&format!("clinic-{name}")),
        }
    }

    /// `nurse-ctl clinic ARGS --db <the administrator's URL>`.
    fn run(&self, args: &[&str]) -> Output {
        self.run_as_url(args, &self.cluster.admin_url(&self.db))
    }

    fn run_as_url(&self, args: &[&str], url: &str) -> Output {
        let mut all = vec!["clinic"];
        all.extend_from_slice(args);
        // The URL through the environment, as docs/clinic.md recommends.
        self.scratch
            .command(&all)
            .env("NURSE_CLINIC_DB", url)
            .output()
            .expect("nurse-ctl runs")
    }

    /// `nurse-ctl --json clinic ARGS`, which must succeed.
    fn json(&self, args: &[&str]) -> Value {
        let mut all = vec!["--json"];
        all.extend_from_slice(args);
        common::json_of(args, &self.run(&all))
    }

    fn init(&self) -> Value {
        self.json(&["init"])
    }

    /// Registers device `name` and logs in with its credential.
    fn device(&self, name: &str) -> (Value, Client) {
        let credential = self.json(&["add-device", name]);
        let client = self.login(&credential);
        (credential, client)
    }

    fn login(&self, credential: &Value) -> Client {
        self.cluster.connect(
            credential["role"].as_str().unwrap(),
            credential["password"].as_str().unwrap(),
            &self.db,
        )
    }

    fn admin(&self) -> Client {
        self.cluster.admin(&self.db)
    }

    /// A therapist's login: a role of the clinic's, granted `nurse_therapist`.
    fn therapist(&self, name: &str) -> Client {
        self.admin()
            .batch_execute(&format!(
                "CREATE ROLE {name} LOGIN PASSWORD 'therapist-test' IN ROLE nurse_therapist"
            ))
            .unwrap();
        self.cluster.connect(name, "therapist-test", &self.db)
    }
}

/// The schema's objects and applied migrations: what "untouched" compares.
fn fingerprint(client: &mut Client) -> Vec<String> {
    client
        .query(
            "SELECT c.relname::text || ':' || c.relkind::text FROM pg_class c
             JOIN pg_namespace n ON n.oid = c.relnamespace WHERE n.nspname = 'clinic'
             UNION ALL SELECT 'migration ' || version || ' ' || name FROM clinic.schema_history
             UNION ALL SELECT 'role ' || rolname FROM pg_roles
                       WHERE rolname IN ('nurse_device', 'nurse_therapist')
             ORDER BY 1",
            &[],
        )
        .unwrap()
        .iter()
        .map(|r| r.get(0))
        .collect()
}

/// A patient written as the device writes one: through the schema's function (V4).
fn add_patient(device: &mut Client, pseudonym: &str) -> Uuid {
    let id = Uuid::new_v4();
    device
        .execute(
            "SELECT clinic.push_patient($1, $2, 'right', 300, 367.5)",
            &[&id, &pseudonym],
        )
        .unwrap();
    id
}

fn add_session(device: &mut Client, patient: Uuid, seq: i64) -> Result<Uuid, postgres::Error> {
    push_session(device, Uuid::new_v4(), patient, seq, 1.25)
}

/// A completed session `id` of RMS error `rms_mm`, through the schema's function (V4).
fn push_session(
    device: &mut Client,
    id: Uuid,
    patient: Uuid,
    seq: i64,
    rms_mm: f64,
) -> Result<Uuid, postgres::Error> {
    device.execute(
        "SELECT clinic.push_session($1, $2, $3, 'circle', now(), now(), 'completed', NULL,
                                    10, 10, 1000, $4, 3.5, NULL)",
        &[&id, &seq, &patient, &rms_mm],
    )?;
    Ok(id)
}

fn count(client: &mut Client, table: &str) -> i64 {
    client
        .query_one(&format!("SELECT count(*) FROM clinic.{table}"), &[])
        .unwrap()
        .get(0)
}

/// The server's message of a failed statement.
fn db_message(err: &postgres::Error) -> String {
    err.as_db_error()
        .map_or_else(|| err.to_string(), |db| db.message().to_owned())
}

#[test]
fn init_creates_the_schema_once_and_again_changes_nothing() {
    let clinic = Clinic::new("init");
    let first = clinic.init();
    assert_eq!(first["from_version"], 0);
    let version = first["version"].as_i64().unwrap();
    assert!(version >= 2, "{first}");
    assert_eq!(first["applied"].as_array().unwrap().len() as i64, version);
    let before = fingerprint(&mut clinic.admin());

    let again = clinic.init();
    assert_eq!(again["from_version"], version);
    assert_eq!(again["applied"], serde_json::json!([]));
    assert_eq!(fingerprint(&mut clinic.admin()), before);
    for table in [
        "devices",
        "patients",
        "prescriptions",
        "sessions",
        "session_repetitions",
    ] {
        assert!(
            before.contains(&format!("{table}:r")),
            "{table} in {before:?}"
        );
    }
    // The human form says so too.
    let out = clinic.run(&["init"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("up to date"));
}

/// A database of an earlier nurse-ctl (only migration 1) is brought up to date, keeping its
/// rows.
#[test]
fn init_upgrades_an_older_schema() {
    let clinic = Clinic::new("upgrade");
    let mut admin = clinic.admin();
    let old = nurse_clinic::schema::init_up_to(&mut admin, 1).unwrap();
    assert_eq!((old.from_version, old.version), (0, 1));
    admin
        .execute(
            "INSERT INTO clinic.devices (name, role_name) VALUES ('old', 'nurse_device_old')",
            &[],
        )
        .unwrap();
    // A device cannot be registered on it before the upgrade.
    refused(
        &clinic.run(&["add-device", "early"]),
        "run nurse-ctl clinic init first",
    );
    let report = clinic.init();
    assert_eq!(report["from_version"], 1);
    let applied = report["applied"].as_array().unwrap();
    assert_eq!(
        applied.len() as i64,
        report["version"].as_i64().unwrap() - 1
    );
    assert!(applied[0].as_str().unwrap().starts_with("V2__"), "{report}");
    assert_eq!(count(&mut admin, "devices"), 1);
    clinic.device("upgraded");
}

/// Two administrators running init at once: each migration is applied once, both succeed.
#[test]
fn two_inits_at_once_apply_each_migration_once() {
    let clinic = Clinic::new("concurrent");
    let reports: Vec<Value> = std::thread::scope(|scope| {
        let runs: Vec<_> = (0..2).map(|_| scope.spawn(|| clinic.init())).collect();
        runs.into_iter().map(|r| r.join().unwrap()).collect()
    });
    let applied: usize = reports
        .iter()
        .map(|r| r["applied"].as_array().unwrap().len())
        .sum();
    assert_eq!(
        applied as i64,
        reports[0]["version"].as_i64().unwrap(),
        "{reports:?}"
    );
    assert_eq!(
        count(&mut clinic.admin(), "schema_history"),
        reports[0]["version"].as_i64().unwrap()
    );
}

#[test]
fn a_schema_newer_than_this_build_is_refused_untouched() {
    let clinic = Clinic::new("too_new");
    let version = clinic.init()["version"].as_i64().unwrap();
    let mut admin = clinic.admin();
    let newer = version as i32 + 1;
    admin
        .execute(
            "INSERT INTO clinic.schema_history (version, name, applied_on, checksum)
             VALUES ($1, 'from_the_future', '2030-01-01T00:00:00Z', '1')",
            &[&newer],
        )
        .unwrap();
    let before = fingerprint(&mut admin);
    refused(
        &clinic.run(&["init"]),
        &format!("version {newer}, newer than this nurse-ctl"),
    );
    refused(
        &clinic.run(&["add-device", "future"]),
        "newer than this nurse-ctl",
    );
    assert_eq!(fingerprint(&mut admin), before);
    assert_eq!(count(&mut admin, "devices"), 0);
}

#[test]
fn a_device_is_registered_and_revoked_and_its_rows_stay() {
    let clinic = Clinic::new("devices");
    clinic.init();
    let (credential, mut device) = clinic.device("home-1");
    assert_eq!(credential["device"], "home-1");
    let role = credential["role"].as_str().unwrap().to_owned();
    assert!(
        role.starts_with("nurse_device_") && !role.contains("home"),
        "{role}"
    );
    let device_id: Uuid = credential["device_id"].as_str().unwrap().parse().unwrap();
    assert_eq!(credential["password"].as_str().unwrap().len(), 48);
    let me: Option<Uuid> = device
        .query_one("SELECT clinic.current_device()", &[])
        .unwrap()
        .get(0);
    assert_eq!(me, Some(device_id));
    let patient = add_patient(&mut device, "P-001");
    add_session(&mut device, patient, 1).unwrap();

    // The human form shows the password once, with the warning.
    let out = clinic.run(&["add-device", "home-2"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("shown this once"));
    refused(&clinic.run(&["add-device", "home-1"]), "already registered");
    refused(&clinic.run(&["add-device", "Home 1"]), "lower-case letters");

    let revoked = clinic.json(&["revoke-device", "home-1"]);
    assert_eq!(revoked["role"], role.as_str());
    assert_eq!(revoked["connections_ended"], 1);
    // The open connection was ended, and the credential no longer logs in.
    assert!(device.query_one("SELECT 1", &[]).is_err());
    let err = clinic
        .cluster
        .try_connect(&role, credential["password"].as_str().unwrap(), &clinic.db)
        .err()
        .expect("a revoked credential cannot log in");
    assert!(
        db_message(&err).contains("password authentication failed"),
        "{err}"
    );
    // Its rows stay, and revoking again keeps the first time.
    let mut admin = clinic.admin();
    assert_eq!(count(&mut admin, "patients"), 1);
    assert_eq!(count(&mut admin, "sessions"), 1);
    let again = clinic.json(&["revoke-device", "home-1"]);
    assert_eq!(again["revoked_at"], revoked["revoked_at"]);
    assert_eq!(again["connections_ended"], 0);
    refused(
        &clinic.run(&["add-device", "home-1"]),
        "registered and revoked",
    );
    refused(
        &clinic.run(&["revoke-device", "nobody"]),
        "no device 'nobody'",
    );
}

#[test]
fn a_device_sees_and_writes_only_its_own_rows() {
    let clinic = Clinic::new("rls");
    clinic.init();
    let (a_cred, mut a) = clinic.device("rls-a");
    let (b_cred, mut b) = clinic.device("rls-b");
    let b_id: Uuid = b_cred["device_id"].as_str().unwrap().parse().unwrap();
    let a_patient = add_patient(&mut a, "P-A");
    let b_patient = add_patient(&mut b, "P-B");
    add_session(&mut a, a_patient, 1).unwrap();
    let b_session = add_session(&mut b, b_patient, 1).unwrap();

    // Reading: only its own rows, and only its own device.
    for (client, own) in [(&mut a, "P-A"), (&mut b, "P-B")] {
        let seen: Vec<String> = client
            .query("SELECT pseudonym FROM clinic.patients", &[])
            .unwrap()
            .iter()
            .map(|r| r.get(0))
            .collect();
        assert_eq!(seen, [own]);
        assert_eq!(count(client, "sessions"), 1);
        assert_eq!(count(client, "devices"), 1);
    }
    let by_id = a
        .query("SELECT 1 FROM clinic.sessions WHERE id = $1", &[&b_session])
        .unwrap();
    assert!(by_id.is_empty(), "A reads B's session by its id");

    // Writing B's rows: an error, and B's rows unchanged. A device has no write privilege on
    // any table (V4): it writes through the schema's functions, which write its own rows only.
    let err = a
        .execute(
            "INSERT INTO clinic.patients (id, device_id, pseudonym, arm, upper_arm_mm, forearm_mm)
             VALUES ($1, $2, 'P-X', 'left', 300, 360)",
            &[&Uuid::new_v4(), &b_id],
        )
        .unwrap_err();
    assert!(db_message(&err).contains("permission denied"), "{err}");
    let err = add_session(&mut a, b_patient, 2).unwrap_err();
    assert!(db_message(&err).contains("foreign key"), "{err}");
    let err = push_session(&mut a, b_session, a_patient, 9, 0.0).unwrap_err();
    assert!(
        db_message(&err).contains("is another device's record"),
        "{err}"
    );
    let err = a
        .execute(
            "UPDATE clinic.sessions SET rms_error_mm = 0 WHERE id = $1",
            &[&b_session],
        )
        .unwrap_err();
    assert!(db_message(&err).contains("permission denied"), "{err}");
    let rms: f64 = b
        .query_one(
            "SELECT rms_error_mm FROM clinic.sessions WHERE id = $1",
            &[&b_session],
        )
        .unwrap()
        .get(0);
    assert_eq!(rms, 1.25);
    // A device reads prescriptions but does not write them, nor register devices.
    let err = a
        .execute(
            "INSERT INTO clinic.prescriptions (patient_id, exercise) VALUES ($1, 'circle')",
            &[&a_patient],
        )
        .unwrap_err();
    assert!(db_message(&err).contains("permission denied"), "{err}");
    refused(
        &clinic.run_as_url(
            &["add-device", "rogue"],
            &clinic.cluster.url(
                a_cred["role"].as_str().unwrap(),
                a_cred["password"].as_str().unwrap(),
                &clinic.db,
            ),
        ),
        "administrator",
    );

    // The therapist sees both devices' rows and prescribes, but writes no session.
    let mut therapist = clinic.therapist("rls_therapist");
    assert_eq!(count(&mut therapist, "patients"), 2);
    assert_eq!(count(&mut therapist, "sessions"), 2);
    assert_eq!(count(&mut therapist, "devices"), 2);
    therapist
        .execute(
            "INSERT INTO clinic.prescriptions (patient_id, exercise, scale, repetitions)
             VALUES ($1, 'figure-eight', 0.8, 3)",
            &[&a_patient],
        )
        .unwrap();
    let prescribed_by: String = a
        .query_one("SELECT prescribed_by::text FROM clinic.prescriptions", &[])
        .unwrap()
        .get(0);
    assert_eq!(prescribed_by, "rls_therapist");
    assert_eq!(count(&mut b, "prescriptions"), 0);
    let err = add_session(&mut therapist, a_patient, 5).unwrap_err();
    assert!(db_message(&err).contains("permission denied"), "{err}");
    let err = therapist
        .execute("UPDATE clinic.patients SET arm = 'left'", &[])
        .unwrap_err();
    assert!(db_message(&err).contains("permission denied"), "{err}");
}

#[test]
fn a_malformed_url_and_a_wrong_password_are_refused_in_one_line() {
    let clinic = Clinic::new("bad_input");
    let out = clinic.run_as_url(
        &["init"],
        "postgresql://nurse_admin:s3cret@host:notaport/clinic",
    );
    refused(&out, "not a PostgreSQL connection URL");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("s3cret"));
    let wrong = clinic
        .cluster
        .url(cluster::ADMIN, "not-the-password", &clinic.db);
    let out = clinic.run_as_url(&["init"], &wrong);
    refused(&out, "password authentication failed");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("not-the-password"));
    // A unix socket has no TLS: requiring it there is refused, not ignored.
    let tls = format!("{}&sslmode=require", clinic.cluster.admin_url(&clinic.db));
    refused(
        &clinic.run_as_url(&["init"], &tls),
        "server does not support TLS",
    );
    // Nothing was written: the database has no clinic schema.
    let has_schema: bool = clinic
        .admin()
        .query_one("SELECT to_regnamespace('clinic') IS NOT NULL", &[])
        .unwrap()
        .get(0);
    assert!(!has_schema);
    // With --json the refusal is also a JSON document on stdout.
    let mut args = vec!["--json", "clinic", "add-device", "x"];
    args.extend(["--db", "postgresql://a:b@h:0x/d"]);
    let out = clinic.scratch.run(&args);
    refused(&out, "--db: not a PostgreSQL connection URL");
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(doc["error"].as_str().unwrap().contains("--db"));
}

/// TLS to the clinic: the server takes TCP connections with TLS only; with `sslmode=require`
/// the client encrypts and verifies the server's certificate against its trust store.
#[test]
fn tls_is_used_and_the_certificate_verified() {
    let clinic = Clinic::new("tls");
    let url = |sslmode| {
        clinic
            .cluster
            .tcp_url(cluster::ADMIN, cluster::ADMIN_PASSWORD, &clinic.db, sslmode)
    };
    // The test certificate is in no trust store of the system's: refused, no fallback.
    refused(
        &clinic.run_as_url(&["init"], &url("require")),
        "certificate verify failed",
    );
    // Trusted (OpenSSL's SSL_CERT_FILE): init over TLS; the server takes no other TCP login.
    let args = ["--json", "clinic", "init"];
    let out = clinic
        .scratch
        .command(&args)
        .env("NURSE_CLINIC_DB", url("require"))
        .env("SSL_CERT_FILE", clinic.cluster.ca_file())
        .output()
        .unwrap();
    let report = common::json_of(&args, &out);
    assert_eq!(report["from_version"], 0);
    refused(
        &clinic.run_as_url(&["init"], &url("disable")),
        "no encryption",
    );
}

/// The clinic's own authority named in `[clinic] ca_file` is trusted besides the system's
/// store (no `SSL_CERT_FILE`), the name still verified; a file that holds no certificate is
/// refused naming it, with nothing written.
#[test]
fn the_clinic_authority_of_the_configuration_is_trusted() {
    let clinic = Clinic::new("ca_file");
    let url = |host: &str| {
        clinic
            .cluster
            .tcp_url(
                cluster::ADMIN,
                cluster::ADMIN_PASSWORD,
                &clinic.db,
                "require",
            )
            .replace("localhost", host)
    };
    let config = |ca: &std::path::Path| {
        let path = clinic
            .scratch
            .0
            .join(format!("ca-{}.toml", ca.file_name().unwrap().display()));
        let text = format!("[clinic]\nca_file = {:?}\n", ca.display().to_string());
        std::fs::write(&path, text).unwrap();
        path
    };
    let trusted = config(&clinic.cluster.ca_file());
    let run = |config: &std::path::Path, url: &str| {
        clinic
            .scratch
            .command(&[
                "--config",
                config.to_str().unwrap(),
                "--json",
                "clinic",
                "init",
            ])
            .env("NURSE_CLINIC_DB", url)
            .env_remove("SSL_CERT_FILE")
            .output()
            .unwrap()
    };
    // The certificate is for `localhost`: the loopback address by number is another name.
    refused(
        &run(&trusted, &url("127.0.0.1")),
        "certificate verify failed",
    );
    let junk = clinic.scratch.0.join("junk.pem");
    std::fs::write(&junk, "not a certificate\n").unwrap();
    refused(&run(&config(&junk), &url("localhost")), "junk.pem");
    let out = run(&trusted, &url("localhost"));
    let report = common::json_of(&["clinic", "init"], &out);
    assert_eq!(report["from_version"], 0);
}

/// The clinic's half of a sync: the same push twice writes once, a later state replaces an
/// earlier one but an ended session is not set back to running, a log over the limit is left
/// out, and another device's record id is refused rather than overwritten.
#[test]
fn a_push_is_idempotent_and_never_takes_another_devices_record() {
    use nurse_clinic::push::{
        PatientRecord, RepetitionRecord, SessionRecord, push_patient, push_session,
    };
    let clinic = Clinic::new("push");
    clinic.init();
    let (_, mut a) = clinic.device("push-a");
    let (_, mut b) = clinic.device("push-b");
    let patient = PatientRecord {
        id: Uuid::new_v4(),
        pseudonym: "P-007".into(),
        arm: "left".into(),
        upper_arm_mm: 310.0,
        forearm_mm: 350.0,
    };
    assert!(push_patient(&mut a, &patient).unwrap());
    assert!(
        !push_patient(&mut a, &patient).unwrap(),
        "the same patient twice"
    );
    let running = SessionRecord {
        id: Uuid::new_v4(),
        device_seq: Some(1),
        patient_id: Some(patient.id),
        exercise: "circle".into(),
        started_at: "2026-12-01T10:00:00Z".into(),
        ended_at: None,
        stopped: "running".into(),
        reason: None,
        duration_s: None,
        planned_s: Some(20.0),
        samples: None,
        rms_error_mm: None,
        max_error_mm: None,
        summary_json: None,
        varone: None,
        hand: None,
        repetitions: Vec::new(),
        log: None,
    };
    let completed = SessionRecord {
        ended_at: Some("2026-12-01T10:00:21Z".into()),
        stopped: "completed".into(),
        duration_s: Some(20.0),
        samples: Some(8000),
        rms_error_mm: Some(0.62),
        max_error_mm: Some(1.4),
        summary_json: Some(r#"{"rms_error_mm": 0.62}"#.into()),
        repetitions: (1..=2)
            .map(|repetition| RepetitionRecord {
                id: Uuid::new_v4(),
                repetition,
                duration_s: Some(10.0),
                rms_error_mm: Some(0.6),
                max_error_mm: Some(1.4),
            })
            .collect(),
        log: Some((Uuid::new_v4(), vec![0x89, b'M', b'C', b'A', b'P'])),
        ..running.clone()
    };
    assert!(
        push_session(&mut a, &running, 1024)
            .unwrap()
            .session_written
    );
    let first = push_session(&mut a, &completed, 1024).unwrap();
    assert!(first.session_written && first.log_written);
    assert_eq!(first.repetitions_written, 2);
    let again = push_session(&mut a, &completed, 1024).unwrap();
    assert_eq!(
        (
            again.session_written,
            again.repetitions_written,
            again.log_written
        ),
        (false, 0, false),
        "the same push twice"
    );
    let late = push_session(&mut a, &running, 1024).unwrap();
    assert!(!late.session_written, "a late copy of the start");
    let stopped: String = a
        .query_one("SELECT stopped FROM clinic.sessions", &[])
        .unwrap()
        .get(0);
    assert_eq!(stopped, "completed");
    let mut admin = clinic.admin();
    assert_eq!(count(&mut admin, "sessions"), 1);
    assert_eq!(count(&mut admin, "session_repetitions"), 2);
    assert_eq!(count(&mut admin, "session_logs"), 1);

    // A log over the limit is left out, the session still written.
    let big = SessionRecord {
        id: Uuid::new_v4(),
        device_seq: None,
        log: Some((Uuid::new_v4(), vec![0; 2048])),
        repetitions: Vec::new(),
        ..completed.clone()
    };
    let pushed = push_session(&mut a, &big, 1024).unwrap();
    assert!(pushed.session_written && pushed.log_over_limit && !pushed.log_written);
    // A session never pushed takes the number after the device's last at the clinic.
    assert_eq!(
        (first.device_seq, again.device_seq, pushed.device_seq),
        (1, 1, 2)
    );

    // Device B sends records with A's ids: refused (by the policy, or by the check after an
    // upsert that found nothing to change), A's rows unchanged.
    let taken = |err: nurse_clinic::ClinicError| {
        let text = err.to_string();
        assert!(
            text.contains("another device's record") || text.contains("row-level security"),
            "{text}"
        );
    };
    let copy = PatientRecord {
        pseudonym: "P-X".into(),
        ..patient.clone()
    };
    taken(push_patient(&mut b, &copy).unwrap_err());
    let moved = PatientRecord {
        arm: "right".into(),
        ..copy
    };
    taken(push_patient(&mut b, &moved).unwrap_err());
    let mut stolen = completed.clone();
    stolen.patient_id = None;
    taken(push_session(&mut b, &stolen, 1024).unwrap_err());
    stolen.stopped = "fault".into();
    taken(push_session(&mut b, &stolen, 1024).unwrap_err());
    assert_eq!(count(&mut b, "sessions"), 0);
    assert_eq!(count(&mut admin, "sessions"), 2);
    let arm: String = admin
        .query_one(
            "SELECT arm FROM clinic.patients WHERE id = $1",
            &[&patient.id],
        )
        .unwrap()
        .get(0);
    assert_eq!(arm, "left");
}

/// Issue 29: a device's login could `LOCK TABLE clinic.sessions IN ACCESS EXCLUSIVE MODE` (its
/// UPDATE right sufficed), and every other device's sync and the therapists' view waited on it.
/// Since V4 a device has no write privilege on any table: no lock but ACCESS SHARE, no row
/// locks, and its own open transaction holds nothing another device waits on.
#[test]
fn a_device_cannot_lock_the_clinics_tables() {
    let clinic = Clinic::new("locks");
    clinic.init();
    let (a_cred, mut a) = clinic.device("lock-a");
    let (_, mut b) = clinic.device("lock-b");
    let a_patient = add_patient(&mut a, "P-A");
    for table in nurse_clinic::security::TABLES {
        for mode in [
            "ACCESS EXCLUSIVE",
            "EXCLUSIVE",
            "SHARE ROW EXCLUSIVE",
            "ROW EXCLUSIVE",
        ] {
            let mut tx = a.transaction().unwrap();
            let err = tx
                .batch_execute(&format!("LOCK TABLE clinic.{table} IN {mode} MODE"))
                .unwrap_err();
            assert!(
                db_message(&err).contains("permission denied"),
                "{table} {mode}: {err}"
            );
        }
        let mut tx = a.transaction().unwrap();
        let err = tx
            .batch_execute(&format!("SELECT 1 FROM clinic.{table} FOR KEY SHARE"))
            .unwrap_err();
        assert!(
            db_message(&err).contains("permission denied"),
            "{table}: {err}"
        );
    }
    // A's transaction left open in the middle of its own push: B pushes at once.
    let mut tx = a.transaction().unwrap();
    tx.execute(
        "SELECT clinic.push_session($1, NULL, $2, 'circle', now(), NULL, 'running', NULL,
                                    NULL, 10, NULL, NULL, NULL, NULL)",
        &[&Uuid::new_v4(), &a_patient],
    )
    .unwrap();
    let since = std::time::Instant::now();
    let b_patient = add_patient(&mut b, "P-B");
    add_session(&mut b, b_patient, 1).unwrap();
    assert!(
        since.elapsed() < std::time::Duration::from_secs(2),
        "B waited {:?} on A",
        since.elapsed()
    );
    tx.rollback().unwrap();
    // And a device's role logs in with timeouts (a client may change its own, not others').
    let settings: Vec<String> = clinic
        .admin()
        .query_one(
            "SELECT rolconfig::text[] FROM pg_roles WHERE rolname = $1",
            &[&a_cred["role"].as_str().unwrap()],
        )
        .unwrap()
        .get(0);
    for (key, value) in nurse_clinic::devices::ROLE_SETTINGS {
        assert!(settings.contains(&format!("{key}={value}")), "{settings:?}");
    }
    let shown: String = a.query_one("SHOW lock_timeout", &[]).unwrap().get(0);
    assert_eq!(shown, "5s");
}

/// Issue 29: NaN and Infinity passed V1's checks (in PostgreSQL `NaN > 0` is true), and a
/// session of 1,000,000 repetitions was taken. Finite figures only, and the device's own
/// bound of 1000 repetitions; a refusal names the record and the rule.
#[test]
fn nan_infinity_and_more_repetitions_than_a_device_plays_are_refused() {
    use nurse_clinic::ClinicError;
    use nurse_clinic::push::{PatientRecord, RepetitionRecord, SessionRecord};
    let clinic = Clinic::new("finite");
    clinic.init();
    let (_, mut a) = clinic.device("finite-a");
    let patient = add_patient(&mut a, "P-A");
    for bad in [f64::NAN, f64::INFINITY] {
        let err = nurse_clinic::push::push_patient(
            &mut a,
            &PatientRecord {
                id: Uuid::new_v4(),
                pseudonym: "P-NAN".into(),
                arm: "left".into(),
                upper_arm_mm: bad,
                forearm_mm: 360.0,
            },
        )
        .unwrap_err();
        assert!(matches!(err, ClinicError::Rejected(_)), "{err}");
        assert!(
            err.to_string().contains("patients_upper_arm_mm_finite"),
            "{err}"
        );
        for (column, rule) in [
            ("rms_error_mm", "sessions_rms_error_mm_finite"),
            ("duration_s", "sessions_duration_s_finite"),
        ] {
            let id = Uuid::new_v4();
            let err = a
                .execute(
                    &format!(
                        "SELECT clinic.push_session($1, NULL, $2, 'circle', now(), now(),
                             'completed', NULL, {}, 10, 10, {}, 1, NULL)",
                        if column == "duration_s" { "$3" } else { "1" },
                        if column == "rms_error_mm" { "$3" } else { "1" },
                    ),
                    &[&id, &patient, &bad],
                )
                .unwrap_err();
            assert!(db_message(&err).contains(rule), "{column} {bad}: {err}");
        }
    }
    // 1000 repetitions are the device's most; the 1001st is refused, naming the session.
    let session = SessionRecord {
        id: Uuid::new_v4(),
        device_seq: None,
        patient_id: Some(patient),
        exercise: "circle".into(),
        started_at: "2026-12-01T10:00:00Z".into(),
        ended_at: Some("2026-12-01T10:10:00Z".into()),
        stopped: "completed".into(),
        reason: None,
        duration_s: Some(600.0),
        planned_s: Some(600.0),
        samples: Some(1000),
        rms_error_mm: Some(0.5),
        max_error_mm: Some(1.0),
        summary_json: None,
        varone: None,
        hand: None,
        repetitions: (1..=1001)
            .map(|repetition| RepetitionRecord {
                id: Uuid::new_v4(),
                repetition,
                duration_s: Some(0.6),
                rms_error_mm: Some(0.5),
                max_error_mm: Some(1.0),
            })
            .collect(),
        log: None,
    };
    let err = nurse_clinic::push::push_session(&mut a, &session, 0).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, ClinicError::Rejected(_)), "{text}");
    assert!(
        text.starts_with(&format!(
            "session {} refused by the clinic: rule session_repetitions_repetition_bound",
            session.id
        )),
        "{text}"
    );
    assert_eq!(count(&mut clinic.admin(), "sessions"), 0, "all or nothing");
    let mut fine = session.clone();
    fine.repetitions.truncate(1000);
    nurse_clinic::push::push_session(&mut a, &fine, 0).unwrap();
    // A summary larger than 1 MiB.
    let mut huge = session.clone();
    huge.id = Uuid::new_v4();
    huge.repetitions.clear();
    huge.summary_json = Some(format!("{{\"pad\": \"{}\"}}", "x".repeat(1 << 20)));
    let err = nurse_clinic::push::push_session(&mut a, &huge, 0).unwrap_err();
    assert!(err.to_string().contains("sessions_summary_size"), "{err}");
    // A therapist's prescription: finite too.
    let mut therapist = clinic.therapist("finite_therapist");
    for (column, value) in [
        ("scale", "'NaN'"),
        ("scale", "'Infinity'"),
        ("duration_s", "'NaN'"),
    ] {
        let err = therapist
            .execute(
                &format!(
                    "INSERT INTO clinic.prescriptions (patient_id, exercise, {column})
                     VALUES ($1, 'circle', {value})"
                ),
                &[&patient],
            )
            .unwrap_err();
        assert!(
            db_message(&err).contains("_finite"),
            "{column} {value}: {err}"
        );
    }
    let err = therapist
        .execute(
            "INSERT INTO clinic.prescriptions (patient_id, exercise, center_x_mm, center_y_mm)
             VALUES ($1, 'circle', 'NaN', 0)",
            &[&patient],
        )
        .unwrap_err();
    assert!(
        db_message(&err).contains("prescriptions_center_finite"),
        "{err}"
    );
}

/// Issue 29: every device could list the others' role names in pg_roles, and a device's name
/// (its role's, `nurse_device_<name>`) may say whose home it is in. Role names are random now,
/// the name is in a column devices cannot read, `add-device` and `revoke-device` still take
/// the name, and V4 renames the roles of an existing clinic (the passwords kept).
#[test]
fn role_names_say_nothing_of_the_device() {
    let clinic = Clinic::new("role_names");
    let mut admin = clinic.admin();
    nurse_clinic::schema::init_up_to(&mut admin, 3).unwrap();
    // A device registered by an older nurse-ctl: its role named after it.
    admin
        .batch_execute(
            "CREATE ROLE \"nurse_device_rossi-home\" LOGIN PASSWORD 'old-password'
                 IN ROLE nurse_device;
             GRANT \"nurse_device_rossi-home\" TO CURRENT_USER;
             INSERT INTO clinic.devices (name, role_name)
                 VALUES ('rossi-home', 'nurse_device_rossi-home');
             CREATE ROLE \"nurse_device_verdi-home\" NOLOGIN IN ROLE nurse_device;
             GRANT \"nurse_device_verdi-home\" TO CURRENT_USER;
             INSERT INTO clinic.devices (name, role_name, revoked_at)
                 VALUES ('verdi-home', 'nurse_device_verdi-home', now());",
        )
        .unwrap();
    let report = clinic.init();
    // The revoked device is not one whose URL is to change (issue 29 review: it was listed).
    let renamed = report["renamed_roles"].as_array().unwrap();
    assert_eq!(renamed.len(), 1, "{report}");
    assert_eq!(renamed[0]["device"], "rossi-home");
    assert_eq!(renamed[0]["from"], "nurse_device_rossi-home");
    let role = renamed[0]["to"].as_str().unwrap().to_owned();
    assert!(
        role.starts_with("nurse_device_") && !role.contains("rossi"),
        "{role}"
    );
    // It keeps the device roles' timeouts, as add-device gives them.
    let settings: Vec<String> = admin
        .query_one(
            "SELECT rolconfig::text[] FROM pg_roles WHERE rolname = $1",
            &[&role],
        )
        .unwrap()
        .get(0);
    for (key, value) in nurse_clinic::devices::ROLE_SETTINGS {
        assert!(settings.contains(&format!("{key}={value}")), "{settings:?}");
    }
    // The password survives the rename; the old name no longer logs in.
    let mut old = clinic.cluster.connect(&role, "old-password", &clinic.db);
    assert!(
        clinic
            .cluster
            .try_connect("nurse_device_rossi-home", "old-password", &clinic.db)
            .is_err()
    );
    // A device registered now: a random role too.
    let (credential, mut bianchi) = clinic.device("bianchi-home");
    let new_role = credential["role"].as_str().unwrap();
    assert!(!new_role.contains("bianchi"), "{new_role}");
    for device in [&mut old, &mut bianchi] {
        let names: Vec<String> = device
            .query("SELECT rolname::text FROM pg_roles", &[])
            .unwrap()
            .iter()
            .map(|r| r.get(0))
            .collect();
        assert!(
            names.iter().all(|n| !n.contains("home")),
            "a device lists {names:?}"
        );
        let err = device
            .query("SELECT name FROM clinic.devices", &[])
            .unwrap_err();
        assert!(db_message(&err).contains("permission denied"), "{err}");
        let own: i64 = device
            .query_one("SELECT count(*) FROM clinic.devices", &[])
            .unwrap()
            .get(0);
        assert_eq!(own, 1);
    }
    // The old device syncs under its new role, and both are revoked by their names.
    add_patient(&mut old, "P-001");
    for name in ["rossi-home", "bianchi-home"] {
        let revoked = clinic.json(&["revoke-device", name]);
        assert!(
            !revoked["role"].as_str().unwrap().contains("home"),
            "{revoked}"
        );
    }
    assert!(
        old.query_one("SELECT 1", &[]).is_err(),
        "its connection ended"
    );
    // Run again, init renames nothing.
    assert_eq!(clinic.init()["renamed_roles"], serde_json::json!([]));
}

/// Issue 29: `clinic init` panicked (exit 101) on a migration history whose checksum was not a
/// number (refinery's `expect`); a date that is not RFC 3339 did the same. One line, exit 2.
#[test]
fn a_damaged_migration_history_is_refused_in_one_line() {
    let clinic = Clinic::new("history");
    clinic.init();
    let mut admin = clinic.admin();
    let before = fingerprint(&mut admin);
    for (column, value) in [("checksum", "not-a-number"), ("applied_on", "yesterday")] {
        let original: String = admin
            .query_one(
                &format!("SELECT {column} FROM clinic.schema_history WHERE version = 1"),
                &[],
            )
            .unwrap()
            .get(0);
        admin
            .execute(
                &format!("UPDATE clinic.schema_history SET {column} = $1 WHERE version = 1"),
                &[&value],
            )
            .unwrap();
        let out = clinic.run(&["init"]);
        refused(
            &out,
            &format!("migration history (clinic.schema_history) is damaged: version 1: {column}"),
        );
        assert!(String::from_utf8_lossy(&out.stderr).contains(value));
        assert_eq!(fingerprint(&mut admin), before);
        admin
            .execute(
                &format!("UPDATE clinic.schema_history SET {column} = $1 WHERE version = 1"),
                &[&original],
            )
            .unwrap();
    }
    assert!(clinic.init()["applied"].as_array().unwrap().is_empty());
}

/// Found with issue 29: a session holding a clinic table open (a device's plain SELECT in a
/// transaction left open) made `clinic init` wait for ever on the migration's lock, and every
/// later session queue behind it. `init`, `add-device` and `revoke-device` now wait at most
/// their lock timeout and fail with nothing changed.
#[test]
fn init_and_add_device_wait_at_most_their_lock_timeout() {
    let clinic = Clinic::new("init_lock");
    let mut admin = clinic.admin();
    nurse_clinic::schema::init_up_to(&mut admin, 3).unwrap();
    let mut holder = clinic.admin();
    let bound =
        std::time::Duration::from_secs(u64::from(nurse_clinic::schema::INIT_LOCK_TIMEOUT_S) + 5);
    for (lock, args) in [
        (
            "LOCK TABLE clinic.sessions IN ACCESS SHARE MODE",
            &["init"][..],
        ),
        (
            "LOCK TABLE clinic.devices IN SHARE MODE",
            &["add-device", "late"][..],
        ),
    ] {
        if args[0] == "add-device" {
            clinic.init();
        }
        let mut tx = holder.transaction().unwrap();
        tx.batch_execute(lock).unwrap();
        let since = std::time::Instant::now();
        let out = clinic.run(args);
        let took = since.elapsed();
        assert_eq!(out.status.code(), Some(1), "{args:?}: {out:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
        assert!(stderr.contains("lock timeout"), "{stderr}");
        assert!(took < bound, "{args:?} took {took:?}");
        tx.rollback().unwrap();
        if args[0] == "init" {
            let version = nurse_clinic::schema::installed_version(&mut admin).unwrap();
            assert_eq!(version, 3, "the refused init changed nothing");
        }
    }
    assert_eq!(count(&mut admin, "devices"), 0);
    clinic.device("late");
}

/// Issue 28: migration V5 keeps V4's `push_session`, so that the call an older device makes is
/// still accepted, writing the session without VARONE's figures; `push_session_v5` carries them, idempotent as V4's, held to the same rules.
#[test]
fn an_older_devices_push_is_accepted_and_a_newer_one_carries_varone() {
    use nurse_clinic::push::{SessionRecord, push_session as push};
    use nurse_store::{HandFigures, VaroneFigures};
    let clinic = Clinic::new("varone_push");
    let mut admin = clinic.admin();
    assert_eq!(clinic.init()["version"], 5);
    let (_, mut device) = clinic.device("varone-push");
    let patient = add_patient(&mut device, "P-028");
    // V4's call, as a nurse-ctl of V4 sends it (`push_session` above): accepted, twice.
    let before = push_session(&mut device, Uuid::new_v4(), patient, 1, 1.25).unwrap();
    let after = push_session(&mut device, Uuid::new_v4(), patient, 2, 1.5).unwrap();
    for id in [before, after] {
        let row = admin
            .query_one(
                "SELECT varone_motion, hand_mean_speed_mm_s FROM clinic.sessions WHERE id = $1",
                &[&id],
            )
            .unwrap();
        let (motion, mean): (Option<String>, Option<f64>) = (row.get(0), row.get(1));
        assert_eq!((motion, mean), (None, None));
    }
    assert_eq!(count(&mut admin, "sessions"), 2);

    let varone = VaroneFigures {
        motion: "flexion".into(),
        levels: [3, 2, 5],
        rms_error_deg: Some(1.75),
        range_of_motion_deg: Some([4.5, 6.25, 38.0]),
        sparc: Some(-1.62),
    };
    let hand = HandFigures {
        mean_speed_mm_s: 48.5,
        peak_speed_mm_s: 121.0,
        sparc: Some(-1.9),
    };
    let record = SessionRecord {
        id: Uuid::new_v4(),
        device_seq: None,
        patient_id: Some(patient),
        exercise: "circle".into(),
        started_at: "2026-12-22T10:00:00Z".into(),
        ended_at: Some("2026-12-22T10:00:30Z".into()),
        stopped: "completed".into(),
        reason: None,
        duration_s: Some(30.0),
        planned_s: Some(30.0),
        samples: Some(1500),
        rms_error_mm: Some(0.4),
        max_error_mm: Some(1.1),
        summary_json: None,
        varone: Some(varone.clone()),
        hand: Some(hand),
        repetitions: Vec::new(),
        log: None,
    };
    let first = push(&mut device, &record, 1024).unwrap();
    assert!(first.session_written);
    assert_eq!(first.device_seq, 3, "after the device's last at the clinic");
    assert!(
        !push(&mut device, &record, 1024).unwrap().session_written,
        "the same push twice"
    );
    let r = admin
        .query_one(
            "SELECT varone_motion, varone_levels, varone_rms_error_deg,
                    ARRAY[varone_rom_pronosupination_deg, varone_rom_deviation_deg,
                          varone_rom_flexion_deg],
                    varone_sparc, hand_mean_speed_mm_s, hand_peak_speed_mm_s, hand_sparc
             FROM clinic.sessions WHERE id = $1",
            &[&record.id],
        )
        .unwrap();
    assert_eq!(r.get::<_, String>(0), "flexion");
    assert_eq!(r.get::<_, Vec<i32>>(1), [3, 2, 5]);
    assert_eq!(r.get::<_, f64>(2), 1.75);
    assert_eq!(r.get::<_, Vec<f64>>(3), [4.5, 6.25, 38.0]);
    assert_eq!(
        (
            r.get::<_, f64>(4),
            r.get::<_, f64>(5),
            r.get::<_, f64>(6),
            r.get::<_, f64>(7)
        ),
        (-1.62, 48.5, 121.0, -1.9)
    );
    // A newer copy (its VARONE figures changed) replaces the older one.
    let mut amended = record.clone();
    amended.varone.as_mut().unwrap().rms_error_deg = Some(1.5);
    assert!(push(&mut device, &amended, 1024).unwrap().session_written);

    // The figures are held to the clinic's rules, named in the refusal, nothing written.
    let mut refused_by = |change: &dyn Fn(&mut SessionRecord), rule: &str| {
        let mut bad = SessionRecord {
            id: Uuid::new_v4(),
            device_seq: None,
            ..record.clone()
        };
        change(&mut bad);
        let err = push(&mut device, &bad, 1024).unwrap_err().to_string();
        assert!(err.contains(&format!("rule {rule}")), "{rule}: {err}");
    };
    refused_by(
        &|s| s.hand.as_mut().unwrap().sparc = Some(f64::NAN),
        "sessions_hand_sparc",
    );
    refused_by(
        &|s| s.hand.as_mut().unwrap().mean_speed_mm_s = f64::INFINITY,
        "sessions_hand_mean_speed_mm_s",
    );
    refused_by(
        &|s| s.varone.as_mut().unwrap().levels = [3, 11, 5],
        "sessions_varone_levels",
    );
    refused_by(
        &|s| s.varone.as_mut().unwrap().motion = "elbow".into(),
        "sessions_varone_motion",
    );
    refused_by(
        &|s| s.varone.as_mut().unwrap().sparc = Some(0.5),
        "sessions_varone_sparc",
    );
    assert_eq!(count(&mut admin, "sessions"), 3);
}

/// Issue 28: VARONE's prescriptions under V3's rules: a therapist writes under its own name
/// only and amends only its own; a device reads its own patients' only and writes none.
#[test]
fn varone_prescriptions_are_the_clinics_and_each_device_reads_its_own() {
    let clinic = Clinic::new("varone_rx");
    clinic.init();
    let (_, mut a) = clinic.device("varone-rx-a");
    let (_, mut b) = clinic.device("varone-rx-b");
    let pa = add_patient(&mut a, "P-001");
    let pb = add_patient(&mut b, "P-001");
    let mut t1 = clinic.therapist("varone_t1");
    let mut t2 = clinic.therapist("varone_t2");
    let written = nurse_clinic::view::prescribe_varone(&mut t1, pa, [3, 2, 5]).unwrap();
    assert_eq!(written.prescribed_by, "varone_t1");
    nurse_clinic::view::prescribe_varone(&mut t2, pb, [1, 1, 1]).unwrap();
    // Under a colleague's name: the policy's check refuses it.
    let spoofed = t1.execute(
        "INSERT INTO clinic.varone_prescriptions
             (patient_id, pronosupination, deviation, flexion, prescribed_by)
         VALUES ($1, 1, 1, 1, 'varone_t2')",
        &[&pa],
    );
    assert!(db_message(&spoofed.unwrap_err()).contains("row-level security"));
    // A colleague's is read but not amended.
    assert_eq!(
        t2.execute(
            "UPDATE clinic.varone_prescriptions SET flexion = 9 WHERE id = $1",
            &[&written.id]
        )
        .unwrap(),
        0
    );
    assert_eq!(
        nurse_clinic::view::varone_prescriptions(&mut t2, pa).unwrap(),
        [written]
    );
    // Each device its own patients' only; no device writes one.
    let pulled = nurse_clinic::pull::varone_prescriptions(&mut a).unwrap();
    assert_eq!(pulled.len(), 1);
    assert_eq!((pulled[0].patient_id, pulled[0].levels), (pa, [3, 2, 5]));
    let written_by_device = a.execute(
        "INSERT INTO clinic.varone_prescriptions (patient_id, pronosupination, deviation, flexion)
         VALUES ($1, 0, 0, 0)",
        &[&pa],
    );
    assert!(db_message(&written_by_device.unwrap_err()).contains("permission denied"));
    // The latest per patient is what a device pulls.
    nurse_clinic::view::prescribe_varone(&mut t1, pa, [4, 4, 4]).unwrap();
    let pulled = nurse_clinic::pull::varone_prescriptions(&mut a).unwrap();
    assert_eq!(
        pulled.iter().map(|p| p.levels).collect::<Vec<_>>(),
        [[4, 4, 4]]
    );
}
