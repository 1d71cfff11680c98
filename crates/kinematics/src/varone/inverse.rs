//! Closed-form inverse kinematics: handgrip pose -> wrist angles, after the paper's equations
//! (3)-(7), with its symbols read against the DH table as follows.
//!
//! - (3): everything is solved in frame 1, `1T4 = (0T1)^-1 0T4`; 0T1 is constant because
//!   theta1 is.
//! - (4): theta3 = asin(q_z / a3) where q is the *wrist point* (origin of frame 3, on the
//!   flexion axis), whose frame-1 z is exactly a3 sin(theta3). The paper's text says q_z and its
//!   formula q_y; with table 2 the handgrip origin's own z is (a3 + a4 cos theta4) sin theta3,
//!   so only the wrist point gives equation (4). It is found from the pose as
//!   `q - a4 U`. The paper's asin covers only |theta3| <= pi/2, but the neutral wrist sits at
//!   theta3 = pi/2 (deviation 0, see [`super::anatomical`]) and radial deviation lies beyond
//!   it; the pose gives cos(theta3) too (W_z below), so the angle is computed as
//!   `atan2(q_z / a3, W_z)` over the whole turn (-pi, pi]: the same value as asin on its
//!   branch, without its lost digits near +/-pi/2, and either side of the neutral posture.
//! - (5): the paper squares W_y and W_z, which loses theta2's sign. The same column W of 1T4 is
//!   `(-c2 s3, -s2 s3, c3)`, so theta2 = atan2(-W_y, -W_x) after dividing by sin(theta3); the
//!   paper's identity `W_y^2 + W_z^2 = s2^2 s3^2 + c3^2` still holds and is tested. Both forms
//!   divide by sin(theta3): at theta3 = 0 the pronosupination and flexion axes coincide and
//!   only theta2 + theta4 is fixed, reported as [`WristIkError::Singular`].
//! - (6)-(7): the 2x2 system `[[c2 c3, -s2], [s2 c3, c2]] (c4, s4) = (U_x, U_y)` (the paper's
//!   `-U_z` is frame 1's U_y; its frame names z what table 2 names y). Its solution is
//!   `s4 = U_y c2 - U_x s2` and `c3 c4 = U_x c2 + U_y s2`. Rather than divide by c3 as the paper
//!   does (undefined at theta3 = +/-pi/2), cos(theta4) is taken as
//!   `c3 (U_x c2 + U_y s2) + s3 U_z`, using U_z = s3 c4; it equals the paper's value wherever
//!   that one exists. The paper's tan^-1(a / b) becomes atan2(sin, cos), which keeps the
//!   quadrant.
//!
//! The input is the full handgrip pose in VARONE's base frame (what the forward kinematics
//! returns; on the device, the IMU's orientation plus the handgrip position). Six numbers
//! over-determine three angles, so the solution is checked by running the forward kinematics
//! and a pose the joints cannot take is refused with [`WristIkError::PoseMismatch`].

use super::dh::{Transform, Vec3, is_finite, rotation_defect};
use super::error::WristIkError;
use super::geometry::{VaroneGeometry, WristAngles};
use crate::math::{atan2, cos, sin};

/// Below this |theta3| the inverse reports [`WristIkError::Singular`]: theta2 alone loses digits
/// like eps / sin(theta3), about 1e-10 rad at this threshold, still well inside the position
/// check's tolerance; closer to the singularity it is noise.
pub const SINGULAR_THETA3_RAD: f64 = 1e-6;

/// How far a target may be from a proper rotation (largest entry of `R^T R - I`): rounding of
/// a matrix that went through a few products passes, a hand-typed or drifting IMU matrix that
/// was never re-orthonormalised does not.
pub const ROTATION_TOLERANCE: f64 = 1e-9;

/// How far the solved pose may miss the target before it counts as one the joints cannot take.
///
/// [`PoseTolerance::EXACT`] is for poses that came out of a forward kinematics (round-off
/// only); a pose assembled from measurements (IMU orientation, tracked position) carries
/// sensor noise and needs a tolerance that matches the sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseTolerance {
    /// Largest distance between the target's origin and the one reached, mm.
    pub position_mm: f64,
    /// Largest difference of one rotation-matrix entry.
    pub rotation: f64,
}

impl PoseTolerance {
    /// Round-off only: 1e-7 mm and 1e-9 per rotation entry.
    pub const EXACT: PoseTolerance = PoseTolerance {
        position_mm: 1e-7,
        rotation: 1e-9,
    };
}

