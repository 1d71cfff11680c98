//! The workspace check every exercise passes before it is played, and what playing yields.

use core::fmt;

use nurse_kinematics::{
    Encoder, EncoderError, Geometry, GeometryParams, JointAngles, Point, Unreachable,
};

use super::Exercise;
use crate::dynamics::LinkageDynamics;
use crate::path::Trajectory;

/// How an exercise is checked: sampled at `rate_hz` from t = 0 to its exact end, each sample
/// through the inverse kinematics of a geometry whose joint limits are narrowed by
/// `joint_margin_rad` on both sides.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkspaceCheck {
    /// Sampling rate of the check, Hz.
    pub rate_hz: f64,
    /// Distance kept from each joint limit, rad.
    pub joint_margin_rad: f64,
}

impl WorkspaceCheck {
    /// 200 Hz (a sample every 5 ms: well under a millimetre apart at the library's speeds) and
    /// no margin beyond the collision limits.
    pub const DEFAULT: WorkspaceCheck = WorkspaceCheck {
        rate_hz: 200.0,
        joint_margin_rad: 0.0,
    };

    /// The default rate with a margin from the joint limits.
    #[must_use]
    pub const fn with_margin(joint_margin_rad: f64) -> Self {
        Self {
            joint_margin_rad,
            ..Self::DEFAULT
        }
    }

    /// The geometry with the joint limits narrowed by the margin (what every sample must reach
    /// in), or why the check itself is malformed.
    ///
    /// # Errors
    /// A rate or margin that makes no check.
    pub fn narrowed(&self, geometry: &Geometry) -> Result<Geometry, CheckError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(CheckError::BadRate {
                rate_hz: self.rate_hz,
            });
        }
        let p = geometry.params();
        let m = self.joint_margin_rad;
        let bad_margin = CheckError::BadMargin {
            margin_rad: m,
            range_rad: p.joint_max_rad - p.joint_min_rad,
        };
        if !(m.is_finite() && m >= 0.0) {
            return Err(bad_margin);
        }
        Geometry::new(GeometryParams {
            joint_min_rad: p.joint_min_rad + m,
            joint_max_rad: p.joint_max_rad - m,
            ..*p
        })
        .map_err(|_| bad_margin)
    }
}

impl Default for WorkspaceCheck {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The first sample of an exercise that lies out of reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutOfReach {
    /// Index of the sample at the check's rate.
    pub sample: usize,
    /// Its time from the start of the exercise, s.
    pub t_s: f64,
    /// Where F would be, mm.
    pub point: Point,
    /// The limit it breaks.
    pub reason: Unreachable,
}

/// Why an exercise was not accepted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CheckError {
    /// A sample lies out of reach.
    Refused(OutOfReach),
    /// The check's sampling rate is not a positive number.
    BadRate {
        /// The rate asked for, Hz.
        rate_hz: f64,
    },
    /// The margin is negative or leaves no joint range.
    BadMargin {
        /// The margin asked for, rad.
        margin_rad: f64,
        /// The joint range it must fit in twice, rad.
        range_rad: f64,
    },
}

impl fmt::Display for CheckError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            CheckError::Refused(r) => write!(
                f,
                "sample {} at t = {:.3} s, F = ({:.1}, {:.1}) mm: {}",
                r.sample, r.t_s, r.point.x_mm, r.point.y_mm, r.reason
            ),
            CheckError::BadRate { rate_hz } => {
                write!(f, "check rate {rate_hz} Hz must be a positive number")
            }
            CheckError::BadMargin {
                margin_rad,
                range_rad,
            } => write!(
                f,
                "joint margin {:.3} deg must be non-negative and leave room in the {:.3} deg range",
                margin_rad.to_degrees(),
                range_rad.to_degrees()
            ),
        }
    }
}

impl core::error::Error for CheckError {}

impl Exercise {
    /// Samples the exercise at `check.rate_hz` (t = 0, 1/rate, ..., and the exact end) through
    /// the inverse kinematics and accepts it only if every sample is reachable within the
    /// narrowed joint limits.
    pub fn check(
        self,
        geometry: &Geometry,
        check: &WorkspaceCheck,
    ) -> Result<CheckedExercise, CheckError> {
        let narrowed = check.narrowed(geometry)?;
        let duration_s = self.duration_s();
        let step_s = 1.0 / check.rate_hz;
        let last = libm::ceil(duration_s * check.rate_hz) as usize;
        for sample in 0..=last {
            let t_s = (sample as f64 * step_s).min(duration_s);
            let point = self.position(t_s);
            if let Err(reason) = narrowed.inverse(point) {
                return Err(CheckError::Refused(OutOfReach {
                    sample,
                    t_s,
                    point,
                    reason,
                }));
            }
        }
        Ok(CheckedExercise {
            exercise: self,
            geometry: *geometry,
            check: *check,
        })
    }
}

/// An exercise that passed its workspace check: the only kind the exercise mode plays.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedExercise {
    exercise: Exercise,
    geometry: Geometry,
    check: WorkspaceCheck,
}

