//! Why a dose was refused, naming the field, the value and the limit.

use alloc::string::String;
use core::fmt;

use super::{MAX_EXERCISE_S, MAX_REPETITIONS, MIN_PERIOD_S, MIN_SCALE};
use crate::exercise::ExerciseKind;

/// A field of a dose, for the words a front end names it with ([`DoseError::named`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DoseField {
    /// The size factor.
    Scale,
    /// The centre, mm.
    Centre,
    /// The time of one repetition, s.
    Period,
    /// The number of repetitions.
    Repetitions,
}

impl DoseField {
    /// The field's key in a dose's JSON (the names a stored row and a request use).
    #[must_use]
    pub const fn key(self) -> &'static str {
        match self {
            DoseField::Scale => "scale",
            DoseField::Centre => "center_mm",
            DoseField::Period => "duration_s",
            DoseField::Repetitions => "repetitions",
        }
    }
}

/// A dose [`Dose::new`](super::Dose::new) refuses.
#[derive(Debug, Clone, PartialEq)]
pub enum DoseError {
    /// An exercise the library does not have.
    UnknownExercise(String),
    /// A repetition count outside `1..=MAX_REPETITIONS`.
    Repetitions(i64),
    /// A centre with a coordinate that is not a finite number, mm.
    CentreNotFinite([f64; 2]),
    /// A scale or repetition time that is not a finite number.
    NotFinite {
        /// Which field.
        field: DoseField,
        /// Its value.
        value: f64,
    },
    /// A scale below [`MIN_SCALE`].
    ScaleTooSmall(f64),
    /// A repetition time below [`MIN_PERIOD_S`], s.
    PeriodTooShort(f64),
    /// All the repetitions last longer than [`MAX_EXERCISE_S`].
    TooLong {
        /// The time of one repetition, s.
        period_s: f64,
        /// How many.
        repetitions: u32,
    },
}

impl DoseError {
    /// The field at fault (`None` for the exercise's name).
    #[must_use]
    pub const fn field(&self) -> Option<DoseField> {
        match self {
            DoseError::UnknownExercise(_) => None,
            DoseError::Repetitions(_) | DoseError::TooLong { .. } => Some(DoseField::Repetitions),
            DoseError::CentreNotFinite(_) => Some(DoseField::Centre),
            DoseError::NotFinite { field, .. } => Some(*field),
            DoseError::ScaleTooSmall(_) => Some(DoseField::Scale),
            DoseError::PeriodTooShort(_) => Some(DoseField::Period),
        }
    }

    /// The refusal in words, each field named by `name` (the command line's options, say);
    /// `Display` names them by their JSON keys ([`DoseField::key`]), in a stored row's words ("5
    /// repetitions", "centre (x, y) mm").
    #[must_use]
    pub fn named(&self, name: fn(DoseField) -> &'static str) -> impl fmt::Display + '_ {
        Named {
            error: self,
            name: Some(name),
        }
    }
}

/// A [`DoseError`] in words: each field named by `name`, or (`None`) in the words of a stored
/// row, where a count reads "5 repetitions" and a centre "centre (x, y) mm".
struct Named<'a> {
    error: &'a DoseError,
    name: Option<fn(DoseField) -> &'static str>,
}

impl fmt::Display for Named<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = self.name.unwrap_or(DoseField::key);
        match (self.error, self.name) {
            (DoseError::Repetitions(n), None) => {
                return write!(f, "{n} repetitions is outside 1..={MAX_REPETITIONS}");
            }
            (DoseError::CentreNotFinite([x, y]), None) => {
                return write!(f, "centre ({x}, {y}) mm is not finite");
            }
            _ => {}
        }
        match self.error {
            DoseError::UnknownExercise(exercise) => {
                write!(f, "unknown exercise '{exercise}': the library has ")?;
                for (i, kind) in ExerciseKind::ALL.iter().enumerate() {
                    let sep = if i == 0 { "" } else { ", " };
                    write!(f, "{sep}{}", kind.name())?;
                }
                Ok(())
            }
            DoseError::Repetitions(n) => write!(
                f,
                "{} {n} is outside 1..={MAX_REPETITIONS}",
                name(DoseField::Repetitions)
            ),
            DoseError::CentreNotFinite([x, y]) => {
                write!(f, "{} ({x}, {y}) mm is not finite", name(DoseField::Centre))
            }
            DoseError::NotFinite { field, value } => {
                write!(f, "{} {value} is not a finite number", name(*field))
            }
            DoseError::ScaleTooSmall(scale) => write!(
                f,
                "{} {scale} is below the smallest, {MIN_SCALE}",
                name(DoseField::Scale)
            ),
            DoseError::PeriodTooShort(period_s) => write!(
                f,
                "{} {period_s} s is shorter than the shortest repetition, {MIN_PERIOD_S} s",
                name(DoseField::Period)
            ),
            DoseError::TooLong {
                period_s,
                repetitions,
            } => write!(
                f,
                "{repetitions} x {period_s} s is longer than the {MAX_EXERCISE_S} s one run may last: fewer repetitions ({}) or a shorter {}",
                name(DoseField::Repetitions),
                name(DoseField::Period)
            ),
        }
    }
}

impl fmt::Display for DoseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Named {
            error: self,
            name: None,
        }
        .fmt(f)
    }
}

impl core::error::Error for DoseError {}
