//! `nurse-ctl ui`'s JSON API without a browser: every endpoint, its refusals (400, one line,
//! nothing moved or written), the token rule off loopback, two pages at once, one run at a
//! time, the emergency stop and the dead man. The runs are on the simulated device paced to
//! the wall clock, as a person watching the interface sees them.

mod common;
mod ui_common;

use std::time::{Duration, Instant};

use common::messages as log_messages;
use serde_json::{Value, json};
use ui_common::UiServer;

const LOOPBACK: &str = "127.0.0.1:0";

/// A short figure eight: one repetition of 4 s at scale 0.6 (after the approach to its start).
fn short_eight(patient: &str) -> Value {
    json!({ "exercise": "figure-eight", "patient": patient, "scale": 0.6, "duration_s": 4.0 })
}

/// The line `nurse-ctl exercise run ARGS` refuses with, in the same data folder.
/// The line `nurse-ctl exercise run ARGS` refuses with, in the same data folder, with the
/// options it names as the API's fields (`--scale` is `scale` there).
fn api_refusal(server: &UiServer, args: &[&str]) -> String {
    let mut line = cli_refusal(server, args);
    for (option, field) in [
        ("--repeat", "repeat"),
        ("--scale", "scale"),
        ("--center", "center_mm"),
        ("--duration", "duration_s"),
        ("--patient", "patient"),
        ("--varone-levels", "varone.levels"),
        ("--varone-motion", "varone.motion"),
    ] {
        line = line.replace(option, field);
    }
    line
}

fn cli_refusal(server: &UiServer, args: &[&str]) -> String {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nurse-ctl"))
        .args(["exercise", "run"])
        .args(args)
        .env("NURSE_DATA_DIR", &server.data)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "refused");
    String::from_utf8(out.stderr)
        .unwrap()
        .trim_end()
        .strip_prefix("error: ")
        .unwrap()
        .to_owned()
}

#[test]
fn one_log_file_for_every_run_is_refused() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nurse-ctl"))
        .args(["--log", "one.mcap", "ui", "--listen", LOOPBACK])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(stderr.contains("leave out --log"), "{stderr}");
    assert!(out.stdout.is_empty(), "nothing served");
}

fn refused(status: u16, doc: &Value, needle: &str) {
    assert_eq!(status, 400, "{doc}");
    let line = doc["error"].as_str().expect("an error line");
    assert!(!line.contains('\n'), "one line: {line}");
    assert!(line.contains(needle), "{needle:?} in {line}");
}

