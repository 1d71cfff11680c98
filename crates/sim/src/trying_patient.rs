//! A simulated patient who tries: they follow the target they are shown as a person would,
//! late by a reaction delay, within their strength, weaker in one direction if they have one,
//! with smooth corrections and a seeded tremor. Parsed from `--sim-patient
//! strength=N,delay=S,seed=K` ([`PatientSpec`]).

use core::f64::consts::TAU;
use std::collections::VecDeque;
use std::str::FromStr;

use nurse_kinematics::Point;
use rand_core::{Rng as _, SeedableRng as _};

/// Who the simulated patient is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatientSpec {
    /// The largest force they can produce on F, N.
    pub strength_n: f64,
    /// Their reaction delay to the target's motion, s.
    pub delay_s: f64,
    /// The seed of their tremor.
    pub seed: u64,
    /// A direction in which they are weaker (angle from +X in the device frame, degrees), if
    /// any.
    pub weak_direction_deg: Option<f64>,
    /// How much weaker, 0 to 1: the strength towards the weak direction is (1 - this) times
    /// the rest.
    pub weak_share: f64,
    /// Tremor amplitude on each axis, N.
    pub tremor_n: f64,
    /// How hard they pull per millimetre they are off the target, N/mm.
    pub stiffness_n_per_mm: f64,
    /// How hard they brake a velocity away from the target's, N s/mm.
    pub damping_n_s_per_mm: f64,
    /// Time constant of their corrections, s: the force follows the intended one through a
    /// critically damped second-order lag, so that it rises smoothly (a bell-shaped rate, like
    /// a minimum-jerk submovement) rather than jumping.
    pub correction_s: f64,
    /// The limp arm's own viscosity, always there, N s/mm.
    pub passive_damping_n_s_per_mm: f64,
}

impl PatientSpec {
    /// The defaults besides strength: 150 ms reaction delay, no weak direction, 0.05 N of
    /// tremor, 0.2 N/mm and 5 N s/m of voluntary tracking (a relaxed arm following a target,
    /// inside the assist law's margin of 0.3 N/mm, `docs/assist.md`), corrections over 60 ms,
    /// 2 N s/m of passive viscosity.
    #[must_use]
    pub const fn with_strength(strength_n: f64) -> Self {
        Self {
            strength_n,
            delay_s: 0.15,
            seed: 0,
            weak_direction_deg: None,
            weak_share: 0.0,
            tremor_n: 0.05,
            stiffness_n_per_mm: 0.2,
            damping_n_s_per_mm: 0.005,
            correction_s: 0.06,
            passive_damping_n_s_per_mm: 0.002,
        }
    }

    /// The strongest patient `strength=` accepts, N.
    pub const MAX_STRENGTH_N: f64 = 50.0;
    /// The longest reaction delay `delay=` accepts, s.
    pub const MAX_DELAY_S: f64 = 1.0;
    /// The largest tremor `tremor=` accepts, N.
    pub const MAX_TREMOR_N: f64 = 2.0;
}

/// Why a `--sim-patient` setting was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PatientSpecError {
    /// A setting that is not `key=value`.
    #[error("--sim-patient: '{0}' is not key=value (for example strength=3,delay=0.15,seed=7)")]
    NotKeyValue(String),
    /// An unknown key.
    #[error(
        "--sim-patient: unknown setting '{0}': use strength, delay, seed, weak, weak_share or tremor"
    )]
    UnknownKey(String),
    /// A value that does not parse or is out of range.
    #[error("--sim-patient: {key} = '{value}' {why}")]
    BadValue {
        /// The key.
        key: &'static str,
        /// The value given.
        value: String,
        /// The range, and what to give.
        why: String,
    },
    /// No strength given.
    #[error("--sim-patient: give the patient's strength, for example strength=3 (N)")]
    NoStrength,
}

fn number(
    key: &'static str,
    value: &str,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<f64, PatientSpecError> {
    let bad = |why: String| PatientSpecError::BadValue {
        key,
        value: value.to_owned(),
        why,
    };
    let v: f64 = value
        .parse()
        .map_err(|_| bad(format!("is not a number ({unit})")))?;
    if !(v.is_finite() && (lo..=hi).contains(&v)) {
        return Err(bad(format!("is outside {lo} ..= {hi} {unit}")));
    }
    Ok(v)
}

impl FromStr for PatientSpec {
    type Err = PatientSpecError;

    /// `strength=N[,delay=S][,seed=K][,weak=DEG][,weak_share=F][,tremor=N]`.
    fn from_str(s: &str) -> Result<Self, PatientSpecError> {
        let mut spec = Self::with_strength(0.0);
        let mut strength = None;
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (key, value) = part
                .split_once('=')
                .ok_or_else(|| PatientSpecError::NotKeyValue(part.to_owned()))?;
            let value = value.trim();
            match key.trim() {
                "strength" => {
                    strength = Some(number("strength", value, 0.0, Self::MAX_STRENGTH_N, "N")?);
                }
                "delay" => spec.delay_s = number("delay", value, 0.0, Self::MAX_DELAY_S, "s")?,
                "seed" => {
                    spec.seed = value.parse().map_err(|_| PatientSpecError::BadValue {
                        key: "seed",
                        value: value.to_owned(),
                        why: "is not a whole number from 0 to 18446744073709551615".to_owned(),
                    })?;
                }
                "weak" => {
                    spec.weak_direction_deg = Some(number("weak", value, -180.0, 180.0, "deg")?);
                    if spec.weak_share == 0.0 {
                        spec.weak_share = 0.5;
                    }
                }
                "weak_share" => spec.weak_share = number("weak_share", value, 0.0, 1.0, "")?,
                "tremor" => spec.tremor_n = number("tremor", value, 0.0, Self::MAX_TREMOR_N, "N")?,
                other => return Err(PatientSpecError::UnknownKey(other.to_owned())),
            }
        }
        spec.strength_n = strength.ok_or(PatientSpecError::NoStrength)?;
        Ok(spec)
    }
}

