//! Issue 29, the command line's part: what a careful tester broke, each case as it was
//! reproduced, on the built `nurse-ctl`.

mod common;

use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{KillOnDrop, Scratch, refused, signal};
use serde_json::Value;

/// The run logs in a data folder.
fn logs(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir.join("logs"))
        .map(|entries| entries.flatten().map(|e| e.path()).collect())
        .unwrap_or_default()
}

/// The output of `child` once it ends, which must be within `limit`.
fn finish_within(mut child: KillOnDrop, limit: Duration) -> std::process::Output {
    let deadline = Instant::now() + limit;
    while child.0.try_wait().unwrap().is_none() {
        assert!(Instant::now() < deadline, "still running after {limit:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut out = std::process::Output {
        status: child.0.wait().unwrap(),
        stdout: Vec::new(),
        stderr: Vec::new(),
    };
    if let Some(mut pipe) = child.0.stdout.take() {
        pipe.read_to_end(&mut out.stdout).unwrap();
    }
    if let Some(mut pipe) = child.0.stderr.take() {
        pipe.read_to_end(&mut out.stderr).unwrap();
    }
    out
}

/// The error line of a refusal.
fn refusal_line(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).trim_end().to_owned()
}

/// `exercise run circle --scale 2` (and 2.5, 3) passed every check and tripped on its current
/// every time (3.41 A > 3.0 A). Now the preflight models the torque along the path and refuses
/// it before anything moves, naming the peak current, the limit and the largest scale that
/// passes; that scale plays to its end.
#[test]
fn a_dose_the_drives_cannot_play_is_refused_before_it_moves() {
    let s = Scratch::new("dose-current");
    for scale in ["2", "2.5", "3"] {
        let out = s.run(&["exercise", "run", "circle", "--scale", scale]);
        refused(&out, "current limit");
        let line = refusal_line(&out);
        assert!(line.contains(" A of motor "), "{line}");
        assert!(line.contains("3.0 A current limit"), "{line}");
        assert!(line.contains("make it scale "), "{line}");
        assert!(logs(&s.0).is_empty(), "a refused run left a log");
    }
    let line = refusal_line(&s.run(&["exercise", "run", "circle", "--scale", "2"]));
    let largest: f64 = line
        .split("make it scale ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no scale in {line}"));
    assert!((1.0..2.0).contains(&largest), "{line}");
    let played = s.json(&["exercise", "run", "circle", "--scale", &largest.to_string()]);
    assert_eq!(played["stopped"], "completed", "{played}");
    // The JSON refusal names the limit.
    let out = s.run(&["--json", "exercise", "run", "circle", "--scale", "2"]);
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["limit"], "current", "{doc}");
}

/// The clinic prescribed scale 3 and the device faulted on it: a prescription is refused
/// where it is made, with the same reason.
#[test]
fn a_prescription_the_drives_cannot_play_is_refused() {
    let s = Scratch::new("dose-prescribe");
    s.json(&["patient", "add", "P1"]);
    let out = s.run(&["patient", "prescribe", "P1", "circle", "--scale", "3"]);
    refused(&out, "current limit");
    let shown = s.json(&["patient", "show", "P1"]);
    assert_eq!(shown["prescriptions"].as_array().unwrap().len(), 0);
    // The README's doses pass.
    s.json(&[
        "patient",
        "prescribe",
        "P1",
        "circle",
        "--scale",
        "0.8",
        "--repeat",
        "3",
    ]);
}

