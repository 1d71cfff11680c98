//! The limits of a dose (an exercise's size, repetition time and repetitions), whoever asks for
//! it: the command line, a stored prescription, the clinic's schema. They live with the
//! exercises rather than with the checks before a run so that every layer that holds a dose (the
//! store among them) can refuse the same numbers without depending on the run loop.
//!
//! [`Dose`] is the one type of a prescribed dose (exercise, scale, centre, repetition time,
//! repetitions) across the workspace: the store's and the clinic's prescriptions, the
//! interface's bodies and Python carry it. [`Dose::new`] is its one check, after which no field
//! is out of range; [`DoseChanges`] are the overrides a command line or a request gives, applied
//! with [`Dose::changed`]; [`Dose::params`] is the one way from a dose to an exercise's
//! [`ExerciseParams`](super::ExerciseParams). With the `serde` feature a dose has one JSON
//! spelling (`exercise`, `scale`, `center_mm`, `duration_s`, `repetitions`), and reads the
//! workspace's older keys too (`centre_mm`, `period_s`, `repeat`).

/// The longest exercise one run plays, s (four hours). The workspace and pace checks sample
/// the whole exercise before it starts, so a duration typed as 1e308 would hang them rather
/// than run.
pub const MAX_EXERCISE_S: f64 = 4.0 * 3600.0;

/// The shortest repetition, s. The pace check samples an exercise every 5 ms, so one of a few
/// microseconds would slip between its samples and "play" in a single cycle.
pub const MIN_PERIOD_S: f64 = 0.1;

/// The smallest size factor: below it F would move a few millimetres, which is no exercise.
pub const MIN_SCALE: f64 = 0.05;

/// The most repetitions one run or prescription may ask for.
pub const MAX_REPETITIONS: u32 = 1000;

/// Whether `repetitions` of `period_s` last longer than one run may, [`MAX_EXERCISE_S`].
#[must_use]
pub fn lasts_too_long(period_s: f64, repetitions: u32) -> bool {
    period_s * f64::from(repetitions) > MAX_EXERCISE_S
}

#[cfg(feature = "alloc")]
mod changes;
#[cfg(feature = "alloc")]
mod error;
#[cfg(all(feature = "alloc", feature = "serde"))]
mod json;
#[cfg(all(test, feature = "alloc"))]
mod tests;
#[cfg(feature = "alloc")]
mod value;

#[cfg(feature = "alloc")]
pub use changes::DoseChanges;
#[cfg(feature = "alloc")]
pub use error::{DoseError, DoseField};
#[cfg(feature = "alloc")]
pub use value::Dose;
