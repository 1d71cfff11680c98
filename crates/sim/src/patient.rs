//! What the patient's hand does to F: nothing, a spring-damper pulling towards a wandering
//! target, or a recorded force series.

use core::f64::consts::TAU;

use nurse_kinematics::Point;

use crate::error::SimError;
use crate::trying_patient::TryingPatient;

/// A hand on F that pulls it towards a target moving on a slow Lissajous curve, through a
/// spring and a damper, with a force limit. Used to test disturbance rejection (motors
/// holding a path) and learning mode (motors free, the hand leads).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringDamperHand {
    /// Centre of the target's wander, mm.
    pub centre_mm: Point,
    /// Half-widths of the wander along X and Y, mm (zero for a fixed target).
    pub amplitude_mm: Point,
    /// Frequencies of the X and Y wander, Hz; unequal values make the target visit the whole
    /// rectangle.
    pub frequency_hz: [f64; 2],
    /// Spring stiffness, N/mm.
    pub stiffness_n_per_mm: f64,
    /// Damping on F's velocity, N s/mm.
    pub damping_n_s_per_mm: f64,
    /// Largest force the hand applies, N.
    pub max_force_n: f64,
}

impl SpringDamperHand {
    /// A hand that holds F towards the fixed point `centre_mm` (no wander): an obstacle, or an
    /// operator's grip moving the arm to a place.
    #[must_use]
    pub const fn holding(
        centre_mm: Point,
        stiffness_n_per_mm: f64,
        damping_n_s_per_mm: f64,
        max_force_n: f64,
    ) -> Self {
        Self {
            centre_mm,
            amplitude_mm: Point::ORIGIN,
            frequency_hz: [0.0, 0.0],
            stiffness_n_per_mm,
            damping_n_s_per_mm,
            max_force_n,
        }
    }

    /// The target at time `t_s`, mm.
    #[must_use]
    pub fn target_mm(&self, t_s: f64) -> Point {
        let [fx, fy] = self.frequency_hz;
        Point::new(
            self.centre_mm.x_mm + self.amplitude_mm.x_mm * libm::sin(TAU * fx * t_s),
            self.centre_mm.y_mm + self.amplitude_mm.y_mm * libm::sin(TAU * fy * t_s),
        )
    }

    /// The hand's force on F at `t_s` with F at `f_mm` moving at `v_mm_s`, N.
    #[must_use]
    pub fn force_n(&self, t_s: f64, f_mm: Point, v_mm_s: Point) -> Point {
        let target = self.target_mm(t_s);
        let raw = (target - f_mm) * self.stiffness_n_per_mm - v_mm_s * self.damping_n_s_per_mm;
        let norm = raw.norm();
        if norm > self.max_force_n && norm > 0.0 {
            raw * (self.max_force_n / norm)
        } else {
            raw
        }
    }
}

/// One sample of a recorded hand force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceSample {
    /// Time since the start of the run, s.
    pub t_s: f64,
    /// Force on F, N.
    pub force_n: Point,
}

/// A recorded force series, interpolated linearly and held at its ends.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedForce {
    samples: Vec<ForceSample>,
}

impl RecordedForce {
    /// A series from samples in time order.
    ///
    /// # Errors
    /// [`SimError::BadForceSeries`] for an empty series, times not strictly increasing, or a
    /// non-finite value.
    pub fn new(samples: Vec<ForceSample>) -> Result<Self, SimError> {
        if samples.is_empty() {
            return Err(SimError::BadForceSeries("no samples"));
        }
        if samples
            .iter()
            .any(|s| !(s.t_s.is_finite() && s.force_n.is_finite()))
        {
            return Err(SimError::BadForceSeries("a sample is not finite"));
        }
        if samples.windows(2).any(|w| w[1].t_s <= w[0].t_s) {
            return Err(SimError::BadForceSeries(
                "sample times must strictly increase",
            ));
        }
        Ok(Self { samples })
    }

