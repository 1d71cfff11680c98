//! Velocity and force mapping between the motors and the end-effector.
//!
//! F = A + k (E - A) and E = H (cos theta1 + cos theta2, sin theta1 + sin theta2), so column i
//! of dF/dtheta is k H (-sin theta_i, cos theta_i): each motor moves F along the normal of its
//! own proximal link. det J = (k H)^2 sin(theta2 - theta1), which is why the transmission index
//! is |det J| / (k H)^2.

use nalgebra::{Matrix2, Vector2};

use crate::error::Singular;
use crate::geometry::Geometry;
use crate::joints::JointAngles;
use crate::point::Point;

/// Below this transmission index the Jacobian counts as singular: its inverse would turn a
/// millimetre per second at F into more than 10^9 times the square pose's motor speed.
pub const SINGULAR_TI: f64 = 1e-9;

/// dF/dtheta at one pose, mm/rad: rows (x, y), columns (theta1, theta2); `m[(row, column)]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jacobian {
    /// The matrix, mm/rad.
    pub m: Matrix2<f64>,
    /// (k H)^2, the largest |det| any pose can have; kept to normalise the determinant.
    det_scale: f64,
}

impl Jacobian {
    /// Determinant, mm^2/rad^2.
    #[must_use]
    pub fn det(&self) -> f64 {
        self.m.determinant()
    }

    /// Transmission index of this pose, |det| normalised to 1 at the square five-bar.
    #[must_use]
    pub fn transmission_index(&self) -> f64 {
        libm::fabs(self.det()) / self.det_scale
    }

    /// End-effector velocity (mm/s) for motor rates `[theta1, theta2]` (rad/s).
    #[must_use]
    pub fn apply(&self, rates_rad_s: [f64; 2]) -> Point {
        (self.m * Vector2::from(rates_rad_s)).into()
    }

    /// dtheta/dF, rad/mm: the inverse matrix.
    ///
    /// # Errors
    /// [`Singular`] when the transmission index is below [`SINGULAR_TI`].
    pub fn inverse(&self) -> Result<Matrix2<f64>, Singular> {
        let ti = self.transmission_index();
        if ti.is_nan() || ti < SINGULAR_TI {
            return Err(Singular { ti });
        }
        // The adjugate times one reciprocal of the determinant: nalgebra's `try_inverse` divides
        // each of the four entries instead, a tenth slower on the set-point path.
        let m = &self.m;
        Ok(Matrix2::new(m[(1, 1)], -m[(0, 1)], -m[(1, 0)], m[(0, 0)]) * (1.0 / self.det()))
    }

    /// Motor rates (rad/s) that move F at `velocity_mm_s`.
    ///
    /// # Errors
    /// [`Singular`] at a singular pose.
    pub fn joint_rates(&self, velocity_mm_s: Point) -> Result<[f64; 2], Singular> {
        Ok((self.inverse()? * Vector2::from(velocity_mm_s)).into())
    }

    /// Motor torques (N mm) that balance a force `force_n` (N) applied at F: tau = J^T f.
    #[must_use]
    pub fn torques_for_force(&self, force_n: Point) -> [f64; 2] {
        self.m.tr_mul(&Vector2::from(force_n)).into()
    }

    /// The force at F (N) that motor torques `torques_nmm` (N mm) produce: f = J^-T tau.
    ///
    /// # Errors
    /// [`Singular`] at a singular pose.
    pub fn force_for_torques(&self, torques_nmm: [f64; 2]) -> Result<Point, Singular> {
        Ok(self.inverse()?.tr_mul(&Vector2::from(torques_nmm)).into())
    }

    /// What the drives can push at F when each motor may give at most `torque_limits_nmm`
    /// (N mm) in either direction.
    ///
    /// The forces they can hold form a parallelogram, |(J^T f)_k| <= tau_k: motor k's limit
    /// is the pair of lines at tau_k / |column k| from the origin (each column has length
    /// k H, so the force every direction gets is the same over the whole workspace), and its
    /// corners, J^-T (+-tau_1, +-tau_2), are the most the two motors give together, in the
    /// best direction. At a singular pose the corners are at infinity (the linkage holds a
    /// force along its singular direction by itself); they are reported as such.
    #[must_use]
    pub fn force_capacity(&self, torque_limits_nmm: [f64; 2]) -> ForceCapacity {
        let columns = [self.m.column(0).norm(), self.m.column(1).norm()];
        let every_direction_n =
            (torque_limits_nmm[0] / columns[0]).min(torque_limits_nmm[1] / columns[1]);
        let [t1, t2] = torque_limits_nmm;
        let best_direction_n = [[t1, t2], [t1, -t2]]
            .into_iter()
            .map(|corner| {
                self.force_for_torques(corner)
                    .map_or(f64::INFINITY, |f| f.norm())
            })
            .fold(0.0, f64::max);
        ForceCapacity {
            every_direction_n,
            best_direction_n,
        }
    }
}

/// The force at F the drives can give at one pose ([`Jacobian::force_capacity`]), N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceCapacity {
    /// The largest force they give in every direction: the inscribed circle of the
    /// parallelogram of holdable forces.
    pub every_direction_n: f64,
    /// The largest they give in the best direction: its farthest corner (infinite at a
    /// singular pose).
    pub best_direction_n: f64,
}

