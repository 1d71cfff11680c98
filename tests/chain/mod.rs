//! The product's own run loop (`nurse_app::run::{Device, Player}`) playing the default figure eight
//! on the simulated device, with a tap that records the physics after every step: for the
//! tests that look past the run's figures into the physics (the golden chain, the paper's
//! tables, the inverse-dynamics check).
//!
//! - [`Tap`]: the plant as the simulated device wires it, plus a record of every physics step.
//! - [`play_figure_eight`]: the default figure eight from its start pose through
//!   [`nurse_app::run::Player::play`] in the streamed mode, and what it recorded.
//! - [`seeded_hand`]: a spring-damper hand drawn from a seed.
#![allow(dead_code, unreachable_pub)]

use std::time::Duration;

use nurse_app::run::homing::Trust;
use nurse_app::run::{Device, Motion, Player, RunSettings, Stopped};
use nurse_app::stop::EmergencyStop;
use nurse_controller::exercise::{
    CheckedExercise, Exercise, ExerciseKind, ExerciseParams, WorkspaceCheck,
};
use nurse_controller::mode::ModeMachine;
use nurse_controller::safety::Supervisor;
use nurse_kinematics::{Geometry, JointAngles, Point};
use nurse_picservo::driver::{Clock, Transport};
use nurse_picservo::emulator::{AxisDrive, BoardInputs, Bus, Mechanism};
use nurse_sim::{Axis, BOARD_AXES, Patient, Plant, PlantConfig, SpringDamperHand};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::SplitMix64;

/// Time the motors get after the exercise's end to settle on its last set-point.
pub const SETTLE: Duration = Duration::from_millis(500);

/// The bus speed of the run (the simulated device's default).
const BAUD: u32 = 115_200;

/// The physics after one step, as the tap saw it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepSample {
    /// Simulated time at the end of the step, s since the plant was built.
    pub t_s: f64,
    /// Measured proximal angles.
    pub angles: JointAngles,
    /// Proximal rates over the step, rad/s.
    pub rates_rad_s: [f64; 2],
    /// F from the physics, mm.
    pub f_mm: Point,
    /// Drive torque at each gear output during the step, N m (M1, M2).
    pub output_torque_nm: [f64; 2],
    /// Force of the table on the wheel under E during the step, N.
    pub table_force_e_n: Point,
    /// Force of the table on the wheel under F during the step, N.
    pub table_force_f_n: Point,
    /// Force of the patient's hand on F during the step, N.
    pub patient_force_n: Point,
    /// Largest pivot gap after the step, mm.
    pub closure_gap_mm: f64,
}

impl StepSample {
    fn of(plant: &Plant) -> Self {
        Self {
            t_s: plant.now_s(),
            angles: plant.joint_angles(),
            rates_rad_s: plant.joint_rates_rad_s(),
            f_mm: plant.f_mm(),
            output_torque_nm: Axis::BOTH.map(|a| plant.output_torque_nm(a)),
            table_force_e_n: plant.table_force_e_n(),
            table_force_f_n: plant.table_force_f_n(),
            patient_force_n: plant.patient_force_n(),
            closure_gap_mm: plant.closure_gap().gap_mm,
        }
    }
}

/// The simulated device's plant as `nurse_sim::simulated_bus` wires it (the [`Plant`] as the
/// boards' [`Mechanism`]), plus a record of the physics after every physics step. The tap only
/// reads, so a tapped run is bit-identical to an untapped one (the golden test checks that).
pub struct Tap {
    inner: Plant,
    last_step: Duration,
    samples: Vec<StepSample>,
}

impl Tap {
    /// Taps `plant`.
    pub fn new(plant: Plant) -> Self {
        let last_step = plant.now();
        Self {
            inner: plant,
            last_step,
            samples: Vec::new(),
        }
    }

    /// The physics.
    pub fn plant(&self) -> &Plant {
        &self.inner
    }

    /// The physics, mutably (to set the patient's hand).
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.inner
    }

    /// Every physics step so far.
    pub fn samples(&self) -> &[StepSample] {
        &self.samples
    }
}

impl Mechanism for Tap {
    fn axis_count(&self) -> usize {
        self.inner.axis_count()
    }

    fn run_to(&mut self, from: Duration, to: Duration, drives: &[AxisDrive]) {
        self.inner.run_to(from, to, drives);
        // The boards tick at 0.512 ms and the physics steps at 1 ms, so only some ticks run a
        // physics step.
        let now = self.inner.now();
        if now != self.last_step {
            self.last_step = now;
            self.samples.push(StepSample::of(&self.inner));
        }
    }

    fn inputs(&self, board: usize) -> BoardInputs {
        self.inner.inputs(board)
    }
}

/// The default figure eight (8 s, one repetition), checked against the prototype's workspace.
pub fn default_figure_eight() -> CheckedExercise {
    let kind = ExerciseKind::FigureEight;
    Exercise::new(kind, &ExerciseParams::defaults(kind))
        .expect("library exercise")
        .check(&Geometry::prototype(), &WorkspaceCheck::DEFAULT)
        .expect("the default figure eight is reachable")
}

/// What a played figure eight left behind.
pub struct FigureEightRun {
    /// The exercise played.
    pub exercise: CheckedExercise,
    /// The start pose: the linkage is built there and the encoders read 0 there.
    pub start: JointAngles,
    /// Every physics step, with `t_s` on the exercise's time line (0 at its first set-point).
    pub steps: Vec<StepSample>,
    /// Positions the boards reported at the end (after [`SETTLE`] on the last set-point).
    pub final_counts: [i32; 2],
    /// The plant's state fingerprint at the end (equal fingerprints: bit-identical runs).
    pub fingerprint: Vec<u64>,
}