    /// The force at `t_s`, N.
    #[must_use]
    pub fn force_n(&self, t_s: f64) -> Point {
        let s = &self.samples;
        let after = s.partition_point(|x| x.t_s <= t_s);
        if after == 0 {
            return s[0].force_n;
        }
        if after == s.len() {
            return s[s.len() - 1].force_n;
        }
        let (a, b) = (s[after - 1], s[after]);
        let w = (t_s - a.t_s) / (b.t_s - a.t_s);
        a.force_n * (1.0 - w) + b.force_n * w
    }
}

/// The patient's hand.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Patient {
    /// No hand force (the arm's weight is in the contact load, not here).
    #[default]
    Absent,
    /// A constant force on F, N: for static torque checks.
    Constant(Point),
    /// A spring-damper to a wandering target.
    SpringDamper(SpringDamperHand),
    /// A recorded force series.
    Recorded(RecordedForce),
    /// A patient who tries to follow the target they are shown ([`TryingPatient`]).
    Trying(Box<TryingPatient>),
}

impl Patient {
    /// The hand's force on F at `t_s`, with F at `f_mm` moving at `v_mm_s`, N.
    #[must_use]
    pub fn force_n(&self, t_s: f64, f_mm: Point, v_mm_s: Point) -> Point {
        match self {
            Patient::Absent => Point::ORIGIN,
            Patient::Constant(f) => *f,
            Patient::SpringDamper(hand) => hand.force_n(t_s, f_mm, v_mm_s),
            Patient::Recorded(series) => series.force_n(t_s),
            Patient::Trying(patient) => patient.last_force_n(),
        }
    }

    /// The hand's force for the physics step at `t_s`, advancing a patient who has a state
    /// (the others are [`Patient::force_n`]).
    pub fn step_force_n(&mut self, t_s: f64, f_mm: Point, v_mm_s: Point) -> Point {
        match self {
            Patient::Trying(patient) => patient.force_n(t_s, f_mm, v_mm_s),
            other => other.force_n(t_s, f_mm, v_mm_s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recorded_series_interpolates_and_holds() {
        let series = RecordedForce::new(vec![
            ForceSample {
                t_s: 1.0,
                force_n: Point::new(0.0, 0.0),
            },
            ForceSample {
                t_s: 2.0,
                force_n: Point::new(10.0, -4.0),
            },
        ])
        .unwrap();
        assert_eq!(series.force_n(0.0), Point::new(0.0, 0.0));
        assert_eq!(series.force_n(1.5), Point::new(5.0, -2.0));
        assert_eq!(series.force_n(3.0), Point::new(10.0, -4.0));
        assert!(RecordedForce::new(vec![]).is_err());
        let unsorted = vec![
            ForceSample {
                t_s: 1.0,
                force_n: Point::ORIGIN,
            },
            ForceSample {
                t_s: 1.0,
                force_n: Point::ORIGIN,
            },
        ];
        assert!(RecordedForce::new(unsorted).is_err());
    }

    #[test]
    fn hand_pulls_towards_its_target_within_its_limit() {
        let hand = SpringDamperHand {
            centre_mm: Point::new(0.0, 424.0),
            amplitude_mm: Point::ORIGIN,
            frequency_hz: [0.1, 0.13],
            stiffness_n_per_mm: 0.5,
            damping_n_s_per_mm: 0.01,
            max_force_n: 20.0,
        };
        let f = hand.force_n(0.0, Point::new(0.0, 414.0), Point::ORIGIN);
        assert_eq!(f, Point::new(0.0, 5.0));
        let far = hand.force_n(0.0, Point::new(0.0, 0.0), Point::ORIGIN);
        assert!((far.norm() - 20.0).abs() < 1e-12);
        let damped = hand.force_n(0.0, Point::new(0.0, 424.0), Point::new(100.0, 0.0));
        assert_eq!(damped, Point::new(-1.0, 0.0));
    }
}
