//! The 5-DoF session end to end (`exercise run NAME --varone-levels P,D,F`): VARONE rides on
//! F while NURSE plays the exercise. The run completes; one log holds both devices' channels
//! stamped on one clock, each monotonic; the wrist at level 0 tracks as `varone simulate` does
//! alone; carrying VARONE raises NURSE's motor currents against the run without it; a
//! patient's stored levels are used when only the motion is given, and the session row carries
//! VARONE's figures; a trip stops NURSE and the wrist with it; bad levels are refused with
//! nothing written.

mod common;

use std::path::Path;

use common::{Scratch, refused};
use serde_json::Value;

/// Every message of `topic` in the log: (log time, s, on the log's clock; the message).
fn stamped(log: &Path, topic: &str) -> Vec<(f64, Value)> {
    let bytes = std::fs::read(log).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == topic)
        .map(|m| {
            (
                m.log_time as f64 * 1e-9,
                serde_json::from_slice(&m.data).unwrap(),
            )
        })
        .collect()
}

/// Mean |current| of each motor over the last `span_s` of the log (the exercise), A.
fn mean_current_a(log: &Path, span_s: f64) -> [f64; 2] {
    let status = stamped(log, "/board/status");
    let end = status.last().unwrap().0;
    std::array::from_fn(|axis| {
        let currents: Vec<f64> = status
            .iter()
            .filter(|(t, m)| *t >= end - span_s && m["axis"].as_u64() == Some(axis as u64))
            .filter_map(|(_, m)| m["current_a"].as_f64())
            .map(f64::abs)
            .collect();
        assert!(currents.len() > 300, "{axis}: {} readings", currents.len());
        currents.iter().sum::<f64>() / currents.len() as f64
    })
}

#[test]
fn varone_rides_on_nurse_in_one_log_on_one_clock() {
    let s = Scratch::new("fivedof");
    let ride = s.json(&["exercise", "run", "circle", "--varone-levels", "0,0,0"]);
    assert_eq!(ride["stopped"], "completed", "{ride}");
    let varone = &ride["varone"];
    assert_eq!(varone["motion"], "flexion", "{ride}");
    assert_eq!(varone["levels"], serde_json::json!([0, 0, 0]));
    assert!((varone["carried_kg"].as_f64().unwrap() - 0.858).abs() < 1e-12);
    let duration_s = ride["duration_s"].as_f64().unwrap();
    // 100 Hz from t = 0 to the end of the exercise.
    let expected_samples = (duration_s * 100.0).round() as u64 + 1;
    assert_eq!(varone["samples"].as_u64(), Some(expected_samples), "{ride}");
    let log = Path::new(ride["log"].as_str().unwrap());

    // Both devices' channels, each in time order, every message stamped with its own t_s on
    // the log's clock (log time = the log's epoch + t_s, one epoch for all).
    let mut epochs = Vec::new();
    for topic in [
        "/joints/measured",
        "/end_effector",
        "/board/status",
        "/varone/imu",
        "/varone/joints",
        "/varone/grip",
    ] {
        let messages = stamped(log, topic);
        assert!(!messages.is_empty(), "{topic} is in the log");
        assert!(
            messages.windows(2).all(|w| w[1].0 >= w[0].0),
            "{topic} is monotonic"
        );
        for (t, m) in &messages {
            epochs.push(t - m["t_s"].as_f64().unwrap());
        }
    }
    let (lo, hi) = epochs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), e| {
            (lo.min(*e), hi.max(*e))
        });
    assert!(hi - lo < 1e-5, "one clock: epochs spread {} s", hi - lo);

    // The wrist's samples lie within NURSE's exercise: 100 Hz from its first cycle, none
    // after NURSE's last.
    let imu = stamped(log, "/varone/imu");
    assert_eq!(imu.len() as u64, expected_samples);
    let nurse = stamped(log, "/end_effector");
    let last_nurse = nurse.last().unwrap().0;
    assert!(imu.last().unwrap().0 <= last_nurse + 1e-6);
    assert!((imu.last().unwrap().0 - imu[0].0 - duration_s).abs() < 1e-6);
    assert!(
        imu.windows(2)
            .all(|w| (w[1].0 - w[0].0 - 0.01).abs() < 1e-6),
        "the wrist keeps its own 100 Hz"
    );

    // The handgrip in NURSE's frame: above the table at F, within the wrist's reach of F.
    let grip = stamped(log, "/varone/grip");
    assert_eq!(grip.len(), imu.len());
    for (t, g) in &grip {
        let (_, f) = nurse
            .iter()
            .find(|(tn, _)| *tn >= *t - 1e-9)
            .expect("a NURSE cycle at or after each grip sample");
        let dx = g["x_mm"].as_f64().unwrap() - f["measured_x_mm"].as_f64().unwrap();
        let dy = g["y_mm"].as_f64().unwrap() - f["measured_y_mm"].as_f64().unwrap();
        // F moves at most a few mm in one 20 ms cycle; the grip is within 80 mm of F.
        assert!(dx.hypot(dy) < 80.0, "grip {dx:.1}, {dy:.1} mm from F");
        assert!(g["z_mm"].as_f64().unwrap() > 0.0);
    }

    // Level 0 tracks as the wrist alone does over the same duration.
    let alone = s.json(&[
        "varone",
        "simulate",
        "--motion",
        "flexion",
        "--level",
        "0",
        "--duration",
        &duration_s.to_string(),
    ]);
    let (rms, rms_alone) = (
        varone["rms_error_deg"].as_f64().unwrap(),
        alone["rms_error_deg"].as_f64().unwrap(),
    );
    assert!(rms < 0.3, "level-0 RMS {rms} deg");
    assert!(
        (rms - rms_alone).abs() < 0.02,
        "riding {rms} deg, alone {rms_alone} deg"
    );

    // Carrying VARONE (its mass at F, its weight on F's wheel) costs current on both motors.
    let plain = s.json(&["exercise", "run", "circle"]);
    assert_eq!(plain["stopped"], "completed");
    assert!(plain.get("varone").is_none(), "{plain}");
    let plain_log = Path::new(plain["log"].as_str().unwrap());
    assert!(stamped(plain_log, "/varone/imu").is_empty());
    let with = mean_current_a(log, duration_s);
    let without = mean_current_a(plain_log, duration_s);
    for axis in 0..2 {
        let ratio = with[axis] / without[axis];
        assert!(
            (1.05..1.6).contains(&ratio),
            "M{}: {:.4} A with VARONE, {:.4} A without (x{ratio:.3})",
            axis + 1,
            with[axis],
            without[axis]
        );
    }
    // The tracking at F stays within the prototype's figures.
    assert!(ride["rms_error_mm"].as_f64().unwrap() < 0.5, "{ride}");
}