/// What the motors are asked for at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointSetpoint {
    /// Where F should be, mm.
    pub f: Point,
    /// Motor angles.
    pub angles: JointAngles,
    /// Motor rates, rad/s.
    pub rates_rad_s: [f64; 2],
}

impl JointSetpoint {
    /// The angles as PIC-SERVO position counts, one encoder per motor.
    pub fn counts(&self, encoders: &[Encoder; 2]) -> Result<[i32; 2], EncoderError> {
        Ok([
            encoders[0].counts_from_rad(self.angles.theta1_rad)?,
            encoders[1].counts_from_rad(self.angles.theta2_rad)?,
        ])
    }

    /// The set-point a share `u` of the way from `self` to `to`, every field interpolated
    /// linearly: F, the angles and the rates (the boards' path segments are straight lines
    /// in joint space; between set-points 20 ms apart the path's curvature is far below the
    /// tracking error).
    #[must_use]
    pub fn lerp(&self, to: &JointSetpoint, u: f64) -> JointSetpoint {
        let mix = |a: f64, b: f64| a + (b - a) * u;
        JointSetpoint {
            f: Point::new(mix(self.f.x_mm, to.f.x_mm), mix(self.f.y_mm, to.f.y_mm)),
            angles: JointAngles::new(
                mix(self.angles.theta1_rad, to.angles.theta1_rad),
                mix(self.angles.theta2_rad, to.angles.theta2_rad),
            ),
            rates_rad_s: [
                mix(self.rates_rad_s[0], to.rates_rad_s[0]),
                mix(self.rates_rad_s[1], to.rates_rad_s[1]),
            ],
        }
    }
}

/// Which of a joint's pace limits a sample breaks, with what it needs and what is allowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PaceLimit {
    /// The joint rate, rad/s.
    Rate {
        /// What the sample needs.
        needed_rad_s: f64,
        /// The limit.
        limit_rad_s: f64,
    },
    /// The joint acceleration, rad/s^2.
    Acceleration {
        /// What the sample needs.
        needed_rad_s2: f64,
        /// The limit.
        limit_rad_s2: f64,
    },
}

/// The first sample of a checked exercise that asks a joint for more than its pace limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TooFast {
    /// Its time from the start of the exercise, s.
    pub t_s: f64,
    /// The motor: 0 for M1 (theta1), 1 for M2.
    pub joint: usize,
    /// The limit broken.
    pub limit: PaceLimit,
}

/// The largest torque a motor needs along an exercise ([`CheckedExercise::peak_torque`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakTorque {
    /// When, s from the start of the exercise.
    pub t_s: f64,
    /// The motor: 0 for M1 (theta1), 1 for M2.
    pub joint: usize,
    /// Its magnitude at the gear output, N mm.
    pub torque_nmm: f64,
}

impl CheckedExercise {
    /// Samples the set-points at the check's rate, from t = 0 to the exact end, and returns
    /// the first sample whose joint rate exceeds `max_rate_rad_s` or whose joint acceleration
    /// (the change of rate from the sample before) exceeds `max_accel_rad_s2`. A time the
    /// inverse kinematics refuses is skipped: the workspace check has already passed it.
    ///
    /// # Errors
    /// The first [`TooFast`] sample.
    pub fn check_pace(&self, max_rate_rad_s: f64, max_accel_rad_s2: f64) -> Result<(), TooFast> {
        let rate_hz = self.check.rate_hz;
        let duration_s = self.duration_s();
        let samples = libm::ceil(duration_s * rate_hz) as usize;
        let mut previous: Option<[f64; 2]> = None;
        for i in 0..=samples {
            let t_s = (i as f64 / rate_hz).min(duration_s);
            let Ok(sp) = self.setpoint(t_s) else {
                continue;
            };
            for joint in 0..2 {
                let rate = sp.rates_rad_s[joint];
                if libm::fabs(rate) > max_rate_rad_s {
                    return Err(TooFast {
                        t_s,
                        joint,
                        limit: PaceLimit::Rate {
                            needed_rad_s: libm::fabs(rate),
                            limit_rad_s: max_rate_rad_s,
                        },
                    });
                }
                if let Some(before) = previous {
                    let accel = libm::fabs((rate - before[joint]) * rate_hz);
                    if accel > max_accel_rad_s2 {
                        return Err(TooFast {
                            t_s,
                            joint,
                            limit: PaceLimit::Acceleration {
                                needed_rad_s2: accel,
                                limit_rad_s2: max_accel_rad_s2,
                            },
                        });
                    }
                }
            }
            previous = Some(sp.rates_rad_s);
        }
        Ok(())
    }

