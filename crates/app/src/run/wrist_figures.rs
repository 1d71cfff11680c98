//! VARONE's motion figures of a 5-DoF session, from the IMU's samples alike for the simulated
//! wrist and the real handgrip: the assessment of the stream (`nurse_controller::varone::assess`
//! with the live stream's tuning, [`crate::handgrip::LIVE_PARAMS`]) against the prescribed
//! motion, the range of motion of each joint, and the smoothness of the exercised joint.

use nurse_controller::analysis::{SparcParams, sparc};
use nurse_controller::varone::{Assessment, ImuSample, PrescribedMotion, assess};
use nurse_kinematics::varone::VaroneGeometry;

/// How the wrist moved over the exercise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristMotion {
    /// RMS of the exercised joint's filtered anatomical angle against the prescription, deg.
    pub rms_error_deg: f64,
    /// Max minus min of each filtered anatomical angle, `[pronosupination, deviation,
    /// flexion]`, deg.
    pub range_of_motion_deg: [f64; 3],
    /// SPARC of the exercised joint's angular speed (closer to 0 is smoother).
    pub sparc: f64,
}

impl WristMotion {
    /// The figures of no assessable motion (too few samples, a motionless handgrip).
    pub const NONE: WristMotion = WristMotion {
        rms_error_deg: f64::NAN,
        range_of_motion_deg: [f64::NAN; 3],
        sparc: f64::NAN,
    };

    /// The figures of `samples` (in time order, on any clock) against `motion`, on the
    /// prototype's wrist; [`WristMotion::NONE`] for a stream the assessment refuses.
    #[must_use]
    pub fn of(samples: &[ImuSample], motion: &PrescribedMotion) -> Self {
        assess(
            &VaroneGeometry::PROTOTYPE,
            samples,
            motion,
            &crate::handgrip::LIVE_PARAMS,
        )
        .map_or(Self::NONE, |a| Self::of_assessment(&a))
    }

    fn of_assessment(a: &Assessment) -> Self {
        let j = a.motion.joint.index();
        // |d angle / dt| between consecutive samples, rad/s: a gap in the stream is one
        // longer step, not a jump.
        let speed: Vec<f64> = a
            .filtered
            .windows(2)
            .zip(a.t_s.windows(2))
            .map(|(q, t)| {
                let d = q[1].to_array()[j] - q[0].to_array()[j];
                (d / (t[1] - t[0])).abs()
            })
            .collect();
        WristMotion {
            rms_error_deg: a.tracking.rms_error_deg,
            range_of_motion_deg: a.range.map(|r| (r.max_rad - r.min_rad).to_degrees()),
            sparc: sparc(&speed, a.rate_hz, &SparcParams::STANDARD).map_or(f64::NAN, |s| s.value),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nurse_controller::varone::WristJoint;
    use nurse_kinematics::varone::{AnatomicalAngles, Vec3, quaternion};

    /// 100 Hz samples of a wrist whose flexion is `flexion_deg(t)`, pronosupination 5 deg.
    fn stream(seconds: f64, flexion_deg: impl Fn(f64) -> f64) -> Vec<ImuSample> {
        let g = VaroneGeometry::PROTOTYPE;
        (0..=(seconds * 100.0) as usize)
            .map(|i| {
                let t_s = i as f64 / 100.0;
                let a =
                    AnatomicalAngles::new(5f64.to_radians(), 0.0, flexion_deg(t_s).to_radians());
                ImuSample {
                    t_s: 3.0 + t_s,
                    orientation: quaternion::from_rotation(&g.forward(a.to_dh()).rotation),
                    rate_rad_s: Vec3::new(0.0, 0.0, 0.1),
                }
            })
            .collect()
    }

    #[test]
    fn a_wrist_that_follows_the_prescription_has_its_range_and_the_sparc_of_its_strokes() {
        let motion = PrescribedMotion::paper(WristJoint::Flexion);
        let f = WristMotion::of(&stream(periods(3), |t| motion.angle_deg(t)), &motion);
        assert!(f.rms_error_deg < 0.5, "{f:?}");
        // 30 cos(2 t): 60 deg from trough to crest on flexion, none on the others.
        assert!((f.range_of_motion_deg[2] - 60.0).abs() < 0.5, "{f:?}");
        assert!(
            f.range_of_motion_deg[0] < 0.1 && f.range_of_motion_deg[1] < 0.1,
            "{f:?}"
        );
        // Three periods are six strokes, each a smooth bell of speed: longer than one bell's
        // -1.41, far shorter than a tremor's (below).
        assert!(f.sparc < -1.41 && f.sparc > -4.0, "{f:?}");
    }

    #[test]
    fn a_tremor_on_the_motion_makes_it_less_smooth_and_further_from_the_prescription() {
        let motion = PrescribedMotion::paper(WristJoint::Flexion);
        let smooth = WristMotion::of(&stream(periods(3), |t| motion.angle_deg(t)), &motion);
        let shaky = WristMotion::of(
            &stream(periods(3), |t| {
                motion.angle_deg(t) + 3.0 * (2.0 * std::f64::consts::PI * 3.0 * t).sin()
            }),
            &motion,
        );
        assert!(shaky.sparc < smooth.sparc - 0.5, "{smooth:?} {shaky:?}");
        assert!(shaky.rms_error_deg > 1.5, "{shaky:?}");
    }

    #[test]
    fn too_few_samples_give_no_figures() {
        let motion = PrescribedMotion::paper(WristJoint::Flexion);
        let f = WristMotion::of(&stream(0.05, |t| motion.angle_deg(t)), &motion);
        assert!(f.rms_error_deg.is_nan() && f.sparc.is_nan(), "{f:?}");
    }

    /// `n` periods of the paper's 2 rad/s motion, s.
    fn periods(n: u32) -> f64 {
        f64::from(n) * std::f64::consts::PI
    }
}
