//! State names and why a request to the mode machine was refused.

use core::fmt;

use nurse_kinematics::Unreachable;

use crate::assist::LawError;
use crate::exercise::{CheckError, ExerciseError};
use crate::safety::SafetyError;

/// The name of a state, for messages and logs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeName {
    /// Holding position, ready for a mode.
    Idle,
    /// Joint displacement.
    Joint,
    /// Cartesian displacement.
    Cartesian,
    /// Playing an exercise.
    Exercise,
    /// Playing an exercise with the patient leading (assist as needed).
    Assisted,
    /// Recording a path moved by hand, motors free.
    Learning,
    /// Decelerating to rest.
    Stopping,
    /// Motors off after a trip, waiting for a reset.
    Fault,
}

impl fmt::Display for ModeName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ModeName::Idle => "idle",
            ModeName::Joint => "joint displacement",
            ModeName::Cartesian => "Cartesian displacement",
            ModeName::Exercise => "exercise",
            ModeName::Assisted => "assisted exercise",
            ModeName::Learning => "learning",
            ModeName::Stopping => "stopping",
            ModeName::Fault => "fault",
        })
    }
}

/// Why a request was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModeError {
    /// The transition is not allowed from the current state.
    NotAllowed {
        /// The current state.
        from: ModeName,
        /// The state asked for.
        to: ModeName,
    },
    /// A joint target is not a pose of the linkage.
    Target(Unreachable),
    /// A rate, speed or deceleration is not a positive number.
    Safety(SafetyError),
    /// The Cartesian move could not be built.
    Exercise(ExerciseError),
    /// The Cartesian move leaves the workspace.
    Check(CheckError),
    /// The assist law could not be set up (level 100, a parameter out of range).
    Assist(LawError),
    /// The channel of an assisted exercise leaves the workspace.
    Channel(CheckError),
}

impl fmt::Display for ModeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModeError::NotAllowed { from, to } => {
                write!(f, "cannot go from {from} to {to}")
            }
            ModeError::Target(e) => write!(f, "joint target: {e}"),
            ModeError::Safety(e) => write!(f, "{e}"),
            ModeError::Exercise(e) => write!(f, "Cartesian move: {e}"),
            ModeError::Check(e) => write!(f, "Cartesian move: {e}"),
            ModeError::Assist(e) => write!(f, "assist: {e}"),
            ModeError::Channel(e) => write!(f, "the assist channel around the path: {e}"),
        }
    }
}

impl core::error::Error for ModeError {}
