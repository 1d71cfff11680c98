//! The combined 5-DoF device: VARONE mounted on NURSE's end-effector F.
//!
//! NURSE moves F in the table plane (z = 0 in NURSE's frame) without turning VARONE's base:
//! this project takes the mount to keep its orientation, with theta1 fixed relative to NURSE's
//! axes, as `docs/device.md` describes it. (A mount bolted to the pantograph link CF would
//! instead turn with that link's heading.) The handgrip pose in NURSE's frame is therefore
//! `Trans(F_x, F_y, 0) 0T4`.

use nalgebra::{Matrix3x5, Vector5};

use super::dh::{Transform, Vec3};
use super::geometry::{VaroneGeometry, WristAngles};
use crate::error::Unreachable;
use crate::geometry::Geometry;
use crate::joints::JointAngles;

/// The combined chain's Jacobian at one posture: the handgrip origin's velocity and angular
/// velocity in NURSE's frame from the two motor rates and the three wrist rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CombinedJacobian {
    /// Linear velocity per rate, mm/rad: columns theta1 (M1), theta2 (M2), then the wrist's
    /// theta2, theta3, theta4.
    pub linear: Matrix3x5<f64>,
    /// Angular velocity per rate: zero for the two motors (F only translates).
    pub angular: Matrix3x5<f64>,
}

impl CombinedJacobian {
    /// The handgrip's velocity (mm/s) and angular velocity (rad/s) for rates
    /// `[motor1, motor2, wrist2, wrist3, wrist4]`, rad/s.
    #[must_use]
    pub fn velocity(&self, rates_rad_s: [f64; 5]) -> (Vec3, Vec3) {
        let rates = Vector5::from(rates_rad_s);
        (self.linear * rates, self.angular * rates)
    }
}

impl VaroneGeometry {
    /// VARONE's base frame in NURSE's frame for motor angles `motors`: a translation to F.
    ///
    /// # Errors
    /// The [`Unreachable`] limit the motor angles break.
    pub fn base_on_nurse(
        &self,
        nurse: &Geometry,
        motors: JointAngles,
    ) -> Result<Transform, Unreachable> {
        let f = nurse.forward_f(motors)?;
        Ok(Transform::translation(f.x_mm, f.y_mm, 0.0))
    }

    /// The handgrip pose in NURSE's frame for the two motor angles and the three wrist angles.
    ///
    /// # Errors
    /// The [`Unreachable`] limit the motor angles break, or [`Unreachable::NonFinite`] for a
    /// non-finite wrist angle.
    pub fn forward_on_nurse(
        &self,
        nurse: &Geometry,
        motors: JointAngles,
        wrist: WristAngles,
    ) -> Result<Transform, Unreachable> {
        if !wrist.is_finite() {
            return Err(Unreachable::NonFinite);
        }
        Ok(self.base_on_nurse(nurse, motors)? * self.forward(wrist))
    }

    /// The combined 6x5 Jacobian in NURSE's frame. Translating the base changes neither the
    /// wrist's columns (they are vectors) nor its axes, so the wrist part is
    /// [`VaroneGeometry::jacobian`] unchanged and the motor part is NURSE's planar Jacobian
    /// with a zero z row.
    ///
    /// # Errors
    /// The [`Unreachable`] limit the motor angles break.
    pub fn jacobian_on_nurse(
        &self,
        nurse: &Geometry,
        motors: JointAngles,
        wrist: WristAngles,
    ) -> Result<CombinedJacobian, Unreachable> {
        nurse.forward_f(motors)?;
        let wrist = self.jacobian(wrist);
        let mut jac = CombinedJacobian {
            linear: Matrix3x5::zeros(),
            angular: Matrix3x5::zeros(),
        };
        jac.linear
            .fixed_view_mut::<2, 2>(0, 0)
            .copy_from(&nurse.jacobian(motors).m);
        jac.linear
            .fixed_columns_mut::<3>(2)
            .copy_from(&wrist.linear);
        jac.angular
            .fixed_columns_mut::<3>(2)
            .copy_from(&wrist.angular);
        Ok(jac)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::point::Point;

    #[test]
    fn the_handgrip_rides_on_f() {
        let nurse = Geometry::prototype();
        let wrist = VaroneGeometry::PROTOTYPE;
        let motors = nurse.inverse(Point::new(0.0, 424.0)).unwrap();
        let q = WristAngles::from_degrees(10.0, 20.0, -30.0);
        let on = wrist.forward_on_nurse(&nurse, motors, q).unwrap();
        let alone = wrist.forward(q);
        let shift = on.translation.vector - alone.translation.vector;
        assert!((shift - Vec3::new(0.0, 424.0, 0.0)).amax() < 1e-9);
        assert_eq!(on.rotation, alone.rotation);
    }

    #[test]
    fn refuses_what_nurse_refuses() {
        let nurse = Geometry::prototype();
        let wrist = VaroneGeometry::PROTOTYPE;
        let q = WristAngles::default();
        assert!(matches!(
            wrist.forward_on_nurse(&nurse, JointAngles::from_degrees(40.0, 120.0), q),
            Err(Unreachable::AssemblyMode { .. })
        ));
        let motors = JointAngles::from_degrees(120.0, 40.0);
        assert_eq!(
            wrist.forward_on_nurse(&nurse, motors, WristAngles::new(f64::NAN, 0.0, 0.0)),
            Err(Unreachable::NonFinite)
        );
    }

    #[test]
    fn combined_jacobian_matches_finite_differences() {
        let nurse = Geometry::prototype();
        let wrist = VaroneGeometry::PROTOTYPE;
        let motors = JointAngles::from_degrees(120.0, 40.0);
        let q = WristAngles::new(0.3, -0.5, 0.8);
        let jac = wrist.jacobian_on_nurse(&nurse, motors, q).unwrap();
        let h = 1e-6;
        let pos = |m: JointAngles, w: WristAngles| {
            wrist
                .forward_on_nurse(&nurse, m, w)
                .unwrap()
                .translation
                .vector
        };
        let bump = |k: usize, s: f64| {
            let mut m = motors.to_array();
            let mut w = q.to_array();
            if k < 2 {
                m[k] += s;
            } else {
                w[k - 2] += s;
            }
            (JointAngles::new(m[0], m[1]), WristAngles::from_array(w))
        };
        for k in 0..5 {
            let (mp, wp) = bump(k, h);
            let (mm, wm) = bump(k, -h);
            let fd = (pos(mp, wp) - pos(mm, wm)) * (1.0 / (2.0 * h));
            let err = (fd - jac.linear.column(k)).amax();
            assert!(
                err <= 1e-6 * jac.linear.column(k).amax().max(1.0),
                "column {k}: {err}"
            );
            let mut unit = [0.0; 5];
            unit[k] = 1.0;
            let (v, w) = jac.velocity(unit);
            assert_eq!(v, jac.linear.column(k).into_owned());
            assert_eq!(w, jac.angular.column(k).into_owned());
        }
        // The motors only translate F in the table plane.
        assert_eq!(jac.angular.fixed_columns::<2>(0).amax(), 0.0);
        assert_eq!(jac.linear.fixed_view::<1, 2>(2, 0).amax(), 0.0);
    }
}