    /// The largest torque either motor needs along the exercise, by the rigid-body model
    /// `dynamics` (the linkage's inertia, the rotors', the table's rolling resistance), from
    /// t = 0 to `until_s` (or the end): sampled at the check's rate, each sample's
    /// accelerations the second differences of the poses one sample before and after it.
    /// A time the inverse kinematics refuses is skipped: the workspace check has passed it.
    #[must_use]
    pub fn peak_torque(&self, dynamics: &LinkageDynamics, until_s: f64) -> PeakTorque {
        let rate_hz = self.check.rate_hz;
        let h_s = 1.0 / rate_hz;
        let end_s = self.duration_s().min(until_s);
        let samples = libm::ceil(end_s * rate_hz) as usize;
        let angles = |t_s: f64| {
            let t_s = t_s.clamp(0.0, self.duration_s());
            self.geometry.inverse(self.exercise.position(t_s))
        };
        let mut peak = PeakTorque {
            t_s: 0.0,
            joint: 0,
            torque_nmm: 0.0,
        };
        for i in 0..=samples {
            let t_s = (i as f64 * h_s).min(end_s);
            let (Ok(q0), Ok(q1), Ok(q2)) = (angles(t_s - h_s), angles(t_s), angles(t_s + h_s))
            else {
                continue;
            };
            let Ok(torque) = dynamics.torques_nmm([q0, q1, q2], h_s, Point::ORIGIN, Point::ORIGIN)
            else {
                continue;
            };
            for (joint, &t) in torque.iter().enumerate() {
                if libm::fabs(t) > peak.torque_nmm {
                    peak = PeakTorque {
                        t_s,
                        joint,
                        torque_nmm: libm::fabs(t),
                    };
                }
            }
        }
        peak
    }

    /// The exercise.
    #[must_use]
    pub const fn exercise(&self) -> &Exercise {
        &self.exercise
    }

    /// The check it passed.
    #[must_use]
    pub const fn check(&self) -> &WorkspaceCheck {
        &self.check
    }

    /// The geometry it was checked against.
    #[must_use]
    pub const fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// Duration, s.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.exercise.duration_s()
    }

    /// The set-point at `t_s`: F from the exercise, angles by inverse kinematics, rates through
    /// the Jacobian. Every sample of the check passed; a time between two samples could in
    /// principle still break a limit, so this stays fallible. At a singular pose, where the
    /// Jacobian cannot be inverted, the rates are the central difference of the angles over
    /// +/- 1 ms instead.
    pub fn setpoint(&self, t_s: f64) -> Result<JointSetpoint, Unreachable> {
        let m = self.exercise.motion(t_s);
        let angles = self.geometry.inverse(m.position)?;
        let rates_rad_s = match self.geometry.jacobian(angles).joint_rates(m.velocity_mm_s) {
            Ok(rates) => rates,
            Err(_) => self.difference_rates(t_s)?,
        };
        Ok(JointSetpoint {
            f: m.position,
            angles,
            rates_rad_s,
        })
    }

    /// Checks that the channel of assist as needed around the path is reachable too: every
    /// point on circles of `width_mm` and half of it around each sample of the check (eight
    /// directions each), within the narrowed joint limits. The assist law keeps its set-point
    /// within the channel's edge of the path; this is what makes every such set-point one the
    /// linkage can reach.
    ///
    /// # Errors
    /// The first point out of reach, with the sample it lies around.
    pub fn check_channel(&self, width_mm: f64) -> Result<(), CheckError> {
        let narrowed = self.check.narrowed(&self.geometry)?;
        for (sample, t_s, point) in self.channel_points(width_mm) {
            if let Err(reason) = narrowed.inverse(point) {
                return Err(CheckError::Refused(OutOfReach {
                    sample,
                    t_s,
                    point,
                    reason,
                }));
            }
        }
        Ok(())
    }

    /// The points [`CheckedExercise::check_channel`] checks: for each sample of the check (its
    /// index and time), F on circles of `width_mm` and half of it around the path's point,
    /// eight directions each.
    pub fn channel_points(&self, width_mm: f64) -> impl Iterator<Item = (usize, f64, Point)> + '_ {
        const DIRECTIONS: u32 = 8;
        let duration_s = self.duration_s();
        let step_s = 1.0 / self.check.rate_hz;
        let last = libm::ceil(duration_s * self.check.rate_hz) as usize;
        (0..=last).flat_map(move |sample| {
            let t_s = (sample as f64 * step_s).min(duration_s);
            let centre = self.exercise.position(t_s);
            [width_mm, 0.5 * width_mm]
                .into_iter()
                .flat_map(move |radius_mm| {
                    (0..DIRECTIONS).map(move |k| {
                        let a = f64::from(k) * core::f64::consts::TAU / f64::from(DIRECTIONS);
                        (
                            sample,
                            t_s,
                            centre + Point::new(libm::cos(a), libm::sin(a)) * radius_mm,
                        )
                    })
                })
        })
    }

    fn difference_rates(&self, t_s: f64) -> Result<[f64; 2], Unreachable> {
        const H_S: f64 = 1e-3;
        let (t0, t1) = ((t_s - H_S).max(0.0), (t_s + H_S).min(self.duration_s()));
        let q0 = self.geometry.inverse(self.exercise.position(t0))?;
        let q1 = self.geometry.inverse(self.exercise.position(t1))?;
        let dt = t1 - t0;
        Ok([
            (q1.theta1_rad - q0.theta1_rad) / dt,
            (q1.theta2_rad - q0.theta2_rad) / dt,
        ])
    }
}
