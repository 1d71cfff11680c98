//! The assessment of a recorded VARONE exercise, after the paper's section 5: joint angles
//! from the IMU's orientation through the inverse kinematics, a low-pass filter, and the root
//! mean square against the prescribed motion p = 30 cos(2 f); with the range of motion of
//! every joint and the smoothness of the movement added, as a therapist reads them.
//!
//! Steps, all on the samples as recorded (no resampling; they must be evenly spaced):
//! 1. angles: [`AngleTracker`] per sample, read as anatomical angles ([`AnatomicalAngles`]:
//!    deviation = DH theta3 - 90 deg), unwrapped so that a joint crossing +/-180 deg does not
//!    jump (a human wrist never gets there; a mounting mistake might);
//! 2. filter: each angle through [`filtfilt`] with a [`Butterworth2`] at
//!    [`AssessmentParams::cutoff_hz`] (5 Hz by default: voluntary wrist motion lies below
//!    it, physiological tremor at 8-12 Hz and sensor noise above);
//! 3. tracking: RMS and largest |filtered angle - p(t - t0)| of the exercised joint, t0 the
//!    first time stamp; also the least-squares fit `offset + A cos(w t - phi)` at the
//!    prescribed rate, whose phase gives the patient's lag (seconds behind the prescription);
//! 4. range of motion: min and max of every filtered angle;
//! 5. smoothness: SPARC ([`crate::analysis::sparc`]) of the handgrip's angular speed, the norm
//!    of the gyro's rate filtered like the angles (the gyro measures it directly, so no
//!    differentiation noise).

use alloc::vec::Vec;

use nurse_kinematics::varone::{AnatomicalAngles, Mat3, VaroneGeometry, Vec3, all_finite};

use super::butterworth::{Butterworth2, default_pad, filtfilt};
use super::error::VaroneError;
use super::imu::{AngleTracker, ImuSample, NEAR_SINGULAR_DEG};
use super::prescribed::PrescribedMotion;
use crate::analysis::{JointRange, Sparc, SparcParams, sparc};

/// Tuning of the assessment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssessmentParams {
    /// Low-pass cut-off, Hz.
    pub cutoff_hz: f64,
    /// Half-width of the held zone about the gimbal lock, deg (see [`AngleTracker`]).
    pub near_singular_deg: f64,
    /// Largest sample interval allowed, as a multiple of the mean one.
    pub max_interval_ratio: f64,
    /// SPARC's tuning.
    pub sparc: SparcParams,
}

impl AssessmentParams {
    /// 5 Hz, 5 deg, intervals up to 1.5 times the mean, standard SPARC.
    pub const DEFAULT: AssessmentParams = AssessmentParams {
        cutoff_hz: 5.0,
        near_singular_deg: NEAR_SINGULAR_DEG,
        max_interval_ratio: 1.5,
        sparc: SparcParams::STANDARD,
    };
}

impl Default for AssessmentParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// How the exercised joint followed the prescription.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tracking {
    /// RMS of filtered angle - prescribed angle, deg.
    pub rms_error_deg: f64,
    /// Largest |filtered angle - prescribed angle|, deg.
    pub max_error_deg: f64,
    /// RMS against the prescription of the unfiltered angle, deg.
    pub rms_error_raw_deg: f64,
    /// Amplitude of the fitted cosine, deg.
    pub amplitude_deg: f64,
    /// Offset of the fitted cosine, deg.
    pub offset_deg: f64,
    /// How far the fitted cosine is behind the prescription, s (negative: ahead).
    pub lag_s: f64,
}

/// The result of [`assess`].
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    /// The prescription it was judged against.
    pub motion: PrescribedMotion,
    /// Number of samples.
    pub samples: usize,
    /// Last time stamp minus the first, s.
    pub duration_s: f64,
    /// Mean sample rate, Hz.
    pub rate_hz: f64,
    /// Samples near the gimbal lock, whose theta2 was held.
    pub held_samples: usize,
    /// Range of motion of `[pronosupination, deviation, flexion]` (anatomical), filtered, rad.
    pub range: [JointRange; 3],
    /// The exercised joint against the prescription.
    pub tracking: Tracking,
    /// SPARC of the handgrip's angular speed.
    pub smoothness: Sparc,
    /// Sample times relative to the first, s.
    pub t_s: Vec<f64>,
    /// Recovered anatomical angles before filtering, rad.
    pub raw: Vec<AnatomicalAngles>,
    /// Filtered anatomical angles, rad.
    pub filtered: Vec<AnatomicalAngles>,
}

