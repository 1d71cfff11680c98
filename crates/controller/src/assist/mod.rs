//! Assist as needed: the patient leads, the robot helps only as much as they need.
//!
//! `docs/assist.md` is the design; this module is its host-side half, below the application:
//!
//! - [`AssistLevel`]: the one number, 100 passive (the exercise's own path, unchanged), 1 to
//!   99 active-assisted, 0 active, negative resistive.
//! - [`DriveModel`] and [`ForceEstimator`]: the patient's force at F from the boards' current
//!   readings (their sign from the position error, [`DriveModel::signed_current_a`]), less
//!   the linkage's own dynamics and friction from the device model, through J^-T.
//! - [`AssistLaw`]: the law, a pure state machine stepped once per host cycle. The estimated
//!   force drives a virtual mass-damper whose state is the streamed set-point (an admittance);
//!   a target runs ahead at the prescribed pace and waits for the patient; help along the
//!   path grows with how far they fall behind, up to the level's share of `assist_force_n`;
//!   walls keep F in a channel; the repetition ends smoothly with a named [`StopReason`] when
//!   F leaves the channel, on a spasm-like pull, when the estimate saturates, when the arm
//!   makes no progress though the help is whole, or when it stalls.
//! - [`Progression`]: the level after a session, at most one step from the last.
//!
//! ```
//! use nurse_controller::assist::{AssistInput, AssistLaw, AssistLevel, AssistParams, AssistState};
//! use nurse_controller::path::{Line, MinimumJerk, Timed, Trajectory};
//! use nurse_kinematics::Point;
//!
//! let path = Timed::new(
//!     Line::new(Point::new(0.0, 400.0), Point::new(100.0, 400.0))?,
//!     MinimumJerk::new(2.0)?,
//! );
//! let level: AssistLevel = "60".parse()?;
//! let mut law = AssistLaw::new(path, level, AssistParams::PROTOTYPE)?;
//! // A patient who does nothing: the robot carries them, with at most 60 % of its force.
//! let mut f = Point::new(0.0, 400.0);
//! for k in 0..400 {
//!     let out = law.step(&AssistInput {
//!         t_s: f64::from(k) * 0.02,
//!         measured_f_mm: f,
//!         measured_v_mm_s: Point::ORIGIN,
//!         patient_force_n: Point::ORIGIN,
//!         force_resolved: true,
//!     });
//!     assert!(out.help_force_n.norm() <= 0.6 * 2.3 + 1e-9);
//!     assert!(out.robot_force_n.norm() <= 2.3 + 1e-9);
//!     f = out.setpoint.position;
//! }
//! assert!(matches!(law.state(), AssistState::Finished(_)));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod drive;
mod estimator;
mod law;
mod level;
mod no_progress;
mod params;
mod progression;

pub use drive::DriveModel;
pub use estimator::{EstimateError, EstimatorInput, ForceEstimate, ForceEstimator};
pub use law::{
    AssistInput, AssistLaw, AssistOutput, AssistState, AssistSummary, FORCE_HISTORY, LawError,
    Outcome, StopReason,
};
pub use level::{AssistLevel, LevelError};
pub use params::{AssistParams, ParamError};
pub use progression::{Progression, RepetitionResult};

#[cfg(test)]
mod tests;
