//! The per-cycle check.

use nurse_kinematics::{Geometry, GeometryParams, Joint, JointAngles};

use super::{Location, SafetyError, SafetyLimits, Signal, Trip, TripKind};
use crate::exercise::JointSetpoint;

/// What the boards reported this cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measured {
    /// Encoder angles.
    pub angles: JointAngles,
    /// Motor rates, rad/s.
    pub rates_rad_s: [f64; 2],
    /// Motor currents, A (signed).
    pub current_a: [f64; 2],
    /// When the freshest status arrived, s (the cycle's clock).
    pub status_t_s: f64,
}

/// One control cycle as the supervisor sees it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cycle {
    /// The cycle's time, s.
    pub t_s: f64,
    /// The set-point sent this cycle.
    pub commanded: JointSetpoint,
    /// The instant the commanded rates are for, s, in the set-points' own time: the
    /// acceleration rule takes their change over the change of this instant. Where the
    /// set-point is the motion evaluated at the cycle's time (a path), `t_s`; a streamed
    /// set-point is for the instant the host computed it for, which an exchange that came
    /// back late (a retry) or cycles run back to back to catch up do not move.
    pub commanded_t_s: f64,
    /// The latest status.
    pub measured: Measured,
    /// Whether the digital or physical emergency stop is pressed.
    pub emergency_stop: bool,
}

/// Checks each cycle against [`SafetyLimits`] and latches the first [`Trip`].
///
/// Order of the checks, most urgent first: emergency stop, lost communication, over-current,
/// measured then commanded joint limits, workspace of the commanded F, commanded then measured
/// rate, commanded acceleration (the change of commanded rate since the last cycle, over the
/// change of the instant those rates are for, [`Cycle::commanded_t_s`]), following error. Each trips when its value is strictly past the limit.
#[derive(Debug, Clone, PartialEq)]
pub struct Supervisor {
    limits: SafetyLimits,
    narrowed: Geometry,
    previous: Option<(f64, [f64; 2])>,
    latched: Option<Trip>,
}

impl Supervisor {
    /// A supervisor for `geometry`, keeping `limits.joint_margin_rad` from its joint limits.
    pub fn new(geometry: &Geometry, limits: SafetyLimits) -> Result<Self, SafetyError> {
        limits.validate()?;
        let p = geometry.params();
        let m = limits.joint_margin_rad;
        let narrowed = Geometry::new(GeometryParams {
            joint_min_rad: p.joint_min_rad + m,
            joint_max_rad: p.joint_max_rad - m,
            ..*p
        })
        .map_err(|_| SafetyError::BadMargin { margin_rad: m })?;
        Ok(Self {
            limits,
            narrowed,
            previous: None,
            latched: None,
        })
    }

    /// The limits enforced.
    #[must_use]
    pub const fn limits(&self) -> &SafetyLimits {
        &self.limits
    }

    /// The latched trip, if any.
    #[must_use]
    pub const fn tripped(&self) -> Option<Trip> {
        self.latched
    }

    /// Clears the latched trip and the acceleration history, after the cause is dealt with.
    pub fn reset(&mut self) {
        self.latched = None;
        self.previous = None;
    }

    /// Checks one cycle. After a trip every later call returns that same trip until
    /// [`Supervisor::reset`].
    pub fn check(&mut self, cycle: &Cycle) -> Result<(), Trip> {
        if let Some(trip) = self.latched {
            return Err(trip);
        }
        let previous = self
            .previous
            .replace((cycle.commanded_t_s, cycle.commanded.rates_rad_s));
        match self.first_broken(cycle, previous) {
            None => Ok(()),
            Some((kind, at)) => {
                let trip = Trip {
                    kind,
                    at,
                    t_s: cycle.t_s,
                };
                self.latched = Some(trip);
                Err(trip)
            }
        }
    }