/// The fewest samples worth assessing: a second at 16 Hz, or a fifth of a second at 100.
pub const MIN_SAMPLES: usize = 16;

/// Recovers, unwrapped, the anatomical wrist angles of every sample, and which were held near
/// the lock.
///
/// # Errors
/// A non-finite rate or time, or an orientation the inverse refuses (none in practice: a unit
/// quaternion's matrix is always a rotation, and the gimbal lock is held through).
pub fn recover_angles(
    geometry: &VaroneGeometry,
    samples: &[ImuSample],
    near_singular_deg: f64,
) -> Result<(Vec<AnatomicalAngles>, Vec<bool>), VaroneError> {
    let mut tracker = AngleTracker::new(*geometry, near_singular_deg);
    let mut angles: Vec<AnatomicalAngles> = Vec::with_capacity(samples.len());
    let mut held = Vec::with_capacity(samples.len());
    for (index, s) in samples.iter().enumerate() {
        if !(s.t_s.is_finite() && all_finite(&s.rate_rad_s)) {
            return Err(VaroneError::NonFinite { index });
        }
        let r = tracker
            .update(s.orientation)
            .map_err(|error| VaroneError::Inverse { index, error })?;
        let a = r.angles.anatomical();
        let q = match angles.last() {
            Some(prev) => {
                let p = prev.to_array();
                AnatomicalAngles::from_array(core::array::from_fn(|i| {
                    unwrap_near(a.to_array()[i], p[i])
                }))
            }
            None => a,
        };
        angles.push(q);
        held.push(r.held);
    }
    Ok((angles, held))
}

/// `angle` plus the whole turns that put it within half a turn of `reference`.
fn unwrap_near(angle: f64, reference: f64) -> f64 {
    let turns = libm::round((reference - angle) / core::f64::consts::TAU);
    angle + turns * core::f64::consts::TAU
}

/// Assesses a recorded exercise against `motion`.
///
/// # Errors
/// Fewer than [`MIN_SAMPLES`], times not strictly increasing or unevenly spaced, a non-finite
/// value, a cut-off at or above half the sample rate, or a motionless handgrip (SPARC needs a
/// speed).
pub fn assess(
    geometry: &VaroneGeometry,
    samples: &[ImuSample],
    motion: &PrescribedMotion,
    params: &AssessmentParams,
) -> Result<Assessment, VaroneError> {
    let motion = motion.validated()?;
    if samples.len() < MIN_SAMPLES {
        return Err(crate::analysis::AnalysisError::TooFewSamples {
            count: samples.len(),
            min: MIN_SAMPLES,
        }
        .into());
    }
    let rate_hz = check_timing(samples, params.max_interval_ratio)?;
    let (raw, held) = recover_angles(geometry, samples, params.near_singular_deg)?;
    let filter = Butterworth2::low_pass(params.cutoff_hz, rate_hz)?;
    let pad = default_pad(params.cutoff_hz, rate_hz);
    let per_joint: [Vec<f64>; 3] = core::array::from_fn(|j| {
        let series: Vec<f64> = raw.iter().map(|q| q.to_array()[j]).collect();
        filtfilt(&filter, &series, pad)
    });
    let filtered: Vec<AnatomicalAngles> = (0..raw.len())
        .map(|i| AnatomicalAngles::new(per_joint[0][i], per_joint[1][i], per_joint[2][i]))
        .collect();
    let t0 = samples[0].t_s;
    let t_s: Vec<f64> = samples.iter().map(|s| s.t_s - t0).collect();

    let range = core::array::from_fn(|j| {
        per_joint[j].iter().fold(
            JointRange {
                min_rad: f64::INFINITY,
                max_rad: f64::NEG_INFINITY,
            },
            |r, &v| JointRange {
                min_rad: r.min_rad.min(v),
                max_rad: r.max_rad.max(v),
            },
        )
    });

    let j = motion.joint.index();
    let measured_deg: Vec<f64> = per_joint[j].iter().map(|v| v.to_degrees()).collect();
    let raw_deg: Vec<f64> = raw.iter().map(|q| q.to_array()[j].to_degrees()).collect();
    let tracking = tracking(&motion, &t_s, &measured_deg, &raw_deg);

    let speed: Vec<f64> = samples.iter().map(|s| s.rate_rad_s.norm()).collect();
    let speed = filtfilt(&filter, &speed, pad);
    let smoothness = sparc(&speed, rate_hz, &params.sparc)?;

    Ok(Assessment {
        motion,
        samples: samples.len(),
        duration_s: t_s[t_s.len() - 1],
        rate_hz,
        held_samples: held.iter().filter(|h| **h).count(),
        range,
        tracking,
        smoothness,
        t_s,
        raw,
        filtered,
    })
}

