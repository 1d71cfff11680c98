//! Unit quaternions: how an IMU reports the handgrip's orientation (the MPU-9250's fusion
//! output), and the bridge between that and the rotation matrices of the DH chain.
//!
//! Convention: Hamilton, `w + x i + y j + z k`, rotating vectors of the moving frame (the
//! handgrip, frame 4) into the fixed frame (VARONE's base, frame 0): the same meaning as the
//! rotation block of [`Transform`](super::Transform). `q` and `-q` are the same rotation;
//! [`UnitQuaternion::from_rotation`] returns the one with `w >= 0`.

use core::fmt;

use super::dh::{Mat3, Vec3};
use crate::math::{cos, sin, sqrt};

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

/// A rotation as a unit quaternion; construct with [`UnitQuaternion::new`], which normalises,
/// so every value of this type has norm 1 to round-off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitQuaternion {
    w: f64,
    x: f64,
    y: f64,
    z: f64,
}

impl UnitQuaternion {
    /// The identity rotation.
    pub const IDENTITY: UnitQuaternion = UnitQuaternion {
        w: 1.0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };

    /// Checks and normalises `w + x i + y j + z k`.
    ///
    /// # Errors
    /// A non-finite component, or a norm farther than [`UNIT_NORM_TOLERANCE`] from 1.
    pub fn new(w: f64, x: f64, y: f64, z: f64) -> Result<Self, QuaternionError> {
        if !(w.is_finite() && x.is_finite() && y.is_finite() && z.is_finite()) {
            return Err(QuaternionError::NonFinite);
        }
        let norm = sqrt(w * w + x * x + y * y + z * z);
        if libm::fabs(norm - 1.0) > UNIT_NORM_TOLERANCE {
            return Err(QuaternionError::NotUnit { norm });
        }
        Ok(Self {
            w: w / norm,
            x: x / norm,
            y: y / norm,
            z: z / norm,
        })
    }

    /// The rotation by `angle_rad` about the unit vector `axis` (not checked; a non-unit axis
    /// is normalised, a zero one gives the identity).
    #[must_use]
    pub fn from_axis_angle(axis: Vec3, angle_rad: f64) -> Self {
        let n = axis.norm();
        if !(n.is_finite() && n > 0.0) {
            return Self::IDENTITY;
        }
        let (s, c) = (sin(0.5 * angle_rad), cos(0.5 * angle_rad));
        let a = axis * (s / n);
        Self {
            w: c,
            x: a.x,
            y: a.y,
            z: a.z,
        }
        .renormalised()
    }

    /// The components `[w, x, y, z]`.
    #[must_use]
    pub const fn to_array(self) -> [f64; 4] {
        [self.w, self.x, self.y, self.z]
    }

    /// The Hamilton product `self * other`: first `other`, then `self`.
    #[must_use]
    pub fn then(self, other: UnitQuaternion) -> UnitQuaternion {
        let (a, b) = (self, other);
        UnitQuaternion {
            w: a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
            x: a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            y: a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
            z: a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        }
        .renormalised()
    }

    /// The rotation matrix (a proper rotation to round-off).
    #[must_use]
    pub fn to_rotation(self) -> Mat3 {
        let UnitQuaternion { w, x, y, z } = self;
        Mat3 {
            rows: [
                [
                    1.0 - 2.0 * (y * y + z * z),
                    2.0 * (x * y - w * z),
                    2.0 * (x * z + w * y),
                ],
                [
                    2.0 * (x * y + w * z),
                    1.0 - 2.0 * (x * x + z * z),
                    2.0 * (y * z - w * x),
                ],
                [
                    2.0 * (x * z - w * y),
                    2.0 * (y * z + w * x),
                    1.0 - 2.0 * (x * x + y * y),
                ],
            ],
        }
    }

