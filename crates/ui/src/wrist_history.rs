//! A 5-DoF session's VARONE figures as the therapist's summary and charts show them, from the
//! log's `/varone/joints` records (the wrist's anatomical angles and the prescription at
//! 100 Hz): the range of motion of each joint, the exercised joint's RMS against the
//! prescription, and the smoothness (SPARC) of the exercised joint's angular speed.

use nurse_controller::analysis::{SparcParams, sparc};
use nurse_controller::varone::WristJoint;
use serde::Serialize;

use nurse_app::runlog::messages::VaroneJoints;

/// VARONE's figures of one session.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct WristFigures {
    /// The exercised joint.
    pub motion: &'static str,
    /// `/varone/joints` records read.
    pub samples: usize,
    /// Range of motion (largest minus smallest anatomical angle) of
    /// `[pronosupination, deviation, flexion]`, deg.
    pub range_of_motion_deg: [f64; 3],
    /// RMS of the exercised joint's angle against the prescription, deg.
    pub rms_error_deg: f64,
    /// SPARC of the exercised joint's angular speed (nearer 0 is smoother); `None` when the
    /// joint did not move or the records are too few.
    pub sparc: Option<f64>,
}

/// The figures of `records`, the exercised joint being `motion`; `None` for fewer than two
/// records.
#[must_use]
pub fn wrist_figures(records: &[VaroneJoints], motion: WristJoint) -> Option<WristFigures> {
    if records.len() < 2 {
        return None;
    }
    let angles: Vec<[f64; 3]> = records
        .iter()
        .map(|r| [r.pronosupination_deg, r.deviation_deg, r.flexion_deg])
        .collect();
    let range_of_motion_deg = std::array::from_fn(|j| {
        let (lo, hi) = angles
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
                (lo.min(a[j]), hi.max(a[j]))
            });
        hi - lo
    });
    let j = motion.index();
    let squares: f64 = records
        .iter()
        .zip(&angles)
        .map(|(r, a)| (a[j] - r.prescribed_deg).powi(2))
        .sum();
    let rms_error_deg = (squares / records.len() as f64).sqrt();
    let span_s = records[records.len() - 1].t_s - records[0].t_s;
    let rate_hz = (records.len() - 1) as f64 / span_s;
    let speed: Vec<f64> = angles
        .windows(2)
        .map(|w| ((w[1][j] - w[0][j]) * rate_hz).abs())
        .collect();
    let sparc = (rate_hz.is_finite() && rate_hz > 0.0)
        .then(|| sparc(&speed, rate_hz, &SparcParams::STANDARD).ok())
        .flatten()
        .map(|s| s.value);
    Some(WristFigures {
        motion: motion.name(),
        samples: records.len(),
        range_of_motion_deg,
        rms_error_deg,
        sparc,
    })
}

#[cfg(test)]
mod tests {
    use super::wrist_figures;
    use nurse_app::runlog::messages::VaroneJoints;
    use nurse_controller::varone::WristJoint;

    fn record(t_s: f64, flexion_deg: f64, prescribed_deg: f64) -> VaroneJoints {
        VaroneJoints {
            t_s,
            prescribed_deg,
            pronosupination_deg: 1.0,
            deviation_deg: -2.0 + t_s,
            flexion_deg,
            resistance_nmm: Some([0.0; 3]),
            hand_nmm: Some([0.0; 3]),
        }
    }

    #[test]
    fn a_cosine_followed_two_degrees_low_has_its_range_and_rms() {
        // p = 30 cos(2 t) for 6 s at 100 Hz, followed 2 deg low.
        let records: Vec<_> = (0..=600)
            .map(|i| {
                let t = f64::from(i) / 100.0;
                let p = 30.0 * (2.0 * t).cos();
                record(t, p - 2.0, p)
            })
            .collect();
        let f = wrist_figures(&records, WristJoint::Flexion).unwrap();
        assert_eq!(f.motion, "flexion");
        assert_eq!(f.samples, 601);
        assert!((f.rms_error_deg - 2.0).abs() < 1e-9, "{}", f.rms_error_deg);
        assert!(f.range_of_motion_deg[0].abs() < 1e-12);
        assert!((f.range_of_motion_deg[1] - 6.0).abs() < 1e-9);
        assert!((f.range_of_motion_deg[2] - 60.0).abs() < 0.01);
        let s = f.sparc.unwrap();
        // A smooth periodic movement: SPARC well below 0, above that of a jerky one.
        assert!((-6.0..-1.0).contains(&s), "{s}");
        assert!(wrist_figures(&records[..1], WristJoint::Flexion).is_none());
    }
}
