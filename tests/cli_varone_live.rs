//! `varone live` end to end, against the emulated handgrip (`sim handgrip`) on a
//! pseudo-terminal, in real time: the faults injected by sequence number (bad frames, a gap,
//! two frames swapped, a pulled link) counted exactly, a silent sensor reported without a
//! hang, a stop signal ending the stream, and the log readable and closed every time.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Output, Stdio};
use std::time::{Duration, Instant};

use common::{KillOnDrop, Scratch};
use serde_json::Value;

/// `sim handgrip --link LINK EXTRA...`, once its link is there.
fn handgrip(s: &Scratch, link: &Path, extra: &[&str]) -> KillOnDrop {
    common::handgrip_on(s, link, extra)
}

fn spawn_live(s: &Scratch, link: &Path, extra: &[&str]) -> Child {
    let mut args = vec![
        "--json",
        "varone",
        "live",
        "--imu-port",
        link.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    s.command(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits for `child`, killing it (and failing) if it has not ended within a minute: a hang
/// is a failure, not a stuck test run.
fn finish(mut child: Child) -> Output {
    let deadline = Instant::now() + Duration::from_secs(60);
    while matches!(child.try_wait(), Ok(None)) {
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("varone live hangs");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

struct Live {
    status: Option<i32>,
    stderr: String,
    result: Value,
}

fn live(s: &Scratch, link: &Path, extra: &[&str]) -> Live {
    let out = finish(spawn_live(s, link, extra));
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let result = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: stdout {:?}, stderr {stderr}", out.stdout));
    Live {
        status: out.status.code(),
        stderr,
        result,
    }
}

/// The log is whole (its summary written: closed by `finish`), holds `frames` IMU messages,
/// and its `stream_health` metadata says how the stream `ended`.
fn log_is_closed_with(result: &Value, frames: u64, ended: &str) {
    let path = PathBuf::from(result["log"].as_str().unwrap());
    let bytes = std::fs::read(&path).unwrap();
    assert!(
        mcap::read::Summary::read(&bytes).unwrap().is_some(),
        "the log {} has its summary",
        path.display()
    );
    let imu = common::messages(&path, "/varone/imu");
    assert_eq!(imu.len() as u64, frames);
    let health = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .filter_map(Result::ok)
        .find_map(|record| match record {
            mcap::records::Record::Metadata(m) if m.name == "stream_health" => Some(m.metadata),
            _ => None,
        })
        .expect("stream_health metadata");
    assert_eq!(health["ended"], ended);
    assert_eq!(
        health["bad_frames"],
        result["stream"]["bad_frames"].to_string()
    );
    assert_eq!(health["gaps"], result["stream"]["gaps"].to_string());
}

#[test]
fn injected_faults_are_counted_exactly_and_a_pulled_link_ends_cleanly() {
    let _turn = common::one_real_time_run_at_a_time();
    let s = Scratch::new("live-faults");
    let link = s.0.join("handgrip");
    let _grip = handgrip(
        &s,
        &link,
        &[
            "--duration",
            "5",
            "--bad-frame",
            "50,120,180",
            "--gap",
            "200:5",
            "--reorder",
            "300",
            "--pull-at",
            "350",
        ],
    );
    let o = live(&s, &link, &["--duration", "20"]);
    assert_eq!(o.status, Some(1), "{}", o.stderr);
    assert_eq!(o.result["ended"], "closed");
    assert!(
        o.stderr
            .trim_end()
            .lines()
            .last()
            .unwrap()
            .contains("the handgrip's port closed"),
        "{}",
        o.stderr
    );
    // 350 frames numbered before the pull, 5 never sent, 3 arrived bad.
    let stream = &o.result["stream"];
    let count = |key: &str| stream[key].as_u64().unwrap();
    assert_eq!(count("frames"), 350 - 5 - 3);
    assert_eq!(count("bad_frames"), 3);
    // Each bad frame leaves its number missing, as the gap does its five.
    assert_eq!(count("gaps"), 3 + 1);
    assert_eq!(count("missing_frames"), 3 + 5);
    assert_eq!(count("out_of_order"), 1);
    assert_eq!(count("duplicates"), 0);
    assert_eq!(count("joined_mid_frame"), 0);
    assert_eq!(o.result["samples"], 342);
    // The assessment of the simulated healthy hand at level 0: on the prescription, the whole
    // range of 2 x 30 deg of flexion.
    let a = &o.result["assessment"];
    assert!(a["rms_error_deg"].as_f64().unwrap() < 1.0, "{a}");
    let flexion = &a["joints"][2];
    assert_eq!(flexion["joint"], "flexion");
    let rom = flexion["rom_deg"].as_f64().unwrap();
    assert!((rom - 60.0).abs() < 2.0, "{rom}");
    // Progress was printed while it ran.
    assert!(
        o.stderr.lines().filter(|l| l.contains("RMS")).count() >= 2,
        "{}",
        o.stderr
    );
    log_is_closed_with(&o.result, 342, "closed");
}

#[test]
fn a_silent_sensor_is_reported_and_the_command_ends() {
    let _turn = common::one_real_time_run_at_a_time();
    let s = Scratch::new("live-silent");
    let link = s.0.join("handgrip");
    let mut grip = handgrip(
        &s,
        &link,
        &["--duration", "5", "--pull-at", "150", "--pull", "silent"],
    );
    let o = live(&s, &link, &["--silence", "0.5"]);
    assert_eq!(o.status, Some(1), "{}", o.stderr);
    assert_eq!(o.result["ended"], "silent");
    let reason = o.result["reason"].as_str().unwrap();
    assert!(
        reason.contains("fell silent") && reason.contains("after sequence 149"),
        "{reason}"
    );
    assert_eq!(o.result["stream"]["frames"], 150);
    assert_eq!(o.result["stream"]["gaps"], 0);
    log_is_closed_with(&o.result, 150, "silent");
    common::signal(grip.id(), "TERM");
    assert!(grip.wait().unwrap().success());
}

#[test]
fn a_sensor_that_never_sends_is_reported() {
    let _turn = common::one_real_time_run_at_a_time();
    let s = Scratch::new("live-mute");
    let link = s.0.join("handgrip");
    let _grip = handgrip(
        &s,
        &link,
        &["--duration", "2", "--pull-at", "0", "--pull", "silent"],
    );
    let o = live(&s, &link, &["--silence", "0.3"]);
    assert_eq!(o.status, Some(1), "{}", o.stderr);
    let reason = o.result["reason"].as_str().unwrap();
    assert!(reason.contains("no frame in"), "{reason}");
    assert_eq!(o.result["samples"], 0);
    assert!(o.result["assessment"].is_null());
    assert!(
        o.result["assessment_error"]
            .as_str()
            .unwrap()
            .contains("needs 16"),
        "{}",
        o.result
    );
    log_is_closed_with(&o.result, 0, "silent");
}

#[test]
fn the_duration_or_a_stop_signal_ends_the_stream_with_the_log_closed() {
    let _turn = common::one_real_time_run_at_a_time();
    let s = Scratch::new("live-ends");
    let link = s.0.join("handgrip");
    let _grip = handgrip(&s, &link, &["--duration", "30"]);
    let o = live(&s, &link, &["--duration", "1.5"]);
    assert_eq!(o.status, Some(0), "{}", o.stderr);
    assert_eq!(o.result["ended"], "duration");
    let frames = o.result["stream"]["frames"].as_u64().unwrap();
    // The first frame at or past 1.5 s of the sensor's time ends it: 0 to 150, at 100 Hz.
    assert_eq!(frames, 151);
    assert_eq!(o.result["stream"]["missing_frames"], 0);
    log_is_closed_with(&o.result, frames, "duration");
    // The log is a VARONE log like `varone simulate`'s: `varone assess` reads it, and finds
    // what the live assessment found (the same samples, the same code).
    let offline = s.json(&["varone", "assess", o.result["log"].as_str().unwrap()]);
    assert_eq!(offline["samples"], 151);
    assert_eq!(offline["motion"], "flexion");
    let live_rms = o.result["assessment"]["rms_error_deg"].as_f64().unwrap();
    let offline_rms = offline["rms_error_deg"].as_f64().unwrap();
    assert!(
        (live_rms - offline_rms).abs() < 1e-9,
        "{live_rms} {offline_rms}"
    );

    // The same port again, as a second session would: the stream goes on where it was (the
    // handgrip does not restart), and SIGTERM ends it as Ctrl-C does.
    let child = spawn_live(&s, &link, &[]);
    std::thread::sleep(Duration::from_millis(1500));
    common::signal(child.id(), "TERM");
    let out = finish(child);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let result: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(result["ended"], "stopped");
    let frames = result["stream"]["frames"].as_u64().unwrap();
    assert!(frames > 0, "{result}");
    log_is_closed_with(&result, frames, "stopped");
}

#[test]
fn a_port_that_is_not_there_is_refused_with_nothing_written() {
    let s = Scratch::new("live-noport");
    let out = s.run(&[
        "varone",
        "live",
        "--imu-port",
        s.0.join("nothing").to_str().unwrap(),
    ]);
    common::refused(&out, "--imu-port");
    assert!(!s.0.join("logs").exists(), "no log folder");
}
