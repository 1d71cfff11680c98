//! The other moving commands on the simulated device, end to end: goto, joint, status,
//! repeatability, learning mode, `sim serve` behind a pseudo-terminal, and Ctrl-C.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

use common::{
    KillOnDrop, Scratch, messages, one_real_time_run_at_a_time, refused, serve_on, signal,
    spawn_exercise, stop_server,
};
use serde_json::Value;

#[test]
fn goto_and_joint_reach_their_targets() {
    let s = Scratch::new("goto");
    let v = s.json(&["goto", "-200", "500"]);
    assert!(v["error_mm"].as_f64().unwrap() < 0.5, "{v}");
    assert_eq!(v["measured_by"], "simulated_plant");
    let v = s.json(&["joint", "120", "60", "--speed", "40"]);
    assert!(
        (v["theta1_deg"].as_f64().unwrap() - 120.0).abs() < 0.05,
        "{v}"
    );
    assert!(
        (v["theta2_deg"].as_f64().unwrap() - 60.0).abs() < 0.05,
        "{v}"
    );
    refused(&s.run(&["goto", "0", "1000"]), "pantograph reach");
    refused(&s.run(&["joint", "179.5", "60"]), "safety margin");
    refused(
        &s.run(&["joint", "120", "60", "--speed", "500"]),
        "rate limit",
    );
    refused(&s.run(&["goto", "100", "400", "--speed", "5000"]), "deg/s");
}

#[test]
fn status_lists_two_sc_boards() {
    let s = Scratch::new("status");
    let v = s.json(&["status"]);
    let boards = v["boards"].as_array().unwrap();
    assert_eq!(boards.len(), 2);
    for (i, b) in boards.iter().enumerate() {
        assert_eq!(b["address"].as_u64().unwrap(), i as u64 + 1);
        assert_eq!(b["version"], 10);
        assert_eq!(
            b["position_counts"], 0,
            "counters start at zero at power-up"
        );
        assert!(b["status"].is_number());
    }
}

#[test]
fn repeatability_reports_the_five_critical_positions() {
    let s = Scratch::new("iso");
    let v = s.json(&["repeatability", "--cycles", "3"]);
    let positions = v["positions"].as_array().unwrap();
    let names: Vec<_> = positions
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["A", "B", "C", "D", "E"]);
    for p in positions {
        // Far better than the prototype's 13 mm: the simulated drive has no play by default.
        assert!(p["accuracy_mm"].as_f64().unwrap() < 1.0, "{p}");
        assert!(p["repeatability_mm"].as_f64().unwrap() < 1.0, "{p}");
    }
    assert_eq!(v["measured_by"], "simulated_plant");
    refused(&s.run(&["repeatability", "--speed", "396"]), "rate limit");
    refused(&s.run(&["repeatability", "--cycles", "1"]), "1");
}

/// Before this fix every joint move was streamed, one trapezoid a cycle. Behind a serial port
/// the replies arrive a varying while late (a USB adapter's latency), the velocity steps no
/// longer come at a regular phase of the cycle, and they rang the servos up to the current
/// limit: ISO 9283 through `sim serve` tripped at 3.1 A, and so did this in-process run with a
/// read held back by up to 2 ms (at t = 3.8 s). Behind such a link a joint move now goes as a
/// path, which the boards play on their own clock.
#[test]
fn joint_moves_behind_a_link_whose_latency_varies_reach_their_poses_without_a_trip() {
    let s = Scratch::new("iso-jitter");
    let v = s.json(&["--sim-fault", "jitter=2", "repeatability", "--cycles", "2"]);
    assert_eq!(v["stopped"], "completed", "{v}");
    for p in v["positions"].as_array().unwrap() {
        assert!(p["accuracy_mm"].as_f64().unwrap() < 0.5, "{p}");
        assert!(p["repeatability_mm"].as_f64().unwrap() < 0.5, "{p}");
    }
    let v = s.json(&["--sim-fault", "jitter=2", "joint", "120", "60"]);
    assert_eq!(v["stopped"], "completed", "{v}");
    for (key, target) in [("theta1_deg", 120.0), ("theta2_deg", 60.0)] {
        let reached = v[key].as_f64().unwrap();
        assert!((reached - target).abs() < 0.05, "{key} {reached}: {v}");
    }
}

