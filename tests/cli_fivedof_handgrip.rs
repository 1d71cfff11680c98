//! The 5-DoF session with the real wrist (`exercise run NAME --imu-port PATH`), end to end:
//! NURSE served by `sim serve` on one pseudo-terminal, the handgrip by `sim handgrip` on
//! another, both in real time. A whole session read with VARONE's figures in the result, the
//! session row and the log (on the run's clock); the emulator's injected faults counted and a
//! handgrip that falls silent reported while NURSE completes; with `[varone] required = true`
//! NURSE stopping smoothly with the stream's reason; a port that is not there refused before
//! anything moves.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{KillOnDrop, Scratch, refused};
use serde_json::Value;

/// Seconds of one repetition of the circle in these tests.
const EXERCISE_S: &str = "6";

/// NURSE served and homed, and the handgrip with `faults`, each on its own link.
struct Bench {
    _nurse: KillOnDrop,
    _grip: KillOnDrop,
    nurse: PathBuf,
    grip: PathBuf,
}

impl Bench {
    fn up(s: &Scratch, faults: &[&str]) -> Self {
        let nurse = s.0.join("nurse.pty");
        let grip = s.0.join("handgrip.pty");
        let served = common::serve_on(s, &nurse);
        let mut args = vec!["--duration", "15"];
        args.extend_from_slice(faults);
        let handgrip = common::handgrip_on(s, &grip, &args);
        Self {
            _nurse: served,
            _grip: handgrip,
            nurse,
            grip,
        }
    }

    /// `nurse-ctl --port NURSE [before...] exercise run circle --duration 6 --imu-port GRIP
    /// [after...]`.
    fn run(&self, s: &Scratch, before: &[&str], after: &[&str]) -> Output {
        let mut args = vec!["--port", self.nurse.to_str().unwrap()];
        args.extend_from_slice(before);
        args.extend_from_slice(&[
            "exercise",
            "run",
            "circle",
            "--duration",
            EXERCISE_S,
            "--imu-port",
            self.grip.to_str().unwrap(),
        ]);
        args.extend_from_slice(after);
        s.run(&args)
    }
}

fn json(out: &Output) -> Value {
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{e}: stdout {}, stderr {}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

/// The metadata record `name` of the log.
fn metadata(log: &Path, name: &str) -> std::collections::BTreeMap<String, String> {
    let bytes = std::fs::read(log).unwrap();
    mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .filter_map(Result::ok)
        .find_map(|record| match record {
            mcap::records::Record::Metadata(m) if m.name == name => Some(m.metadata),
            _ => None,
        })
        .unwrap_or_else(|| panic!("{name} metadata in {}", log.display()))
}

fn f64_of(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("a number: {v}"))
}

