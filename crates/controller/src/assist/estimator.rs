//! The patient's force at F, estimated every cycle from the motor currents.
//!
//! The motors' output torques (from the currents, [`DriveModel`]) are what the linkage needs
//! for its own motion (rigid-body dynamics and the table's rolling resistance,
//! [`LinkageDynamics`]) less what the patient's hand does through the linkage:
//!
//! ```text
//! tau_motor = tau_model(q, qd, qdd) - J^T f_patient   =>   f_patient = J^-T (tau_model - tau_motor)
//! ```

use core::fmt;

use nurse_kinematics::{Geometry, JointAngles, Point, Singular, Unreachable};

use super::drive::DriveModel;
use crate::dynamics::LinkageDynamics;

/// Half-width of the three poses the rigid-body model is evaluated on, s: short enough that
/// the motion over it is the instant's (the model is exact for a quadratic), long enough that
/// the second differences do not lose digits.
const MODEL_SPAN_S: f64 = 0.01;

/// What one cycle measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorInput {
    /// The motor angles.
    pub angles: JointAngles,
    /// Their rates, rad/s.
    pub rates_rad_s: [f64; 2],
    /// Their accelerations, rad/s^2 (the commanded ones: the measured angles are too coarse
    /// to be differentiated twice at the cycle rate).
    pub accelerations_rad_s2: [f64; 2],
    /// The motor currents, signed, A ([`DriveModel::signed_current_a`]).
    pub current_a: [f64; 2],
}

/// The estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceEstimate {
    /// The patient's force on F, N, device frame.
    pub force_n: Point,
    /// Whether both currents are below the ceiling the estimate trusts: a current at or above
    /// it (a sense near saturation, or the drive at its limit) no longer tells force.
    pub resolved: bool,
    /// The motors' output torques from the currents, N mm.
    pub motor_torque_nmm: [f64; 2],
    /// What the linkage's own motion needs, N mm.
    pub model_torque_nmm: [f64; 2],
}

/// Why there is no estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EstimateError {
    /// The measured pose cannot be assembled.
    Pose(Unreachable),
    /// The pose is singular: J^-T does not exist.
    Singular(Singular),
}

impl fmt::Display for EstimateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EstimateError::Pose(e) => write!(f, "no force estimate: {e}"),
            EstimateError::Singular(e) => write!(f, "no force estimate: {e}"),
        }
    }
}

impl core::error::Error for EstimateError {}

/// The estimator: the device's model, nothing measured.
#[derive(Debug, Clone)]
pub struct ForceEstimator {
    dynamics: LinkageDynamics,
    drives: [DriveModel; 2],
    current_ceiling_a: f64,
}

impl ForceEstimator {
    /// An estimator for the linkage `dynamics` driven by `drives` (M1, M2); currents at or
    /// above `current_ceiling_a` make the estimate unresolved.
    #[must_use]
    pub fn new(dynamics: LinkageDynamics, drives: [DriveModel; 2], current_ceiling_a: f64) -> Self {
        Self {
            dynamics,
            drives,
            current_ceiling_a,
        }
    }

    /// The geometry of the model.
    #[must_use]
    pub const fn geometry(&self) -> &Geometry {
        self.dynamics.geometry()
    }

    /// The drive models.
    #[must_use]
    pub const fn drives(&self) -> &[DriveModel; 2] {
        &self.drives
    }

