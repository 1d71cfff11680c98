//! Unit quaternions: how an IMU reports the handgrip's orientation (the MPU-9250's fusion
//! output), and the bridge between that and the rotation matrices of the DH chain.
//!
//! The type is nalgebra's [`UnitQuaternion`](nalgebra::UnitQuaternion) (composition with `*`,
//! `to_rotation_matrix`, `from_scaled_axis`, ...); this module adds what an IMU record needs
//! on top: [`from_wxyz`] refuses four numbers that are not an orientation rather than
//! normalising anything, [`from_rotation`] picks one of the two quaternions of a rotation, and
//! [`wxyz`] writes the components in the order IMU logs use.
//!
//! Convention: Hamilton, `w + x i + y j + z k`, rotating vectors of the moving frame (the
//! handgrip, frame 4) into the fixed frame (VARONE's base, frame 0): the same meaning as the
//! rotation of a [`Transform`](super::Transform). `q` and `-q` are the same rotation;
//! [`from_rotation`] returns the one with `w >= 0`.

use core::fmt;

use nalgebra::Quaternion;

use super::dh::{Rotation, all_finite};

/// How far from 1 the norm of a quaternion may be before it is refused rather than
/// normalised: a logged quaternion rounded to six decimals is off by about 1e-6; one off by a
/// thousandth is not a unit quaternion in another convention, it is a broken record.
pub const UNIT_NORM_TOLERANCE: f64 = 1e-3;

/// Why four numbers are not an orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum QuaternionError {
    /// A component is NaN or infinite.
    NonFinite,
    /// The norm is farther than [`UNIT_NORM_TOLERANCE`] from 1.
    NotUnit {
        /// The norm found.
        norm: f64,
    },
}

impl fmt::Display for QuaternionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            QuaternionError::NonFinite => f.write_str("quaternion has a non-finite component"),
            QuaternionError::NotUnit { norm } => write!(
                f,
                "quaternion norm is {norm:.6}; an orientation needs a unit quaternion (within {UNIT_NORM_TOLERANCE})"
            ),
        }
    }
}

impl core::error::Error for QuaternionError {}

/// A rotation as a unit quaternion (nalgebra's, in f64): every value has norm 1 to round-off.
pub type UnitQuaternion = nalgebra::UnitQuaternion<f64>;

/// Checks and normalises `w + x i + y j + z k`.
///
/// # Errors
/// A non-finite component, or a norm farther than [`UNIT_NORM_TOLERANCE`] from 1.
pub fn from_wxyz(w: f64, x: f64, y: f64, z: f64) -> Result<UnitQuaternion, QuaternionError> {
    let q = Quaternion::new(w, x, y, z);
    if !all_finite(&q.coords) {
        return Err(QuaternionError::NonFinite);
    }
    let norm = q.norm();
    if libm::fabs(norm - 1.0) > UNIT_NORM_TOLERANCE {
        return Err(QuaternionError::NotUnit { norm });
    }
    Ok(UnitQuaternion::new_normalize(q))
}

/// The quaternion of a rotation matrix, the one of the pair `q`, `-q` with `w >= 0`.
#[must_use]
pub fn from_rotation(r: &Rotation) -> UnitQuaternion {
    let q = UnitQuaternion::from_rotation_matrix(r).into_inner();
    UnitQuaternion::new_normalize(if q.w < 0.0 { -q } else { q })
}

/// The components `[w, x, y, z]`.
#[must_use]
pub fn wxyz(q: &UnitQuaternion) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::varone::dh::Vec3;
    use core::f64::consts::FRAC_PI_2;
    use nalgebra::Unit;

    fn about(axis: Vec3, angle: f64) -> UnitQuaternion {
        UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), angle)
    }

    #[test]
    fn a_quarter_turn_about_z() {
        let q = about(Vec3::z(), FRAC_PI_2);
        let r = q.to_rotation_matrix();
        let rz = Rotation::from_axis_angle(&Vec3::z_axis(), FRAC_PI_2);
        assert!((r.matrix() - rz.matrix()).amax() < 1e-15);
        let back = from_rotation(&r);
        for (a, b) in wxyz(&back).iter().zip(wxyz(&q)) {
            assert!((a - b).abs() < 1e-15);
        }
    }

    #[test]
    fn round_trips_through_every_branch_and_keeps_w_non_negative() {
        // Half turns about x, y and z reach the three branches off the trace.
        for axis in [Vec3::x(), Vec3::y(), Vec3::z(), Vec3::new(0.3, -0.5, 0.8)] {
            for angle in [0.2, 3.1, -2.9, -3.1] {
                let r = about(axis, angle).to_rotation_matrix();
                let q = from_rotation(&r);
                assert!(q.w >= 0.0, "{axis:?} {angle}: {q:?}");
                assert!((q.norm() - 1.0).abs() < 1e-15);
                let back = q.to_rotation_matrix();
                assert!(
                    (back.matrix() - r.matrix()).amax() < 1e-14,
                    "{axis:?} {angle}"
                );
            }
        }
    }

    #[test]
    fn composition_matches_matrix_products() {
        let a = about(Vec3::new(1.0, 2.0, 3.0), 0.7);
        let b = about(Vec3::new(-1.0, 0.5, 0.0), -1.3);
        let ab = (a * b).to_rotation_matrix();
        let product = a.to_rotation_matrix() * b.to_rotation_matrix();
        assert!((ab.matrix() - product.matrix()).amax() < 1e-14);
    }

    #[test]
    fn refuses_what_is_not_an_orientation_and_normalises_rounding() {
        assert_eq!(
            from_wxyz(f64::NAN, 0.0, 0.0, 0.0),
            Err(QuaternionError::NonFinite)
        );
        assert_eq!(
            from_wxyz(0.0, 0.0, f64::INFINITY, 0.0),
            Err(QuaternionError::NonFinite)
        );
        assert!(matches!(
            from_wxyz(2.0, 0.0, 0.0, 0.0),
            Err(QuaternionError::NotUnit { .. })
        ));
        assert!(from_wxyz(0.0, 0.0, 0.0, 0.0).is_err());
        let q = from_wxyz(1.000_001, 0.0, 0.0, 0.0).unwrap();
        assert_eq!(wxyz(&q), [1.0, 0.0, 0.0, 0.0]);
        // The order of the components: x, y, z are i, j, k.
        let h = core::f64::consts::FRAC_1_SQRT_2;
        let q = from_wxyz(h, 0.0, h, 0.0).unwrap();
        let r = q.to_rotation_matrix();
        assert!((r * Vec3::z() - Vec3::x()).amax() < 1e-15);
        assert_eq!(wxyz(&q), [q.w, 0.0, q.j, 0.0]);
    }
}