/// Relative slack for |wrist z| / a3 just above 1 from rounding; beyond it the target is
/// refused, never clamped.
const ASIN_SLACK: f64 = 1e-12;

impl VaroneGeometry {
    /// The wrist angles that put the handgrip frame at `target` (in VARONE's base frame 0),
    /// with theta2, theta3, theta4 in (-pi, pi]; the pose must be reached
    /// to round-off ([`PoseTolerance::EXACT`]).
    ///
    /// # Errors
    /// A non-finite input, a rotation block that is not a rotation, a wrist point the deviation
    /// gimbal cannot reach, the gimbal-lock singularity |theta3| < [`SINGULAR_THETA3_RAD`], or a
    /// pose the three joints cannot take.
    pub fn inverse(&self, target: &Transform) -> Result<WristAngles, WristIkError> {
        self.inverse_within(target, PoseTolerance::EXACT)
    }

    /// [`VaroneGeometry::inverse`] with the final check at `tolerance`, for measured poses.
    /// The angles are the closed form's; the tolerance only decides whether they are accepted.
    ///
    /// # Errors
    /// As [`VaroneGeometry::inverse`], with [`WristIkError::PoseMismatch`] judged against
    /// `tolerance`.
    pub fn inverse_within(
        &self,
        target: &Transform,
        tolerance: PoseTolerance,
    ) -> Result<WristAngles, WristIkError> {
        if !is_finite(target) {
            return Err(WristIkError::NonFinite);
        }
        let defect = rotation_defect(target.rotation.matrix());
        if defect.is_nan() || defect > ROTATION_TOLERANCE {
            return Err(WristIkError::NotARotation { defect });
        }
        let p = self.params();
        // Equation (3): work in frame 1.
        let t14 = self.mount().inverse() * target;
        let u: Vec3 = t14.rotation.matrix().column(0).into_owned();
        let w: Vec3 = t14.rotation.matrix().column(2).into_owned();
        let wrist = t14.translation.vector - u * p.a4_mm;

        // Equation (4).
        let ratio = wrist.z / p.a3_mm;
        if libm::fabs(ratio) > 1.0 + ASIN_SLACK {
            return Err(WristIkError::DeviationOutOfReach {
                offset_mm: wrist.z,
                a3_mm: p.a3_mm,
            });
        }
        // sin(theta3) from equation (4), cos(theta3) = W_z from the column equation (5) uses:
        // the whole turn, so that both sides of the neutral theta3 = pi/2 are reached.
        let theta3 = atan2(libm::fmax(-1.0, libm::fmin(1.0, ratio)), w.z);
        let (s3, c3) = (sin(theta3), cos(theta3));

        if libm::fabs(theta3) < SINGULAR_THETA3_RAD {
            // With s3 = 0, U = (cos(theta2 + theta4), sin(theta2 + theta4), 0).
            return Err(WristIkError::Singular {
                theta3_rad: theta3,
                theta2_plus_theta4_rad: atan2(u.y, u.x),
            });
        }

        // Equation (5), sign-preserving: W = (-c2 s3, -s2 s3, c3).
        let sign = if s3 > 0.0 { 1.0 } else { -1.0 };
        let theta2 = atan2(-w.y * sign, -w.x * sign);
        let (s2, c2) = (sin(theta2), cos(theta2));

        // Equations (6)-(7), without the division by c3.
        let s4 = u.y * c2 - u.x * s2;
        let c4 = c3 * (u.x * c2 + u.y * s2) + s3 * u.z;
        let theta4 = atan2(s4, c4);

        // atan2 already returns (-pi, pi].
        let angles = WristAngles::new(theta2, theta3, theta4);
        let reached = self.forward(angles);
        let position_error_mm = (reached.translation.vector - target.translation.vector).norm();
        let rotation_error = (reached.rotation.matrix() - target.rotation.matrix()).amax();
        if !(position_error_mm <= tolerance.position_mm && rotation_error <= tolerance.rotation) {
            return Err(WristIkError::PoseMismatch {
                position_error_mm,
                rotation_error,
            });
        }
        Ok(angles)
    }
}

#[cfg(test)]
mod tests {
    use super::super::anatomical::AnatomicalAngles;
    use super::super::dh::{Mat3, Rotation};
    use super::*;

    #[test]
    fn recovers_a_typical_wrist_posture() {
        let g = VaroneGeometry::PROTOTYPE;
        let q = WristAngles::from_degrees(20.0, -15.0, 36.8);
        let back = g.inverse(&g.forward(q)).unwrap();
        for (a, b) in back.to_array().iter().zip(q.to_array()) {
            assert!((a - b).abs() < 1e-12, "{back:?} vs {q:?}");
        }
    }