#[test]
fn learning_records_by_hand_and_replays_the_same_path() {
    let s = Scratch::new("learn");
    let rec = s.json(&["learn", "record", "reach", "--duration", "6"]);
    assert_eq!(rec["samples"].as_u64().unwrap(), 301, "{rec}");
    assert!(
        rec["path_length_mm"].as_f64().unwrap() > 100.0,
        "the hand moved F: {rec}"
    );
    refused(&s.run(&["learn", "record", "reach"]), "exists already");
    refused(
        &s.run(&["learn", "replay", "nothing"]),
        "'nothing' does not exist",
    );

    let replay = s.json(&["learn", "replay", "reach"]);
    assert_eq!(replay["stopped"], "completed");
    assert!(replay["rms_error_mm"].as_f64().unwrap() < 1.0, "{replay}");
    // Every point of the recording lies on the replayed path (measured F), within 2 mm: the
    // replay reproduces the recording, less the smoothing.
    let recorded: Vec<[f64; 2]> = messages(Path::new(rec["log"].as_str().unwrap()), "/tf")
        .iter()
        .filter_map(|m| {
            m["transforms"]
                .as_array()?
                .iter()
                .find(|t| t["child_frame_id"] == "F")
                .cloned()
        })
        .map(|t| {
            [
                t["translation"]["x"].as_f64().unwrap() * 1e3,
                t["translation"]["y"].as_f64().unwrap() * 1e3,
            ]
        })
        .collect();
    let replayed: Vec<[f64; 2]> =
        messages(Path::new(replay["log"].as_str().unwrap()), "/end_effector")
            .iter()
            .map(|m| {
                [
                    m["measured_x_mm"].as_f64().unwrap(),
                    m["measured_y_mm"].as_f64().unwrap(),
                ]
            })
            .collect();
    assert!(recorded.len() > 20 && replayed.len() > 200);
    let worst = recorded
        .iter()
        .map(|r| {
            replayed
                .iter()
                .map(|p| (p[0] - r[0]).hypot(p[1] - r[1]))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    assert!(
        worst < 2.0,
        "a recorded point is {worst} mm off the replayed path"
    );
}

#[test]
fn sim_serve_is_a_real_serial_port_for_another_nurse_ctl() {
    let _turn = one_real_time_run_at_a_time();
    let s = Scratch::new("serve");
    let link = s.0.join("nurse.pty");
    let mut server = KillOnDrop(
        s.command(&["sim", "serve", "--link", link.to_str().unwrap()])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let deadline = Instant::now() + Duration::from_secs(10);
    while !link.exists() {
        assert!(Instant::now() < deadline, "no link appeared");
        std::thread::sleep(Duration::from_millis(20));
    }
    let v = s.json(&["--port", link.to_str().unwrap(), "status"]);
    assert_eq!(v["boards"].as_array().unwrap().len(), 2, "{v}");
    assert_eq!(v["device"], link.to_str().unwrap());
    // The configuration file can name the port instead.
    let config = s.0.join("device.toml");
    std::fs::write(
        &config,
        format!("[device]\nport = {:?}\n", link.to_str().unwrap()),
    )
    .unwrap();
    let v = s.json(&["--config", config.to_str().unwrap(), "status"]);
    assert_eq!(v["device"], link.to_str().unwrap());
    // Ctrl-C ends the server cleanly and removes the link.
    signal(server.id(), "INT");
    let status = server.wait().unwrap();
    assert!(status.success(), "{status:?}");
    assert!(!link.exists());
}

#[test]
fn ctrl_c_during_an_exercise_stops_smoothly_with_a_valid_log() {
    let s = Scratch::new("ctrlc");
    // Paced to the wall clock through a pseudo-terminal, so that there is time to press it.
    let (server, link, _turn) = serve(&s);
    let exercise = exercise_under_way(&s, &link);
    signal(exercise.id(), "INT");
    let out = exited_with_1(exercise);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("emergency stop"), "{stderr}");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stopped"], "estop");
    let log = PathBuf::from(v["log"].as_str().unwrap());
    let events = messages(&log, "/safety");
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0]["action"], "smooth_stop_then_motor_off");
    assert!(
        mcap::Summary::read(&std::fs::read(&log).unwrap())
            .unwrap()
            .is_some(),
        "log finished"
    );
    // The motors are off: the boards report the servo disabled.
    let status = s.json(&["--port", link.to_str().unwrap(), "status"]);
    for b in status["boards"].as_array().unwrap() {
        assert!(
            b["flags"]
                .as_array()
                .unwrap()
                .iter()
                .any(|f| f == "position_error"),
            "{b}"
        );
    }
    stop_server(server, "INT");
}

/// `sim serve` on a pseudo-terminal in the scratch folder, and the turn to use it.
fn serve(s: &Scratch) -> (KillOnDrop, PathBuf, std::sync::MutexGuard<'static, ()>) {
    let turn = one_real_time_run_at_a_time();
    let link = s.0.join("nurse.pty");
    (serve_on(s, &link), link, turn)
}