/// `patient export` copied whatever file a session row named (a restored backup pointing
/// at another file). Now it copies only what the interface serves: a regular MCAP file
/// inside the data folder; the others are named as not copied.
#[test]
fn export_copies_only_mcap_logs_inside_the_data_folder() {
    let s = Scratch::new("export-log-rule");
    let elsewhere = Scratch::new("export-log-rule-out");
    s.json(&["patient", "add", "P1"]);
    s.json(&["exercise", "run", "elbow", "--patient", "P1"]);
    s.json(&["exercise", "run", "elbow", "--patient", "P1"]);
    let secret = elsewhere.0.join("secret.mcap");
    std::fs::write(&secret, b"\x89MCAP0\r\nnot the patient's").unwrap();
    let inside_not_mcap = s.0.join("logs").join("notes.mcap");
    std::fs::write(&inside_not_mcap, b"plain text").unwrap();
    let db = rusqlite::Connection::open(s.0.join("nurse.sqlite3")).unwrap();
    let ids: Vec<i64> = db
        .prepare("SELECT id FROM sessions ORDER BY id")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    db.execute(
        "UPDATE sessions SET log_path = ?1 WHERE id = ?2",
        rusqlite::params![secret.display().to_string(), ids[0]],
    )
    .unwrap();
    db.execute(
        "UPDATE sessions SET log_path = ?1 WHERE id = ?2",
        rusqlite::params![inside_not_mcap.display().to_string(), ids[1]],
    )
    .unwrap();
    drop(db);
    let out = elsewhere.0.join("export");
    let v = s.json(&["patient", "export", "P1", "--out", out.to_str().unwrap()]);
    assert_eq!(v["logs"], 0, "{v}");
    let refused_logs = v["logs_refused"].as_array().unwrap();
    assert_eq!(refused_logs.len(), 2, "{v}");
    assert!(
        refused_logs[0]
            .as_str()
            .unwrap()
            .contains("not inside the data folder")
    );
    assert!(
        refused_logs[1]
            .as_str()
            .unwrap()
            .contains("not an MCAP file")
    );
    assert!(!out.join("logs").exists(), "a log was copied");
}

/// `backup DATA/nurse.sqlite3-journal` exited 0, and the next command deleted the backup as
/// SQLite's hot journal; `DATA/run.reserve` and `DATA/ESTOP` were written over the same
/// way. Every output inside the data folder is refused, nothing written; so is a restore from
/// one of the folder's own files.
#[test]
fn outputs_inside_the_data_folder_are_refused() {
    let s = Scratch::new("outputs-inside");
    s.json(&["patient", "add", "P1"]);
    for name in [
        "nurse.sqlite3-journal",
        "run.reserve",
        "ESTOP",
        "copy.sqlite3",
    ] {
        let dest = s.0.join(name);
        let out = s.run(&["backup", dest.to_str().unwrap()]);
        refused(&out, "inside the data folder");
        assert!(!dest.exists(), "backup wrote {name}");
    }
    let out = s.run(&[
        "backup",
        "--with-logs",
        s.0.join("logs/b").to_str().unwrap(),
    ]);
    refused(&out, "inside the data folder");
    let out = s.run(&[
        "patient",
        "export",
        "P1",
        "--out",
        s.0.join("logs/export").to_str().unwrap(),
    ]);
    refused(&out, "inside the data folder");
    assert!(!s.0.join("logs/export").exists());
    for own in ["nurse.sqlite3", "nurse.sqlite3-wal", "run.lock"] {
        let out = s.run(&["restore", s.0.join(own).to_str().unwrap()]);
        refused(&out, "the data folder's own");
    }
    assert_eq!(s.json(&["patient", "list"]).as_array().unwrap().len(), 1);
}

