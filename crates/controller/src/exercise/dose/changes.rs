//! The overrides of a dose a command line or a request gives.

/// What a command line or a request changes of a dose; what is left out stays. Applied with
/// [`Dose::changed`](super::Dose::changed), which checks the result as a whole. The
/// repetitions are an `i64` so that a count no `u32` holds is refused with its value and the
/// limit, not wrapped or clamped on the way in.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DoseChanges {
    /// Size factor.
    pub scale: Option<f64>,
    /// Centre, mm.
    pub centre_mm: Option<[f64; 2]>,
    /// Time of one repetition, s.
    pub period_s: Option<f64>,
    /// Repetitions.
    pub repetitions: Option<i64>,
}
