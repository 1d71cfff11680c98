//! Helpers for the validation tests: the default figure eight played on the simulated device
//! the way `nurse-ctl exercise run` plays it, through the whole chain (host driver -> bytes on
//! the emulated RS-485 bus -> two emulated PIC-SERVO SC boards -> physics), with a tap that
//! records the physics after every step.
//!
//! - [`StreamingDevice`]: the driver over the bus, set up as the run loop sets it up (gains,
//!   reset, enable) and commanded with the run loop's streaming scheme, one coordinated move
//!   per 20 ms cycle.
//! - [`Tap`]: the plant as `simulated_bus` wires it, plus a record of every physics step.
//! - [`play_figure_eight`]: the default figure eight from its start pose, and what it recorded.
//! - [`seeded_hand`]: a spring-damper hand drawn from a seed.
#![allow(dead_code, unreachable_pub)]

use std::time::Duration;

use nurse_controller::exercise::{
    CheckedExercise, Exercise, ExerciseKind, ExerciseParams, WorkspaceCheck,
};
use nurse_kinematics::{Encoder, Geometry, JointAngles, Point};
use nurse_picservo::codec::{
    AccelerationWord, Counts, Gains, LoadTrajectory, SetGain, StatusReply, TrajectoryFlags,
    VelocityWord,
};
use nurse_picservo::driver::{Clock, Network, NetworkConfig, Timing, Transport};
use nurse_picservo::emulator::{AxisDrive, BoardInputs, Bus, Mechanism};
use nurse_sim::{Axis, BOARD_AXES, Patient, Plant, PlantConfig, SpringDamperHand};

/// The run loop's control cycle.
pub const CYCLE: Duration = Duration::from_millis(20);

/// Share of an axis's lag behind the set-point made up in one cycle (the run loop's value).
pub const LAG_CORRECTION: f64 = 0.7;

/// Acceleration of every streamed move: the supervisor's limit, 360 deg/s^2.
pub const MAX_ACCEL_DEG_S2: f64 = 360.0;

/// Encoder counts per output revolution (4 x 1000 lines x 71).
pub const COUNTS_PER_REV: u32 = 284_000;

/// The project's board gains (as the run loop's `RunSettings::prototype` sends them).
pub const GAINS: SetGain = SetGain {
    gains: Gains::NURSE,
    step_multiplier: Some(1),
};

/// Time the motors get after the exercise's end to settle on its last set-point, s.
pub const SETTLE_S: f64 = 0.5;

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

/// The simulated device's plant exactly as `nurse_sim::simulated_bus` wires it (the
/// [`Plant`] as the boards' [`Mechanism`]), plus a record of the physics after every physics
/// step.
/// The tap only reads, so a tapped run is bit-identical to an untapped one (the golden test
/// checks that).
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

/// Position and command position of both axes, from one reply each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AxisCounts {
    /// Encoder counts, M1 first.
    pub counts: [i32; 2],
    /// Command positions (encoder plus position error), counts.
    pub command_counts: [i32; 2],
}

impl AxisCounts {
    fn of(replies: [StatusReply; 2]) -> Self {
        let counts = replies.map(|r| r.position.map_or(0, Counts::get));
        let command_counts = [0, 1].map(|axis| {
            let error = replies[axis]
                .position_error
                .map_or(0, |e| i32::from(e.get()));
            counts[axis].wrapping_add(error)
        });
        Self {
            counts,
            command_counts,
        }
    }
}

/// The two boards driven as the run loop drives them.
pub struct StreamingDevice<T: Transport + Clock> {
    network: Network<T>,
    last_goal_counts: Option<[i32; 2]>,
    accel_counts_s2: f64,
}

impl<T: Transport + Clock> StreamingDevice<T> {
    /// Brings up the bus, sets the project's gains, makes the present position count 0 and
    /// switches both servos on where the motors are.
    pub fn connect(transport: T) -> Self {
        let mut network =
            Network::init(transport, &NetworkConfig::NURSE, Timing::default()).expect("bus up");
        for axis in 0..2 {
            let mut a = network.axis(axis).expect("axis");
            a.set_gains(GAINS).expect("gains");
            a.reset_position().expect("reset position");
            a.clear_bits().expect("clear bits");
            a.enable().expect("enable");
        }
        let accel_counts_s2 =
            MAX_ACCEL_DEG_S2.to_radians() * f64::from(COUNTS_PER_REV) / std::f64::consts::TAU;
        Self {
            network,
            last_goal_counts: None,
            accel_counts_s2,
        }
    }

    /// Both axes' positions now, without moving.
    pub fn read(&mut self) -> AxisCounts {
        let a = self
            .network
            .axis(0)
            .expect("axis 0")
            .status()
            .expect("status");
        let b = self
            .network
            .axis(1)
            .expect("axis 1")
            .status()
            .expect("status");
        AxisCounts::of([a, b])
    }