    /// The quaternion of a rotation matrix, with `w >= 0`, by Shepperd's method (take the
    /// largest of the four squared components from the diagonal, then the others from the
    /// off-diagonal sums, so that no division is by a small number).
    #[must_use]
    pub fn from_rotation(r: &Mat3) -> Self {
        let m = &r.rows;
        let trace = m[0][0] + m[1][1] + m[2][2];
        let q = if trace >= m[0][0] && trace >= m[1][1] && trace >= m[2][2] {
            let s = 2.0 * sqrt(1.0 + trace);
            UnitQuaternion {
                w: 0.25 * s,
                x: (m[2][1] - m[1][2]) / s,
                y: (m[0][2] - m[2][0]) / s,
                z: (m[1][0] - m[0][1]) / s,
            }
        } else if m[0][0] >= m[1][1] && m[0][0] >= m[2][2] {
            let s = 2.0 * sqrt(1.0 + m[0][0] - m[1][1] - m[2][2]);
            UnitQuaternion {
                w: (m[2][1] - m[1][2]) / s,
                x: 0.25 * s,
                y: (m[0][1] + m[1][0]) / s,
                z: (m[0][2] + m[2][0]) / s,
            }
        } else if m[1][1] >= m[2][2] {
            let s = 2.0 * sqrt(1.0 + m[1][1] - m[0][0] - m[2][2]);
            UnitQuaternion {
                w: (m[0][2] - m[2][0]) / s,
                x: (m[0][1] + m[1][0]) / s,
                y: 0.25 * s,
                z: (m[1][2] + m[2][1]) / s,
            }
        } else {
            let s = 2.0 * sqrt(1.0 + m[2][2] - m[0][0] - m[1][1]);
            UnitQuaternion {
                w: (m[1][0] - m[0][1]) / s,
                x: (m[0][2] + m[2][0]) / s,
                y: (m[1][2] + m[2][1]) / s,
                z: 0.25 * s,
            }
        };
        let q = if q.w < 0.0 {
            UnitQuaternion {
                w: -q.w,
                x: -q.x,
                y: -q.y,
                z: -q.z,
            }
        } else {
            q
        };
        q.renormalised()
    }

    fn renormalised(self) -> Self {
        let n = sqrt(self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z);
        Self {
            w: self.w / n,
            x: self.x / n,
            y: self.y / n,
            z: self.z / n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_turn_about_z() {
        let q = UnitQuaternion::from_axis_angle(Vec3::Z, core::f64::consts::FRAC_PI_2);
        let r = q.to_rotation();
        assert!(r.max_abs_diff(&Mat3::rot_z(core::f64::consts::FRAC_PI_2)) < 1e-15);
        let back = UnitQuaternion::from_rotation(&r);
        for (a, b) in back.to_array().iter().zip(q.to_array()) {
            assert!((a - b).abs() < 1e-15);
        }
    }

    #[test]
    fn round_trips_through_every_branch_of_shepperd() {
        // Half turns about x, y and z reach the three off-trace branches.
        for axis in [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::Z,
            Vec3::new(0.3, -0.5, 0.8),
        ] {
            for angle in [0.2, 3.1, -2.9] {
                let r = UnitQuaternion::from_axis_angle(axis, angle).to_rotation();
                let back = UnitQuaternion::from_rotation(&r).to_rotation();
                assert!(back.max_abs_diff(&r) < 1e-14, "{axis:?} {angle}");
                assert!(r.rotation_defect() < 1e-14);
            }
        }
    }

    #[test]
    fn composition_matches_matrix_products() {
        let a = UnitQuaternion::from_axis_angle(Vec3::new(1.0, 2.0, 3.0), 0.7);
        let b = UnitQuaternion::from_axis_angle(Vec3::new(-1.0, 0.5, 0.0), -1.3);
        let ab = a.then(b).to_rotation();
        assert!(ab.max_abs_diff(&a.to_rotation().mul(&b.to_rotation())) < 1e-14);
    }

    #[test]
    fn refuses_what_is_not_an_orientation_and_normalises_rounding() {
        assert_eq!(
            UnitQuaternion::new(f64::NAN, 0.0, 0.0, 0.0),
            Err(QuaternionError::NonFinite)
        );
        assert!(matches!(
            UnitQuaternion::new(2.0, 0.0, 0.0, 0.0),
            Err(QuaternionError::NotUnit { .. })
        ));
        assert!(UnitQuaternion::new(0.0, 0.0, 0.0, 0.0).is_err());
        let q = UnitQuaternion::new(1.000_001, 0.0, 0.0, 0.0).unwrap();
        assert_eq!(q.to_array(), [1.0, 0.0, 0.0, 0.0]);
    }
}
