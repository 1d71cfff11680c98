//! The geometric Jacobian of the paper's equation (9): joint rates -> the handgrip's linear and
//! angular velocity, and its transpose, handgrip force and moment -> joint torques.
//!
//! Column i (a revolute joint turning about z_{i-1} through the origin o_{i-1}) is
//! `[z_{i-1} x (p - o_{i-1}); z_{i-1}]`, everything in VARONE's base frame 0. The paper's
//! `^{i-1}P_n` is read as the vector from o_{i-1} to the reference point p. Equation (9) runs
//! over all four rows of table 2; theta1 is the mount's constant, so its column never carries
//! a rate and is left out: the Jacobian here is 6x3, columns theta2, theta3, theta4.

use super::dh::{Mat3, Transform, Vec3};
use super::geometry::{VaroneGeometry, WristAngles};

/// The 6x3 geometric Jacobian at one posture as its two 3x3 blocks, columns (theta2, theta3,
/// theta4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristJacobian {
    /// Linear velocity of the reference point per joint rate, mm/rad (J_v).
    pub linear: Mat3,
    /// Angular velocity per joint rate (J_w; its columns are the joint axes, unit vectors).
    pub angular: Mat3,
}

impl WristJacobian {
    /// The reference point's velocity (mm/s) and the handgrip's angular velocity (rad/s) for
    /// joint rates `[theta2', theta3', theta4']` in rad/s.
    #[must_use]
    pub fn velocity(&self, rates_rad_s: [f64; 3]) -> (Vec3, Vec3) {
        let rates = Vec3::from(rates_rad_s);
        (self.linear * rates, self.angular * rates)
    }

    /// Joint torques (N mm) that balance a force (N) and a moment (N mm) applied at the
    /// reference point: `J^T (f, m)`. VARONE's joints are passive, so these are the torques its
    /// magnetic brakes must hold, or what the hand feels through them.
    #[must_use]
    pub fn torques_nmm(&self, force_n: Vec3, moment_nmm: Vec3) -> [f64; 3] {
        (self.linear.tr_mul(&force_n) + self.angular.tr_mul(&moment_nmm)).into()
    }
}

/// The Jacobian columns for joints theta2..theta4 of a point `p_mm` (frame 0) carried by link
/// `link` (1 to 4: joints up to `link` move it, later ones do not; their columns are zero).
pub(crate) fn point_jacobian(frames: &[Transform; 5], link: usize, p_mm: Vec3) -> WristJacobian {
    let mut jac = WristJacobian {
        linear: Mat3::zeros(),
        angular: Mat3::zeros(),
    };
    // Joint j = 2, 3, 4 turns about z_{j-1}, the z axis of frames[j - 1].
    for (col, j) in (2..=4).enumerate() {
        if j > link {
            break;
        }
        let axis: Vec3 = frames[j - 1].rotation.matrix().column(2).into_owned();
        let origin = frames[j - 1].translation.vector;
        jac.linear.set_column(col, &axis.cross(&(p_mm - origin)));
        jac.angular.set_column(col, &axis);
    }
    jac
}

impl VaroneGeometry {
    /// The geometric Jacobian of the handgrip frame's origin at `angles`.
    #[must_use]
    pub fn jacobian(&self, angles: WristAngles) -> WristJacobian {
        let frames = self.frames(angles);
        point_jacobian(&frames, 4, frames[4].translation.vector)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_axes_are_unit_and_theta3_is_perpendicular_to_its_neighbours() {
        let g = VaroneGeometry::PROTOTYPE;
        let j = g.jacobian(WristAngles::new(0.3, 0.7, -1.0));
        for axis in j.angular.column_iter() {
            assert!((axis.norm() - 1.0).abs() < 1e-14);
        }
        // Gimbal: each DH twist is a quarter turn, so consecutive axes are perpendicular.
        let a = j.angular;
        assert!(a.column(0).dot(&a.column(1)).abs() < 1e-14);
        assert!(a.column(1).dot(&a.column(2)).abs() < 1e-14);
    }

    #[test]
    fn a_point_on_an_earlier_link_ignores_the_later_joints() {
        let g = VaroneGeometry::PROTOTYPE;
        let frames = g.frames(WristAngles::new(0.3, 0.7, -1.0));
        let p = frames[2].translation.vector + Vec3::new(5.0, -3.0, 2.0);
        let j = point_jacobian(&frames, 2, p);
        assert_eq!(j.linear.fixed_columns::<2>(1).amax(), 0.0);
        assert_eq!(j.angular.fixed_columns::<2>(1).amax(), 0.0);
        assert!(j.linear.column(0).norm() > 1.0);
    }

    #[test]
    fn at_gimbal_lock_the_first_and_last_axes_coincide() {
        let g = VaroneGeometry::PROTOTYPE;
        let j = g.jacobian(WristAngles::new(0.5, 0.0, 0.2));
        assert!(j.angular.column(0).cross(&j.angular.column(2)).norm() < 1e-14);
    }

    #[test]
    fn torques_are_the_transpose_of_the_velocity_map() {
        // Power balance: f . v + m . w = tau . q' for any rates.
        let g = VaroneGeometry::PROTOTYPE;
        let j = g.jacobian(WristAngles::new(-0.2, 0.4, 0.9));
        let (f, m) = (Vec3::new(1.0, -2.0, 0.5), Vec3::new(30.0, 10.0, -20.0));
        let rates = [0.3, -1.1, 0.7];
        let (v, w) = j.velocity(rates);
        let tau = j.torques_nmm(f, m);
        let power = tau[0] * rates[0] + tau[1] * rates[1] + tau[2] * rates[2];
        assert!((power - (f.dot(&v) + m.dot(&w))).abs() < 1e-11);
    }
}
