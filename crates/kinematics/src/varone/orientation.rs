//! Inverse kinematics from the handgrip's orientation alone: what an IMU in the handgrip
//! measures. The full inverse ([`VaroneGeometry::inverse`]) also needs the handgrip's position
//! for equation (4); an IMU gives none, so here theta3 comes from the rotation too.
//!
//! In frame 1 the chain's rotation is `Rz(theta2) Ry(-theta3) Rz(theta4)` (the two quarter
//! twists of table 2 turn joint 3 into a rotation about -y1), so its third column is the
//! paper's `W = (-c2 s3, -s2 s3, c3)`: cos(theta3) = W_z and |sin(theta3)| = |(W_x, W_y)|.
//! theta2 then follows from W as in equation (5) and theta4 from the 2x2 system of equations
//! (6)-(7), with the same formulas as the full inverse.
//!
//! The orientation fixes the angles only up to one twin: (theta2 + pi, -theta3, theta4 + pi)
//! gives the same rotation. The position would tell them apart; without it the caller says
//! which is meant by a `theta2_hint_rad` (the previous sample's pronosupination, or 0 for a
//! forearm near neutral) and the twin whose theta2 is nearer to it is returned. Every rotation
//! is some posture of the gimbal, so nothing is refused except non-rotations and the gimbal
//! lock at sin(theta3) = 0, where only theta2 + theta4 is known.

use super::dh::{Rotation, Vec3, all_finite, rotation_defect};
use super::error::WristIkError;
use super::geometry::{VaroneGeometry, WristAngles};
use super::inverse::{ROTATION_TOLERANCE, SINGULAR_THETA3_RAD};
use crate::math::{atan2, cos, sin, sqrt};

/// `a - b` wrapped into (-pi, pi].
fn wrapped_difference(a: f64, b: f64) -> f64 {
    let d = atan2(sin(a - b), cos(a - b));
    if d <= -core::f64::consts::PI {
        d + core::f64::consts::TAU
    } else {
        d
    }
}

impl VaroneGeometry {
    /// The wrist angles whose handgrip frame has orientation `rotation` (frame 4's axes in
    /// frame 0), of the two twins the one whose theta2 is nearer to `theta2_hint_rad`; angles
    /// in (-pi, pi].
    ///
    /// # Errors
    /// [`WristIkError::NonFinite`], [`WristIkError::NotARotation`], or
    /// [`WristIkError::Singular`] when |sin(theta3)| < [`SINGULAR_THETA3_RAD`] (there
    /// `theta2_plus_theta4_rad` is exact for theta3 near 0; a deviation near a half turn, far
    /// beyond a human wrist, locks the difference instead).
    pub fn inverse_orientation(
        &self,
        rotation: &Rotation,
        theta2_hint_rad: f64,
    ) -> Result<WristAngles, WristIkError> {
        if !all_finite(rotation.matrix()) || !theta2_hint_rad.is_finite() {
            return Err(WristIkError::NonFinite);
        }
        let defect = rotation_defect(rotation.matrix());
        if defect.is_nan() || defect > ROTATION_TOLERANCE {
            return Err(WristIkError::NotARotation { defect });
        }
        let r14 = self.mount().rotation.inverse() * rotation;
        let u: Vec3 = r14.matrix().column(0).into_owned();
        let w: Vec3 = r14.matrix().column(2).into_owned();
        let s3_abs = sqrt(w.x * w.x + w.y * w.y);
        let c3 = w.z;
        if s3_abs < SINGULAR_THETA3_RAD {
            return Err(WristIkError::Singular {
                theta3_rad: atan2(s3_abs, c3),
                theta2_plus_theta4_rad: atan2(u.y, u.x),
            });
        }
        let solve = |sign: f64| {
            let theta3 = atan2(sign * s3_abs, c3);
            let s3 = sign * s3_abs;
            let theta2 = atan2(-w.y * sign, -w.x * sign);
            let (s2, c2) = (sin(theta2), cos(theta2));
            let s4 = u.y * c2 - u.x * s2;
            let c4 = c3 * (u.x * c2 + u.y * s2) + s3 * u.z;
            WristAngles::new(theta2, theta3, atan2(s4, c4))
        };
        let (plus, minus) = (solve(1.0), solve(-1.0));
        let distance =
            |q: &WristAngles| libm::fabs(wrapped_difference(q.theta2_rad, theta2_hint_rad));
        Ok(if distance(&minus) < distance(&plus) {
            minus
        } else {
            plus
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_the_posture_nearest_the_hint_and_its_twin() {
        let g = VaroneGeometry::PROTOTYPE;
        let q = WristAngles::from_degrees(25.0, -18.0, 33.0);
        let r = g.forward(q).rotation;
        let near = g.inverse_orientation(&r, 0.0).unwrap();
        for (a, b) in near.to_array().iter().zip(q.to_array()) {
            assert!((a - b).abs() < 1e-12, "{near:?}");
        }
        let twin = g.inverse_orientation(&r, 3.0).unwrap();
        assert!((twin.theta3_rad + q.theta3_rad).abs() < 1e-12, "{twin:?}");
        assert!((g.forward(twin).rotation.matrix() - r.matrix()).amax() < 1e-12);
    }

    #[test]
    fn agrees_with_the_full_inverse() {
        let g = VaroneGeometry::PROTOTYPE;
        for q in [
            WristAngles::from_degrees(-40.0, 30.0, -20.0),
            WristAngles::from_degrees(80.0, 5.0, 60.0),
            WristAngles::from_degrees(0.0, -45.0, 0.0),
        ] {
            let pose = g.forward(q);
            let full = g.inverse(&pose).unwrap();
            let imu = g.inverse_orientation(&pose.rotation, 0.0).unwrap();
            for (a, b) in full.to_array().iter().zip(imu.to_array()) {
                assert!((a - b).abs() < 1e-11, "{full:?} vs {imu:?}");
            }
        }
    }

    #[test]
    fn gimbal_lock_reports_the_sum() {
        let g = VaroneGeometry::PROTOTYPE;
        let r = g.forward(WristAngles::new(0.3, 0.0, 0.5)).rotation;
        match g.inverse_orientation(&r, 0.0) {
            Err(WristIkError::Singular {
                theta2_plus_theta4_rad,
                ..
            }) => assert!((theta2_plus_theta4_rad - 0.8).abs() < 1e-12),
            other => panic!("expected Singular, got {other:?}"),
        }
        let bad = Rotation::from_matrix_unchecked(super::super::Mat3::from_diagonal(&Vec3::new(
            1.0, 1.0, -1.0,
        )));
        assert!(matches!(
            g.inverse_orientation(&bad, 0.0),
            Err(WristIkError::NotARotation { .. })
        ));
    }
}
