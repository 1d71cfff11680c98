//! A whole simulated exercise: the wrist integrated at its fixed step, sampled by the IMU at
//! its rate, with the ground truth kept beside every reading for tests and plots.

use nurse_controller::varone::{
    ElectromagnetCommand, ImuSample, PrescribedMotion, WristResistance,
};
use nurse_kinematics::varone::{AnatomicalAngles, VaroneGeometry, WristAngles, WristDynamics};

use super::hand::WristHand;
use super::imu::{ImuNoise, SimulatedImu};
use super::wrist::{SimulatedWrist, WristSimConfig};
use crate::error::SimError;

/// A simulated exercise: the wrist, how long, and how the IMU samples it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristRunConfig {
    /// The wrist, hand and prescription.
    pub wrist: WristSimConfig,
    /// How long, s.
    pub duration_s: f64,
    /// IMU sample rate, Hz; a whole number of integration steps per sample.
    pub imu_rate_hz: f64,
    /// The IMU's noise.
    pub noise: ImuNoise,
}

impl WristRunConfig {
    /// The prototype wrist (geometry, masses, brakes of the project's estimates), a healthy
    /// hand, `motion` at coil `commands`, for `duration_s`, 1 ms steps, a 100 Hz noiseless IMU.
    #[must_use]
    pub fn prototype(
        motion: PrescribedMotion,
        commands: [ElectromagnetCommand; 3],
        duration_s: f64,
    ) -> Self {
        Self {
            wrist: WristSimConfig {
                dynamics: WristDynamics::prototype(VaroneGeometry::PROTOTYPE),
                resistance: WristResistance::PROTOTYPE,
                commands,
                hand: WristHand::HEALTHY,
                motion,
                dt_s: 1e-3,
            },
            duration_s,
            imu_rate_hz: 100.0,
            noise: ImuNoise::default(),
        }
    }

    /// Integration steps per IMU sample.
    ///
    /// # Errors
    /// [`SimError::BadParameter`] for a duration, step or rate that is not a positive finite
    /// number, a sample period that is not a whole number of steps, noise that is negative,
    /// or a prescription out of range.
    pub fn steps_per_sample(&self) -> Result<u64, SimError> {
        let bad = |name, value, why| Err(SimError::BadParameter { name, value, why });
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return bad(
                "duration_s",
                self.duration_s,
                "must be a positive number of seconds",
            );
        }
        if !(self.wrist.dt_s.is_finite() && self.wrist.dt_s > 0.0 && self.wrist.dt_s <= 0.01) {
            return bad("dt_s", self.wrist.dt_s, "must be in (0, 0.01] s");
        }
        if !(self.imu_rate_hz.is_finite() && self.imu_rate_hz > 0.0) {
            return bad("imu_rate_hz", self.imu_rate_hz, "must be a positive number");
        }
        let steps = (1.0 / (self.imu_rate_hz * self.wrist.dt_s)).round();
        if steps < 1.0 || (steps * self.wrist.dt_s * self.imu_rate_hz - 1.0).abs() > 1e-9 {
            return bad(
                "imu_rate_hz",
                self.imu_rate_hz,
                "the sample period must be a whole number of integration steps",
            );
        }
        for (name, v) in [
            ("noise.orientation_deg", self.noise.orientation_deg),
            ("noise.rate_deg_s", self.noise.rate_deg_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v, "must be a non-negative number");
            }
        }
        if self.wrist.motion.validated().is_err() {
            return bad(
                "motion",
                self.wrist.motion.amplitude_deg,
                "amplitude must be >= 0 deg and the rate > 0 rad/s",
            );
        }
        Ok(steps as u64)
    }
}

/// One IMU sample with the truth behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristRecord {
    /// What the IMU reported.
    pub imu: ImuSample,
    /// The true joint angles, DH (read them with [`WristRecord::anatomical`]).
    pub angles: WristAngles,
    /// The true joint rates, rad/s.
    pub rates_rad_s: [f64; 3],
    /// The exercised joint's prescribed anatomical angle, deg.
    pub prescribed_deg: f64,
    /// The brakes' torques, N mm.
    pub resistance_nmm: [f64; 3],
    /// The hand's torques, N mm.
    pub hand_nmm: [f64; 3],
}

impl WristRecord {
    /// The true joint angles, anatomical.
    #[must_use]
    pub fn anatomical(&self) -> AnatomicalAngles {
        self.angles.anatomical()
    }
}

/// The result of [`simulate_wrist`].
#[derive(Debug, Clone, PartialEq)]
pub struct WristRun {
    /// The configuration it ran with.
    pub config: WristRunConfig,
    /// One record per IMU sample, from t = 0 to the duration.
    pub records: Vec<WristRecord>,
    /// Energy the hand put in, J.
    pub hand_work_j: f64,
    /// Energy the brakes took out, J (never negative).
    pub dissipated_j: f64,
    /// Kinetic + potential energy at the start and at the end, J.
    pub energy_j: [f64; 2],
}

impl WristRun {
    /// The IMU stream alone.
    #[must_use]
    pub fn imu(&self) -> Vec<ImuSample> {
        self.records.iter().map(|r| r.imu).collect()
    }

    /// The largest |torque| of each brake, N mm.
    #[must_use]
    pub fn peak_resistance_nmm(&self) -> [f64; 3] {
        peak(self.records.iter().map(|r| r.resistance_nmm))
    }

