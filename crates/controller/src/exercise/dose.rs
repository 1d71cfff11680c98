//! The limits of a dose (an exercise's size, repetition time and repetitions), whoever asks for
//! it: the command line, a stored prescription, the clinic's schema. They live with the
//! exercises rather than with the checks before a run so that every layer that holds a dose (the
//! store among them) can refuse the same numbers without depending on the run loop.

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