/// The patient's state as they try.
#[derive(Debug, Clone, PartialEq)]
pub struct TryingPatient {
    spec: PatientSpec,
    /// The targets they were shown, oldest first, (time s, point mm).
    seen: VecDeque<(f64, Point)>,
    /// The smoothed voluntary force and its rate.
    force_n: Point,
    force_rate_n_s: Point,
    last_t_s: Option<f64>,
    tremor_hz: [f64; 2],
    tremor_phase_rad: [f64; 2],
    last_force_n: Point,
}

impl TryingPatient {
    /// A patient as `spec` says.
    #[must_use]
    pub fn new(spec: PatientSpec) -> Self {
        let mut rng = rand_xoshiro::SplitMix64::seed_from_u64(spec.seed);
        let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        // Physiological tremor lies between 4 and 7 Hz.
        let tremor_hz = [4.0 + 3.0 * unit(), 4.0 + 3.0 * unit()];
        let tremor_phase_rad = [TAU * unit(), TAU * unit()];
        Self {
            spec,
            seen: VecDeque::new(),
            force_n: Point::ORIGIN,
            force_rate_n_s: Point::ORIGIN,
            last_t_s: None,
            tremor_hz,
            tremor_phase_rad,
            last_force_n: Point::ORIGIN,
        }
    }

    /// Who they are.
    #[must_use]
    pub const fn spec(&self) -> &PatientSpec {
        &self.spec
    }

    /// Shows them the target at `t_s` (the host calls this every cycle with what the screen
    /// shows).
    pub fn show_target(&mut self, t_s: f64, target_mm: Point) {
        if self.seen.back().is_some_and(|&(t, _)| t_s <= t) {
            return;
        }
        self.seen.push_back((t_s, target_mm));
        // Keep what the delay needs, and a little more for the velocity.
        let keep_from = t_s - self.spec.delay_s - 0.1;
        while self.seen.len() > 2 && self.seen[1].0 < keep_from {
            self.seen.pop_front();
        }
    }

    /// The target as they perceive it at `t_s` (the one shown `delay_s` earlier,
    /// interpolated), and its velocity, or `None` before anything was shown.
    fn perceived(&self, t_s: f64) -> Option<(Point, Point)> {
        let at = t_s - self.spec.delay_s;
        let first = *self.seen.front()?;
        if at <= first.0 || self.seen.len() == 1 {
            return Some((first.1, Point::ORIGIN));
        }
        let after = self.seen.iter().position(|&(t, _)| t > at);
        let (a, b) = match after {
            Some(i) => (self.seen[i - 1], self.seen[i]),
            None => (
                self.seen[self.seen.len() - 2],
                self.seen[self.seen.len() - 1],
            ),
        };
        let span = b.0 - a.0;
        let w = ((at - a.0) / span).min(1.0);
        let velocity = (b.1 - a.1) * (1.0 / span);
        Some((a.1 * (1.0 - w) + b.1 * w, velocity))
    }

    /// Their strength in the direction `u` (a unit vector), N.
    fn strength_towards(&self, u: Point) -> f64 {
        let s = &self.spec;
        match s.weak_direction_deg {
            Some(deg) => {
                let towards = u.dot(Point::from_angle(deg.to_radians())).max(0.0);
                s.strength_n * (1.0 - s.weak_share * towards)
            }
            None => s.strength_n,
        }
    }