impl Geometry {
    /// The Jacobian dF/dtheta at motor angles `q`. It is defined for any angles; whether the
    /// pose is reachable is [`Geometry::forward`]'s question.
    #[must_use]
    pub fn jacobian(&self, q: JointAngles) -> Jacobian {
        let kh = self.amplification() * self.h_mm();
        let (s1, c1) = (
            crate::math::sin(q.theta1_rad),
            crate::math::cos(q.theta1_rad),
        );
        let (s2, c2) = (
            crate::math::sin(q.theta2_rad),
            crate::math::cos(q.theta2_rad),
        );
        Jacobian {
            m: Matrix2::new(-kh * s1, -kh * s2, kh * c1, kh * c2),
            det_scale: kh * kh,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central difference of forward kinematics: an independent reference for J.
    fn numeric_jacobian(g: &Geometry, q: JointAngles) -> Matrix2<f64> {
        let h = 1e-6;
        let f = |d1: f64, d2: f64| {
            g.forward_f(JointAngles::new(q.theta1_rad + d1, q.theta2_rad + d2))
                .unwrap()
        };
        let c1 = (f(h, 0.0) - f(-h, 0.0)) * (0.5 / h);
        let c2 = (f(0.0, h) - f(0.0, -h)) * (0.5 / h);
        Matrix2::from_columns(&[c1.into(), c2.into()])
    }

    #[test]
    fn matches_finite_differences_of_forward_kinematics() {
        let g = Geometry::prototype();
        for (t1, t2) in [(120.0, 40.0), (100.0, 70.0), (150.0, 30.0), (95.0, 10.0)] {
            let q = JointAngles::from_degrees(t1, t2);
            let (j, n) = (g.jacobian(q).m, numeric_jacobian(&g, q));
            assert!((j - n).amax() < 1e-5, "{t1},{t2}: {j} vs {n}");
        }
    }

    #[test]
    fn velocity_and_force_maps_invert_each_other() {
        let g = Geometry::prototype();
        let j = g.jacobian(JointAngles::from_degrees(130.0, 50.0));
        let v = Point::new(35.0, -12.0);
        let back = j.apply(j.joint_rates(v).unwrap());
        assert!(back.distance(v) < 1e-9);
        let inverse = j.inverse().unwrap();
        assert!((inverse - j.m.try_inverse().unwrap()).amax() < 1e-15 * inverse.amax());
        assert!((inverse * j.m - Matrix2::identity()).amax() < 1e-12);
        let force = Point::new(3.0, 7.0);
        let again = j.force_for_torques(j.torques_for_force(force)).unwrap();
        assert!(again.distance(force) < 1e-9);
    }

    #[test]
    fn virtual_work_balances() {
        // tau . w = f . v for any motion: power is the same on both sides of the linkage.
        let g = Geometry::prototype();
        let j = g.jacobian(JointAngles::from_degrees(110.0, 35.0));
        let (w, force) = ([0.3, -0.7], Point::new(-4.0, 9.0));
        let v = j.apply(w);
        let tau = j.torques_for_force(force);
        let lhs = tau[0] * w[0] + tau[1] * w[1];
        let rhs = force.x_mm * v.x_mm + force.y_mm * v.y_mm;
        assert!((lhs - rhs).abs() < 1e-9 * rhs.abs().max(1.0));
    }

    /// Hand-computed at the home pose (the square five-bar): the columns are k H = 720 mm long
    /// and at right angles, so the nominal 1657 N mm per motor gives 1657 / 720 = 2.301 N in
    /// every direction, and sqrt(2) times that (3.254 N) along a diagonal, where both motors
    /// share the load.
    #[test]
    fn force_capacity_at_home_is_the_square_of_two_motors() {
        let g = Geometry::prototype();
        let j = g.jacobian(JointAngles::from_degrees(135.0, 45.0));
        let cap = j.force_capacity([1657.0, 1657.0]);
        assert!(
            (cap.every_direction_n - 1657.0 / 720.0).abs() < 1e-9,
            "{cap:?}"
        );
        assert!(
            (cap.best_direction_n - 1657.0 / 720.0 * core::f64::consts::SQRT_2).abs() < 1e-9,
            "{cap:?}"
        );
        // Any force inside the circle needs at most the limit on each motor.
        for k in 0..36 {
            let a = f64::from(k) * core::f64::consts::TAU / 36.0;
            let f = Point::new(libm::cos(a), libm::sin(a)) * cap.every_direction_n;
            let tau = j.torques_for_force(f);
            assert!(tau.iter().all(|t| t.abs() <= 1657.0 + 1e-9), "{tau:?}");
        }
    }

    /// Away from the square the parallelogram stretches: the every-direction force stays k H's,
    /// the best direction grows as 1 / cos of half the angle between the links' normals.
    #[test]
    fn force_capacity_stretches_towards_a_singularity() {
        let g = Geometry::prototype();
        let j = g.jacobian(JointAngles::from_degrees(120.0, 60.0));
        let cap = j.force_capacity([1000.0, 1000.0]);
        assert!((cap.every_direction_n - 1000.0 / 720.0).abs() < 1e-9);
        // Columns 60 degrees apart: the corners lie at (1000 / 720) / cos(30 deg) and
        // (1000 / 720) / sin(30 deg).
        let expected = 1000.0 / 720.0 / libm::sin(30f64.to_radians());
        assert!((cap.best_direction_n - expected).abs() < 1e-9, "{cap:?}");
        let singular = g.jacobian(JointAngles::from_degrees(90.0, 90.0));
        assert!(
            singular
                .force_capacity([1000.0, 1000.0])
                .best_direction_n
                .is_infinite()
        );
    }

    #[test]
    fn stretched_pose_is_singular() {
        let g = Geometry::prototype();
        let j = g.jacobian(JointAngles::from_degrees(90.0, 90.0));
        assert!(j.inverse().is_err());
        assert!(j.joint_rates(Point::new(1.0, 0.0)).is_err());
    }
}
