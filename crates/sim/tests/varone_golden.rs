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
//! targeted test still passes. Tolerance `nurse_golden::Tolerance::SNAPSHOT`, as every snapshot's: the run is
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

#[test]
fn seeded_flexion_exercise_matches_the_snapshot() {
    nurse_golden::Snapshot::at(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/varone_flexion.json"),
    )
    .check(&summary());
}