/// The mean sample rate, after checking that times increase and are evenly spaced.
fn check_timing(samples: &[ImuSample], max_ratio: f64) -> Result<f64, VaroneError> {
    for (index, w) in samples.windows(2).enumerate() {
        if !(w[0].t_s.is_finite() && w[1].t_s.is_finite()) {
            return Err(VaroneError::NonFinite { index });
        }
        if w[1].t_s <= w[0].t_s {
            return Err(VaroneError::TimeNotIncreasing { index: index + 1 });
        }
    }
    let n = samples.len();
    let mean_dt = (samples[n - 1].t_s - samples[0].t_s) / (n - 1) as f64;
    let worst = samples
        .windows(2)
        .map(|w| w[1].t_s - w[0].t_s)
        .fold(0.0, f64::max);
    let ratio = worst / mean_dt;
    if ratio > max_ratio {
        return Err(VaroneError::UnevenSampling { worst_ratio: ratio });
    }
    Ok(1.0 / mean_dt)
}

fn tracking(
    motion: &PrescribedMotion,
    t_s: &[f64],
    filtered_deg: &[f64],
    raw_deg: &[f64],
) -> Tracking {
    let n = t_s.len() as f64;
    let (mut sq, mut sq_raw, mut worst) = (0.0, 0.0, 0.0f64);
    for ((&t, &m), &r) in t_s.iter().zip(filtered_deg).zip(raw_deg) {
        let p = motion.angle_deg(t);
        sq += (m - p) * (m - p);
        sq_raw += (r - p) * (r - p);
        worst = worst.max(libm::fabs(m - p));
    }
    let (a, b, c) = fit_cosine(motion.rate_rad_s, t_s, filtered_deg);
    let phase = libm::atan2(b, a);
    Tracking {
        rms_error_deg: libm::sqrt(sq / n),
        max_error_deg: worst,
        rms_error_raw_deg: libm::sqrt(sq_raw / n),
        amplitude_deg: libm::hypot(a, b),
        offset_deg: c,
        lag_s: phase / motion.rate_rad_s,
    }
}