impl FigureEightRun {
    /// The steps within the exercise, t in [0, duration].
    pub fn during_exercise(&self) -> impl Iterator<Item = &StepSample> {
        let end = self.exercise.duration_s();
        self.steps
            .iter()
            .filter(move |s| s.t_s >= 0.0 && s.t_s <= end)
    }
}

/// Plays the default figure eight on a tapped plant built from `config` in the exercise's start
/// pose (the run's home, so the encoders read 0 there), through the product's run loop: the
/// device brought up as `nurse-ctl` brings it up, the supervisor watching, the exercise played
/// by the mode machine, the last set-point held for [`SETTLE`]. The patient's hand takes hold
/// once the servos are on: during the bus's start-up the motors are free and a hand would pull
/// the linkage off the start pose before the encoders are zeroed.
pub fn play_figure_eight(config: PlantConfig) -> FigureEightRun {
    let exercise = default_figure_eight();
    let start = exercise.setpoint(0.0).expect("start set-point").angles;
    let patient = config.patient.clone();
    let plant = Plant::new(
        PlantConfig {
            patient: Patient::Absent,
            ..config
        },
        start,
    )
    .expect("plant");
    let bus = Bus::new(Tap::new(plant), BOARD_AXES.len()).expect("bus");
    let played = play(bus, &exercise, start, |bus| {
        bus.plant_mut().plant_mut().set_patient(patient);
    });
    let tap = played.device.transport().plant();
    let epoch_s = played.epoch.as_secs_f64();
    let steps = tap
        .samples()
        .iter()
        .map(|s| StepSample {
            t_s: s.t_s - epoch_s,
            ..*s
        })
        .collect();
    FigureEightRun {
        fingerprint: tap.plant().state_fingerprint(),
        exercise,
        start,
        steps,
        final_counts: played.final_counts,
    }
}

/// What [`play`] leaves.
pub struct Played<T: Transport + Clock> {
    /// The device, still connected, its servos holding the last set-point.
    pub device: Device<T>,
    /// Link time of the exercise's t = 0.
    pub epoch: Duration,
    /// Positions the boards reported at the end.
    pub final_counts: [i32; 2],
}

/// Brings up the device on `transport` (the linkage at `start`, the run's home), calls
/// `on_connect` with the transport once the servos are on, plays `exercise` with the product's
/// [`Player`] and holds its end for [`SETTLE`]. Panics unless the run completes.
pub fn play<T: Transport + Clock>(
    transport: T,
    exercise: &CheckedExercise,
    start: JointAngles,
    on_connect: impl FnOnce(&mut T),
) -> Played<T> {
    let geometry = Geometry::prototype();
    // Streamed, so that the exercise's clock is the link's from its first set-point on: in
    // path mode the boards start the path a few milliseconds after its points are planned,
    // and the physics would have to be judged against that start. The path mode's own run is
    // pinned through the command line (`tests/golden_run.rs`).
    let settings = RunSettings {
        home: start,
        motion: Motion::Stream,
        ..RunSettings::prototype()
    };
    let params = geometry.params();
    // The simulated device is built at `start` with its counters at zero: born homed.
    let mut device = Device::connect(transport, BAUD, settings.clone(), Trust::BornHomed)
        .expect("the device comes up")
        .with_joint_range(params.joint_min_rad, params.joint_max_rad)
        .expect("joint range");
    on_connect(device.transport_mut());
    let supervisor = Supervisor::new(&geometry, settings.limits).expect("supervisor");
    let mut player = Player::new(device, geometry, supervisor, None, EmergencyStop::new());
    let here = player
        .device()
        .read()
        .expect("first status")
        .measured
        .angles;
    let mut mode =
        ModeMachine::new(geometry, here, settings.limits.max_accel_rad_s2).expect("mode machine");
    let t0_s = player.t_s();
    let epoch = player.device().now();
    mode.start_exercise(t0_s, exercise.clone())
        .expect("the exercise starts");
    let stopped = player.play(&mut mode, None, |_| {});
    assert_eq!(
        stopped,
        Stopped::Completed,
        "the figure eight did not complete"
    );
    let (mut device, _) = player.into_parts();
    let settled = device.now() + SETTLE;
    device.wait_until(settled);
    let final_counts = device.read().expect("last status").counts;
    Played {
        device,
        epoch,
        final_counts,
    }
}

/// A patient's hand drawn from `seed` with the workspace's seeded generator: a spring-damper
/// pulling F towards a target that wanders about the figure eight's centre, gentle enough that
/// the motors keep the path (a few newtons at most), irregular enough that the motors feel it
/// on both axes.
pub fn seeded_hand(seed: u64) -> SpringDamperHand {
    let mut rng = SplitMix64::seed_from_u64(seed);
    let mut uniform = |lo: f64, hi: f64| {
        // The top 53 bits as a fraction in [0, 1).
        let unit = (rng.next_u64() >> 11) as f64 / (1_u64 << 53) as f64;
        lo + (hi - lo) * unit
    };
    SpringDamperHand {
        centre_mm: Point::new(uniform(-30.0, 30.0), 424.0 + uniform(-20.0, 20.0)),
        amplitude_mm: Point::new(uniform(60.0, 120.0), uniform(30.0, 60.0)),
        frequency_hz: [uniform(0.1, 0.3), uniform(0.1, 0.3)],
        stiffness_n_per_mm: uniform(0.01, 0.02),
        damping_n_s_per_mm: uniform(0.0005, 0.001),
        max_force_n: 3.0,
    }
}