#[test]
fn a_whole_session_on_the_real_handgrip_is_read_logged_and_assessed() {
    let _turn = common::one_real_time_run_at_a_time();
    let s = Scratch::new("fivedof-handgrip");
    s.json(&["patient", "add", "P1", "--arm", "right"]);
    s.json(&[
        "patient",
        "prescribe",
        "P1",
        "circle",
        "--varone-levels",
        "2,4,6",
    ]);
    let bench = Bench::up(&s, &[]);
    let out = bench.run(&s, &["--json"], &["--patient", "P1"]);
    let r = json(&out);
    assert_eq!(out.status.code(), Some(0), "{r}");
    assert_eq!(r["stopped"], "completed", "{r}");
    let v = &r["varone"];
    // No simulated wrist: the handgrip's stream, assessed against what P1 is prescribed.
    assert_eq!(v["source"], "handgrip", "{v}");
    assert_eq!(v["levels"], serde_json::json!([2, 4, 6]), "{v}");
    assert_eq!(v["motion"], "flexion", "{v}");
    assert!(v.get("peak_resistance_nmm").is_none(), "{v}");
    let duration_s = f64_of(&r["duration_s"]);
    let samples = v["samples"].as_u64().unwrap();
    // 100 Hz over the exercise, within 3 %.
    let expected = duration_s * 100.0;
    assert!(
        (samples as f64 - expected).abs() < 0.03 * expected,
        "{samples} samples over {duration_s} s"
    );
    // The emulated patient follows p = 30 cos(2 t) on flexion at level 0 (0.2 deg in
    // `varone live`); their flexion sweeps the prescription's 60 deg, nothing else moves.
    let rms = f64_of(&v["rms_error_deg"]);
    assert!(rms < 1.0, "{v}");
    let rom = &v["range_of_motion_deg"];
    assert!((f64_of(&rom[2]) - 60.0).abs() < 2.0, "{v}");
    assert!(f64_of(&rom[0]) < 1.0 && f64_of(&rom[1]) < 1.0, "{v}");
    let sparc = f64_of(&v["sparc"]);
    assert!((-6.0..-1.0).contains(&sparc), "{v}");
    let stream = &v["stream"];
    assert_eq!(stream["ended"], "duration", "{v}");
    assert!(stream["reason"].is_null(), "{v}");
    assert_eq!(stream["bad_frames"], 0, "{v}");
    assert_eq!(stream["gaps"], 0, "{v}");

    // The log: the three VARONE channels, each sample on the run's clock inside the exercise
    // NURSE played (the last cycle minus the exercise's duration, to the last cycle).
    let log = PathBuf::from(r["log"].as_str().unwrap());
    let cycles = common::messages(&log, "/end_effector");
    let last_cycle_s = f64_of(&cycles.last().unwrap()["t_s"]);
    let imu = common::messages(&log, "/varone/imu");
    assert_eq!(imu.len() as u64, samples);
    for m in &imu {
        let t = f64_of(&m["t_s"]);
        assert!(
            t >= last_cycle_s - duration_s - 0.05 && t <= last_cycle_s + 0.05,
            "{t} s outside the exercise (last cycle {last_cycle_s} s)"
        );
    }
    let joints = common::messages(&log, "/varone/joints");
    assert_eq!(joints.len() as u64, samples);
    assert!(joints[0].get("resistance_nmm").is_none(), "{}", joints[0]);
    // Each joint sample's prescription is p(t) from the exercise's start.
    let worst = joints
        .iter()
        .map(|j| (f64_of(&j["flexion_deg"]) - f64_of(&j["prescribed_deg"])).abs())
        .fold(0.0, f64::max);
    assert!(worst < 5.0, "flexion {worst} deg from the prescription");
    assert_eq!(common::messages(&log, "/varone/grip").len() as u64, samples);
    assert_eq!(metadata(&log, "stream_health")["ended"], "duration");
    assert_eq!(metadata(&log, "varone")["source"], "handgrip");

    // The session row carries VARONE's figures as the simulated wrist's does.
    let session = r["session"].as_i64().unwrap().to_string();
    let shown = s.json(&["session", "show", &session]);
    assert_eq!(shown["varone"]["motion"], "flexion", "{shown}");
    assert_eq!(shown["varone"]["levels"], serde_json::json!([2, 4, 6]));
    assert!((f64_of(&shown["varone"]["rms_error_deg"]) - rms).abs() < 1e-12);
}

