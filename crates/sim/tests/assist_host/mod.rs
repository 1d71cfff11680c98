//! A host for the assist tests: the run loop's streamed mode in a few lines (read how
//! `Device::command` streams: a trapezoidal goal per board every 20 ms, velocity from the
//! set-points' pace plus a share of the lag, the goal a lead ahead), over the driver's bytes
//! into two emulated PIC-SERVO SC boards and the physics, with the boards on the assist gains
//! (`Gains::ASSIST`).
//! The force estimate is made from what the boards report (current magnitude, position error,
//! counts), never from the plant.
#![allow(dead_code, unreachable_pub)]

use std::time::Duration;

use nurse_controller::assist::{DriveModel, EstimatorInput, ForceEstimate, ForceEstimator};
use nurse_controller::firmware::Gains;
use nurse_controller::path::{Line, MinimumJerk, Timed, Trajectory};
use nurse_kinematics::{Encoder, Geometry, JointAngles, Point};
use nurse_picservo::codec::{LoadTrajectory, SetGain, StatusReply};
use nurse_picservo::driver::{Network, NetworkConfig, Timing, Transport};
use nurse_sim::{Patient, Plant, PlantConfig, SimulatedBus, simulated_bus};

pub const CYCLE: Duration = Duration::from_millis(20);
pub const CYCLE_S: f64 = 0.02;
/// The run loop's share of the lag made up per cycle and its lead (`src/run/device.rs`).
const LAG_CORRECTION: f64 = 0.7;
const LEAD_CYCLES: f64 = 1.5;
/// The supervisor's rate and acceleration limits (`SafetyLimits::PROTOTYPE`), counts.
const MAX_RATE_RAD_S: f64 = 120.0 * std::f64::consts::PI / 180.0;
const MAX_ACCEL_RAD_S2: f64 = 360.0 * std::f64::consts::PI / 180.0;
/// A current the estimate no longer trusts, A: the supervisor's limit.
pub const CURRENT_CEILING_A: f64 = 3.0;
/// Motor current per current-sense count, A (`[device] amps_per_adc_count`).
const AMPS_PER_COUNT: f64 = 1.0 / 39.0;

pub fn home() -> JointAngles {
    JointAngles::from_degrees(135.0, 45.0)
}

/// The estimator of the simulated prototype, from its parts' figures.
pub fn estimator() -> ForceEstimator {
    PlantConfig::default().force_estimator(CURRENT_CEILING_A)
}

/// What the host knows after one cycle.
#[derive(Debug, Clone, Copy)]
pub struct Measured {
    pub t_s: f64,
    pub angles: JointAngles,
    pub rates_rad_s: [f64; 2],
    pub f_mm: Point,
    pub v_mm_s: Point,
    /// Signed currents, A.
    pub current_a: [f64; 2],
    pub estimate: ForceEstimate,
    /// The plant's truth at the reply, for comparison only.
    pub true_hand_n: Point,
    pub true_current_a: [f64; 2],
}

impl Measured {
    /// The larger motor current, A (the plant's truth).
    pub fn peak_current_a(&self) -> f64 {
        self.true_current_a[0]
            .abs()
            .max(self.true_current_a[1].abs())
    }
}

pub struct Host {
    pub network: Network<SimulatedBus>,
    geometry: Geometry,
    encoders: [Encoder; 2],
    estimator: ForceEstimator,
    drives: [DriveModel; 2],
    gains: Gains,
    /// Goals of the last three cycles (oldest first), counts.
    goals: Vec<[i32; 2]>,
    last_counts: Option<[i32; 2]>,
    command_counts: [i32; 2],
    start: Duration,
    k: u32,
}

impl Host {
    /// The simulated device at home, brought up on the assist gains with the counters zeroed
    /// there, then `patient` puts their hand on F (a hand on the free arm during bring-up
    /// would move it before the counters are zeroed).
    pub fn new(patient: Patient) -> Self {
        Self::with_gains(patient, SetGain::ASSIST)
    }

    /// [`Host::new`] with other gains (`SetGain::NURSE` for passive guidance).
    pub fn with_gains(patient: Patient, set_gain: SetGain) -> Self {
        let bus = simulated_bus(PlantConfig::default(), home()).expect("device");
        let mut network =
            Network::init(bus, &NetworkConfig::NURSE, Timing::default()).expect("bus");
        let gains = set_gain.gains;
        for axis in 0..2 {
            let mut a = network.axis(axis).expect("axis");
            a.set_gains(set_gain).expect("gains");
            a.reset_position().expect("reset");
            a.enable().expect("enable");
        }
        network.transport_mut().plant_mut().set_patient(patient);
        let encoders = [
            Encoder::new(284_000, home().theta1_rad).unwrap(),
            Encoder::new(284_000, home().theta2_rad).unwrap(),
        ];
        let start = network.transport().now();
        let estimator = estimator();
        let drives = *estimator.drives();
        Self {
            network,
            geometry: Geometry::prototype(),
            encoders,
            estimator,
            drives,
            gains,
            goals: vec![[0, 0]; 3],
            last_counts: None,
            command_counts: [0, 0],
            start,
            k: 0,
        }
    }

