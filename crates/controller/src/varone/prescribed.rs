//! The prescribed wrist motion of the VARONE paper's equation (23), `p = 30 cos(2 f)`.
//!
//! The paper gives no unit for p or f. This project reads p in degrees (its plots and its
//! measured range, +36.8 / -32.3 deg, are degrees about a 30 deg amplitude) and f as time in
//! seconds, so the exercise is a cosine of 30 deg amplitude at 2 rad/s: a period of pi s
//! (about 3.14 s) and a peak rate of 60 deg/s, a comfortable wrist tempo. One joint follows
//! it about its anatomical zero (the neutral posture, `nurse_kinematics::varone::anatomical`);
//! the other two hold a rest posture, neutral by default.

use super::error::VaroneError;
use super::joint::WristJoint;
use nurse_kinematics::varone::AnatomicalAngles;

/// `theta_joint(t) = amplitude cos(rate t)` for one joint, the others at `rest`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrescribedMotion {
    /// The joint that follows the cosine.
    pub joint: WristJoint,
    /// Amplitude, deg (the paper's 30).
    pub amplitude_deg: f64,
    /// Angular rate of the cosine, rad/s (the paper's 2).
    pub rate_rad_s: f64,
    /// Posture of the other two joints, anatomical (the exercised joint's entry is ignored).
    pub rest: AnatomicalAngles,
}

impl PrescribedMotion {
    /// The paper's motion on `joint`, the other joints at neutral (their three axes
    /// orthogonal, far from the gimbal lock at -90 deg of deviation).
    #[must_use]
    pub fn paper(joint: WristJoint) -> Self {
        Self {
            joint,
            amplitude_deg: 30.0,
            rate_rad_s: 2.0,
            rest: AnatomicalAngles::NEUTRAL,
        }
    }

    /// Checks the numbers.
    ///
    /// # Errors
    /// [`VaroneError::BadParameter`] for a non-finite or negative amplitude, a rate that is
    /// not positive, or a non-finite rest angle.
    pub fn validated(self) -> Result<Self, VaroneError> {
        if !(self.amplitude_deg.is_finite() && self.amplitude_deg >= 0.0) {
            return Err(VaroneError::BadParameter {
                what: "prescribed amplitude (deg)",
                value: self.amplitude_deg,
            });
        }
        if !(self.rate_rad_s.is_finite() && self.rate_rad_s > 0.0) {
            return Err(VaroneError::BadParameter {
                what: "prescribed rate (rad/s)",
                value: self.rate_rad_s,
            });
        }
        if !self.rest.is_finite() {
            return Err(VaroneError::BadParameter {
                what: "rest posture (rad)",
                value: f64::NAN,
            });
        }
        Ok(self)
    }

    /// The exercised joint's prescribed anatomical angle at `t_s`, deg.
    #[must_use]
    pub fn angle_deg(&self, t_s: f64) -> f64 {
        self.amplitude_deg * libm::cos(self.rate_rad_s * t_s)
    }

    /// The whole prescribed posture at `t_s`, anatomical, rad.
    #[must_use]
    pub fn anatomical(&self, t_s: f64) -> AnatomicalAngles {
        let mut q = self.rest.to_array();
        q[self.joint.index()] = self.angle_deg(t_s).to_radians();
        AnatomicalAngles::from_array(q)
    }

    /// The whole prescribed posture at `t_s` as the chain's DH angles, with its rates and
    /// accelerations (rad, rad/s, rad/s^2), in the chain's order: what the simulated wrist's
    /// integrator and the dynamics take. The rates are the anatomical ones (the two sets of
    /// angles differ by a constant).
    #[must_use]
    pub fn posture(&self, t_s: f64) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let mut qd = [0.0; 3];
        let mut qdd = [0.0; 3];
        let i = self.joint.index();
        let a = self.amplitude_deg.to_radians();
        let w = self.rate_rad_s;
        let (s, c) = (libm::sin(w * t_s), libm::cos(w * t_s));
        qd[i] = -a * w * s;
        qdd[i] = -a * w * w * c;
        (self.anatomical(t_s).to_dh().to_array(), qd, qdd)
    }

    /// The period of the cosine, s.
    #[must_use]
    pub fn period_s(&self) -> f64 {
        core::f64::consts::TAU / self.rate_rad_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_motion_in_numbers() {
        let p = PrescribedMotion::paper(WristJoint::Flexion);
        assert_eq!(p.angle_deg(0.0), 30.0);
        assert!((p.period_s() - core::f64::consts::PI).abs() < 1e-15);
        let (q, qd, _) = p.posture(core::f64::consts::FRAC_PI_4);
        assert!(q[2].abs() < 1e-15);
        assert!((qd[2].to_degrees() + 60.0).abs() < 1e-12);
        // The rest posture is neutral: deviation 0 is DH theta3 = 90 deg.
        assert!((q[1].to_degrees() - 90.0).abs() < 1e-12);
        let d = PrescribedMotion::paper(WristJoint::Deviation);
        let (q, _, _) = d.posture(0.0);
        assert!((q[1].to_degrees() - 120.0).abs() < 1e-12);
        assert!((d.anatomical(0.0).deviation_rad.to_degrees() - 30.0).abs() < 1e-12);
        assert!(
            PrescribedMotion {
                rate_rad_s: 0.0,
                ..p
            }
            .validated()
            .is_err()
        );
    }
}