    /// One cycle of the run loop's streaming scheme (`Device::command` in the root package):
    /// each axis gets the set-point's pace plus [`LAG_CORRECTION`] of its lag per cycle, and a
    /// goal beyond the set-point by 1.5 cycles of travel plus the braking distance, so the
    /// profile cruises through the cycle; both start with one group Start Motion. Returns the
    /// positions the boards reported as they took their trajectories.
    pub fn command(&mut self, goal_counts: [i32; 2], from: &AxisCounts) -> AxisCounts {
        let previous = self.last_goal_counts.unwrap_or(from.command_counts);
        let cycle_s = CYCLE.as_secs_f64();
        let accel = self.accel_counts_s2;
        let trajectories = [0, 1].map(|axis| {
            let pace = f64::from(goal_counts[axis] - previous[axis]) / cycle_s;
            let lag = f64::from(previous[axis] - from.command_counts[axis]);
            let velocity = pace + LAG_CORRECTION * lag / cycle_s;
            let lead = velocity.abs() * 1.5 * cycle_s + velocity * velocity / (2.0 * accel);
            let aim = f64::from(from.command_counts[axis]) + velocity.signum() * lead;
            LoadTrajectory {
                flags: TrajectoryFlags::SERVO_ON,
                position: Some(Counts::new(aim.round() as i32)),
                velocity: Some(
                    VelocityWord::from_counts_per_s(velocity.abs())
                        .unwrap()
                        .into(),
                ),
                acceleration: Some(AccelerationWord::from_counts_per_s2(accel).unwrap().into()),
                pwm: None,
            }
        });
        let replies = self
            .network
            .move_together(&trajectories)
            .expect("coordinated move");
        self.last_goal_counts = Some(goal_counts);
        AxisCounts::of([replies[0], replies[1]])
    }

    /// Time on the bus's clock.
    pub fn now(&self) -> Duration {
        self.network.transport().now()
    }

    /// Lets time pass until `t`.
    pub fn wait_until(&mut self, t: Duration) {
        let now = self.now();
        if t > now {
            self.network.transport_mut().delay(t - now);
        }
    }

    /// The transport.
    pub fn transport(&self) -> &T {
        self.network.transport()
    }

    /// The transport, mutably.
    pub fn transport_mut(&mut self) -> &mut T {
        self.network.transport_mut()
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
    /// Every physics step, with `t_s` on the exercise's time line (0 at its first command).
    pub steps: Vec<StepSample>,
    /// Positions the boards reported at the end (after [`SETTLE_S`] on the last set-point).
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

/// The encoder of each motor, count 0 at `start`.
pub fn encoders_at(start: JointAngles) -> [Encoder; 2] {
    [start.theta1_rad, start.theta2_rad]
        .map(|zero| Encoder::new(COUNTS_PER_REV, zero).expect("valid encoder"))
}

/// Plays the default figure eight on a plant built from `config` in the exercise's start pose:
/// each 20 ms cycle the set-point one cycle ahead is streamed to the boards, as
/// `nurse-ctl exercise run` does after its approach; after the end the last set-point is held
/// for [`SETTLE_S`]. The patient's hand takes hold once the servos are on: during the bus's
/// start-up the motors are free and a hand would pull the linkage off the start pose before the
/// encoders are zeroed.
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
    let outcome = stream(bus, &exercise, start, |bus| {
        bus.plant_mut().plant_mut().set_patient(patient);
    });
    let tap = outcome.device.transport().plant();
    let epoch_s = outcome.epoch.as_secs_f64();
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
        final_counts: outcome.final_counts,
    }
}

/// What [`stream`] leaves.
pub struct Streamed<T: Transport + Clock> {
    /// The device, still connected.
    pub device: StreamingDevice<T>,
    /// Bus time of the first command: t = 0 of the exercise.
    pub epoch: Duration,
    /// Positions the boards reported at the end.
    pub final_counts: [i32; 2],
}

/// Connects to the boards on `transport` (the linkage at `start`), calls `on_connect` with the
/// transport once the servos are on, then streams `exercise` and holds its end for
/// [`SETTLE_S`].
pub fn stream<T: Transport + Clock>(
    transport: T,
    exercise: &CheckedExercise,
    start: JointAngles,
    on_connect: impl FnOnce(&mut T),
) -> Streamed<T> {
    let encoders = encoders_at(start);
    let mut device = StreamingDevice::connect(transport);
    on_connect(device.transport_mut());
    let epoch = device.now();
    let mut readout = device.read();
    let duration_s = exercise.duration_s();
    let cycles = ((duration_s + SETTLE_S) / CYCLE.as_secs_f64()).round() as u32;
    for k in 0..cycles {
        let t_next_s = (f64::from(k + 1) * CYCLE.as_secs_f64()).min(duration_s);
        let setpoint = exercise.setpoint(t_next_s).expect("set-point");
        let goal = setpoint.counts(&encoders).expect("set-point in counts");
        readout = device.command(goal, &readout);
        device.wait_until(epoch + CYCLE * (k + 1));
    }
    let final_counts = device.read().counts;
    Streamed {
        device,
        epoch,
        final_counts,
    }
}

/// SplitMix64: a tiny deterministic generator, so a scenario drawn from a seed is the same on
/// every machine and every run.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from `seed`.
    pub const fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A value uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        // The top 53 bits as a fraction in [0, 1).
        let unit = (self.next_u64() >> 11) as f64 / (1_u64 << 53) as f64;
        lo + (hi - lo) * unit
    }
}

/// A patient's hand drawn from `seed`: a spring-damper pulling F towards a target that wanders
/// about the figure eight's centre, gentle enough that the motors keep the path (a few newtons
/// at most), irregular enough that the motors feel it on both axes.
pub fn seeded_hand(seed: u64) -> SpringDamperHand {
    let mut rng = SplitMix64::new(seed);
    SpringDamperHand {
        centre_mm: Point::new(rng.uniform(-30.0, 30.0), 424.0 + rng.uniform(-20.0, 20.0)),
        amplitude_mm: Point::new(rng.uniform(60.0, 120.0), rng.uniform(30.0, 60.0)),
        frequency_hz: [rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.3)],
        stiffness_n_per_mm: rng.uniform(0.01, 0.02),
        damping_n_s_per_mm: rng.uniform(0.0005, 0.001),
        max_force_n: 3.0,
    }
}
