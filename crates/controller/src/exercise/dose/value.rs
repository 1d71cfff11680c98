//! The validated dose: a library exercise and how much of it, checked once.

use alloc::string::ToString as _;

use super::{
    DoseChanges, DoseError, DoseField, MAX_REPETITIONS, MIN_PERIOD_S, MIN_SCALE, lasts_too_long,
};
use crate::exercise::{ArmModel, ArmSide, ExerciseKind, ExerciseParams};
use nurse_kinematics::Point;

/// A library exercise with its dose: scale, centre, repetition time and repetitions. Made only
/// by [`Dose::new`] (or read from JSON through it), so no field is out of range: the scale is
/// at least [`MIN_SCALE`], the repetition time at least [`MIN_PERIOD_S`], the repetitions in
/// `1..=MAX_REPETITIONS`, every number finite and the whole no longer than one run may last.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "super::json::DoseJson", into = "super::json::DoseJson")
)]
pub struct Dose {
    exercise: ExerciseKind,
    scale: f64,
    centre_mm: Option<[f64; 2]>,
    period_s: Option<f64>,
    repetitions: u32,
}

impl Dose {
    /// The dose of `exercise` (a library name) with these numbers, or the first of them that is
    /// out of range, named with its value and its limit. `centre_mm` and `period_s` left out
    /// keep the exercise's own. `repetitions` is taken as whatever integer the caller holds
    /// (the clinic's `i32`, a request's `i64`) and refused outside `1..=MAX_REPETITIONS`.
    ///
    /// # Errors
    /// The [`DoseError`].
    pub fn new(
        exercise: &str,
        scale: f64,
        centre_mm: Option<[f64; 2]>,
        period_s: Option<f64>,
        repetitions: impl Into<i64>,
    ) -> Result<Self, DoseError> {
        let kind = ExerciseKind::from_name(exercise)
            .ok_or_else(|| DoseError::UnknownExercise(exercise.to_string()))?;
        Self::of(kind, scale, centre_mm, period_s, repetitions.into())
    }

    /// The library's dose of `kind`: scale 1, its own centre and repetition time, once.
    #[must_use]
    pub const fn defaults(kind: ExerciseKind) -> Self {
        Self {
            exercise: kind,
            scale: 1.0,
            centre_mm: None,
            period_s: None,
            repetitions: 1,
        }
    }

    fn of(
        exercise: ExerciseKind,
        scale: f64,
        centre_mm: Option<[f64; 2]>,
        period_s: Option<f64>,
        repetitions: i64,
    ) -> Result<Self, DoseError> {
        let repetitions = u32::try_from(repetitions)
            .ok()
            .filter(|n| (1..=MAX_REPETITIONS).contains(n))
            .ok_or(DoseError::Repetitions(repetitions))?;
        let finite = |field, value: f64| {
            if value.is_finite() {
                Ok(value)
            } else {
                Err(DoseError::NotFinite { field, value })
            }
        };
        finite(DoseField::Scale, scale)?;
        if let Some(p) = period_s {
            finite(DoseField::Period, p)?;
        }
        if let Some(c) = centre_mm.filter(|c| !c.iter().all(|v| v.is_finite())) {
            return Err(DoseError::CentreNotFinite(c));
        }
        if scale < MIN_SCALE {
            return Err(DoseError::ScaleTooSmall(scale));
        }
        if let Some(p) = period_s.filter(|&p| p < MIN_PERIOD_S) {
            return Err(DoseError::PeriodTooShort(p));
        }
        let whole_period_s = period_s.unwrap_or(exercise.default_period_s());
        if lasts_too_long(whole_period_s, repetitions) {
            return Err(DoseError::TooLong {
                period_s: whole_period_s,
                repetitions,
            });
        }
        Ok(Self {
            exercise,
            scale,
            centre_mm,
            period_s,
            repetitions,
        })
    }

    /// This dose with `changes` applied, checked again as a whole.
    ///
    /// # Errors
    /// The [`DoseError`] of the changed dose.
    pub fn changed(&self, changes: &DoseChanges) -> Result<Self, DoseError> {
        Self::of(
            self.exercise,
            changes.scale.unwrap_or(self.scale),
            changes.centre_mm.or(self.centre_mm),
            changes.period_s.or(self.period_s),
            changes
                .repetitions
                .unwrap_or_else(|| i64::from(self.repetitions)),
        )
    }

    /// The exercise's parameters for this dose, on a patient's `side` and `arm`: the one way
    /// from a dose to what [`Exercise::new`](crate::exercise::Exercise::new) builds.
    #[must_use]
    pub fn params(&self, side: ArmSide, arm: ArmModel) -> ExerciseParams {
        let defaults = ExerciseParams::defaults(self.exercise);
        ExerciseParams {
            centre: self
                .centre_mm
                .map_or(defaults.centre, |[x, y]| Point::new(x, y)),
            scale: self.scale,
            period_s: self.period_s.unwrap_or(defaults.period_s),
            repetitions: self.repetitions,
            side,
            arm,
        }
    }

    /// The exercise.
    #[must_use]
    pub const fn exercise(&self) -> ExerciseKind {
        self.exercise
    }

    /// The size factor (1 for the library size).
    #[must_use]
    pub const fn scale(&self) -> f64 {
        self.scale
    }

    /// The centre, mm; `None` keeps the exercise's own.
    #[must_use]
    pub const fn centre_mm(&self) -> Option<[f64; 2]> {
        self.centre_mm
    }

    /// The time of one repetition, s; `None` keeps the exercise's own.
    #[must_use]
    pub const fn period_s(&self) -> Option<f64> {
        self.period_s
    }

    /// How many repetitions, `1..=MAX_REPETITIONS`.
    #[must_use]
    pub const fn repetitions(&self) -> u32 {
        self.repetitions
    }
}