    #[test]
    fn the_papers_identity_for_w_holds_in_frame_one() {
        let g = VaroneGeometry::PROTOTYPE;
        let q = WristAngles::new(1.2, 0.5, -2.0);
        let t14 = g.mount().inverse() * g.forward(q);
        let w = t14.rotation.matrix().column(2);
        let (s2, s3, c3) = (sin(q.theta2_rad), sin(q.theta3_rad), cos(q.theta3_rad));
        let lhs = w.z * w.z + w.y * w.y;
        assert!((lhs - (s2 * s2 * s3 * s3 + c3 * c3)).abs() < 1e-14);
    }

    #[test]
    fn reports_the_gimbal_lock_with_the_sum_it_still_knows() {
        let g = VaroneGeometry::PROTOTYPE;
        let q = WristAngles::new(0.4, 0.0, 0.9);
        match g.inverse(&g.forward(q)) {
            Err(WristIkError::Singular {
                theta3_rad,
                theta2_plus_theta4_rad,
            }) => {
                assert!(theta3_rad.abs() < 1e-12);
                assert!((theta2_plus_theta4_rad - 1.3).abs() < 1e-12);
            }
            other => panic!("expected Singular, got {other:?}"),
        }
    }

    /// Radial deviation puts theta3 beyond pi/2, outside the paper's asin branch.
    #[test]
    fn solves_either_side_of_the_neutral_deviation() {
        let g = VaroneGeometry::PROTOTYPE;
        for deviation_deg in [-30.0, -5.0, 0.0, 5.0, 20.0] {
            let q = AnatomicalAngles::from_degrees(15.0, deviation_deg, -25.0).to_dh();
            let back = g.inverse(&g.forward(q)).unwrap();
            for (a, b) in back.to_array().iter().zip(q.to_array()) {
                assert!((a - b).abs() < 1e-12, "{back:?} vs {q:?}");
            }
        }
    }

    #[test]
    fn solves_at_a_quarter_turn_of_deviation_where_the_papers_division_fails() {
        let g = VaroneGeometry::PROTOTYPE;
        let q = WristAngles::new(-0.8, core::f64::consts::FRAC_PI_2, 0.6);
        let back = g.inverse(&g.forward(q)).unwrap();
        for (a, b) in back.to_array().iter().zip(q.to_array()) {
            assert!((a - b).abs() < 1e-12, "{back:?} vs {q:?}");
        }
    }

    #[test]
    fn refuses_poses_the_joints_cannot_take() {
        let g = VaroneGeometry::PROTOTYPE;
        let good = g.forward(WristAngles::new(0.3, 0.4, 0.5));

        let mut shifted = good;
        shifted.translation.vector += Vec3::new(1.0, 0.0, 0.0);
        assert!(matches!(
            g.inverse(&shifted),
            Err(WristIkError::PoseMismatch { .. })
        ));

        let mut far = good;
        far.translation.vector += Vec3::new(0.0, 500.0, 0.0);
        assert!(matches!(
            g.inverse(&far),
            Err(WristIkError::DeviationOutOfReach { .. })
        ));

        let mut skewed = good;
        skewed.rotation = Rotation::from_matrix_unchecked(
            skewed.rotation.matrix() * Mat3::from_diagonal(&Vec3::new(1.0, 1.01, 1.0)),
        );
        assert!(matches!(
            g.inverse(&skewed),
            Err(WristIkError::NotARotation { .. })
        ));

        let mut nan = good;
        nan.translation.vector.z = f64::NAN;
        assert_eq!(g.inverse(&nan), Err(WristIkError::NonFinite));
    }

    #[test]
    fn a_measured_pose_passes_only_a_tolerance_that_admits_its_noise() {
        let g = VaroneGeometry::PROTOTYPE;
        let q = AnatomicalAngles::from_degrees(-12.0, 10.0, 25.0).to_dh();
        let mut measured = g.forward(q);
        measured.translation.vector += Vec3::new(0.02, -0.01, 0.0);
        assert!(matches!(
            g.inverse(&measured),
            Err(WristIkError::PoseMismatch { .. })
        ));
        let sensor = PoseTolerance {
            position_mm: 0.5,
            rotation: 1e-3,
        };
        let back = g.inverse_within(&measured, sensor).unwrap();
        for (a, b) in back.to_array().iter().zip(q.to_array()) {
            assert!((a - b).abs() < 1e-3, "{back:?} vs {q:?}");
        }
    }
}