/// A circle exercise started on the served device, three seconds into its run.
fn exercise_under_way(s: &Scratch, link: &Path) -> std::process::Child {
    let child = spawn_exercise(s, link, "circle");
    std::thread::sleep(Duration::from_secs(3));
    child
}

/// Waits for a run that must stop on a fault or an emergency stop (exit status 1).
fn exited_with_1(child: std::process::Child) -> Output {
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn a_pulled_cable_mid_exercise_ends_the_run_with_exit_1_and_a_readable_log() {
    let s = Scratch::new("cable");
    let (mut server, link, _turn) = serve(&s);
    let exercise = exercise_under_way(&s, &link);
    // The device vanishes at once, as when the USB adapter is pulled.
    server.kill().unwrap();
    server.wait().unwrap();
    let out = exited_with_1(exercise);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("device"), "{stderr}");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stopped"], "fault");
    let log = PathBuf::from(v["log"].as_str().unwrap());
    let events = messages(&log, "/safety");
    // The stop, then the motor-off at the close: with the bus gone neither can be sent, and
    // the log says so each time.
    assert_eq!(events.len(), 2, "{events:?}");
    for event in &events {
        assert_eq!(event["kind"], "communication", "{event}");
        assert_eq!(event["action"], "bus_unreachable", "{event}");
    }
    assert!(
        events[1]["message"]
            .as_str()
            .unwrap()
            .starts_with("closing the bus")
    );
    assert!(
        mcap::Summary::read(&std::fs::read(&log).unwrap())
            .unwrap()
            .is_some()
    );
    // The session row says how it ended.
    let sessions = s.json(&["session", "list"]);
    assert_eq!(sessions[0]["stopped"], "fault");
}

#[test]
fn backlash_makes_the_simulated_arm_less_repeatable() {
    let s = Scratch::new("backlash");
    let stiff = s.json(&["repeatability", "--cycles", "3"]);
    let loose = s.json(&["repeatability", "--cycles", "3", "--backlash-deg", "0.15"]);
    let worst = |v: &Value, key: &str| {
        v["positions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p[key].as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    // 0.15 degrees of play at the motors lets F wander by up to 0.15 deg x 720 mm/rad = 1.9 mm.
    // (From about 0.2 degrees the servo can hunt in the play until the current trip stops the
    // run safely: 0.2 stayed under it with the platform's float functions and crosses it, at
    // 3.19 A, with libm's, whose last bits differ; 0.15 stays clear of it, at 1.3 mm.)
    assert!(
        worst(&loose, "accuracy_mm") > 2.0 * worst(&stiff, "accuracy_mm"),
        "{loose} vs {stiff}"
    );
    assert!(worst(&loose, "accuracy_mm") < 5.0, "{loose}");
}

#[test]
fn the_estop_command_stops_a_run_in_another_process() {
    let s = Scratch::new("estop");
    let (server, link, _turn) = serve(&s);
    let exercise = exercise_under_way(&s, &link);
    let pressed = s.json(&["estop"]);
    assert!(pressed["file"].as_str().unwrap().ends_with("ESTOP"));
    let out = exited_with_1(exercise);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stopped"], "estop");
    let events = messages(Path::new(v["log"].as_str().unwrap()), "/safety");
    assert_eq!(events[0]["action"], "smooth_stop_then_motor_off");
    // A run started after the press is not stopped by it.
    let later = s.json(&["--port", link.to_str().unwrap(), "joint", "120", "60"]);
    assert_eq!(later["stopped"], "completed");
    stop_server(server, "INT");
}

#[test]
fn a_killed_run_leaves_the_database_intact_and_the_log_readable_to_its_last_chunk() {
    let s = Scratch::new("sigkill");
    let (server, link, _turn) = serve(&s);
    let log = s.0.join("killed.mcap");
    let mut run = s
        .command(&[
            "--port",
            link.to_str().unwrap(),
            "--log",
            log.to_str().unwrap(),
            "exercise",
            "run",
            "figure-eight",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Long enough for the first chunks (1000 messages, about 3 s of a run) to be flushed.
    std::thread::sleep(Duration::from_secs(6));
    run.kill().unwrap(); // SIGKILL: no handler, no flush, no finish
    run.wait().unwrap();
    // The database opens, and the session says the run never finished.
    let sessions = s.json(&["session", "list"]);
    assert_eq!(sessions[0]["stopped"], "running", "{sessions}");
    // The log has no summary but its flushed chunks read back.
    let bytes = std::fs::read(&log).unwrap();
    assert!(
        mcap::Summary::read(&bytes)
            .map(|s| s.is_none())
            .unwrap_or(true)
    );
    let recovered = messages(&log, "/joints/measured").len();
    assert!(
        recovered >= 100,
        "only {recovered} measured samples recovered"
    );
    stop_server(server, "INT");
}
