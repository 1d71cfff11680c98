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

/// Runs a simulated exercise.
///
/// # Errors
/// [`SimError::BadParameter`] as [`WristRunConfig::steps_per_sample`] says.
pub fn simulate_wrist(config: &WristRunConfig) -> Result<WristRun, SimError> {
    let steps = config.steps_per_sample()?;
    let samples = (config.duration_s * config.imu_rate_hz + 1e-9).floor() as u64 + 1;
    let geometry = config.wrist.dynamics.geometry;
    let mut wrist = SimulatedWrist::new(config.wrist);
    let mut imu = SimulatedImu::new(geometry, config.noise);
    let w = &config.wrist;
    let mut records = Vec::with_capacity(samples as usize);
    let (mut hand_work_j, mut dissipated_j) = (0.0, 0.0);
    let start_energy = wrist.energy_j();
    for k in 0..samples {
        let s = *wrist.state();
        let t_s = k as f64 / config.imu_rate_hz;
        let q = WristAngles::from_array(s.q_rad);
        let gravity = w.dynamics.gravity_nmm(q);
        let (qt, qdt, _) = w.motion.posture(t_s);
        records.push(WristRecord {
            imu: imu.read(t_s, q, s.qd_rad_s),
            angles: q,
            rates_rad_s: s.qd_rad_s,
            prescribed_deg: w.motion.angle_deg(t_s),
            resistance_nmm: w.resistance.torques_nmm(w.commands, s.qd_rad_s),
            hand_nmm: w.hand.torques_nmm((qt, qdt), s.q_rad, s.qd_rad_s, gravity),
        });
        if k + 1 == samples {
            break;
        }
        for _ in 0..steps {
            wrist.step();
            let after = wrist.state();
            // Power at the new rates (the ones the positions moved with), times the step.
            for i in 0..3 {
                hand_work_j += after.hand_nmm[i] * after.qd_rad_s[i] * w.dt_s * 1e-3;
                dissipated_j -= after.resistance_nmm[i] * after.qd_rad_s[i] * w.dt_s * 1e-3;
            }
        }
    }
    Ok(WristRun {
        config: *config,
        records,
        hand_work_j,
        dissipated_j,
        energy_j: [start_energy, wrist.energy_j()],
    })
}
