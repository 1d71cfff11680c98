//! What the run loop adds for an assisted exercise (`exercise run --assist LEVEL`,
//! `docs/assist.md`): each cycle, the patient's force at F estimated from what the boards
//! reported (the current's magnitude, its sign from the position error under the assist gains,
//! less the linkage's own dynamics and friction from the device model, through J^-T), and the
//! law's input made of it. The law itself is the mode machine's
//! ([`ModeMachine::tick_assisted`](nurse_controller::mode::ModeMachine::tick_assisted)).

use nurse_controller::assist::{AssistInput, EstimatorInput, ForceEstimator};
use nurse_controller::firmware::Gains;
use nurse_kinematics::{Geometry, JointAngles, Point};
use nurse_picservo::codec::SetGain;

use super::device::Readout;

/// The estimator and what it needs from one cycle to the next.
#[derive(Debug, Clone)]
pub struct Interaction {
    estimator: ForceEstimator,
    /// The gains the boards run while assisted: the current's sign comes from their
    /// proportional term.
    gains: Gains,
    /// The angles of the last three set-points sent, oldest first: their second difference is
    /// the commanded acceleration the linkage's model is given.
    sent: [Option<JointAngles>; 3],
}

/// One cycle's interaction at F, for the log and the figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InteractionSample {
    /// The patient's estimated force, N.
    pub hand_n: Point,
    /// The robot's force on the patient the law asked for, N.
    pub robot_n: Point,
    /// The target the patient is shown, mm.
    pub target_mm: Point,
}

impl Interaction {
    /// The gains an assisted exercise runs on (`Gains::ASSIST`, `docs/assist.md`).
    pub const GAINS: SetGain = SetGain::ASSIST;

    /// An estimator of the device's model for the boards on [`Interaction::GAINS`].
    #[must_use]
    pub fn new(estimator: ForceEstimator) -> Self {
        Self {
            estimator,
            gains: Self::GAINS.gains,
            sent: [None; 3],
        }
    }

    /// Notes the angles of a set-point just sent.
    pub fn sent(&mut self, angles: JointAngles) {
        self.sent = [self.sent[1], self.sent[2], Some(angles)];
    }

    /// The law's input for the cycle whose status is `readout` (its rates measured, sampled at
    /// `t_s`), the patient's force estimated from it. A pose the estimate cannot be made at
    /// (singular, not assembled) gives an unresolved zero force: the law then stops smoothly
    /// (`force_beyond_estimate`).
    #[must_use]
    pub fn input(
        &self,
        t_s: f64,
        readout: &Readout,
        geometry: &Geometry,
        cycle_s: f64,
    ) -> AssistInput {
        let m = &readout.measured;
        let errors = readout
            .replies
            .map(|r| r.position_error.map_or(0, |e| i32::from(e.get())));
        let drives = self.estimator.drives();
        let current_a = [0, 1].map(|k| {
            drives[k].signed_current_a(m.current_a[k], errors[k], &self.gains, m.rates_rad_s[k])
        });
        let accelerations_rad_s2 = match self.sent {
            [Some(a), Some(b), Some(c)] => {
                let second = |x: f64, y: f64, z: f64| (z - 2.0 * y + x) / (cycle_s * cycle_s);
                [
                    second(a.theta1_rad, b.theta1_rad, c.theta1_rad),
                    second(a.theta2_rad, b.theta2_rad, c.theta2_rad),
                ]
            }
            _ => [0.0; 2],
        };
        let estimate = self
            .estimator
            .estimate(&EstimatorInput {
                angles: m.angles,
                rates_rad_s: m.rates_rad_s,
                accelerations_rad_s2,
                current_a,
            })
            .ok();
        let measured_f_mm = geometry
            .forward_f(m.angles)
            .unwrap_or(Point::new(f64::NAN, f64::NAN));
        let measured_v_mm_s = geometry.jacobian(m.angles).apply(m.rates_rad_s);
        AssistInput {
            t_s,
            measured_f_mm,
            measured_v_mm_s,
            patient_force_n: estimate.map_or(Point::ORIGIN, |e| e.force_n),
            force_resolved: estimate.is_some_and(|e| e.resolved),
        }
    }
}

/// The assist law's parameters on this configuration: the prototype's
/// (`AssistParams::PROTOTYPE`, `docs/assist.md`) at its cycle, with its `[limits]
/// assist_force_n`.
#[must_use]
pub fn params(config: &crate::config::Config) -> nurse_controller::assist::AssistParams {
    nurse_controller::assist::AssistParams {
        cycle_s: config.run.cycle.as_secs_f64(),
        assist_force_n: config.run.assist_force_n,
        ..nurse_controller::assist::AssistParams::PROTOTYPE
    }
}

/// The patient-force estimator of this configuration's device: its linkage and the drives'
/// catalogue figures (those the simulated prototype is built to, `nurse_sim::DriveParams`),
/// currents at or above the supervisor's limit unresolved. Nothing of it is measured.
#[must_use]
pub fn estimator(config: &crate::config::Config) -> ForceEstimator {
    nurse_sim::PlantConfig {
        geometry: config.geometry,
        ..nurse_sim::PlantConfig::default()
    }
    .force_estimator(config.run.limits.max_current_a)
}
