//! Golden figures of the whole chain along the default figure eight, physics included.
//!
//! A seeded run (the patient's spring-damper hand drawn from [`SEED`]) goes through everything
//! the rest of the project relies on: the product's run loop (`nurse_app::run::Player`, the
//! supervisor, the mode machine, the streaming of set-points), the host driver's bytes, the emulated RS-485 bus and its
//! timing, both emulated PIC-SERVO SC boards (firmware PID, trajectory generator, group start),
//! the drive trains (motor, gearhead, encoder), the rapier2d linkage, the table contact and the
//! hand. Its summary (F tracking error, final counts, output-torque extremes, largest pivot gap)
//! is compared with the committed snapshot `tests/golden/figure_eight_chain.json`.
//! `tests/golden_run.rs` pins the command's figures; this one pins the physics under them.
//!
//! What the snapshot protects: any change anywhere in that chain that changes how the device
//! moves shows up here, even one that every targeted test still accepts (a retuned solver, a
//! reordered force, a firmware rounding, a bus timing change). The tolerance is tight on
//! purpose (`nurse_golden::Tolerance::SNAPSHOT`): the run is bit-for-bit deterministic, so on the
//! same platform the figures repeat exactly, and the margin only absorbs the last bits a
//! different `libm` or compiler could change. A deliberate change of behaviour means a new
//! snapshot; regenerate it with
//!
//! ```text
//! NURSE_UPDATE_GOLDEN=1 cargo test --test chain_golden
//! ```
//!
//! and say in the commit why the figures moved.

mod chain;

use std::path::PathBuf;

use nurse_sim::{Patient, PlantConfig, simulated_bus};
use serde_json::{Value, json};

use chain::FigureEightRun;

/// Seed of the patient's hand.
const SEED: u64 = 2024;

fn snapshot_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/figure_eight_chain.json")
}

fn config() -> PlantConfig {
    PlantConfig {
        patient: Patient::SpringDamper(chain::seeded_hand(SEED)),
        ..PlantConfig::default()
    }
}

/// The figures the snapshot holds.
#[derive(Debug, Clone, PartialEq)]
struct Summary {
    /// RMS distance of F (physics) from the exercise's F at the same instant, over every
    /// physics step of the exercise, mm.
    rms_f_error_mm: f64,
    /// Largest such distance, mm.
    max_f_error_mm: f64,
    /// Encoder positions the boards reported after the settle, M1 then M2.
    final_counts: [i32; 2],
    /// Most negative and most positive gear-output torque of each motor, N mm.
    output_torque_min_nmm: [f64; 2],
    /// See `output_torque_min_nmm`.
    output_torque_max_nmm: [f64; 2],
    /// Largest pivot gap, mm.
    max_closure_gap_mm: f64,
    /// Largest force of the hand on F, N.
    max_patient_force_n: f64,
    /// Physics steps recorded, from power-up to the end of the settle.
    physics_steps: usize,
}

impl Summary {
    fn of(run: &FigureEightRun) -> Self {
        let mut sum_sq = 0.0;
        let mut count = 0_usize;
        let mut summary = Summary {
            rms_f_error_mm: 0.0,
            max_f_error_mm: 0.0,
            final_counts: run.final_counts,
            output_torque_min_nmm: [f64::INFINITY; 2],
            output_torque_max_nmm: [f64::NEG_INFINITY; 2],
            max_closure_gap_mm: 0.0,
            max_patient_force_n: 0.0,
            physics_steps: run.steps.len(),
        };
        for s in run.during_exercise() {
            let wanted = run.exercise.setpoint(s.t_s).expect("set-point").f;
            let error = wanted.distance(s.f_mm);
            sum_sq += error * error;
            count += 1;
            summary.max_f_error_mm = summary.max_f_error_mm.max(error);
            for axis in 0..2 {
                let torque_nmm = s.output_torque_nm[axis] * 1e3;
                summary.output_torque_min_nmm[axis] =
                    summary.output_torque_min_nmm[axis].min(torque_nmm);
                summary.output_torque_max_nmm[axis] =
                    summary.output_torque_max_nmm[axis].max(torque_nmm);
            }
            summary.max_closure_gap_mm = summary.max_closure_gap_mm.max(s.closure_gap_mm);
            summary.max_patient_force_n = summary.max_patient_force_n.max(s.patient_force_n.norm());
        }
        assert!(count > 0, "no physics step within the exercise");
        summary.rms_f_error_mm = (sum_sq / count as f64).sqrt();
        summary
    }

    fn to_json(&self) -> Value {
        json!({
            "scenario": {
                "exercise": "figure-eight (defaults: 8 s, one repetition)",
                "patient": "spring-damper hand from chain::seeded_hand",
                "seed": SEED,
                "plant": "PlantConfig::default() (rolling resistance, 37 N arm load)",
            },
            "rms_f_error_mm": self.rms_f_error_mm,
            "max_f_error_mm": self.max_f_error_mm,
            "final_counts": self.final_counts,
            "output_torque_min_nmm": self.output_torque_min_nmm,
            "output_torque_max_nmm": self.output_torque_max_nmm,
            "max_closure_gap_mm": self.max_closure_gap_mm,
            "max_patient_force_n": self.max_patient_force_n,
            "physics_steps": self.physics_steps,
        })
    }
}

/// The seeded run's summary matches the committed snapshot.
#[test]
fn figure_eight_matches_the_golden_snapshot() {
    let summary = Summary::of(&chain::play_figure_eight(config()));
    nurse_golden::Snapshot::at(snapshot_path()).check(&summary.to_json());
}

/// The summary is also sane in itself, so a snapshot regenerated from a broken chain does not
/// go unnoticed: the hand pushed, the motors still held the path within a few millimetres,
/// the loops stayed closed and both boards came back to the start.
#[test]
fn golden_run_is_a_sane_run() {
    let s = Summary::of(&chain::play_figure_eight(config()));
    eprintln!("{s:#?}");
    assert!(s.max_patient_force_n > 1.0, "the hand did not push: {s:?}");
    assert!(s.rms_f_error_mm < 3.0 && s.max_f_error_mm < 6.0, "{s:?}");
    assert!(s.max_closure_gap_mm < 0.01, "{s:?}");
    // 50 counts is 0.06 degrees at the motor, 0.3 mm at F.
    assert!(s.final_counts.iter().all(|c| c.abs() < 50), "{s:?}");
    for axis in 0..2 {
        assert!(s.output_torque_min_nmm[axis] < 0.0 && s.output_torque_max_nmm[axis] > 0.0);
    }
}

/// Two runs are bit-identical, and the tap the tests record with changes nothing: the same run
/// through `nurse_sim::simulated_bus` itself ends in the same physics state.
#[test]
fn runs_are_deterministic_and_the_tap_is_transparent() {
    let first = chain::play_figure_eight(config());
    let second = chain::play_figure_eight(config());
    assert_eq!(first.fingerprint, second.fingerprint);
    assert_eq!(first.steps, second.steps);
    assert_eq!(first.final_counts, second.final_counts);

    let exercise = chain::default_figure_eight();
    let start = exercise.setpoint(0.0).expect("start").angles;
    let quiet = PlantConfig {
        patient: Patient::Absent,
        ..config()
    };
    let bus = simulated_bus(quiet, start).expect("simulated device");
    let hand = config().patient;
    let plain = chain::play(bus, &exercise, start, |bus| {
        bus.plant_mut().set_patient(hand);
    });
    let plain_fingerprint = plain.device.transport().plant().state_fingerprint();
    assert_eq!(plain.final_counts, first.final_counts);
    assert_eq!(plain_fingerprint, first.fingerprint);
}