    /// Their force on F at `t_s` with F at `f_mm` moving at `v_mm_s`, N; advances their state
    /// (call once per physics step, in time order).
    pub fn force_n(&mut self, t_s: f64, f_mm: Point, v_mm_s: Point) -> Point {
        let dt = self.last_t_s.map_or(0.0, |last| (t_s - last).max(0.0));
        self.last_t_s = Some(t_s);
        let s = self.spec;
        let intended = match self.perceived(t_s) {
            Some((target, target_v)) => {
                let raw = (target - f_mm) * s.stiffness_n_per_mm
                    + (target_v - v_mm_s) * s.damping_n_s_per_mm;
                let n = raw.norm();
                if n > 0.0 {
                    let limit = self.strength_towards(raw * (1.0 / n));
                    if n > limit { raw * (limit / n) } else { raw }
                } else {
                    raw
                }
            }
            None => Point::ORIGIN,
        };
        // Critically damped second-order lag, integrated semi-implicitly.
        let w = 1.0 / s.correction_s;
        let accel = (intended - self.force_n) * (w * w) - self.force_rate_n_s * (2.0 * w);
        self.force_rate_n_s = self.force_rate_n_s + accel * dt;
        self.force_n = self.force_n + self.force_rate_n_s * dt;
        let tremor = Point::new(
            libm::sin(TAU * self.tremor_hz[0] * t_s + self.tremor_phase_rad[0]),
            libm::sin(TAU * self.tremor_hz[1] * t_s + self.tremor_phase_rad[1]),
        ) * s.tremor_n;
        self.last_force_n = self.force_n + tremor - v_mm_s * s.passive_damping_n_s_per_mm;
        self.last_force_n
    }

    /// The force of the last step, N.
    #[must_use]
    pub const fn last_force_n(&self) -> Point {
        self.last_force_n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_settings_and_names_what_is_wrong() {
        let spec: PatientSpec = "strength=3,delay=0.2,seed=7".parse().unwrap();
        assert_eq!(spec.strength_n, 3.0);
        assert_eq!(spec.delay_s, 0.2);
        assert_eq!(spec.seed, 7);
        let weak: PatientSpec = "strength=10, weak=90, weak_share=0.7, tremor=0"
            .parse()
            .unwrap();
        assert_eq!(weak.weak_direction_deg, Some(90.0));
        assert_eq!(weak.weak_share, 0.7);
        assert_eq!(weak.tremor_n, 0.0);
        let default_delay: PatientSpec = "strength=1".parse().unwrap();
        assert_eq!(default_delay.delay_s, 0.15);
        let err = |s: &str| s.parse::<PatientSpec>().unwrap_err().to_string();
        assert!(
            err("strength=-1").contains("outside 0 ..= 50 N"),
            "{}",
            err("strength=-1")
        );
        assert!(err("strength=3,delay=2").contains("delay = '2' is outside 0 ..= 1 s"));
        assert!(err("strength=abc").contains("is not a number"));
        assert!(err("strength=3,speed=2").contains("unknown setting 'speed'"));
        assert!(err("strength").contains("not key=value"));
        assert!(err("delay=0.1").contains("give the patient's strength"));
        assert!(err("strength=3,seed=-1").contains("whole number"));
    }

    /// Shown a target that jumps 20 mm, the patient does nothing for the delay, then pulls
    /// smoothly (no step in force) up to their strength.
    #[test]
    fn reacts_late_smoothly_and_within_strength() {
        let spec = PatientSpec {
            tremor_n: 0.0,
            passive_damping_n_s_per_mm: 0.0,
            ..PatientSpec::with_strength(3.0)
        };
        let mut p = TryingPatient::new(spec);
        let f = Point::new(0.0, 400.0);
        p.show_target(0.0, f);
        p.show_target(1.0, f);
        p.show_target(1.001, Point::new(20.0, 400.0));
        let mut t: f64 = 0.0;
        let mut last = Point::ORIGIN;
        let mut first_pull = None;
        while t < 2.0 {
            t += 1e-3;
            p.show_target(t.max(1.002), Point::new(20.0, 400.0));
            let force = p.force_n(t, f, Point::ORIGIN);
            assert!(force.norm() <= 3.0 + 1e-9, "{force:?}");
            assert!((force - last).norm() < 0.05, "a step in force at t = {t}");
            if first_pull.is_none() && force.x_mm > 0.1 {
                first_pull = Some(t);
            }
            last = force;
        }
        let first = first_pull.unwrap();
        assert!(first > 1.15 && first < 1.25, "{first}");
        assert!((last.x_mm - 3.0).abs() < 0.01, "{last:?}");
    }

    #[test]
    fn weaker_towards_the_weak_direction_and_the_tremor_is_seeded() {
        let spec = PatientSpec {
            weak_direction_deg: Some(0.0),
            weak_share: 0.6,
            ..PatientSpec::with_strength(5.0)
        };
        let p = TryingPatient::new(spec);
        assert!((p.strength_towards(Point::new(1.0, 0.0)) - 2.0).abs() < 1e-12);
        assert!((p.strength_towards(Point::new(-1.0, 0.0)) - 5.0).abs() < 1e-12);
        assert!((p.strength_towards(Point::new(0.0, 1.0)) - 5.0).abs() < 1e-12);
        let tremor = |seed| {
            let mut p = TryingPatient::new(PatientSpec {
                seed,
                ..PatientSpec::with_strength(0.0)
            });
            (0..200)
                .map(|k| p.force_n(f64::from(k) * 1e-3, Point::ORIGIN, Point::ORIGIN))
                .collect::<Vec<_>>()
        };
        assert_eq!(tremor(3), tremor(3));
        assert_ne!(tremor(3), tremor(4));
        assert!(
            tremor(3)
                .iter()
                .all(|f| f.norm() <= 0.05 * 2f64.sqrt() + 1e-12)
        );
    }
}