fn log_files(server: &UiServer) -> usize {
    std::fs::read_dir(server.data.join("logs")).map_or(0, |d| d.count())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_endpoint_answers_and_bad_input_is_a_400_that_moves_nothing() {
    let s = UiServer::start("endpoints", LOOPBACK);

    // The pages are served from the binary.
    let (status, page) = s.get_bytes("/").await;
    assert_eq!(status, 200);
    assert!(String::from_utf8_lossy(&page).contains("EMERGENCY STOP"));
    let (status, page) = s.get_bytes("/patient.html").await;
    assert_eq!(status, 200);
    assert!(String::from_utf8_lossy(&page).contains("patient.js"));
    assert_eq!(s.get_bytes("/nothing-here.js").await.0, 404);
    let (status, doc) = s.call("GET", "/api/nothing-here", None).await;
    assert_eq!((status, doc["error"].is_string()), (404, true));

    // The library.
    let (status, library) = s.call("GET", "/api/exercises", None).await;
    assert_eq!(status, 200);
    let names: Vec<&str> = library
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap())
        .collect();
    assert!(
        names.contains(&"figure-eight") && names.contains(&"circle"),
        "{names:?}"
    );

    // Patients: add, refusals, edit, list, show.
    let (status, p) = s
        .call(
            "POST",
            "/api/patients",
            Some(&json!({ "id": "P-001", "arm": "left" })),
        )
        .await;
    assert_eq!(status, 201, "{p}");
    assert_eq!(p["arm"], "left");
    let (status, doc) = s
        .call("POST", "/api/patients", Some(&json!({ "id": "P-001" })))
        .await;
    refused(status, &doc, "P-001");
    let (status, doc) = s
        .call("POST", "/api/patients", Some(&json!({ "id": "P 1" })))
        .await;
    refused(status, &doc, "letters, digits");
    let (status, doc) = s
        .call(
            "POST",
            "/api/patients",
            Some(&json!({ "id": "P-002", "upper_arm_mm": 10.0 })),
        )
        .await;
    refused(status, &doc, "plausible");
    let (status, doc) = s
        .call(
            "POST",
            "/api/patients",
            Some(&json!({ "id": "P-003", "arm": "both" })),
        )
        .await;
    refused(status, &doc, "neither left nor right");
    let (status, doc) = s
        .call(
            "POST",
            "/api/patients",
            Some(&json!({ "id": "P-004", "height": 1 })),
        )
        .await;
    refused(status, &doc, "unknown field");
    let bearer = format!("Bearer {}", s.token.as_deref().unwrap());
    let (status, doc) = s
        .call_with(
            "POST",
            "/api/patients",
            None,
            &[
                ("content-type", "application/json"),
                ("authorization", &bearer),
            ],
        )
        .await;
    refused(status, &doc, "not the JSON");
    let (status, p) = s
        .call(
            "PUT",
            "/api/patients/P-001",
            Some(&json!({ "arm": "right", "upper_arm_mm": 310.0, "forearm_mm": 340.0 })),
        )
        .await;
    assert_eq!(status, 200, "{p}");
    assert_eq!(
        (p["arm"].as_str(), p["forearm_mm"].as_f64()),
        (Some("right"), Some(340.0))
    );
    // What an edit leaves out keeps its stored value.
    let (status, p) = s
        .call(
            "PUT",
            "/api/patients/P-001",
            Some(&json!({ "forearm_mm": 330.0 })),
        )
        .await;
    assert_eq!(status, 200, "{p}");
    assert_eq!(
        (
            p["arm"].as_str(),
            p["upper_arm_mm"].as_f64(),
            p["forearm_mm"].as_f64()
        ),
        (Some("right"), Some(310.0), Some(330.0))
    );
    let (status, doc) = s
        .call(
            "PUT",
            "/api/patients/P-404",
            Some(&json!({ "arm": "right" })),
        )
        .await;
    refused(status, &doc, "P-404");
    let (status, list) = s.call("GET", "/api/patients", None).await;
    assert_eq!((status, list.as_array().unwrap().len()), (200, 1));

    // Prescriptions: stored when playable, refused with the command line's own line when not.
    let (status, rx) = s
        .call(
            "POST",
            "/api/patients/P-001/prescriptions",
            Some(&json!({ "exercise": "figure-eight", "scale": 0.8, "repeat": 2 })),
        )
        .await;
    assert_eq!(status, 201, "{rx}");
    assert_eq!(
        (rx["scale"].as_f64(), rx["repetitions"].as_u64()),
        (Some(0.8), Some(2))
    );
    let (status, doc) = s
        .call(
            "POST",
            "/api/patients/P-001/prescriptions",
            Some(&json!({ "exercise": "figure-eight", "scale": 5.0 })),
        )
        .await;
    let cli = api_refusal(&s, &["figure-eight", "--patient", "P-001", "--scale", "5"]);
    refused(status, &doc, "leaves the workspace");
    assert_eq!(doc["error"], cli, "the same refusal as the command line");
    assert_eq!(doc["limit"], "pantograph_reach");
    let (status, doc) = s
        .call(
            "POST",
            "/api/patients/P-001/prescriptions",
            Some(&json!({ "exercise": "figure-eight", "repeat": 0 })),
        )
        .await;
    refused(status, &doc, "repeat 0 is outside");
    let (status, doc) = s
        .call(
            "POST",
            "/api/patients/P-404/prescriptions",
            Some(&json!({ "exercise": "circle" })),
        )
        .await;
    refused(status, &doc, "P-404");
    let (status, details) = s.call("GET", "/api/patients/P-001", None).await;
    assert_eq!(status, 200);
    assert_eq!(
        details["prescriptions"].as_array().unwrap().len(),
        1,
        "refused prescriptions are not stored"
    );
    assert_eq!(details["sessions"], 0);
    // The page's details are `patient show --json`'s, key for key.
    let show = std::process::Command::new(env!("CARGO_BIN_EXE_nurse-ctl"))
        .args(["--json", "patient", "show", "P-001"])
        .env("NURSE_DATA_DIR", &s.data)
        .output()
        .unwrap();
    assert!(show.status.success());
    let show: Value = serde_json::from_slice(&show.stdout).unwrap();
    assert_eq!(
        details, show,
        "GET /api/patients/P-001 and `patient show --json`"
    );

    // The preview: the prescription's path, and the refusals of the command line.
    let (status, preview) = s
        .call(
            "POST",
            "/api/preview",
            Some(&json!({ "exercise": "figure-eight", "patient": "P-001" })),
        )
        .await;
    assert_eq!(status, 200, "{preview}");
    assert_eq!(preview["repetitions"], 2, "the prescription's");
    assert_eq!(preview["path_mm"].as_array().unwrap().len(), 240);
    let (status, doc) = s
        .call(
            "POST",
            "/api/preview",
            Some(&json!({ "exercise": "figure-eight", "duration_s": 0.5 })),
        )
        .await;
    assert_eq!(
        doc["error"],
        api_refusal(&s, &["figure-eight", "--duration", "0.5"])
    );
    refused(status, &doc, "limit");
    let (status, doc) = s
        .call(
            "POST",
            "/api/preview",
            Some(&json!({ "exercise": "juggling" })),
        )
        .await;
    refused(status, &doc, "unknown exercise 'juggling'");

    // The workspace map.
    let (status, map) = s.call("GET", "/api/workspace", None).await;
    assert_eq!(status, 200);
    let points = map["points"].as_array().unwrap();
    assert!(points.len() > 1000, "{} points", points.len());
    assert!(
        points
            .iter()
            .all(|p| (0.0..=1.0).contains(&p[2].as_f64().unwrap()))
    );

    // The device: both boards with the motor supply on, nothing moved.
    let (status, device) = s.call("POST", "/api/device/read", None).await;
    assert_eq!(status, 200, "{device}");
    let boards = device["status"]["boards"].as_array().unwrap();
    assert_eq!(boards.len(), 2);
    assert!(
        boards
            .iter()
            .all(|b| b["flags"].as_array().unwrap().contains(&json!("power_on")))
    );
    assert_eq!(device["last_fault"], Value::Null);

    // A refused run: 400 with the line, no session row, no log, nothing moved.
    let (status, doc) = s
        .call(
            "POST",
            "/api/runs",
            Some(&json!({ "exercise": "figure-eight", "patient": "P-001", "scale": 5.0 })),
        )
        .await;
    assert_eq!(doc["error"], cli, "the same refusal as the command line");
    refused(status, &doc, "leaves the workspace");
    let (status, doc) = s
        .call(
            "POST",
            "/api/runs",
            Some(&json!({ "exercise": "circle", "patient": "P-404" })),
        )
        .await;
    refused(status, &doc, "P-404");
    let (_, sessions) = s.call("GET", "/api/sessions", None).await;
    assert_eq!(sessions, json!([]), "no session for a refused run");
    assert_eq!(log_files(&s), 0, "no log for a refused run");
    let (status, state) = s.call("GET", "/api/run", None).await;
    assert_eq!((status, state["state"].as_str()), (200, Some("idle")));

    // Sessions that do not exist.
    let (status, doc) = s.call("GET", "/api/sessions/99", None).await;
    refused(status, &doc, "99");
    let (status, doc) = s.call("GET", "/api/sessions/99/log", None).await;
    refused(status, &doc, "99");
    let (status, doc) = s.call("GET", "/api/sessions?patient=P-404", None).await;
    refused(status, &doc, "P-404");
    let (status, doc) = s.call("GET", "/api/patients/P-404/progress", None).await;
    refused(status, &doc, "P-404");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn off_loopback_every_request_needs_the_printed_token_and_the_stop_none() {
    let s = UiServer::start("token", "0.0.0.0:0");
    let token = s.token.clone().expect("a token is printed");
    assert_eq!(token.len(), 32);
    // The printed addresses carry one-time codes, never the token.
    assert!(s.printed.contains("/login?code="), "{}", s.printed);
    assert!(!s.printed.contains(&token), "{}", s.printed);
    // Without the token, or with a wrong one: 401, nothing read, nothing moved.
    for (method, path, body) in [
        ("GET", "/api/patients", None),
        ("POST", "/api/patients", Some(json!({ "id": "P-001" }))),
        ("POST", "/api/runs", Some(json!({ "exercise": "circle" }))),
        ("GET", "/api/device", None),
        ("POST", "/api/device/read", None),
    ] {
        let (status, doc) = s.call_with(method, path, body.as_ref(), &[]).await;
        assert_eq!(status, 401, "{method} {path}: {doc}");
        assert!(doc["error"].as_str().unwrap().contains("token"));
        let wrong = s
            .call_with(
                method,
                path,
                body.as_ref(),
                &[("authorization", "Bearer 0123")],
            )
            .await;
        assert_eq!(wrong.0, 401, "{method} {path}");
    }
    // Never from the URL, even the right one: a query ends up in logs and the history.
    for query in [format!("token=wrong{token}"), format!("token={token}")] {
        let (status, doc) = s
            .call_with("GET", &format!("/api/patients?{query}"), None, &[])
            .await;
        assert_eq!(status, 401, "{doc}");
        assert!(doc["error"].as_str().unwrap().contains("never in the URL"));
    }
    // The token is no cookie: only a session a code was spent for is.
    let (status, _) = s
        .call_with(
            "GET",
            "/api/patients",
            None,
            &[("cookie", &format!("nurse_session_{}={token}", s.port()))],
        )
        .await;
    assert_eq!(status, 401);
    assert_eq!(log_files(&s), 0, "nothing moved");
    // With it in the header: as before.
    let (status, _) = s
        .call("POST", "/api/patients", Some(&json!({ "id": "P-001" })))
        .await;
    assert_eq!(status, 201);
    // The emergency stop needs none: anyone who reaches the server may stop the arm.
    let (status, doc) = s.call_with("POST", "/api/stop", None, &[]).await;
    assert_eq!(
        (status, doc["pressed"].as_bool()),
        (200, Some(true)),
        "{doc}"
    );
    // The pages themselves carry no patient data and need no token.
    assert_eq!(s.get_bytes("/").await.0, 200);
}

/// `nurse-ctl ui` before this fix admitted every request on loopback: any account on the
/// computer (`runuser -u nobody -- curl .../api/patients`, then `POST /api/runs`) read every
/// patient's name and moved the arm, while the data folder (0700) refused that account.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn another_local_account_is_refused_on_loopback_and_the_owner_served() {
    let s = UiServer::start("other-account", LOOPBACK);
    s.call(
        "POST",
        "/api/patients",
        Some(&json!({ "id": "P-001", "name": "Ann Example" })),
    )
    .await;
    // As the tester did: another account on the same computer, at the same loopback address.
    let as_nobody = |args: &[&str]| {
        let out = std::process::Command::new("runuser")
            .args(["-u", "nobody", "--", "curl", "-s", "-w", "\\n%{http_code}"])
            .args(args)
            .output()
            .expect("runuser and curl run (the tests run as root)");
        let text = String::from_utf8(out.stdout).unwrap();
        let (body, code) = text.rsplit_once('\n').unwrap();
        (code.to_owned(), body.to_owned())
    };
    let (code, body) = as_nobody(&[&format!("{}/api/patients", s.base)]);
    assert_eq!(code, "401", "{body}");
    assert!(!body.contains("Ann Example"), "{body}");
    let (code, body) = as_nobody(&[
        "-X",
        "POST",
        "-H",
        "content-type: application/json",
        "-d",
        r#"{"exercise":"circle"}"#,
        &format!("{}/api/runs", s.base),
    ]);
    assert_eq!(code, "401", "{body}");
    assert_eq!(log_files(&s), 0, "nothing moved");
    // The stop stays open to anyone who can reach the server.
    let (code, _) = as_nobody(&["-X", "POST", &format!("{}/api/stop", s.base)]);
    assert_eq!(code, "200");

    // The owner: the printed address's one-time code, spent once for an HttpOnly,
    // SameSite=Strict session cookie with a lifetime, and a redirect to the page.
    let (status, location, cookie) = s.open_printed(&s.printed).await;
    assert_eq!((status, location.as_str()), (303, "/"));
    let cookie = cookie.expect("a session cookie");
    for attribute in ["HttpOnly", "SameSite=Strict", "Path=/", "Max-Age=43200"] {
        assert!(cookie.contains(attribute), "{attribute} in {cookie}");
    }
    let session = cookie.split(';').next().unwrap().to_owned();
    assert!(!session.contains(s.token.as_deref().unwrap()), "{session}");
    let (status, again, none) = s.open_printed(&s.printed).await;
    assert_eq!((status, again.as_str(), none), (303, "/", None), "spent");
    let patient_view = s.printed_patient.clone().unwrap();
    let (_, location, other) = s.open_printed(&patient_view).await;
    assert_eq!(location, "/patient.html");
    assert!(
        other.is_some(),
        "the patient view's address has a code of its own"
    );
    let (status, list) = s
        .call_with("GET", "/api/patients", None, &[("cookie", &session)])
        .await;
    assert_eq!(status, 200);
    assert_eq!(list[0]["name"], "Ann Example");
    // The live channel takes the cookie (what a browser sends with it), and refuses none.
    let request = s.live_request(&[("cookie", &session)]);
    let (mut socket, _) = tokio_tungstenite::connect_async(request).await.unwrap();
    use futures_util::StreamExt as _;
    assert!(socket.next().await.unwrap().unwrap().is_text());
    let refused = tokio_tungstenite::connect_async(s.live_request(&[])).await;
    assert!(refused.is_err(), "the live channel without credentials");
    // A browser without a session signs in with the token once.
    let (status, headers, _) = s
        .call_headers("POST", "/api/login", Some(&json!({ "token": "0123" })), &[])
        .await;
    assert_eq!((status, headers.get("set-cookie")), (401, None));
    let token = s.token.clone().unwrap();
    let (status, headers, _) = s
        .call_headers("POST", "/api/login", Some(&json!({ "token": token })), &[])
        .await;
    assert_eq!(status, 204);
    assert!(headers["set-cookie"].to_str().unwrap().contains("HttpOnly"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn on_loopback_other_sites_and_other_host_names_are_refused() {
    let s = UiServer::start("origin", LOOPBACK);
    let host = s.base.trim_start_matches("http://").to_owned();
    let (status, doc) = s
        .call_with("GET", "/api/patients", None, &[("host", "evil.example")])
        .await;
    assert_eq!(status, 403, "DNS rebinding: {doc}");
    let (status, _) = s
        .call_with(
            "POST",
            "/api/runs",
            Some(&json!({ "exercise": "circle" })),
            &[("origin", "http://evil.example")],
        )
        .await;
    assert_eq!(status, 403, "a page from another site");
    let own = format!("http://{host}");
    let bearer = format!("Bearer {}", s.token.as_deref().unwrap());
    let (status, _) = s
        .call_with(
            "GET",
            "/api/patients",
            None,
            &[("origin", own.as_str()), ("authorization", &bearer)],
        )
        .await;
    assert_eq!(status, 200, "the interface's own pages");
    assert_eq!(log_files(&s), 0, "nothing moved");
}

/// Every `sample` event of `events`.
fn samples(events: &[Value]) -> Vec<&Value> {
    events.iter().filter(|e| e["type"] == "sample").collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_is_watched_by_two_pages_refuses_a_second_and_is_stored() {
    let s = UiServer::start("run", LOOPBACK);
    s.call("POST", "/api/patients", Some(&json!({ "id": "P-001" })))
        .await;
    let mut first = s.live().await;
    let mut second = s.live().await;
    for page in [&mut first, &mut second] {
        let hello = page.next(Duration::from_secs(5)).await.unwrap();
        assert_eq!(
            (hello["type"].as_str(), hello["state"].as_str()),
            (Some("state"), Some("idle"))
        );
    }
    let (status, started) = s
        .call("POST", "/api/runs", Some(&short_eight("P-001")))
        .await;
    assert_eq!(status, 202, "{started}");
    let session = started["session"].as_i64().unwrap();
    assert_eq!(started["path_mm"].as_array().unwrap().len(), 240);
    // One device, one run.
    let (status, doc) = s
        .call("POST", "/api/runs", Some(&json!({ "exercise": "circle" })))
        .await;
    assert_eq!(status, 409, "{doc}");
    assert!(
        doc["error"]
            .as_str()
            .unwrap()
            .contains("one device, one run")
    );
    let (_, state) = s.call("GET", "/api/run", None).await;
    assert_eq!(state["state"], "running");
    assert_eq!(state["clients"], 2);

    let (events, ended) = first.until("ended", Duration::from_secs(40)).await;
    let ended = ended.expect("the run ends")["result"].clone();
    let (other, other_end) = second.until("ended", Duration::from_secs(5)).await;
    assert!(other_end.is_some(), "the second page sees the end too");
    assert_eq!(ended["stopped"], "completed", "{ended}");
    assert_eq!(ended["session"], session);

    // Both pages got every cycle, at the loop's rate.
    let (mine, theirs) = (samples(&events), samples(&other));
    assert_eq!(mine.len(), theirs.len());
    let exercise: Vec<&&Value> = mine.iter().filter(|s| s["phase"] == "exercise").collect();
    assert_eq!(exercise.len(), ended["samples"].as_u64().unwrap() as usize);
    let span_s =
        exercise.last().unwrap()["t_s"].as_f64().unwrap() - exercise[0]["t_s"].as_f64().unwrap();
    let rate_hz = (exercise.len() - 1) as f64 / span_s;
    assert!(rate_hz >= 30.0, "{rate_hz} frames/s");
    assert!(mine.iter().any(|s| s["phase"] == "approach"));
    assert_eq!(exercise.last().unwrap()["repetition"], 1);

    // Each sample is the log's F at the same instant.
    let log = std::path::PathBuf::from(ended["log"].as_str().unwrap());
    let logged = log_messages(&log, "/end_effector");
    let by_time: std::collections::HashMap<u64, &Value> = logged
        .iter()
        .map(|m| (m["t_s"].as_f64().unwrap().to_bits(), m))
        .collect();
    for sample in &mine {
        let m = by_time[&sample["t_s"].as_f64().unwrap().to_bits()];
        assert_eq!(sample["measured_mm"][0], m["measured_x_mm"]);
        assert_eq!(sample["measured_mm"][1], m["measured_y_mm"]);
        assert_eq!(sample["target_mm"][0], m["commanded_x_mm"]);
    }

    // The history: the row, its result, its tracking, its log, the progress figures.
    let (_, row) = s
        .call("GET", &format!("/api/sessions/{session}"), None)
        .await;
    assert_eq!(row["stopped"], "completed");
    assert_eq!(row["summary"]["rms_error_mm"], ended["rms_error_mm"]);
    let (status, tracking) = s
        .call("GET", &format!("/api/sessions/{session}/tracking"), None)
        .await;
    assert_eq!(status, 200);
    assert_eq!(tracking["samples"].as_u64().unwrap() as usize, logged.len());
    let (status, bytes) = s.get_bytes(&format!("/api/sessions/{session}/log")).await;
    assert_eq!(status, 200);
    assert_eq!(bytes, std::fs::read(&log).unwrap());
    let (_, progress) = s.call("GET", "/api/patients/P-001/progress", None).await;
    let figures = &progress["sessions"][0];
    assert_eq!(figures["session"], session);
    assert!(figures["sparc"].as_f64().unwrap() < 0.0, "{figures}");
    assert!(
        figures["mean_speed_mm_s"].as_f64().unwrap() > 10.0,
        "{figures}"
    );
    let rom = figures["range_of_motion_deg"].as_array().unwrap();
    assert!(rom.iter().all(|r| r.as_f64().unwrap() > 1.0), "{figures}");
    let (_, sessions) = s.call("GET", "/api/sessions?patient=P-001", None).await;
    assert_eq!(sessions.as_array().unwrap().len(), 1);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_stop_button_ends_a_run_smoothly_and_the_row_says_so() {
    let s = UiServer::start("stop", LOOPBACK);
    let mut page = s.live().await;
    let (status, started) = s
        .call("POST", "/api/runs", Some(&short_eight("P-001")))
        .await;
    // The patient does not exist: refused, nothing moved.
    assert_eq!(status, 400, "{started}");
    s.call("POST", "/api/patients", Some(&json!({ "id": "P-001" })))
        .await;
    let (status, started) = s
        .call("POST", "/api/runs", Some(&short_eight("P-001")))
        .await;
    assert_eq!(status, 202, "{started}");
    // Stop it a second into the exercise.
    loop {
        let e = page.next(Duration::from_secs(20)).await.expect("samples");
        if e["type"] == "sample" && e["exercise_t_s"].as_f64().unwrap() > 1.0 {
            break;
        }
    }
    let pressed = Instant::now();
    let (status, doc) = s.call("POST", "/api/stop", None).await;
    assert_eq!((status, doc["run_under_way"].as_bool()), (200, Some(true)));
    let (_, ended) = page.until("ended", Duration::from_secs(10)).await;
    let stopped_after = pressed.elapsed();
    let ended = ended.expect("the run ends")["result"].clone();
    assert!(
        stopped_after < Duration::from_millis(500),
        "{stopped_after:?}"
    );
    assert_eq!(
        (ended["stopped"].as_str(), ended["reason"].as_str()),
        (Some("estop"), Some("emergency stop"))
    );
    let log = std::path::PathBuf::from(ended["log"].as_str().unwrap());
    let events = log_messages(&log, "/safety");
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0]["action"], "smooth_stop_then_motor_off");
    let (_, row) = s
        .call(
            "GET",
            &format!("/api/sessions/{}", started["session"]),
            None,
        )
        .await;
    assert_eq!(
        (row["stopped"].as_str(), row["reason"].as_str()),
        (Some("estop"), Some("emergency stop"))
    );
    // The next run is not stopped by the old press.
    let (status, _) = s
        .call("POST", "/api/runs", Some(&short_eight("P-001")))
        .await;
    assert_eq!(status, 202);
    let (events, _) = page.until("sample", Duration::from_secs(5)).await;
    assert!(events.iter().all(|e| e["type"] != "ended"), "{events:?}");
    s.call("POST", "/api/stop", None).await;
    let (_, ended) = page.until("ended", Duration::from_secs(10)).await;
    assert_eq!(ended.unwrap()["result"]["stopped"], "estop");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_stops_when_a_page_stays_connected_but_silent_for_two_seconds() {
    // A frozen page (a hung tab, one kept in the back-forward cache) keeps its socket open
    // but answers nothing: it does not keep a run going.
    let s = UiServer::start("frozen", LOOPBACK);
    let mut page = s.live().await;
    let (status, started) = s
        .call(
            "POST",
            "/api/runs",
            Some(&json!({ "exercise": "figure-eight", "repeat": 3 })),
        )
        .await;
    assert_eq!(status, 202, "{started}");
    let _ = page.until("sample", Duration::from_secs(10)).await;
    let silent = Instant::now();
    let session = started["session"].as_i64().unwrap();
    let row = s.session_ended(session, Duration::from_secs(10)).await;
    assert!(
        silent.elapsed() >= Duration::from_millis(1500),
        "{:?}",
        silent.elapsed()
    );
    assert_eq!(row["stopped"], "estop");
    let (_, state) = s.call("GET", "/api/run", None).await;
    assert_eq!(state["clients"], 1, "the page is still connected");
    page.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_stops_when_no_page_has_been_connected_for_two_seconds() {
    let s = UiServer::start("dead-man", LOOPBACK);
    let mut page = s.live().await;
    let session = run_under_way(&s, &mut page).await;
    // Its last answer as it closes: the 2 s count from here.
    page.say(r#"{"type":"alive"}"#).await;
    page.close().await;
    let closed = Instant::now();
    let row = s.session_ended(session, Duration::from_secs(10)).await;
    let after = closed.elapsed();
    assert!(after >= Duration::from_secs(2), "not before 2 s: {after:?}");
    assert!(after < Duration::from_millis(2500), "{after:?}");
    assert_eq!(row["stopped"], "estop");
    let (_, state) = s.call("GET", "/api/run", None).await;
    assert_eq!(
        state["last"]["stopped_by"],
        "dead man: no interface heard from for 2 s"
    );
}

/// A run of three figure eights (long enough for what a test does to it) for `P-001`, with a
/// page that answers; returns its session once it is in its exercise.
async fn run_under_way(s: &UiServer, page: &mut ui_common::Live) -> i64 {
    if s.call("GET", "/api/patients/P-001", None).await.0 != 200 {
        s.call("POST", "/api/patients", Some(&json!({ "id": "P-001" })))
            .await;
    }
    let (status, started) = s
        .call(
            "POST",
            "/api/runs",
            Some(&json!({ "exercise": "figure-eight", "patient": "P-001", "repeat": 3 })),
        )
        .await;
    assert_eq!(status, 202, "{started}");
    loop {
        let e = page.next(Duration::from_secs(20)).await.expect("samples");
        if e["type"] == "sample" && e["phase"] == "exercise" {
            return started["session"].as_i64().unwrap();
        }
    }
}

/// Opens `count` connections to `address` that never send a byte, while `page` goes on
/// answering as a page would: on a loaded machine the connecting can take longer than the dead
/// man's bound, and a page that fell silent meanwhile would end the run for its own reason.
/// Panics if the run ends while they are opened.
async fn hold_idle_connections(
    address: &str,
    count: usize,
    page: &mut ui_common::Live,
) -> Vec<std::net::TcpStream> {
    let address = address.to_owned();
    let opening = std::thread::spawn(move || {
        (0..count)
            .map(|_| std::net::TcpStream::connect(&address).expect("loopback connects"))
            .collect::<Vec<_>>()
    });
    while !opening.is_finished() {
        if let Some(e) = page.next(Duration::from_millis(100)).await {
            assert_ne!(
                e["type"], "ended",
                "the run ended while connections were opened: {e}"
            );
        }
    }
    opening.join().expect("the connecting thread")
}

/// Before this fix about 1100 idle TCP connections (no token, never a byte) left `POST
/// /api/stop` unanswered for 10.6 s while the run went on: the server had no header timeout and
/// no cap, and once out of file descriptors accepted nothing. Here the server may hold 256
/// descriptors and 400 idle connections are held open.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_stop_is_answered_and_the_run_stops_under_hundreds_of_idle_connections() {
    const IDLE: usize = 400;
    let s = UiServer::start_wrapped(
        "idle-flood",
        LOOPBACK,
        &[],
        &[],
        &["prlimit", "--nofile=256"],
    );
    let mut page = s.live().await;
    let session = run_under_way(&s, &mut page).await;
    let address = s.base.trim_start_matches("http://").to_owned();
    let idle = hold_idle_connections(&address, IDLE, &mut page).await;
    let _ = page.until("sample", Duration::from_millis(300)).await;
    // A new connection's stop is answered, and the run stops.
    let pressed = Instant::now();
    let stop = tokio::time::timeout(
        Duration::from_secs(2),
        s.call_with("POST", "/api/stop", None, &[]),
    )
    .await
    .expect("the stop is answered within 2 s");
    assert_eq!(stop.0, 200, "{}", stop.1);
    let (_, ended) = page.until("ended", Duration::from_secs(5)).await;
    assert_eq!(ended.expect("the run ends")["result"]["stopped"], "estop");
    assert!(
        pressed.elapsed() < Duration::from_secs(2),
        "{:?}",
        pressed.elapsed()
    );
    assert_eq!(
        s.session_ended(session, Duration::from_secs(2)).await["stopped"],
        "estop"
    );
    // The stop over the live channel the page holds needs no new connection at all.
    let session = run_under_way(&s, &mut page).await;
    let more = hold_idle_connections(&address, IDLE, &mut page).await;
    page.say(r#"{"type":"stop"}"#).await;
    let (_, answer) = page.until("stop_answer", Duration::from_secs(2)).await;
    let answer = answer.expect("the stop is answered on the live channel");
    assert_eq!(answer["answer"]["pressed"], true, "{answer}");
    assert_eq!(answer["answer"]["run_under_way"], true, "{answer}");
    let (_, ended) = page.until("ended", Duration::from_secs(5)).await;
    assert_eq!(ended.expect("the run ends")["result"]["stopped"], "estop");
    assert_eq!(
        s.session_ended(session, Duration::from_secs(2)).await["stopped"],
        "estop"
    );
    drop((idle, more));
}

/// Before this fix a new `/api/live` connection counted as a page answering: a client that
/// only reconnected every 1.9 s kept an unattended run going to its end.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_only_reconnects_does_not_keep_a_run_going() {
    let s = UiServer::start("reconnects", LOOPBACK);
    let mut page = s.live().await;
    let session = run_under_way(&s, &mut page).await;
    page.close().await;
    let since = Instant::now();
    let mut reconnects = 0;
    let row = loop {
        let (_, row) = s
            .call("GET", &format!("/api/sessions/{session}"), None)
            .await;
        if row["stopped"] != "running" {
            break row;
        }
        assert!(
            since.elapsed() < Duration::from_secs(8),
            "still running after {reconnects} reconnects: {row}"
        );
        // Connects, says nothing, goes; again 1.9 s later.
        let silent = s.live().await;
        tokio::time::sleep(Duration::from_millis(1900)).await;
        silent.close().await;
        reconnects += 1;
    };
    assert_eq!(row["stopped"], "estop");
    assert!(
        since.elapsed() < Duration::from_secs(5),
        "{:?}",
        since.elapsed()
    );
    let (_, state) = s.call("GET", "/api/run", None).await;
    assert_eq!(
        state["last"]["stopped_by"],
        "dead man: no interface heard from for 2 s"
    );
}

/// Before this fix a live-channel client could make the server buffer 64 MiB per connection
/// (tungstenite's default) with an unfinished fragmented message.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_live_message_longer_than_the_channel_needs_closes_it() {
    use futures_util::{SinkExt as _, StreamExt as _};
    use tokio_tungstenite::tungstenite::Message;
    use tokio_tungstenite::tungstenite::protocol::frame::Frame;
    use tokio_tungstenite::tungstenite::protocol::frame::coding::{Data, OpCode};
    let s = UiServer::start("frames", LOOPBACK);
    // Fragments each within the frame bound, a message beyond it, never finished.
    let mut fragmented = s.live().await;
    let socket = fragmented.socket();
    assert!(socket.next().await.unwrap().unwrap().is_text(), "the state");
    let chunk = vec![b'a'; 512];
    socket
        .send(Message::Frame(Frame::message(
            chunk.clone(),
            OpCode::Data(Data::Text),
            false,
        )))
        .await
        .unwrap();
    for _ in 0..16 {
        if socket
            .send(Message::Frame(Frame::message(
                chunk.clone(),
                OpCode::Data(Data::Continue),
                false,
            )))
            .await
            .is_err()
        {
            break;
        }
    }
    // One frame beyond the bound, on another connection.
    let mut large = s.live().await;
    let big = large.socket();
    assert!(big.next().await.unwrap().unwrap().is_text(), "the state");
    let _ = big.send(Message::Text("x".repeat(4096).into())).await;
    for socket in [fragmented.socket(), large.socket()] {
        let closed = tokio::time::timeout(Duration::from_secs(3), async {
            loop {
                match socket.next().await {
                    None | Some(Err(_)) | Some(Ok(Message::Close(_))) => return,
                    Some(Ok(_)) => {}
                }
            }
        })
        .await;
        assert!(
            closed.is_ok(),
            "the server closes a connection that sends more than 1 KiB at once"
        );
    }
    // A page's own messages still pass.
    let mut page = s.live().await;
    assert_eq!(
        page.next(Duration::from_secs(5)).await.unwrap()["type"],
        "state"
    );
    page.say(r#"{"type":"alive"}"#).await;
    let (status, state) = s.call("GET", "/api/run", None).await;
    assert_eq!(
        (status, state["clients"].as_u64()),
        (200, Some(1)),
        "{state}"
    );
}

/// Before this fix the API's answers carried no `Cache-Control: no-store` (after `patient
/// delete` the browser's cache still held the name), and the router's own errors were plain
/// text or empty (a 405), where docs/ui.md promises `{"error", "limit"}` everywhere.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_api_answer_is_no_store_and_every_error_json() {
    let s = UiServer::start("no-store", LOOPBACK);
    let bearer = format!("Bearer {}", s.token.as_deref().unwrap());
    let auth = [("authorization", bearer.as_str())];
    s.call(
        "POST",
        "/api/patients",
        Some(&json!({ "id": "P-001", "name": "Ann" })),
    )
    .await;
    for (method, path, headers, expected) in [
        ("GET", "/api/patients", &auth[..], 200),
        ("GET", "/api/patients/P-001", &auth[..], 200),
        ("GET", "/api/run", &auth[..], 200),
        ("GET", "/api/patients", &[][..], 401),
        ("GET", "/api/patients", &[("host", "evil.example")][..], 403),
        ("GET", "/api/nothing-here", &auth[..], 404),
        ("DELETE", "/api/patients", &auth[..], 405),
        ("GET", "/api/sessions/not-a-number", &auth[..], 400),
        ("GET", "/api/live", &auth[..], 400),
        ("POST", "/api/stop", &[][..], 200),
    ] {
        let (status, answer, doc) = s.call_headers(method, path, None, headers).await;
        assert_eq!(status, expected, "{method} {path}: {doc}");
        assert_eq!(
            answer.get("cache-control").map(|v| v.to_str().unwrap()),
            Some("no-store"),
            "{method} {path}"
        );
        if status >= 400 {
            let line = doc["error"]
                .as_str()
                .unwrap_or_else(|| panic!("{method} {path}: JSON error, got {doc}"));
            assert!(
                !line.is_empty() && !line.contains('\n'),
                "{method} {path}: {line}"
            );
            assert!(doc.get("limit").is_some(), "{method} {path}: {doc}");
        }
    }
}

/// Before this fix `GET /api/device` brought the bus up and reset the boards (the status
/// read): any web page could make a browser send one with an `<img>`, and a loop of them made
/// every start answer 409. Here the device is a port that does not exist: a read would fail.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_get_of_the_device_never_touches_it() {
    let port = std::env::temp_dir().join("nurse-ui-no-such-port");
    let s = UiServer::start_args(
        "device-get",
        LOOPBACK,
        &[],
        &["--port".as_ref(), port.as_os_str()],
    );
    for _ in 0..20 {
        let (status, doc) = s.call("GET", "/api/device", None).await;
        assert_eq!(status, 200, "{doc}");
        assert_eq!(
            (doc["status"].is_null(), doc["run_under_way"].as_bool()),
            (true, Some(false)),
            "{doc}"
        );
    }
    // Reading the boards is a POST, behind the origin and token checks.
    let (status, doc) = s.call("POST", "/api/device/read", None).await;
    assert!(status == 400 || status == 500, "{status} {doc}");
    assert!(
        doc["error"]
            .as_str()
            .unwrap()
            .contains("nurse-ui-no-such-port"),
        "{doc}"
    );
    let (status, _) = s
        .call_with(
            "POST",
            "/api/device/read",
            None,
            &[("origin", "http://evil.example")],
        )
        .await;
    assert_eq!(status, 403);
    // On the simulated device the read answers the boards, and the GET then shows that read.
    let sim = UiServer::start("device-read", LOOPBACK);
    let (status, read) = sim.call("POST", "/api/device/read", None).await;
    assert_eq!(status, 200, "{read}");
    assert_eq!(
        read["status"]["boards"].as_array().map(Vec::len),
        Some(2),
        "{read}"
    );
    let (_, shown) = sim.call("GET", "/api/device", None).await;
    assert_eq!(shown["status"], read["status"]);
    assert!(
        shown["read_at"].as_u64().unwrap() > 1_600_000_000_000,
        "{shown}"
    );
}

/// Before this fix the interface's stop answered 500 and the run went on when a run from the
/// command line held the data folder and the emergency-stop file could not be written (a full
/// disk); `nurse-ctl estop` then signals the run lock's holder, and now the interface does the
/// same. Here the server may write no byte (`ulimit -f 0`), the run is on a served device.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
// The turn is held for the whole test on purpose: it only keeps the real-time runs of this
// binary's tests apart, and each test has a runtime of its own.
#[allow(clippy::await_holding_lock)]
async fn the_stop_stops_a_command_line_run_when_the_stop_file_cannot_be_written() {
    let scratch = common::Scratch::new("ui-estop-unwritable");
    let _turn = common::one_real_time_run_at_a_time();
    let link = scratch.0.join("nurse.pty");
    let device = common::serve_on(&scratch, &link);
    let run = common::spawn_exercise(&scratch, &link, "circle");
    let data = scratch.0.to_str().unwrap();
    let s = UiServer::start_wrapped(
        "estop-unwritable",
        LOOPBACK,
        &[("NURSE_DATA_DIR", data)],
        &[],
        &["sh", "-c", "ulimit -f 0; exec \"$0\" \"$@\""],
    );
    // The run holds the folder: the second interface says so, and refuses a start with 409.
    let deadline = Instant::now() + Duration::from_secs(10);
    let state = loop {
        let (_, state) = s.call("GET", "/api/run", None).await;
        if state["state"] == "elsewhere" || Instant::now() > deadline {
            break state;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(state["state"], "elsewhere", "{state}");
    assert_eq!(state["elsewhere_pid"], run.id());
    let (status, doc) = s
        .call("POST", "/api/runs", Some(&json!({ "exercise": "circle" })))
        .await;
    assert_eq!(status, 409, "{doc}");
    let (status, doc) = s.call_with("POST", "/api/stop", None, &[]).await;
    assert_eq!(status, 200, "{doc}");
    assert_eq!(doc["signalled"], run.id(), "{doc}");
    let out = run.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let result: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(result["stopped"], "estop", "{result}");
    common::stop_server(device, "INT");
}

/// An assisted run from the interface (`assist` in the run's body, a simulated patient who
/// tries given to `nurse-ctl ui`): the live view shows the patient the law's target, which is
/// not the set-point that follows them, and the result has the assist block the patient view
/// shows as their own share; a level out of range is a 400 naming the range.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_assisted_run_shows_the_laws_target_and_the_patients_share() {
    let global = [
        std::ffi::OsStr::new("--sim-patient"),
        std::ffi::OsStr::new("strength=3,seed=7"),
    ];
    let s = UiServer::start_args("assisted", LOOPBACK, &[], &global);
    let (status, doc) = s
        .call(
            "POST",
            "/api/runs",
            Some(&json!({ "exercise": "circle", "assist": 150 })),
        )
        .await;
    assert_eq!(status, 400, "{doc}");
    assert!(
        doc["error"].as_str().unwrap().contains("-100 ..= 100"),
        "{doc}"
    );
    let mut page = s.live().await;
    page.next(Duration::from_secs(5)).await.unwrap();
    let body = json!({ "exercise": "figure-eight", "scale": 0.6, "duration_s": 4.0, "assist": 50 });
    let (status, started) = s.call("POST", "/api/runs", Some(&body)).await;
    assert_eq!(status, 202, "{started}");
    let (events, ended) = page.until("ended", Duration::from_secs(40)).await;
    let result = ended.expect("the run ends")["result"].clone();
    assert_eq!(result["stopped"], "completed", "{result}");
    assert_eq!(result["assist"]["level"], 50, "{result}");
    let share = result["assist"]["patient_work_share"].as_f64().unwrap();
    assert!(share > 0.5 && share <= 1.0, "{result}");
    // The target shown is the law's: during the exercise it leads the set-point the log has.
    let log = std::path::PathBuf::from(result["log"].as_str().unwrap());
    let logged = log_messages(&log, "/end_effector");
    let commanded: std::collections::HashMap<u64, (f64, f64)> = logged
        .iter()
        .map(|m| {
            (
                m["t_s"].as_f64().unwrap().to_bits(),
                (
                    m["commanded_x_mm"].as_f64().unwrap(),
                    m["commanded_y_mm"].as_f64().unwrap(),
                ),
            )
        })
        .collect();
    let all = samples(&events);
    let exercise: Vec<&&Value> = all.iter().filter(|e| e["phase"] == "exercise").collect();
    assert!(exercise.len() > 100);
    let apart = exercise
        .iter()
        .filter(|e| {
            let (x, y) = commanded[&e["t_s"].as_f64().unwrap().to_bits()];
            let t = &e["target_mm"];
            (t[0].as_f64().unwrap() - x).hypot(t[1].as_f64().unwrap() - y) > 1.0
        })
        .count();
    assert!(apart > exercise.len() / 2, "{apart} of {}", exercise.len());
}

/// `nurse-ctl ARGS` in the server's data folder, its `--json` document.
fn cli_json(server: &UiServer, args: &[&str]) -> Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nurse-ctl"))
        .arg("--json")
        .args(args)
        .env("NURSE_DATA_DIR", &server.data)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The 5-DoF session from the interface (`"varone"` in the run's body): the command line's
/// refusals word for word with nothing moved, the patient's stored levels when the body leaves
/// them out, the wrist's angles on the live channel as the log has them, and VARONE's figures
/// (range of motion, RMS against the prescription, SPARC) in the history.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_five_dof_run_from_the_interface_rides_at_the_patients_levels_and_shows_the_wrist() {
    let s = UiServer::start("fivedof", LOOPBACK);
    s.call("POST", "/api/patients", Some(&json!({ "id": "P-001" })))
        .await;
    cli_json(
        &s,
        &[
            "patient",
            "prescribe",
            "P-001",
            "circle",
            "--varone-levels",
            "2,4,6",
        ],
    );
    let (_, details) = s.call("GET", "/api/patients/P-001", None).await;
    assert_eq!(details["varone_levels"], json!([2, 4, 6]), "{details}");

    // Refused as `exercise run` refuses, nothing moved and no log begun.
    let cases: [(Value, &[&str]); 4] = [
        (
            json!({ "levels": [2, 11, 0] }),
            &["figure-eight", "--varone-levels", "2,11,0"],
        ),
        (
            json!({}),
            &[
                "figure-eight",
                "--patient",
                "NOBODY",
                "--varone-motion",
                "flexion",
            ],
        ),
        (
            json!({ "levels": [1, 1, 1] }),
            &["figure-eight", "--assist", "50", "--varone-levels", "1,1,1"],
        ),
        (
            json!({ "levels": [2, 11, 0], "motion": "deviation" }),
            &[
                "figure-eight",
                "--varone-levels",
                "2,11,0",
                "--varone-motion",
                "deviation",
            ],
        ),
    ];
    for (varone, args) in cases {
        let mut body = json!({ "exercise": "figure-eight", "varone": varone });
        if args.contains(&"NOBODY") {
            body["patient"] = json!("NOBODY");
        }
        if args.contains(&"--assist") {
            body["assist"] = json!(50);
        }
        let (status, doc) = s.call("POST", "/api/runs", Some(&body)).await;
        assert_eq!(status, 400, "{doc}");
        assert_eq!(
            doc["error"].as_str().unwrap(),
            api_refusal(&s, args),
            "{body}"
        );
    }
    let (status, doc) = s
        .call(
            "POST",
            "/api/runs",
            Some(&json!({ "exercise": "circle", "varone": { "motion": "twist" } })),
        )
        .await;
    refused(status, &doc, "pronosupination, deviation, flexion");
    let (status, doc) = s
        .call(
            "POST",
            "/api/runs",
            Some(&json!({ "exercise": "circle", "varone": { "level": [1, 1, 1] } })),
        )
        .await;
    refused(status, &doc, "unknown field `level`");
    assert_eq!(log_files(&s), 0, "nothing started");

    let mut page = s.live().await;
    page.next(Duration::from_secs(5)).await.unwrap();
    let mut body = short_eight("P-001");
    body["varone"] = json!({ "motion": "deviation" });
    let (status, started) = s.call("POST", "/api/runs", Some(&body)).await;
    assert_eq!(status, 202, "{started}");
    let session = started["session"].as_i64().unwrap();
    let (events, ended) = page.until("ended", Duration::from_secs(40)).await;
    let result = ended.expect("the run ends")["result"].clone();
    assert_eq!(result["stopped"], "completed", "{result}");
    assert_eq!(
        result["varone"]["levels"],
        json!([2, 4, 6]),
        "the stored levels"
    );
    assert_eq!(result["varone"]["motion"], "deviation");

    // Live: no wrist in the approach; in the exercise the wrist's latest record, at most a
    // cycle behind NURSE's sample, its angles those the log's /varone/joints has then.
    let log = std::path::PathBuf::from(result["log"].as_str().unwrap());
    let joints = log_messages(&log, "/varone/joints");
    let by_time: std::collections::HashMap<u64, &Value> = joints
        .iter()
        .map(|m| (m["t_s"].as_f64().unwrap().to_bits(), m))
        .collect();
    let all = samples(&events);
    assert!(
        all.iter()
            .filter(|e| e["phase"] == "approach")
            .all(|e| e.get("wrist").is_none())
    );
    let wrists: Vec<&Value> = all
        .iter()
        .filter(|e| e["phase"] == "exercise")
        .filter_map(|e| {
            let w = e.get("wrist")?;
            let lag_s = e["t_s"].as_f64().unwrap() - w["t_s"].as_f64().unwrap();
            assert!((-1e-9..=0.021).contains(&lag_s), "{lag_s} s behind: {e}");
            Some(w)
        })
        .collect();
    assert!(
        wrists.len() > 150,
        "{} samples with the wrist",
        wrists.len()
    );
    for w in &wrists {
        assert_eq!(w["joint"], "deviation");
        let m = by_time[&w["t_s"].as_f64().unwrap().to_bits()];
        assert_eq!(w["angles_deg"][1], m["deviation_deg"]);
        assert_eq!(w["angles_deg"][2], m["flexion_deg"]);
        assert_eq!(w["prescribed_deg"], m["prescribed_deg"]);
    }
    let swing = wrists
        .iter()
        .map(|w| w["angles_deg"][1].as_f64().unwrap())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    assert!(
        swing.1 - swing.0 > 20.0,
        "the exercised joint moves: {swing:?}"
    );

    // The session's VARONE figures, as the run stored them: the result's.
    let (status, wrist) = s
        .call("GET", &format!("/api/sessions/{session}/varone"), None)
        .await;
    assert_eq!(status, 200, "{wrist}");
    assert_eq!(wrist["motion"], "deviation");
    for key in ["range_of_motion_deg", "sparc", "levels"] {
        assert_eq!(wrist[key], result["varone"][key], "{key}");
    }
    let rms = result["varone"]["rms_error_deg"].as_f64().unwrap();
    assert!(
        (wrist["rms_error_deg"].as_f64().unwrap() - rms).abs() < 1e-9,
        "{wrist}"
    );
    // The range is the IMU's (filtered) over every sample, the live swing the true angle's at
    // the samples shown: within a degree of each other.
    let rom = wrist["range_of_motion_deg"][1].as_f64().unwrap();
    assert!(
        (rom - (swing.1 - swing.0)).abs() < 1.0 && rom < 70.0,
        "{wrist} against the live swing {swing:?}"
    );
    assert!(wrist["sparc"].as_f64().unwrap() < 0.0, "{wrist}");
    let (_, progress) = s.call("GET", "/api/patients/P-001/progress", None).await;
    assert_eq!(progress["sessions"][0]["varone"], wrist);
    // A session without VARONE has none to show.
    let (status, doc) = s.call("GET", "/api/sessions/999/varone", None).await;
    assert_eq!(status, 400, "{doc}");
}

/// The forms' defaults are the command line's: a patient added with nothing but an id has the
/// lengths and arm `GET /api/defaults` offers, and a run's VARONE the configuration's levels.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_forms_defaults_are_the_command_lines() {
    let s = UiServer::start("defaults", LOOPBACK);
    let (status, defaults) = s.call("GET", "/api/defaults", None).await;
    assert_eq!(status, 200, "{defaults}");
    cli_json(&s, &["patient", "add", "P-CLI"]);
    let added = cli_json(&s, &["patient", "show", "P-CLI"]);
    for key in ["arm", "upper_arm_mm", "forearm_mm"] {
        assert_eq!(defaults["patient"][key], added[key], "{key}: {added}");
    }
    assert_eq!(defaults["patient"]["upper_arm_mm"], 320.0);
    assert_eq!(defaults["patient"]["forearm_mm"], 347.5);
    assert_eq!(defaults["run"]["assist"], 100);
    assert_eq!(defaults["run"]["varone"]["levels"], json!([0, 0, 0]));
    assert_eq!(defaults["run"]["varone"]["motion"], "flexion");
}

/// `ui --imu-port PATH`: a session started from the page reads the real handgrip's stream (here
/// `sim handgrip`'s, the patient working flexion), logs it and shows the wrist live; its figures
/// are the stream's.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_the_handgrips_port_a_run_from_the_page_reads_the_real_wrist() {
    let scratch = common::Scratch::new("ui-handgrip");
    let link = scratch.0.join("handgrip.pty");
    let _grip = common::handgrip_on(&scratch, &link, &["--duration", "30"]);
    let s = UiServer::start_ui(
        "handgrip",
        LOOPBACK,
        &["--imu-port", link.to_str().unwrap()],
    );
    s.call("POST", "/api/patients", Some(&json!({ "id": "P-001" })))
        .await;
    let mut page = s.live().await;
    page.next(Duration::from_secs(5)).await.unwrap();
    let mut body = short_eight("P-001");
    body["varone"] = json!({ "levels": [1, 2, 3], "motion": "flexion" });
    let (status, started) = s.call("POST", "/api/runs", Some(&body)).await;
    assert_eq!(status, 202, "{started}");
    let (events, ended) = page.until("ended", Duration::from_secs(40)).await;
    let result = ended.expect("the run ends")["result"].clone();
    assert_eq!(result["stopped"], "completed", "{result}");
    let v = &result["varone"];
    assert_eq!(v["source"], "handgrip", "{v}");
    assert_eq!(v["levels"], json!([1, 2, 3]), "{v}");
    assert_eq!(v["stream"]["ended"], "duration", "{v}");
    // The emulated patient sweeps the prescription's 60 deg of flexion, 100 samples a second.
    let rom = v["range_of_motion_deg"][2].as_f64().unwrap();
    assert!(rom > 20.0 && rom < 62.0, "{v}");
    let wrists: Vec<&Value> = samples(&events)
        .into_iter()
        .filter_map(|e| e.get("wrist"))
        .collect();
    assert!(
        wrists.len() > 100,
        "{} samples with the wrist",
        wrists.len()
    );
    assert!(wrists.iter().all(|w| w["joint"] == "flexion"));
    let log = std::path::PathBuf::from(result["log"].as_str().unwrap());
    let logged = log_messages(&log, "/varone/joints").len() as f64;
    let expected = result["duration_s"].as_f64().unwrap() * 100.0;
    assert!(logged > 0.5 * expected, "{logged} joints logged");
    // The clinic's view has no device and so no handgrip.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_nurse-ctl"))
        .args([
            "ui",
            "--clinic",
            "postgresql://x@localhost/x",
            "--imu-port",
            "/dev/null",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "refused");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--imu-port"));
}