/// Least squares `y ~ a cos(w t) + b sin(w t) + c`, by the 3x3 normal equations (the system
/// is tiny and well-conditioned over more than a period).
fn fit_cosine(rate_rad_s: f64, t_s: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let mut m = Mat3::zeros();
    let mut v = Vec3::zeros();
    for (&t, &yi) in t_s.iter().zip(y) {
        let basis = Vec3::new(libm::cos(rate_rad_s * t), libm::sin(rate_rad_s * t), 1.0);
        m += basis * basis.transpose();
        v += basis * yi;
    }
    match m.lu().solve(&v) {
        Some(x) if libm::fabs(m.determinant()) >= 1e-12 => (x.x, x.y, x.z),
        _ => (0.0, 0.0, y.iter().sum::<f64>() / y.len() as f64),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::varone::WristJoint;
    use nurse_kinematics::varone::{WristAngles, quaternion};

    /// A stream of exact orientations for DH angles `q(t)`, rates left at a plausible constant.
    fn stream(n: usize, rate_hz: f64, q: impl Fn(f64) -> WristAngles) -> Vec<ImuSample> {
        let g = VaroneGeometry::PROTOTYPE;
        (0..n)
            .map(|i| {
                let t = i as f64 / rate_hz;
                ImuSample {
                    t_s: t,
                    orientation: quaternion::from_rotation(&g.forward(q(t)).rotation),
                    rate_rad_s: Vec3::new(0.0, 0.0, 1.0 + 0.5 * libm::sin(2.0 * t)),
                }
            })
            .collect()
    }

    #[test]
    fn a_perfect_patient_has_no_error_and_the_full_range() {
        let motion = PrescribedMotion::paper(WristJoint::Flexion);
        let samples = stream(1000, 100.0, |t| {
            let (q, _, _) = motion.posture(t);
            WristAngles::from_array(q)
        });
        let a = assess(
            &VaroneGeometry::PROTOTYPE,
            &samples,
            &motion,
            &AssessmentParams::DEFAULT,
        )
        .unwrap();
        assert!(a.tracking.rms_error_deg < 0.05, "{:?}", a.tracking);
        assert!(a.tracking.rms_error_raw_deg < 1e-9, "{:?}", a.tracking);
        assert!((a.tracking.amplitude_deg - 30.0).abs() < 0.05);
        assert!(a.tracking.lag_s.abs() < 1e-3);
        assert!((a.range[2].max_rad.to_degrees() - 30.0).abs() < 0.05);
        assert!((a.range[2].min_rad.to_degrees() + 30.0).abs() < 0.05);
        assert!((a.range[1].span_rad()).abs() < 1e-9);
        assert_eq!(a.held_samples, 0);
        assert!((a.rate_hz - 100.0).abs() < 1e-9);
    }

    #[test]
    fn a_constant_offset_is_its_own_rms_and_a_delay_is_its_lag() {
        let motion = PrescribedMotion::paper(WristJoint::Pronosupination);
        let offset_deg = 4.0;
        let delay_s = 0.2;
        let samples = stream(1200, 100.0, |t| {
            let (mut q, _, _) = motion.posture(t);
            q[0] = (offset_deg + motion.angle_deg(t - delay_s)).to_radians();
            WristAngles::from_array(q)
        });
        let no_delay = stream(1200, 100.0, |t| {
            let (mut q, _, _) = motion.posture(t);
            q[0] += offset_deg.to_radians();
            WristAngles::from_array(q)
        });
        let g = VaroneGeometry::PROTOTYPE;
        let p = AssessmentParams::DEFAULT;
        let shifted = assess(&g, &no_delay, &motion, &p).unwrap();
        assert!((shifted.tracking.rms_error_deg - offset_deg).abs() < 0.02);
        let late = assess(&g, &samples, &motion, &p).unwrap();
        assert!(
            (late.tracking.lag_s - delay_s).abs() < 2e-3,
            "{:?}",
            late.tracking
        );
        assert!((late.tracking.offset_deg - offset_deg).abs() < 0.05);
    }

    /// Deviation is assessed about its anatomical zero: the DH theta3 swings about 90 deg, the
    /// reported range about 0.
    #[test]
    fn deviation_is_read_about_the_neutral_posture() {
        let motion = PrescribedMotion::paper(WristJoint::Deviation);
        let samples = stream(1000, 100.0, |t| {
            let (q, _, _) = motion.posture(t);
            WristAngles::from_array(q)
        });
        let a = assess(
            &VaroneGeometry::PROTOTYPE,
            &samples,
            &motion,
            &AssessmentParams::DEFAULT,
        )
        .unwrap();
        assert!(a.tracking.rms_error_raw_deg < 1e-9, "{:?}", a.tracking);
        assert!((a.range[1].max_rad.to_degrees() - 30.0).abs() < 0.05);
        assert!((a.range[1].min_rad.to_degrees() + 30.0).abs() < 0.05);
        assert!(a.range[0].span_rad().abs() < 1e-9 && a.range[2].span_rad().abs() < 1e-9);
        assert_eq!(a.held_samples, 0);
    }

    #[test]
    fn refuses_bad_timing() {
        let motion = PrescribedMotion::paper(WristJoint::Flexion);
        let g = VaroneGeometry::PROTOTYPE;
        let p = AssessmentParams::DEFAULT;
        let neutral = AnatomicalAngles::NEUTRAL.to_dh();
        let mut samples = stream(100, 100.0, |_| neutral);
        assert!(matches!(
            assess(&g, &samples[..5], &motion, &p),
            Err(VaroneError::Analysis(_))
        ));
        samples[50].t_s = samples[49].t_s;
        assert_eq!(
            assess(&g, &samples, &motion, &p),
            Err(VaroneError::TimeNotIncreasing { index: 50 })
        );
        let mut gappy = stream(100, 100.0, |_| neutral);
        for s in &mut gappy[60..] {
            s.t_s += 0.5;
        }
        assert!(matches!(
            assess(&g, &gappy, &motion, &p),
            Err(VaroneError::UnevenSampling { .. })
        ));
    }
}