/// `patient list` printed names raw: a newline forged a row for a patient who does not
/// exist, and escape sequences reached the terminal. Now every control character is shown
/// escaped, one row per patient.
#[test]
fn names_with_control_characters_are_shown_escaped() {
    let s = Scratch::new("names-escaped");
    let forged = "Ann\nP-999 right  320.0 +  347.5 mm  Forged";
    s.json(&["patient", "add", "P1", "--name", forged]);
    s.json(&[
        "patient",
        "add",
        "P2",
        "--name",
        "\u{1b}[2J\u{1b}]0;owned\u{7}Bob\u{202e}",
    ]);
    let out = s.run(&["patient", "list"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 2, "{text}");
    assert!(text.contains("Ann\\nP-999"), "{text}");
    assert!(
        !text.contains('\u{1b}') && !text.contains('\u{7}'),
        "{text:?}"
    );
    assert!(!text.contains('\u{202e}'), "{text:?}");
    let shown = s.run(&["patient", "show", "P2"]);
    let shown = String::from_utf8(shown.stdout).unwrap();
    assert!(!shown.contains('\u{1b}'), "{shown:?}");
    assert!(shown.contains("\\u{1b}[2J"), "{shown}");
    // JSON keeps the name as stored.
    let list = s.json(&["patient", "list"]);
    assert_eq!(list[0]["name"], forged);
}

/// `sim handgrip` behind its schedule (a host that asked for the stream and does not read)
/// ignored SIGTERM and ended 47 s after it. Now it ends within a second.
#[test]
fn sim_handgrip_behind_schedule_ends_on_sigterm() {
    let s = Scratch::new("handgrip-sigterm");
    let link = s.0.join("grip.pty");
    let mut grip = common::handgrip_on(&s, &link, &["--duration", "120"]);
    // Ask for the stream, then read it slowly (as `varone live` did while it re-ran its
    // assessment): the pseudo-terminal fills, every write waits, the stream falls behind.
    let mut host = serialport::new(link.to_str().unwrap(), 115_200)
        .timeout(Duration::from_millis(50))
        .open()
        .unwrap();
    host.write_all(&[0]).unwrap();
    let reading = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
    let reader = {
        let reading = reading.clone();
        std::thread::spawn(move || {
            let mut buf = [0u8; 16];
            while reading.load(std::sync::atomic::Ordering::Relaxed) {
                let _ = host.read(&mut buf);
                std::thread::sleep(Duration::from_millis(50));
            }
        })
    };
    std::thread::sleep(Duration::from_secs(5));
    signal(grip.0.id(), "TERM");
    let sent = Instant::now();
    let status = loop {
        if let Some(status) = grip.0.try_wait().unwrap() {
            break status;
        }
        assert!(
            sent.elapsed() < Duration::from_secs(3),
            "sim handgrip still running {:?} after SIGTERM",
            sent.elapsed()
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    reading.store(false, std::sync::atomic::Ordering::Relaxed);
    reader.join().unwrap();
    assert!(status.success(), "{status:?}");
}

/// `patient delete` racing `exercise run --patient` made the run exit 1 and leave a log of
/// nobody's (14 of 30 tries): the delete ran between the run's checks (which read the
/// patient) and its run lock. A run of 1000 repetitions checks for a few seconds, long enough
/// for the delete to land there every time; the run is now refused, exit 2, with no log left.
#[test]
fn a_patient_deleted_as_their_run_starts_leaves_no_orphan_log() {
    let s = Scratch::new("delete-race");
    for attempt in 0..3 {
        s.json(&["patient", "add", "P1"]);
        let run = KillOnDrop(
            s.command(&[
                "--json",
                "exercise",
                "run",
                "elbow",
                "--repeat",
                "1000",
                "--patient",
                "P1",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
        );
        std::thread::sleep(Duration::from_millis(200));
        let deleted = s.run(&["patient", "delete", "P1", "--confirm", "P1"]);
        assert!(
            deleted.status.success(),
            "attempt {attempt}: {}",
            String::from_utf8_lossy(&deleted.stderr)
        );
        let out = finish_within(run, Duration::from_secs(60));
        assert_eq!(
            out.status.code(),
            Some(2),
            "attempt {attempt}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            logs(&s.0).is_empty(),
            "attempt {attempt}: a log outlived its patient: {:?}",
            logs(&s.0)
        );
    }
}

/// `NURSE_DATA_DIR=' '` made a folder named " "; a relative `XDG_DATA_HOME` was used where
/// the XDG specification says to ignore it; an empty `NURSE_UI_CLINIC` was reported as a
/// malformed `--clinic`.
#[test]
fn blank_and_relative_environment_values_are_not_taken_as_given() {
    let s = Scratch::new("env-values");
    let out = Command::new(env!("CARGO_BIN_EXE_nurse-ctl"))
        .args(["patient", "list"])
        .current_dir(&s.0)
        .env("NURSE_DATA_DIR", " ")
        .output()
        .unwrap();
    refused(&out, "NURSE_DATA_DIR is set but empty");
    assert!(!s.0.join(" ").exists(), "a folder named ' ' was made");
    let out = s.run(&["--data-dir", "  ", "patient", "list"]);
    refused(&out, "only white space");

    let home = s.0.join("home");
    std::fs::create_dir(&home).unwrap();
    let args = ["--json", "patient", "list"];
    let out = Command::new(env!("CARGO_BIN_EXE_nurse-ctl"))
        .args(args)
        .current_dir(&s.0)
        .env_remove("NURSE_DATA_DIR")
        .env("HOME", &home)
        .env("XDG_DATA_HOME", "relative/data")
        .output()
        .unwrap();
    common::json_of(&args, &out);
    assert!(
        !s.0.join("relative").exists(),
        "the relative XDG_DATA_HOME was used"
    );
    assert!(home.join(".local/share/nurse/nurse.sqlite3").exists());

    for (env, args) in [
        ("NURSE_UI_CLINIC", &["ui", "--listen", "127.0.0.1:0"][..]),
        ("NURSE_CLINIC_URL", &["sync"][..]),
        ("NURSE_CLINIC_DB", &["clinic", "init"][..]),
    ] {
        let out = s.command(args).env(env, "").output().unwrap();
        refused(&out, &format!("{env} is set but empty"));
    }
}