    /// The patient's force at F for one cycle's measurements.
    ///
    /// # Errors
    /// A pose that cannot be assembled or is singular.
    pub fn estimate(&self, input: &EstimatorInput) -> Result<ForceEstimate, EstimateError> {
        let q = input.angles.to_array();
        let h = MODEL_SPAN_S;
        let at = |sign: f64| {
            let p = |k: usize| {
                q[k] + sign * input.rates_rad_s[k] * h + 0.5 * input.accelerations_rad_s2[k] * h * h
            };
            JointAngles::new(p(0), p(1))
        };
        let model_torque_nmm = self
            .dynamics
            .torques_nmm(
                [at(-1.0), input.angles, at(1.0)],
                h,
                Point::ORIGIN,
                Point::ORIGIN,
            )
            .map_err(EstimateError::Pose)?;
        let motor_torque_nmm = [0, 1]
            .map(|k| self.drives[k].output_torque_nmm(input.current_a[k], input.rates_rad_s[k]));
        let jacobian = self.geometry().jacobian(input.angles);
        let force_n = jacobian
            .force_for_torques([
                model_torque_nmm[0] - motor_torque_nmm[0],
                model_torque_nmm[1] - motor_torque_nmm[1],
            ])
            .map_err(EstimateError::Singular)?;
        let resolved = input
            .current_a
            .iter()
            .all(|i| libm::fabs(*i) < self.current_ceiling_a);
        Ok(ForceEstimate {
            force_n,
            resolved,
            motor_torque_nmm,
            model_torque_nmm,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{BarSpec, TableLoads};

    const DRIVE: DriveModel = crate::assist::drive::TEST_PROTOTYPE;

    fn estimator(bar_kg_per_m: f64, rolling: f64) -> ForceEstimator {
        let dynamics = LinkageDynamics::new(
            Geometry::prototype(),
            BarSpec {
                kg_per_m: bar_kg_per_m,
                width_mm: 25.0,
            },
            DRIVE.ratio * DRIVE.ratio * 10.8e-7,
            TableLoads {
                rolling_coefficient: rolling,
                load_f_n: 37.0,
                load_e_n: 9.5,
            },
        );
        ForceEstimator::new(dynamics, [DRIVE; 2], 3.0)
    }

    /// At rest in the home pose the Jacobian's columns are k H (-sin, cos) of 135 and 45 deg.
    /// A patient pushing F by (1, 0) N is held by J^T f = 720 x (-0.7071, -0.7071) N mm: the
    /// motors must give +509.1 N mm each, i.e. 509.1 / 1171.6 = 0.4346 A. Fed those currents the
    /// estimator gives back (1, 0) N.
    #[test]
    fn at_rest_the_held_force_comes_back_by_hand() {
        let est = estimator(1.08, 0.01);
        let i = 720.0 * core::f64::consts::FRAC_1_SQRT_2 / DRIVE.torque_nmm_per_a();
        assert!((i - 0.4346).abs() < 1e-4, "{i}");
        let e = est
            .estimate(&EstimatorInput {
                angles: JointAngles::from_degrees(135.0, 45.0),
                rates_rad_s: [0.0; 2],
                accelerations_rad_s2: [0.0; 2],
                current_a: [i, i],
            })
            .unwrap();
        assert!(e.force_n.distance(Point::new(1.0, 0.0)) < 1e-6, "{e:?}");
        assert!(e.resolved);
        assert!(e.model_torque_nmm.iter().all(|t| t.abs() < 1e-9));
    }

    /// Moving without a patient, the currents that exactly drive the linkage's own dynamics
    /// (inverted through the drive model) estimate zero force; 0.1 A more on M1 while driving
    /// is J^-T of the extra torque, opposite in sign.
    #[test]
    fn the_linkages_own_motion_is_not_the_patients() {
        let est = estimator(1.08, 0.01);
        let angles = JointAngles::from_degrees(120.0, 50.0);
        let rates = [0.3, -0.2];
        let accel = [1.5, 0.7];
        let probe = est
            .estimate(&EstimatorInput {
                angles,
                rates_rad_s: rates,
                accelerations_rad_s2: accel,
                current_a: [0.0; 2],
            })
            .unwrap();
        // Invert the drive model for the torque the motion needs (both drive forward here:
        // torque and rate of one sign on each motor), by bisection.
        let current_for = |k: usize, torque: f64| {
            let (mut lo, mut hi) = (-5.0, 5.0);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if DRIVE.output_torque_nmm(mid, rates[k]) < torque {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let needed = probe.model_torque_nmm;
        let currents = [current_for(0, needed[0]), current_for(1, needed[1])];
        let input = EstimatorInput {
            angles,
            rates_rad_s: rates,
            accelerations_rad_s2: accel,
            current_a: currents,
        };
        let e = est.estimate(&input).unwrap();
        assert!(e.force_n.norm() < 1e-6, "{e:?}");
        let more = est
            .estimate(&EstimatorInput {
                current_a: [currents[0] + 0.1, currents[1]],
                ..input
            })
            .unwrap();
        let extra = [
            DRIVE.output_torque_nmm(currents[0] + 0.1, rates[0]) - e.motor_torque_nmm[0],
            0.0,
        ];
        let expected = Geometry::prototype()
            .jacobian(angles)
            .force_for_torques([-extra[0], 0.0])
            .unwrap();
        assert!(
            more.force_n.distance(expected) < 1e-6,
            "{more:?} vs {expected:?}"
        );
    }

    #[test]
    fn a_current_at_the_ceiling_is_unresolved_and_a_singular_pose_refused() {
        let est = estimator(1.08, 0.01);
        let input = EstimatorInput {
            angles: JointAngles::from_degrees(135.0, 45.0),
            rates_rad_s: [0.0; 2],
            accelerations_rad_s2: [0.0; 2],
            current_a: [3.0, 0.2],
        };
        assert!(!est.estimate(&input).unwrap().resolved);
        let singular = EstimatorInput {
            angles: JointAngles::from_degrees(90.0, 90.0),
            ..input
        };
        assert!(est.estimate(&singular).is_err());
    }
}
