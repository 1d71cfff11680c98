//! Golden figures of the product's own run: `nurse-ctl --json exercise run figure-eight` on the
//! simulated device, with a patient pulling at F (`--sim-fault hand=2`, its seeded wander), from
//! the command line through the run loop of `src/run/`, the driver's bytes, the emulated boards
//! and the physics, compared with the committed snapshots in `tests/golden/`.
//!
//! What the snapshot protects: any change that changes how the product moves the arm, even one
//! every targeted test still accepts (the run loop's lead and lag, a set-point's timing, the
//! supervisor's filter, a firmware rounding, the physics). The simulated device runs on virtual
//! time, so the run repeats to the bit on one platform; the tolerance (the one rule of every
//! snapshot, `nurse_golden::Tolerance::SNAPSHOT`) only absorbs what another `libm` or compiler
//! could change. A deliberate change of behaviour means a new snapshot:
//!
//! ```text
//! NURSE_UPDATE_GOLDEN=1 cargo test --test golden_run
//! ```
//!
//! and the commit says why the figures moved. Two snapshots: the streamed mode
//! (`figure_eight_run.json`, `[device] motion = "stream"`) and path mode, the default
//! (`figure_eight_path_run.json`).

mod common;

use std::path::PathBuf;

use common::Scratch;
use serde_json::Value;

/// The result's keys that say how the run moved (not where its log went).
const FIGURES: [&str; 7] = [
    "stopped",
    "duration_s",
    "planned_s",
    "samples",
    "rms_error_mm",
    "max_error_mm",
    "joints",
];

/// Runs the scenario with `motion` (`[device] motion`) and compares it with `snapshot`.
fn matches_snapshot(name: &str, motion: &str, snapshot: &str) {
    let s = Scratch::new(name);
    let config = s.0.join("device.toml");
    std::fs::write(&config, format!("[device]\nmotion = \"{motion}\"\n")).unwrap();
    let config = config.to_str().unwrap();
    let result = s.json(&[
        "--config",
        config,
        "--sim-fault",
        "hand=2",
        "exercise",
        "run",
        "figure-eight",
    ]);
    let figures: serde_json::Map<String, Value> = FIGURES
        .iter()
        .map(|&k| (k.to_owned(), result[k].clone()))
        .collect();
    let mut now = serde_json::Map::new();
    now.insert(
        "scenario".into(),
        Value::String(format!(
            "nurse-ctl --json --sim-fault hand=2 exercise run figure-eight (simulated device, [device] motion = \"{motion}\")"
        )),
    );
    now.extend(figures);
    let now = Value::Object(now);
    nurse_golden::Snapshot::at(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/golden")
            .join(snapshot),
    )
    .check(&now);
}

/// The streamed mode, one trapezoidal goal per board per cycle: kept as it was before path
/// mode became the default.
#[test]
fn the_streamed_figure_eight_run_matches_its_snapshot() {
    matches_snapshot("golden-stream", "stream", "figure_eight_run.json");
}

/// Path mode, the default: the exercise from the boards' path buffers.
#[test]
fn the_path_mode_figure_eight_run_matches_its_snapshot() {
    matches_snapshot("golden-path", "path", "figure_eight_path_run.json");
}
