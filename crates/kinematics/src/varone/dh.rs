//! The Denavit-Hartenberg link transform, and the names the wrist's chain gives nalgebra's
//! fixed-size types (f64, no allocation; positions in millimetres).
//!
//! Convention: standard (distal) Denavit-Hartenberg,
//! `A_i = Rot_z(theta_i) Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i)`, so that
//!
//! ```text
//!       | cos t  -sin t cos al   sin t sin al   a cos t |
//! A_i = | sin t   cos t cos al  -cos t sin al   a sin t |
//!       |   0        sin al         cos al         d    |
//!       |   0          0              0            1    |
//! ```
//!
//! Joint i turns about z_{i-1}; frame i sits at the far end of link i. Frames chain with `*`:
//! `0T2 = 0T1 * 1T2`.

use nalgebra::{Dim, Matrix, Matrix3, RawStorage, Rotation3, Translation3, Vector3};

use crate::math::{cos, sin};

/// A 3-vector: a position (mm), a direction, or an angular velocity, by context.
pub type Vec3 = Vector3<f64>;

/// A 3x3 matrix: an inertia tensor, a block of a Jacobian, or a rotation matrix that has not
/// been checked yet.
pub type Mat3 = Matrix3<f64>;

/// A rotation matrix; its columns are the moving frame's axes in the fixed frame (the paper's
/// U, V, W of equation (2)).
pub type Rotation = Rotation3<f64>;

/// A rigid transform `p -> R p + t`, kept as its rotation matrix and its translation (mm):
/// the homogeneous `[[R, t], [0, 1]]` that `to_homogeneous` writes out. `a * b` is first `b`,
/// then `a`; `inverse` is `[[R^T, -R^T t], [0, 1]]`.
pub type Transform = nalgebra::IsometryMatrix3<f64>;

/// How far `m` is from a proper rotation: the largest entry of `m^T m - I`, or infinity if
/// the determinant is not positive (a reflection or a degenerate matrix).
#[must_use]
pub fn rotation_defect(m: &Mat3) -> f64 {
    let det = m.determinant();
    if det.is_nan() || det <= 0.0 {
        return f64::INFINITY;
    }
    (m.tr_mul(m) - Mat3::identity()).amax()
}

/// Whether every entry of a vector or matrix is a finite number (nalgebra has no such test).
#[must_use]
pub fn all_finite<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// Whether every entry of the transform (rotation and translation) is a finite number.
#[must_use]
pub fn is_finite(t: &Transform) -> bool {
    all_finite(t.rotation.matrix()) && all_finite(&t.translation.vector)
}

/// One row of a Denavit-Hartenberg table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// Twist about x_i, rad.
    pub alpha_rad: f64,
    /// Length along x_i, mm.
    pub a_mm: f64,
    /// Offset along z_{i-1}, mm.
    pub d_mm: f64,
    /// Joint angle about z_{i-1}, rad.
    pub theta_rad: f64,
}

impl DhRow {
    /// `Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)`: frame i in frame i-1.
    #[must_use]
    pub fn transform(&self) -> Transform {
        let (st, ct) = (sin(self.theta_rad), cos(self.theta_rad));
        let (sa, ca) = (sin(self.alpha_rad), cos(self.alpha_rad));
        Transform::from_parts(
            Translation3::new(self.a_mm * ct, self.a_mm * st, self.d_mm),
            Rotation::from_matrix_unchecked(Mat3::new(
                ct,
                -st * ca,
                st * sa,
                st,
                ct * ca,
                -ct * sa,
                0.0,
                sa,
                ca,
            )),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::FRAC_PI_2;

    /// Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha) built from its four factors must equal
    /// the closed-form matrix.
    #[test]
    fn dh_row_is_the_product_of_its_four_factors() {
        let row = DhRow {
            alpha_rad: 0.7,
            a_mm: 30.0,
            d_mm: -12.0,
            theta_rad: -1.1,
        };
        let turn = |axis, angle| {
            Transform::from_parts(
                Translation3::identity(),
                Rotation::from_axis_angle(&axis, angle),
            )
        };
        let product = turn(Vec3::z_axis(), row.theta_rad)
            * Transform::translation(0.0, 0.0, row.d_mm)
            * Transform::translation(row.a_mm, 0.0, 0.0)
            * turn(Vec3::x_axis(), row.alpha_rad);
        let t = row.transform();
        assert!((t.rotation.matrix() - product.rotation.matrix()).amax() < 1e-15);
        assert!((t.translation.vector - product.translation.vector).amax() < 1e-13);
        assert!((t.to_homogeneous() - product.to_homogeneous()).amax() < 1e-13);
    }

    #[test]
    fn a_quarter_twist_maps_z_to_minus_y() {
        // Rot_x(+pi/2) sends y to z and z to -y: the columns for y_i and z_i read (0, 0, 1)
        // and (0, -1, 0).
        let t = DhRow {
            alpha_rad: FRAC_PI_2,
            a_mm: 0.0,
            d_mm: 0.0,
            theta_rad: 0.0,
        }
        .transform();
        let r = t.rotation.matrix();
        assert!((r.column(2) - Vec3::new(0.0, -1.0, 0.0)).amax() < 1e-15);
        assert!((r.column(1) - Vec3::new(0.0, 0.0, 1.0)).amax() < 1e-15);
    }

    #[test]
    fn inverse_undoes_a_transform() {
        let t = DhRow {
            alpha_rad: -0.4,
            a_mm: 50.0,
            d_mm: 80.0,
            theta_rad: 2.0,
        }
        .transform();
        let id = t * t.inverse();
        assert!((id.rotation.matrix() - Mat3::identity()).amax() < 1e-15);
        assert!(id.translation.vector.amax() < 1e-13);
        assert!(rotation_defect(t.rotation.matrix()) < 1e-15);
        let p = Vec3::new(1.0, -2.0, 3.0);
        let back = t.inverse().transform_point(&t.transform_point(&p.into()));
        assert!((back.coords - p).amax() < 1e-13);
    }

    #[test]
    fn a_reflection_is_not_a_rotation() {
        let m = Mat3::from_diagonal(&Vec3::new(1.0, 1.0, -1.0));
        assert_eq!(rotation_defect(&m), f64::INFINITY);
        assert_eq!(rotation_defect(&Mat3::identity()), 0.0);
        assert_eq!(rotation_defect(&Mat3::zeros()), f64::INFINITY);
    }

    #[test]
    fn a_non_finite_entry_is_seen_in_either_block() {
        let mut t = Transform::identity();
        assert!(is_finite(&t));
        t.translation.vector.z = f64::NAN;
        assert!(!is_finite(&t));
        let mut m = Mat3::identity();
        m[(1, 2)] = f64::INFINITY;
        let r = Transform::from_parts(Translation3::identity(), Rotation::from_matrix_unchecked(m));
        assert!(!is_finite(&r));
    }
}
