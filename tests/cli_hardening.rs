//! What a careful tester broke on the host side, one test per case (RELIABILITY.md,
//! "The host side"): a motor must never be left holding and every stop must be smooth; nothing
//! the user has may be destroyed; errors say the right thing with the right status.
//!
//! Some cases need a disk that fills up: the run is then started inside a private mount
//! namespace (`unshare --user --map-root-user --mount`, which needs no privileges) with a small
//! tmpfs as its data folder, and the evidence is copied out before the namespace goes.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{
    KillOnDrop, Scratch, messages, one_real_time_run_at_a_time, refused, serve_on, signal,
    spawn_exercise, stop_server,
};
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_nurse-ctl");

/// How many messages a log holds, read the way a reader of a cut log reads it: up to the first
/// record that does not parse.
fn readable_messages(log: &Path) -> usize {
    let bytes = std::fs::read(log).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .take_while(Result::is_ok)
        .count()
}

/// Waits for a child and returns its output, failing the test after `limit` (the child's
/// output is small: a JSON result and one line).
fn finish_within(mut child: KillOnDrop, limit: Duration) -> Output {
    use std::io::Read as _;
    let deadline = Instant::now() + limit;
    let status = loop {
        if let Some(status) = child.0.try_wait().unwrap() {
            break status;
        }
        assert!(Instant::now() < deadline, "still running after {limit:?}");
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stdout = Vec::new();
    let mut stderr = Vec::new();
    if let Some(mut out) = child.0.stdout.take() {
        out.read_to_end(&mut stdout).unwrap();
    }
    if let Some(mut err) = child.0.stderr.take() {
        err.read_to_end(&mut stderr).unwrap();
    }
    Output {
        status,
        stdout,
        stderr,
    }
}

fn stderr_line(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    stderr
}

/// Runs `script` with `sh` in a private mount namespace where `$DATA` is a fresh tmpfs of
/// `size` (e.g. `600k`, private as a data folder is), `$BIN` the built nurse-ctl and `$OUT` a folder of the scratch, which
/// outlives the namespace.
fn in_small_tmpfs(s: &Scratch, size: &str, script: &str) -> PathBuf {
    let data = s.0.join("tmpfs");
    let out = s.0.join("out");
    std::fs::create_dir_all(&data).unwrap();
    std::fs::create_dir_all(&out).unwrap();
    let status = Command::new("unshare")
        .args(["--user", "--map-root-user", "--mount", "sh", "-c"])
        .arg(format!(
            "set -u; mount -t tmpfs -o size={size},mode=0700 tmpfs \"$DATA\" || exit 99; {script}"
        ))
        .env("DATA", &data)
        .env("OUT", &out)
        .env("BIN", BIN)
        .env("NURSE_DATA_DIR", &data)
        .status()
        .unwrap();
    assert!(status.success(), "the namespace script failed: {status:?}");
    out
}

/// A full disk mid-run (here a 1 MiB tmpfs as data folder) is a fault: the run stops smoothly,
/// switches the motors off, keeps what was logged and ends its session row. Before, the run
/// left at the failed write with exit 1, no stop, no motor-off and the row `running`.
#[test]
fn a_full_disk_mid_run_is_a_fault_with_a_smooth_stop_and_an_ended_session() {
    let _turn = one_real_time_run_at_a_time();
    let s = Scratch::new("disk-full");
    let out = in_small_tmpfs(
        &s,
        "1m",
        r#"
        "$BIN" --json exercise run figure-eight --repeat 20 > "$OUT/result.json" 2> "$OUT/stderr"
        echo $? > "$OUT/status"
        "$BIN" --json session list > "$OUT/sessions.json"
        cp "$DATA"/logs/*.mcap "$OUT/run.mcap"
        ls -a "$DATA" > "$OUT/files"
        "#,
    );
    let read = |name: &str| std::fs::read_to_string(out.join(name)).unwrap();
    assert_eq!(read("status").trim(), "1", "stderr: {}", read("stderr"));
    let stderr = read("stderr");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("No space left on device"), "{stderr}");
    assert!(stderr.contains("cannot write the log"), "{stderr}");
    let result: Value = serde_json::from_str(&read("result.json")).unwrap();
    assert_eq!(result["stopped"], "fault", "{result}");
    let played = result["duration_s"].as_f64().unwrap();
    let planned = result["planned_s"].as_f64().unwrap();
    assert!(played > 0.0 && played < planned, "{result}");
    // The session row says how the run ended, even on a full disk.
    let sessions: Value = serde_json::from_str(&read("sessions.json")).unwrap();
    assert_eq!(sessions[0]["stopped"], "fault", "{sessions}");
    // What reached the disk whole reads back: at least the first chunk of the exercise.
    assert!(readable_messages(&out.join("run.mcap")) >= 1000);
    // The room kept for the end of the run was given back.
    assert!(!read("files").contains("run.reserve"), "{}", read("files"));
}

/// A process limit on file size (`ulimit -f`) killed the run with SIGXFSZ at the write that
/// crossed it. Now the write fails and the run stops as for a full disk.
#[test]
fn a_file_size_limit_is_a_fault_not_a_kill() {
    let _turn = one_real_time_run_at_a_time();
    let s = Scratch::new("fsize");
    let log = s.0.join("limited.mcap");
    let out = Command::new("bash")
        .arg("-c")
        // 400 KiB per file: the database and the reserve fit, the log of twenty figure eights
        // does not.
        .arg(format!(
            "ulimit -f 400; exec \"$0\" --json --log {} exercise run figure-eight --repeat 20",
            log.display()
        ))
        .arg(BIN)
        .env("NURSE_DATA_DIR", &s.0)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{:?}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = stderr_line(&out);
    assert!(stderr.contains("File too large"), "{stderr}");
    let result: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(result["stopped"], "fault");
    assert!(readable_messages(&log) >= 1000);
    let sessions = s.json(&["session", "list"]);
    assert_eq!(sessions[0]["stopped"], "fault", "{sessions}");
}

/// The same full disk, through `sim serve`: afterwards `status` finds both boards, servos
/// off. Before, the boards were left at 115200 baud with the servos on, and `status` found
/// none.
#[test]
fn after_a_full_disk_the_served_boards_are_off_and_found_again() {
    let _turn = one_real_time_run_at_a_time();
    let s = Scratch::new("disk-full-served");
    let link = s.0.join("nurse.pty");
    let server = serve_on(&s, &link);
    // The store is made first, so that the run's log is what fills the disk: 500 KiB leaves it
    // room for about a quarter of the figure eight. That data folder homes the robot for itself
    // (homing records live in the data folder).
    let out = in_small_tmpfs(
        &s,
        "500k",
        &format!(
            r#"
            "$BIN" patient list > /dev/null
            "$BIN" --port {link} home --commission --yes > /dev/null
            "$BIN" --json --port {link} exercise run figure-eight > "$OUT/result.json" 2> "$OUT/stderr"
            echo $? > "$OUT/status"
            "#,
            link = link.display()
        ),
    );
    let read = |name: &str| std::fs::read_to_string(out.join(name)).unwrap();
    assert_eq!(read("status").trim(), "1", "stderr: {}", read("stderr"));
    assert!(
        read("stderr").contains("No space left"),
        "{}",
        read("stderr")
    );
    let status = s.json(&["--port", link.to_str().unwrap(), "status"]);
    let boards = status["boards"].as_array().unwrap();
    assert_eq!(boards.len(), 2, "{status}");
    for b in boards {
        let flags = b["flags"].as_array().unwrap();
        assert!(
            flags.iter().any(|f| f == "position_error"),
            "servo off: {b}"
        );
    }
    stop_server(server, "INT");
}

/// SIGTERM (a service manager stopping nurse-ctl) and SIGHUP (a closed terminal) during a run
/// killed it with the arm holding; now both stop it as Ctrl-C does. And `sim serve` on SIGTERM
/// removes its link.
#[test]
fn sigterm_and_sighup_stop_a_run_smoothly_and_sigterm_ends_sim_serve_cleanly() {
    let _turn = one_real_time_run_at_a_time();
    let s = Scratch::new("signals");
    let link = s.0.join("nurse.pty");
    let server = serve_on(&s, &link);
    for name in ["TERM", "HUP"] {
        let run = KillOnDrop(spawn_exercise(&s, &link, "circle"));
        std::thread::sleep(Duration::from_secs(3));
        signal(run.0.id(), name);
        let out = finish_within(run, Duration::from_secs(20));
        assert_eq!(out.status.code(), Some(1), "SIG{name}: {:?}", out.status);
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["stopped"], "estop", "SIG{name}");
        let events = messages(Path::new(v["log"].as_str().unwrap()), "/safety");
        assert_eq!(
            events[0]["action"], "smooth_stop_then_motor_off",
            "SIG{name}: {events:?}"
        );
        // The result gives the time played, not the time planned.
        let played = v["duration_s"].as_f64().unwrap();
        assert!(played < v["planned_s"].as_f64().unwrap(), "SIG{name}: {v}");
    }
    stop_server(server, "TERM");
    assert!(
        std::fs::symlink_metadata(&link).is_err(),
        "SIGTERM leaves no link"
    );
}

/// An emergency stop pressed while a run is still checking its exercise (before the device is
/// even brought up) was ignored: the file's watcher took its baseline after the checks. Now a
/// press at any time after the command started stops the run at its first motion, and so does
/// SIGTERM, which before the handler was installed killed the process.
#[test]
fn an_emergency_stop_during_the_checks_stops_the_run_at_its_first_motion() {
    let _turn = one_real_time_run_at_a_time();
    for press in ["estop", "TERM"] {
        let s = Scratch::new(&format!("early-{press}"));
        // A long exercise, so that its checks (sampling all of it) take a while.
        let run = KillOnDrop(
            s.command(&[
                "--json",
                "exercise",
                "run",
                "figure-eight",
                "--repeat",
                "200",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
        );
        std::thread::sleep(Duration::from_millis(40));
        if press == "estop" {
            let pressed = s.run(&["estop"]);
            assert!(pressed.status.success(), "{pressed:?}");
        } else {
            signal(run.0.id(), press);
        }
        let out = finish_within(run, Duration::from_secs(60));
        assert_eq!(
            out.status.code(),
            Some(1),
            "{press}: {:?} {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["stopped"], "estop", "{press}: {v}");
        assert_eq!(v["samples"], 0, "{press}: the exercise never started: {v}");
    }
}

/// The emergency stop could be disabled: with the data folder's ESTOP made a folder, or a link
/// to /dev/null, `estop` failed and runs still started. Now a run refuses to start (exit 2, one
/// line, nothing moved), and `estop` works whatever is in the way.
#[test]
fn an_emergency_stop_that_cannot_be_pressed_refuses_the_run_and_estop_clears_the_way() {
    let _turn = one_real_time_run_at_a_time();
    let s = Scratch::new("estop-blocked");
    let estop = s.0.join("ESTOP");
    std::fs::create_dir(&estop).unwrap();
    std::fs::write(estop.join("keep.txt"), b"a file of the user's").unwrap();
    refused(&s.run(&["goto", "0", "424"]), "is a folder");
    assert!(!s.0.join("logs").exists(), "nothing moved, no log");
    // `estop` moves the folder aside, keeping what is in it, and presses.
    let pressed = s.json(&["estop"]);
    assert!(estop.is_file(), "{pressed}");
    let aside = PathBuf::from(pressed["moved_aside"].as_str().unwrap());
    assert_eq!(
        std::fs::read(aside.join("keep.txt")).unwrap(),
        b"a file of the user's"
    );

    std::fs::remove_file(&estop).unwrap();
    std::os::unix::fs::symlink("/dev/null", &estop).unwrap();
    refused(&s.run(&["joint", "120", "60"]), "symbolic link");
    s.json(&["estop"]);
    let meta = std::fs::symlink_metadata(&estop).unwrap();
    assert!(
        meta.file_type().is_file(),
        "the link was replaced by the file"
    );
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device(),
        "/dev/null itself is untouched"
    );
    // With the way clear, runs start again.
    assert_eq!(s.json(&["joint", "120", "60"])["stopped"], "completed");
}

use std::os::unix::fs::FileTypeExt as _;

/// `--log DATA_DIR/nurse.sqlite3` truncated the patient database. Logs are always new files
/// now: an existing path, whatever it is, is refused in one line and left byte-identical.
#[test]
fn a_log_never_overwrites_anything() {
    let _turn = one_real_time_run_at_a_time();
    let s = Scratch::new("log-overwrite");
    s.json(&["patient", "add", "P-1"]);
    let database = s.0.join("nurse.sqlite3");
    let before = std::fs::read(&database).unwrap();
    let out = s.run(&["--log", database.to_str().unwrap(), "goto", "0", "424"]);
    refused(&out, "exists already");
    assert_eq!(std::fs::read(&database).unwrap(), before);
    assert_eq!(s.json(&["patient", "list"]).as_array().unwrap().len(), 1);
    // The same for a device and for the CSV outputs.
    refused(
        &s.run(&["--log", "/dev/full", "goto", "0", "424"]),
        "/dev/full",
    );
    let csv = s.0.join("map.csv");
    std::fs::write(&csv, b"earlier results").unwrap();
    refused(
        &s.run(&["workspace", "--step", "50", "--csv", csv.to_str().unwrap()]),
        "exists already",
    );
    assert_eq!(std::fs::read(&csv).unwrap(), b"earlier results");
    assert!(!s.0.join("logs").exists(), "nothing moved, no log");
}

/// Two runs on one device: a second run on the same data folder, or on the same serial port
/// from another data folder, is refused while the first is under way, naming which lock and
/// why. Two `sim serve` on one link took it from each other; now the second is refused, and the
/// first keeps and removes its own link.
#[test]
fn one_device_one_run_and_one_server_per_link() {
    let _turn = one_real_time_run_at_a_time();
    let s = Scratch::new("one-run");
    let link = s.0.join("nurse.pty");
    let server = serve_on(&s, &link);
    let second_server = s.run(&["sim", "serve", "--link", link.to_str().unwrap()]);
    refused(&second_server, "another `sim serve`");
    assert!(link.exists(), "the first server's link stays");

    let first = KillOnDrop(spawn_exercise(&s, &link, "circle"));
    std::thread::sleep(Duration::from_secs(2));
    // The same data folder, even on the simulated device.
    let out = s.run(&["joint", "120", "60"]);
    refused(&out, &format!("another run (pid {})", first.0.id()));
    // The same port from another data folder; `status` would reinitialise the boards too.
    let other = Scratch::new("one-run-other");
    let port = link.to_str().unwrap();
    refused(&other.run(&["--port", port, "goto", "0", "424"]), "in use");
    refused(&other.run(&["--port", port, "status"]), "in use");
    signal(first.0.id(), "INT");
    let out = finish_within(first, Duration::from_secs(20));
    assert_eq!(out.status.code(), Some(1));
    // Free again.
    let v = other.json(&["--port", port, "status"]);
    assert_eq!(v["boards"].as_array().unwrap().len(), 2);
    stop_server(server, "TERM");
    assert!(std::fs::symlink_metadata(&link).is_err());
}

/// A move refused once the device was up (its pace is checked from where F is) left the boards
/// initialised with the servos on (nothing closed the bus) and a log of nothing behind. Now the
/// dropped device stops and closes the bus, and the log goes with the refusal.
#[test]
fn a_refusal_after_the_device_came_up_leaves_no_log_and_the_boards_closed() {
    let _turn = one_real_time_run_at_a_time();
    let s = Scratch::new("late-refusal");
    let link = s.0.join("nurse.pty");
    let server = serve_on(&s, &link);
    let port = link.to_str().unwrap();
    refused(
        &s.run(&["--port", port, "goto", "300", "600", "--speed", "5000"]),
        "move from",
    );
    let logs = s.0.join("logs");
    let left: Vec<_> = std::fs::read_dir(&logs)
        .map(|d| d.filter_map(Result::ok).map(|e| e.path()).collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "no log of a refused move: {left:?}");
    // The boards were put back to their power-up speed: the next program finds them.
    let status = s.json(&["--port", port, "status"]);
    assert_eq!(status["boards"].as_array().unwrap().len(), 2, "{status}");
    stop_server(server, "TERM");
}

/// A run killed with SIGKILL (which nothing can catch) leaves the boards at 115200 baud, the
/// servos holding their last goal. The next bring-up found no board at the power-up speed, so
/// nothing could switch them off short of a power cycle; now it resets them at every other
/// speed when nobody answers at 19200, which switches their motors off, and finds them.
#[test]
fn after_a_killed_run_the_next_command_finds_and_resets_the_boards() {
    let _turn = one_real_time_run_at_a_time();
    let s = Scratch::new("killed-then-found");
    let link = s.0.join("nurse.pty");
    let server = serve_on(&s, &link);
    let mut run = KillOnDrop(spawn_exercise(&s, &link, "circle"));
    std::thread::sleep(Duration::from_secs(3));
    run.0.kill().unwrap(); // SIGKILL: no handler, no stop, no close
    run.0.wait().unwrap();
    let status = s.json(&["--port", link.to_str().unwrap(), "status"]);
    let boards = status["boards"].as_array().unwrap();
    assert_eq!(boards.len(), 2, "{status}");
    for b in boards {
        let flags = b["flags"].as_array().unwrap();
        assert!(
            flags.iter().any(|f| f == "position_error"),
            "servo off: {b}"
        );
    }
    stop_server(server, "TERM");
}
