//! `nurse-ctl exercise ...` on the simulated device, end to end: the README's main job, its
//! JSON, its log and its session row; refusals before anything moves; a safety trip.

mod common;

use std::path::PathBuf;

use common::{Scratch, refused};
use serde_json::Value;

#[test]
fn the_figure_eight_runs_on_the_simulated_device_within_tolerance() {
    let scratch = Scratch::new("fig8");
    scratch.run(&["patient", "add", "P1"]);
    let out = scratch.run(&[
        "--json",
        "exercise",
        "run",
        "figure-eight",
        "--patient",
        "P1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["exercise"], "figure-eight");
    assert_eq!(v["stopped"], "completed");
    assert_eq!(v["duration_s"], 8.0);
    // 8 s at 50 Hz.
    let samples = v["samples"].as_u64().unwrap();
    assert!((395..=405).contains(&samples), "{samples}");
    // The targets for the default gains: RMS under 1 mm, maximum under 3 mm.
    let rms = v["rms_error_mm"].as_f64().unwrap();
    let max = v["max_error_mm"].as_f64().unwrap();
    assert!(rms < 1.0 && max < 3.0, "rms {rms} max {max}");
    let joints = v["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 2);
    for j in joints {
        for key in [
            "min_deg",
            "max_deg",
            "max_abs_vel_deg_s",
            "max_abs_acc_deg_s2",
            "peak_torque_nmm",
        ] {
            assert!(j[key].is_number(), "{key} in {j}");
        }
        // About 20 degrees of travel per motor (`docs/device.md`).
        let travel = j["max_deg"].as_f64().unwrap() - j["min_deg"].as_f64().unwrap();
        assert!((15.0..30.0).contains(&travel), "{travel}");
    }

    // The log opens with the mcap crate, holds every topic and ends with a summary.
    let log = PathBuf::from(v["log"].as_str().unwrap());
    let bytes = std::fs::read(&log).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a finished log");
    let topics: Vec<_> = summary.channels.values().map(|c| c.topic.clone()).collect();
    for topic in [
        "/joints/command",
        "/joints/measured",
        "/end_effector",
        "/board/status",
        "/tf",
        "/mode",
    ] {
        assert!(topics.iter().any(|t| t == topic), "{topic} in {topics:?}");
    }
    let stats = summary.stats.expect("statistics");
    assert!(stats.message_count > 2000, "{stats:?}");

    // The session is in the patient's history with its figures.
    let history = scratch.run(&["--json", "session", "list", "--patient", "P1"]);
    let sessions: Value = serde_json::from_slice(&history.stdout).unwrap();
    assert_eq!(sessions[0]["stopped"], "completed");
    assert!((sessions[0]["rms_error_mm"].as_f64().unwrap() - rms).abs() < 1e-12);
}

#[test]
fn exercises_that_cannot_be_played_are_refused_before_anything_moves() {
    let scratch = Scratch::new("refuse");
    refused(
        &scratch.run(&["exercise", "run", "cartwheel"]),
        "unknown exercise 'cartwheel'",
    );
    refused(
        &scratch.run(&["exercise", "run", "figure-eight", "--scale", "5"]),
        "leaves the workspace at t =",
    );
    refused(
        &scratch.run(&["exercise", "run", "figure-eight", "--center", "0,850"]),
        "pantograph reach",
    );
    refused(
        &scratch.run(&["exercise", "run", "figure-eight", "--duration", "0.5"]),
        "deg/s",
    );
    refused(
        &scratch.run(&["exercise", "run", "circle", "--patient", "nobody"]),
        "'nobody' does not exist",
    );
    refused(
        &scratch.run(&["--baud", "12345", "exercise", "run", "circle"]),
        "12345 baud",
    );
    // Nothing ran, so no log was written.
    assert!(!scratch.0.join("logs").exists());
}

#[test]
fn a_safety_trip_stops_smoothly_exits_1_and_is_logged() {
    let scratch = Scratch::new("trip");
    let config = scratch.0.join("tight.toml");
    // A following-error limit far below what any real motion keeps.
    std::fs::write(&config, "[limits]\nmax_following_error_deg = 0.001\n").unwrap();
    let out = scratch.run(&[
        "--json",
        "--config",
        config.to_str().unwrap(),
        "exercise",
        "run",
        "circle",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("following error"), "{stderr}");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stopped"], "fault");
    let bytes = std::fs::read(v["log"].as_str().unwrap()).unwrap();
    let events: Vec<Value> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .filter_map(Result::ok)
        .filter(|m| m.channel.topic == "/safety")
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0]["kind"], "following_error");
    assert_eq!(events[0]["action"], "smooth_stop_then_motor_off");
}

#[test]
fn the_library_lists_four_exercises() {
    let scratch = Scratch::new("list");
    let out = scratch.run(&["--json", "exercise", "list"]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let names: Vec<_> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap().to_owned())
        .collect();
    assert_eq!(names, ["shoulder", "elbow", "figure-eight", "circle"]);
    assert!(v[2]["duration_s"].as_f64().unwrap() == 8.0);
}

#[test]
fn the_slow_bus_works_with_a_longer_cycle() {
    let scratch = Scratch::new("slow");
    let config = scratch.0.join("slow.toml");
    std::fs::write(&config, "[device]\ncycle_ms = 60\n").unwrap();
    let out = scratch.run(&[
        "--json",
        "--baud",
        "19200",
        "--config",
        config.to_str().unwrap(),
        "exercise",
        "run",
        "circle",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    // 8 s at 16.7 Hz.
    assert!((128..=138).contains(&v["samples"].as_u64().unwrap()), "{v}");
    assert!(v["rms_error_mm"].as_f64().unwrap() < 3.0, "{v}");
}