    fn first_broken(
        &self,
        c: &Cycle,
        previous: Option<(f64, [f64; 2])>,
    ) -> Option<(TripKind, Location)> {
        let l = &self.limits;
        if c.emergency_stop {
            return Some((TripKind::EmergencyStop, Location::Device));
        }
        let silent_s = c.t_s - c.measured.status_t_s;
        if exceeds(silent_s, l.status_timeout_s) {
            let kind = TripKind::LostCommunication {
                silent_s,
                timeout_s: l.status_timeout_s,
            };
            return Some((kind, Location::Device));
        }
        let per_joint = |values: [f64; 2], limit: f64| {
            JOINTS
                .into_iter()
                .zip(values)
                .find(|(_, v)| exceeds(libm::fabs(*v), limit))
        };
        if let Some((j, current_a)) = per_joint(c.measured.current_a, l.max_current_a) {
            let kind = TripKind::OverCurrent {
                current_a,
                limit_a: l.max_current_a,
            };
            return Some((kind, Location::Joint(j)));
        }
        for (signal, angles) in [
            (Signal::Measured, c.measured.angles),
            (Signal::Commanded, c.commanded.angles),
        ] {
            if let Some(found) = self.joint_limit(signal, angles) {
                return Some(found);
            }
        }
        if let Err(reason) = self.narrowed.inverse(c.commanded.f) {
            return Some((
                TripKind::Workspace { reason },
                Location::Point(c.commanded.f),
            ));
        }
        for (signal, rates) in [
            (Signal::Commanded, c.commanded.rates_rad_s),
            (Signal::Measured, c.measured.rates_rad_s),
        ] {
            if let Some((j, rate_rad_s)) = per_joint(rates, l.max_rate_rad_s) {
                let kind = TripKind::Rate {
                    signal,
                    rate_rad_s,
                    limit_rad_s: l.max_rate_rad_s,
                };
                return Some((kind, Location::Joint(j)));
            }
        }
        if let Some((t0_s, rates0)) = previous {
            let dt_s = c.commanded_t_s - t0_s;
            if dt_s > 0.0 {
                let r = c.commanded.rates_rad_s;
                let accel = [(r[0] - rates0[0]) / dt_s, (r[1] - rates0[1]) / dt_s];
                if let Some((j, accel_rad_s2)) = per_joint(accel, l.max_accel_rad_s2) {
                    let kind = TripKind::Acceleration {
                        accel_rad_s2,
                        limit_rad_s2: l.max_accel_rad_s2,
                    };
                    return Some((kind, Location::Joint(j)));
                }
            }
        }
        let (q, m) = (c.commanded.angles, c.measured.angles);
        let error = [q.theta1_rad - m.theta1_rad, q.theta2_rad - m.theta2_rad];
        if let Some((j, error_rad)) = per_joint(error, l.max_following_error_rad) {
            let kind = TripKind::FollowingError {
                error_rad,
                limit_rad: l.max_following_error_rad,
            };
            return Some((kind, Location::Joint(j)));
        }
        None
    }

    fn joint_limit(&self, signal: Signal, angles: JointAngles) -> Option<(TripKind, Location)> {
        let p = self.narrowed.params();
        let (min_rad, max_rad) = (p.joint_min_rad, p.joint_max_rad);
        JOINTS
            .into_iter()
            .zip(angles.to_array())
            .find(|(_, a)| !(min_rad..=max_rad).contains(a))
            .map(|(j, angle_rad)| {
                let kind = TripKind::JointLimit {
                    signal,
                    angle_rad,
                    min_rad,
                    max_rad,
                };
                (kind, Location::Joint(j))
            })
    }
}

const JOINTS: [Joint; 2] = [Joint::Theta1, Joint::Theta2];

/// Strictly past the limit; a NaN (a broken sensor or set-point) always counts as past.
fn exceeds(value: f64, limit: f64) -> bool {
    value.is_nan() || value > limit
}
