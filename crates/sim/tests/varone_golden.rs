//! Golden figures of a seeded simulated VARONE exercise and its assessment.
//!
//! Flexion at level 6 for two periods with a noisy IMU (seeded), assessed the way
//! `nurse-ctl varone assess` does it. The summary (true and assessed RMS, lag, SPARC, range,
//! peak torques, energy) is compared with the committed snapshot
//! `tests/golden/varone_flexion.json`.
//!
//! What the snapshot protects: the whole VARONE chain (Lagrangian dynamics, brake laws, level
//! mapping, hand model, implicit step, IMU model and noise, orientation inverse, filter,
//! metrics). A change anywhere in it that moves the figures shows up here even when every
//! targeted test still passes. Tolerance 1e-6 relative, as in `golden.rs`: the run is
//! deterministic, the margin only absorbs a different platform `libm`. Regenerate after a
//! deliberate change with
//!
//! ```text
//! NURSE_UPDATE_GOLDEN=1 cargo test -p nurse-sim --test varone_golden
//! ```
//!
//! and say in the commit why the figures moved.

use std::path::PathBuf;

use nurse_controller::varone::{
    AssessmentParams, LevelScale, PrescribedMotion, WristJoint, assess,
};
use nurse_sim::varone::{ImuNoise, WristRunConfig, simulate_wrist};
use serde_json::{Value, json};

const RELATIVE_TOLERANCE: f64 = 1e-6;

fn summary() -> Value {
    let joint = WristJoint::Flexion;
    let command = LevelScale::DEFAULT.command(6).unwrap();
    let mut config = WristRunConfig::prototype(PrescribedMotion::paper(joint), [command; 3], 6.3);
    config.noise = ImuNoise {
        orientation_deg: 0.2,
        rate_deg_s: 1.0,
        seed: 2024,
    };
    let run = simulate_wrist(&config).unwrap();
    let g = config.wrist.dynamics.geometry;
    let a = assess(
        &g,
        &run.imu(),
        &config.wrist.motion,
        &AssessmentParams::DEFAULT,
    )
    .unwrap();
    json!({
        "samples": run.records.len(),
        "true_rms_error_deg": run.rms_error_deg(),
        "assessed_rms_error_deg": a.tracking.rms_error_deg,
        "lag_s": a.tracking.lag_s,
        "amplitude_deg": a.tracking.amplitude_deg,
        "sparc": a.smoothness.value,
        "flexion_rom_deg": a.range[2].span_rad().to_degrees(),
        "peak_resistance_nmm": run.peak_resistance_nmm(),
        "peak_hand_nmm": run.peak_hand_nmm(),
        "hand_work_j": run.hand_work_j,
        "dissipated_j": run.dissipated_j,
    })
}

fn close(a: &Value, b: &Value, path: &str) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len(), "{path}: keys differ");
            for (k, v) in x {
                close(v, &y[k], &format!("{path}.{k}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}");
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                close(v, w, &format!("{path}[{i}]"));
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            let scale = x.abs().max(1.0);
            assert!(
                (x - y).abs() <= RELATIVE_TOLERANCE * scale,
                "{path}: {x} vs snapshot {y}"
            );
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

#[test]
fn seeded_flexion_exercise_matches_the_snapshot() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/varone_flexion.json");
    let now = summary();
    if std::env::var_os("NURSE_UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, serde_json::to_string_pretty(&now).unwrap() + "\n").unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path).expect("the committed snapshot");
    let snapshot: Value = serde_json::from_str(&text).unwrap();
    close(&now, &snapshot, "summary");
}
