//! Why a VARONE model or assessment refuses its input: small `Copy` values with the numbers
//! involved, like the rest of the crate's errors.

use core::fmt;

use nurse_kinematics::varone::WristIkError;

use crate::analysis::AnalysisError;

/// A refused VARONE parameter, command or data set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VaroneError {
    /// An electromagnet command outside [0, 1] or not a number.
    BadCommand {
        /// The value given.
        value: f64,
    },
    /// A resistance level above the scale's top.
    BadLevel {
        /// The level given.
        level: u8,
        /// The highest level of the scale.
        max: u8,
    },
    /// A model or filter parameter out of range.
    BadParameter {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// Sample `index` is not later than the one before it.
    TimeNotIncreasing {
        /// The sample's index (0-based).
        index: usize,
    },
    /// Sample `index` has a non-finite value.
    NonFinite {
        /// The sample's index (0-based).
        index: usize,
    },
    /// The samples are not evenly spaced enough for a filter designed at one rate.
    UnevenSampling {
        /// Largest interval over the mean interval.
        worst_ratio: f64,
    },
    /// The inverse kinematics refused sample `index`'s orientation.
    Inverse {
        /// The sample's index (0-based).
        index: usize,
        /// Why.
        error: WristIkError,
    },
    /// A metric could not be computed.
    Analysis(AnalysisError),
}

impl fmt::Display for VaroneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            VaroneError::BadCommand { value } => write!(
                f,
                "electromagnet command {value} is not in [0, 1] (0 off, 1 full current)"
            ),
            VaroneError::BadLevel { level, max } => {
                write!(f, "resistance level {level} is above the top level {max}")
            }
            VaroneError::BadParameter { what, value } => {
                write!(f, "{what} = {value} is out of range")
            }
            VaroneError::TimeNotIncreasing { index } => write!(
                f,
                "sample {index}: its time is not later than the previous sample's"
            ),
            VaroneError::NonFinite { index } => {
                write!(f, "sample {index}: a value is not a finite number")
            }
            VaroneError::UnevenSampling { worst_ratio } => write!(
                f,
                "samples are unevenly spaced (an interval {worst_ratio:.2} times the mean); resample first"
            ),
            VaroneError::Inverse { index, error } => write!(f, "sample {index}: {error}"),
            VaroneError::Analysis(e) => e.fmt(f),
        }
    }
}

impl core::error::Error for VaroneError {}

impl From<AnalysisError> for VaroneError {
    fn from(e: AnalysisError) -> Self {
        VaroneError::Analysis(e)
    }
}