    /// The largest |torque| the hand applied on each joint, N mm.
    #[must_use]
    pub fn peak_hand_nmm(&self) -> [f64; 3] {
        peak(self.records.iter().map(|r| r.hand_nmm))
    }

    /// RMS of the exercised joint's true anatomical angle against the prescription, deg.
    #[must_use]
    pub fn rms_error_deg(&self) -> f64 {
        let j = self.config.wrist.motion.joint.index();
        let sum: f64 = self
            .records
            .iter()
            .map(|r| {
                let e = r.anatomical().to_degrees()[j] - r.prescribed_deg;
                e * e
            })
            .sum();
        (sum / self.records.len() as f64).sqrt()
    }
}

fn peak(rows: impl Iterator<Item = [f64; 3]>) -> [f64; 3] {
    rows.fold([0.0; 3], |acc, t| {
        core::array::from_fn(|i| acc[i].max(t[i].abs()))
    })
}

/// The wrist stepped at its own fixed step inside another loop, on that loop's clock: each
/// [`WristStepper::advance_to`] runs the integration up to a time and hands back the IMU
/// samples due by then. [`simulate_wrist`] is one call to it; the 5-DoF session (`exercise
/// run ... --varone-levels`) calls it once per NURSE control cycle.
#[derive(Debug, Clone)]
pub struct WristStepper {
    config: WristRunConfig,
    steps: u64,
    samples: u64,
    next: u64,
    wrist: SimulatedWrist,
    imu: SimulatedImu,
    hand_work_j: f64,
    dissipated_j: f64,
    start_energy_j: f64,
}

impl WristStepper {
    /// A wrist at rest at the start of its prescription, its first sample due at t = 0.
    ///
    /// # Errors
    /// [`SimError::BadParameter`] as [`WristRunConfig::steps_per_sample`] says.
    pub fn new(config: &WristRunConfig) -> Result<Self, SimError> {
        let steps = config.steps_per_sample()?;
        let samples = (config.duration_s * config.imu_rate_hz + 1e-9).floor() as u64 + 1;
        let wrist = SimulatedWrist::new(config.wrist);
        let start_energy_j = wrist.energy_j();
        Ok(Self {
            config: *config,
            steps,
            samples,
            next: 0,
            imu: SimulatedImu::new(config.wrist.dynamics.geometry, config.noise),
            wrist,
            hand_work_j: 0.0,
            dissipated_j: 0.0,
            start_energy_j,
        })
    }

    /// The samples the whole run has (one at t = 0, one per period up to the duration).
    #[must_use]
    pub const fn samples(&self) -> u64 {
        self.samples
    }

    /// Whether every sample has been taken.
    #[must_use]
    pub const fn done(&self) -> bool {
        self.next >= self.samples
    }

    /// Takes every sample due at or before `t_s` (seconds since the wrist's start), stepping
    /// the wrist between them; nothing past the duration.
    pub fn advance_to(&mut self, t_s: f64) -> Vec<WristRecord> {
        let mut out = Vec::new();
        while self.next < self.samples {
            let t_k = self.next as f64 / self.config.imu_rate_hz;
            if t_k > t_s + 1e-9 {
                break;
            }
            out.push(self.record(t_k));
            self.next += 1;
            if self.next < self.samples {
                self.step_sample();
            }
        }
        out
    }

    fn record(&mut self, t_s: f64) -> WristRecord {
        let w = &self.config.wrist;
        let s = *self.wrist.state();
        let q = WristAngles::from_array(s.q_rad);
        let gravity = w.dynamics.gravity_nmm(q);
        let (qt, qdt, _) = w.motion.posture(t_s);
        WristRecord {
            imu: self.imu.read(t_s, q, s.qd_rad_s),
            angles: q,
            rates_rad_s: s.qd_rad_s,
            prescribed_deg: w.motion.angle_deg(t_s),
            resistance_nmm: w.resistance.torques_nmm(w.commands, s.qd_rad_s),
            hand_nmm: w.hand.torques_nmm((qt, qdt), s.q_rad, s.qd_rad_s, gravity),
        }
    }

    fn step_sample(&mut self) {
        let dt_s = self.config.wrist.dt_s;
        for _ in 0..self.steps {
            self.wrist.step();
            let after = self.wrist.state();
            // Power at the new rates (the ones the positions moved with), times the step.
            for i in 0..3 {
                self.hand_work_j += after.hand_nmm[i] * after.qd_rad_s[i] * dt_s * 1e-3;
                self.dissipated_j -= after.resistance_nmm[i] * after.qd_rad_s[i] * dt_s * 1e-3;
            }
        }
    }

    /// The run so far, from `records` (the samples taken, in order).
    #[must_use]
    pub fn finish(self, records: Vec<WristRecord>) -> WristRun {
        WristRun {
            config: self.config,
            records,
            hand_work_j: self.hand_work_j,
            dissipated_j: self.dissipated_j,
            energy_j: [self.start_energy_j, self.wrist.energy_j()],
        }
    }
}

/// Runs a simulated exercise.
///
/// # Errors
/// [`SimError::BadParameter`] as [`WristRunConfig::steps_per_sample`] says.
pub fn simulate_wrist(config: &WristRunConfig) -> Result<WristRun, SimError> {
    let mut stepper = WristStepper::new(config)?;
    let records = stepper.advance_to(config.duration_s);
    Ok(stepper.finish(records))
}