#[test]
fn bad_frames_and_gaps_are_counted_and_a_silent_handgrip_is_reported_while_nurse_completes() {
    let _turn = common::one_real_time_run_at_a_time();
    let s = Scratch::new("fivedof-handgrip-faults");
    let bench = Bench::up(
        &s,
        &[
            "--bad-frame",
            "50,120",
            "--gap",
            "200:5",
            "--pull-at",
            "350",
            "--pull",
            "silent",
        ],
    );
    let out = bench.run(&s, &["--json"], &[]);
    let r = json(&out);
    assert_eq!(out.status.code(), Some(0), "{r}");
    assert_eq!(r["stopped"], "completed", "{r}");
    let v = &r["varone"];
    let stream = &v["stream"];
    assert_eq!(stream["bad_frames"], 2, "{v}");
    // Each bad frame is a missing one to the sequence, beside the gap of five.
    assert_eq!(stream["gaps"], 3, "{v}");
    assert_eq!(stream["missing_frames"], 7, "{v}");
    assert_eq!(stream["ended"], "silent", "{v}");
    let reason = stream["reason"].as_str().unwrap();
    assert!(
        reason.contains("fell silent") && reason.contains("after sequence 349"),
        "{reason}"
    );
    // Frames 0..350 but the two bad ones and the five never sent.
    assert_eq!(v["samples"], 343, "{v}");
    // 3.5 s of samples, then a second of silence: reported inside the 6 s exercise.
    let log = PathBuf::from(r["log"].as_str().unwrap());
    let imu = common::messages(&log, "/varone/imu");
    let first_s = f64_of(&imu[0]["t_s"]);
    let ended_at = f64_of(&stream["ended_at_s"]) - first_s;
    assert!(
        (4.3..5.5).contains(&ended_at),
        "{ended_at} s into the exercise"
    );
    let events = common::messages(&log, "/safety");
    let event = events
        .iter()
        .find(|e| e["kind"] == "varone")
        .unwrap_or_else(|| panic!("a varone event in {events:?}"));
    assert_eq!(event["action"], "nurse_continues");
    assert!(event["message"].as_str().unwrap().contains("fell silent"));
    let health = metadata(&log, "stream_health");
    assert_eq!(health["ended"], "silent");
    assert_eq!(health["bad_frames"], "2");
    assert!(health["reason"].contains("fell silent"));
    // The figures are those of the samples that came.
    assert!(f64_of(&v["rms_error_deg"]) < 1.0, "{v}");
}

#[test]
fn a_session_that_needs_the_wrist_stops_nurse_smoothly_when_the_handgrip_falls_silent() {
    let _turn = common::one_real_time_run_at_a_time();
    let s = Scratch::new("fivedof-handgrip-required");
    let config = s.0.join("nurse.toml");
    std::fs::write(&config, "[varone]\nrequired = true\n").unwrap();
    let bench = Bench::up(&s, &["--pull-at", "200", "--pull", "silent"]);
    let out = bench.run(&s, &["--config", config.to_str().unwrap()], &[]);
    let text = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{text} {stderr}");
    // The text result says how far NURSE got and why, and names the handgrip's silence.
    assert!(text.contains("circle: fault after"), "{text}");
    assert!(text.contains("the sensor fell silent"), "{text}");
    assert!(
        stderr.contains("VARONE is required ([varone] required = true)"),
        "{stderr}"
    );
    let log = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("log: "))
        .unwrap_or_else(|| panic!("the log in {text}"));
    let events = common::messages(Path::new(log), "/safety");
    let stop = events
        .iter()
        .find(|e| e["kind"] == "varone")
        .unwrap_or_else(|| panic!("a varone event in {events:?}"));
    // The smooth stop of any fault: the boards decelerate, then the motors go off.
    assert_eq!(stop["action"], "smooth_stop_then_motor_off", "{stop}");
    assert!(stop["message"].as_str().unwrap().contains("fell silent"));
    // 2 s of samples and a second of silence into the 6 s exercise.
    let imu = common::messages(Path::new(log), "/varone/imu");
    assert_eq!(imu.len(), 200);
    let stopped_s = f64_of(&stop["t_s"]) - f64_of(&imu[0]["t_s"]);
    assert!(
        (2.8..4.0).contains(&stopped_s),
        "{stopped_s} s into the exercise"
    );
    let list = s.json(&["session", "list"]);
    assert_eq!(list[0]["stopped"], "fault", "{list}");
}

#[test]
fn a_handgrip_port_that_is_not_there_or_not_a_port_is_refused_before_anything_moves() {
    let s = Scratch::new("fivedof-handgrip-refused");
    let missing = s.0.join("no-such-port");
    let out = s.run(&[
        "exercise",
        "run",
        "circle",
        "--imu-port",
        missing.to_str().unwrap(),
    ]);
    refused(&out, "no such port");
    let plain = s.0.join("plain-file");
    std::fs::write(&plain, "not a port").unwrap();
    let out = s.run(&[
        "exercise",
        "run",
        "circle",
        "--imu-port",
        plain.to_str().unwrap(),
    ]);
    refused(&out, "cannot open it");
    // Nothing ran: no session, no log.
    assert_eq!(s.json(&["session", "list"]), serde_json::json!([]));
    let logs = s.0.join("logs");
    assert!(
        !logs.exists() || std::fs::read_dir(&logs).unwrap().next().is_none(),
        "no log"
    );
}
