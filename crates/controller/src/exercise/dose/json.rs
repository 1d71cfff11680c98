//! A dose's one JSON spelling, and the older keys it still reads.

use alloc::string::String;

use super::{Dose, DoseError};

/// A dose as JSON holds it: `exercise`, `scale`, `center_mm`, `duration_s`, `repetitions`.
/// Stored JSON and older clients spelled the centre `centre_mm`, the repetition time
/// `period_s` and the repetitions `repeat`: those are read too. Read through
/// [`Dose::new`], so JSON cannot hold a dose the constructor would refuse.
#[derive(serde::Serialize, serde::Deserialize)]
pub(super) struct DoseJson {
    exercise: String,
    scale: f64,
    #[serde(alias = "centre_mm")]
    center_mm: Option<[f64; 2]>,
    #[serde(alias = "period_s")]
    duration_s: Option<f64>,
    #[serde(alias = "repeat")]
    repetitions: i64,
}

impl TryFrom<DoseJson> for Dose {
    type Error = DoseError;

    fn try_from(j: DoseJson) -> Result<Self, DoseError> {
        Dose::new(
            &j.exercise,
            j.scale,
            j.center_mm,
            j.duration_s,
            j.repetitions,
        )
    }
}

impl From<Dose> for DoseJson {
    fn from(d: Dose) -> Self {
        Self {
            exercise: String::from(d.exercise().name()),
            scale: d.scale(),
            center_mm: d.centre_mm(),
            duration_s: d.period_s(),
            repetitions: i64::from(d.repetitions()),
        }
    }
}