#[test]
fn a_patients_stored_levels_ride_and_the_session_keeps_the_figures() {
    let s = Scratch::new("fivedof-patient");
    s.json(&[
        "patient",
        "add",
        "P1",
        "--upper-arm-mm",
        "300",
        "--forearm-mm",
        "360",
    ]);
    s.json(&[
        "patient",
        "prescribe",
        "P1",
        "circle",
        "--varone-levels",
        "2,4,6",
    ]);
    // Without a VARONE option the session is NURSE's alone.
    let plain = s.json(&["exercise", "run", "circle", "--patient", "P1"]);
    assert!(plain.get("varone").is_none(), "{plain}");
    // The motion alone rides at the stored levels.
    let ride = s.json(&[
        "exercise",
        "run",
        "circle",
        "--patient",
        "P1",
        "--varone-motion",
        "deviation",
    ]);
    assert_eq!(ride["stopped"], "completed", "{ride}");
    assert_eq!(ride["varone"]["levels"], serde_json::json!([2, 4, 6]));
    assert_eq!(ride["varone"]["motion"], "deviation");
    let rms = ride["varone"]["rms_error_deg"].as_f64().unwrap();
    // Level 4 on deviation resists: well above level 0's 0.2 deg, below level 10's 4.3.
    assert!((0.5..4.3).contains(&rms), "{rms}");
    let session = ride["session"].as_i64().unwrap();
    let shown = s.json(&["session", "show", &session.to_string()]);
    assert_eq!(shown["varone"]["motion"], "deviation", "{shown}");
    assert_eq!(shown["varone"]["levels"], serde_json::json!([2, 4, 6]));
    assert!((shown["varone"]["rms_error_deg"].as_f64().unwrap() - rms).abs() < 1e-12);
    assert!(shown["rms_error_mm"].as_f64().is_some(), "{shown}");

    // Levels out of range: refused, nothing run or stored.
    let before = s.json(&["session", "list"]).as_array().unwrap().len();
    refused(
        &s.run(&["exercise", "run", "circle", "--varone-levels", "2,11,0"]),
        "11",
    );
    assert_eq!(
        s.json(&["session", "list"]).as_array().unwrap().len(),
        before
    );
}

#[test]
fn a_trip_stops_nurse_and_the_wrist_with_it() {
    let s = Scratch::new("fivedof-trip");
    let out = s.run(&[
        "--json",
        "--sim-fault",
        "block@6",
        "exercise",
        "run",
        "circle",
        "--varone-levels",
        "0,0,0",
    ]);
    assert_eq!(out.status.code(), Some(1), "a stopped run exits 1");
    let ride: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(ride["stopped"], "fault", "{ride}");
    assert!(
        ride["reason"].as_str().unwrap().contains("safety"),
        "{ride}"
    );
    // The wrist sampled only while NURSE played: 100 Hz over the time played.
    let played_s = ride["duration_s"].as_f64().unwrap();
    assert!(played_s < ride["planned_s"].as_f64().unwrap());
    let samples = ride["varone"]["samples"].as_f64().unwrap();
    assert!(
        (samples - (played_s * 100.0 + 1.0)).abs() <= 3.0,
        "{samples} samples over {played_s} s"
    );
    let log = Path::new(ride["log"].as_str().unwrap());
    let last_wrist = stamped(log, "/varone/imu").last().unwrap().0;
    let trip = stamped(log, "/safety");
    assert!(!trip.is_empty(), "the trip is logged");
    assert!(last_wrist <= trip.last().unwrap().0 + 1e-6);
    let list = s.json(&["session", "list"]);
    let row = &list.as_array().unwrap()[0];
    assert_eq!(row["stopped"], "fault");
    assert_eq!(row["varone"]["levels"], serde_json::json!([0, 0, 0]));
}