    /// Brings F from home to `to` on a straight line in 2 s (then holds 0.2 s), as the run
    /// loop's approach to an exercise's start; the last cycle's measurement.
    pub fn approach(&mut self, to: Point) -> Measured {
        let home_f = self.geometry.forward_f(home()).expect("home assembles");
        let line = Timed::new(
            Line::new(home_f, to).expect("a line"),
            MinimumJerk::new(2.0).expect("a duration"),
        );
        let mut m = self.cycle(home_f);
        for k in 1..=110 {
            m = self.cycle(line.position(f64::from(k) * CYCLE_S));
        }
        m
    }

    /// Shows a patient who tries the target now (what the screen shows).
    pub fn show_patient(&mut self, target_mm: Point) {
        let plant = self.plant();
        let now_s = plant.now_s();
        if let Patient::Trying(p) = plant.patient_mut() {
            p.show_target(now_s, target_mm);
        }
    }

    pub fn plant(&mut self) -> &mut Plant {
        self.network.transport_mut().plant_mut()
    }

    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// Sends the set-point due at the next cycle (F at `f_mm`), reads both boards, waits for
    /// the next cycle, and says what was measured.
    pub fn cycle(&mut self, f_mm: Point) -> Measured {
        let q = self
            .geometry
            .inverse(f_mm)
            .expect("the set-point is reachable");
        let goal = [
            self.encoders[0].counts_from_rad(q.theta1_rad).unwrap(),
            self.encoders[1].counts_from_rad(q.theta2_rad).unwrap(),
        ];
        let last = self.goals[2];
        let accel = self.encoders[0].counts_per_s(MAX_ACCEL_RAD_S2);
        let max_rate = self.encoders[0].counts_per_s(MAX_RATE_RAD_S);
        let trajectories = [0, 1].map(|axis| {
            let pace = f64::from(goal[axis] - last[axis]) / CYCLE_S;
            let lag = f64::from(last[axis] - self.command_counts[axis]);
            let velocity = (pace + LAG_CORRECTION * lag / CYCLE_S).clamp(-max_rate, max_rate);
            let lead = velocity.abs() * LEAD_CYCLES * CYCLE_S + velocity * velocity / (2.0 * accel);
            let aim = f64::from(self.command_counts[axis]) + velocity.signum() * lead;
            LoadTrajectory::trapezoidal(aim.round() as i32, velocity.abs(), accel).unwrap()
        });
        let replies = self.network.move_together(&trajectories).expect("bus");
        self.goals.remove(0);
        self.goals.push(goal);
        let measured = self.measure([replies[0], replies[1]]);
        self.k += 1;
        let next = self.start + CYCLE * self.k;
        let now = self.network.transport().now();
        if next > now {
            self.network.transport_mut().delay(next - now);
        }
        measured
    }

    fn measure(&mut self, replies: [StatusReply; 2]) -> Measured {
        let counts = replies.map(|r| r.position.map_or(0, |c| c.get()));
        let errors = replies.map(|r| r.position_error.map_or(0, |e| i32::from(e.get())));
        self.command_counts = [counts[0] + errors[0], counts[1] + errors[1]];
        let angles = JointAngles::new(
            self.encoders[0].rad_from_counts(counts[0]),
            self.encoders[1].rad_from_counts(counts[1]),
        );
        let rates_rad_s = match self.last_counts {
            Some(last) => [0, 1].map(|k| {
                f64::from(counts[k] - last[k]) * self.encoders[k].rad_per_count() / CYCLE_S
            }),
            None => [0.0; 2],
        };
        self.last_counts = Some(counts);
        let magnitude = replies.map(|r| {
            r.current_sense
                .map_or(0.0, |c| f64::from(c.get()) * AMPS_PER_COUNT)
        });
        let current_a = [0, 1].map(|k| {
            self.drives[k].signed_current_a(magnitude[k], errors[k], &self.gains, rates_rad_s[k])
        });
        // The commanded accelerations: the second difference of the goals sent.
        let g = &self.goals;
        let accelerations_rad_s2 = [0, 1].map(|k| {
            f64::from(g[2][k] - 2 * g[1][k] + g[0][k]) * self.encoders[k].rad_per_count()
                / (CYCLE_S * CYCLE_S)
        });
        let estimate = self
            .estimator
            .estimate(&EstimatorInput {
                angles,
                rates_rad_s,
                accelerations_rad_s2,
                current_a,
            })
            .expect("a regular pose");
        let f_mm = self.geometry.forward_f(angles).expect("assembled");
        let v_mm_s = self.geometry.jacobian(angles).apply(rates_rad_s);
        let t_s = (self.network.transport().now() - self.start).as_secs_f64();
        let plant = self.plant();
        let true_hand_n = plant.patient_force_n();
        let true_current_a = [
            plant.current_a(nurse_sim::Axis::M1),
            plant.current_a(nurse_sim::Axis::M2),
        ];
        Measured {
            t_s,
            angles,
            rates_rad_s,
            f_mm,
            v_mm_s,
            current_a,
            estimate,
            true_hand_n,
            true_current_a,
        }
    }
}

/// Root mean square of the differences.
pub fn rms(errors: &[Point]) -> f64 {
    (errors.iter().map(|e| e.dot(*e)).sum::<f64>() / errors.len() as f64).sqrt()
}
