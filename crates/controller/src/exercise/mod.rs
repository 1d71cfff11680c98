//! Exercises: the library of the papers' four arm exercises, customised per patient without any
//! mechanical change, and checked against the workspace before they may be played.
//!
//! [`ExerciseKind`] names an exercise; [`ExerciseParams`] customises it (centre, scale, period,
//! repetitions, arm side, the patient's [`ArmModel`]); [`Exercise::new`] builds the motion of F;
//! [`Exercise::check`] samples it through the inverse kinematics and returns a
//! [`CheckedExercise`], the only thing the exercise mode plays, or the [`OutOfReach`] naming the
//! first sample that breaks a limit.
//!
//! Shapes. Shoulder and elbow exercises are arcs about the modelled shoulder or elbow, swept out
//! and back with minimum-jerk strokes, through the centre at mid-sweep; scale multiplies the
//! sweep (60 degrees at scale 1). The figure eight and the circle are scaled about the centre
//! and played with [`SmoothLoop`]. Left-arm exercises are mirrored about x = centre.

mod arm;
mod check;
pub mod dose;
mod error;
mod library;
#[cfg(feature = "alloc")]
mod replay;

pub use arm::ArmModel;
pub use check::{
    CheckError, CheckedExercise, JointSetpoint, OutOfReach, PaceLimit, PeakTorque, TooFast,
    WorkspaceCheck,
};
pub use error::ExerciseError;
pub use library::ExerciseKind;
#[cfg(feature = "alloc")]
pub use replay::{RAMP_S, Replay};

use nurse_kinematics::Point;

use crate::path::{
    Arc, FigureEight, Line, MinimumJerk, Motion, OutAndBack, SmoothLoop, Timed, Trajectory,
};

/// Which of the patient's arms the exercise is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ArmSide {
    /// The right arm: the library's shapes as stated.
    #[default]
    Right,
    /// The left arm: the right-arm shape mirrored about the patient's sagittal plane.
    Left,
}

/// Per-patient customisation of a library exercise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExerciseParams {
    /// Where the exercise is centred (the hand's rest point), mm.
    pub centre: Point,
    /// Size factor, 1 for the library size (see [`ExerciseKind::base_size`]).
    pub scale: f64,
    /// Time for one repetition, s.
    pub period_s: f64,
    /// How many times it is played.
    pub repetitions: u32,
    /// Which arm.
    pub side: ArmSide,
    /// The patient's arm.
    pub arm: ArmModel,
}

impl ExerciseParams {
    /// Default exercise centre: the figure eight's, (0, 424) mm.
    pub const DEFAULT_CENTRE: Point = FigureEight::DEFAULT_CENTRE;

    /// The library defaults for `kind`: centre (0, 424) mm, scale 1, the kind's period, one
    /// repetition, right arm, mean adult arm.
    #[must_use]
    pub const fn defaults(kind: ExerciseKind) -> Self {
        Self {
            centre: Self::DEFAULT_CENTRE,
            scale: 1.0,
            period_s: kind.default_period_s(),
            repetitions: 1,
            side: ArmSide::Right,
            arm: ArmModel::MEAN_ADULT,
        }
    }
}

/// The motion of F for one prescribed exercise. Not yet known to be playable: see
/// [`Exercise::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct Exercise {
    name: &'static str,
    shape: Shape,
    /// Mirror about this x (mm), for the left arm.
    mirror_x_mm: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
enum Shape {
    Sweep(Timed<Arc, OutAndBack>),
    Loop(Timed<FigureEight, SmoothLoop>),
    Circle(Timed<Arc, SmoothLoop>),
    Move(Timed<Line, MinimumJerk>),
    #[cfg(feature = "alloc")]
    Recorded(Replay),
}

impl Exercise {
    /// Builds `kind` customised by `params`.
    pub fn new(kind: ExerciseKind, params: &ExerciseParams) -> Result<Self, ExerciseError> {
        let scale = positive("scale", params.scale)?;
        let period_s = params.period_s;
        let centre = params.centre;
        let size = kind.base_size() * scale;
        let shape = match kind {
            ExerciseKind::Shoulder | ExerciseKind::Elbow => {
                params.arm.validate()?;
                let pivot = if kind == ExerciseKind::Shoulder {
                    params.arm.shoulder(centre)
                } else {
                    params.arm.elbow(centre)
                };
                let radial = centre - pivot;
                // Start at the lateral end (clockwise of the centre), sweep medially.
                let arc = Arc::new(pivot, radial.norm(), radial.angle_rad() - 0.5 * size, size)?;
                Shape::Sweep(Timed::new(
                    arc,
                    OutAndBack::new(period_s, params.repetitions)?,
                ))
            }
            ExerciseKind::FigureEight => Shape::Loop(Timed::new(
                FigureEight::new(centre, size, 0.5 * size)?,
                SmoothLoop::new(period_s, params.repetitions)?,
            )),
            ExerciseKind::Circle => Shape::Circle(Timed::new(
                Arc::circle(centre, size, core::f64::consts::PI)?,
                SmoothLoop::new(period_s, params.repetitions)?,
            )),
        };
        let mirror_x_mm = match params.side {
            ArmSide::Right => None,
            ArmSide::Left => Some(centre.x_mm),
        };
        Ok(Self {
            name: kind.name(),
            shape,
            mirror_x_mm,
        })
    }

    /// Name of a Cartesian displacement.
    pub const MOVE_NAME: &'static str = "cartesian-move";

    /// The shortest duration of a [`Exercise::line_move`], s.
    pub const MIN_MOVE_S: f64 = 0.3;

    /// A Cartesian displacement: F on a straight line from `from` to `to`, a minimum-jerk
    /// stroke whose peak speed is `peak_speed_mm_s` (the stroke lasts 15/8 of distance over
    /// peak speed, at least 1 ms).
    pub fn line_move(from: Point, to: Point, peak_speed_mm_s: f64) -> Result<Self, ExerciseError> {
        let peak = positive("peak speed (mm/s)", peak_speed_mm_s)?;
        let line = Line::new(from, to)?;
        // A short move still takes MIN_MOVE_S: the minimum-jerk acceleration grows as length /
        // duration^2, so a millimetre done "at speed" would ask the motors for a jolt.
        let duration_s =
            (MinimumJerk::PEAK_OVER_MEAN * line.length_mm() / peak).max(Self::MIN_MOVE_S);
        Ok(Self {
            name: Self::MOVE_NAME,
            shape: Shape::Move(Timed::new(line, MinimumJerk::new(duration_s)?)),
            mirror_x_mm: None,
        })
    }

    /// A recorded (learning-mode) path as an exercise, played where it was recorded.
    #[cfg(feature = "alloc")]
    #[must_use]
    pub fn recorded(replay: Replay) -> Self {
        Self {
            name: Replay::NAME,
            shape: Shape::Recorded(replay),
            mirror_x_mm: None,
        }
    }

    /// The exercise's stable name (a library name, or `recorded`).
    #[must_use]
    pub const fn name(&self) -> &'static str {
        self.name
    }
}

fn positive(what: &'static str, value: f64) -> Result<f64, ExerciseError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ExerciseError::NotPositive { what, value })
    }
}

impl Trajectory for Exercise {
    fn duration_s(&self) -> f64 {
        match &self.shape {
            Shape::Sweep(t) => t.duration_s(),
            Shape::Loop(t) => t.duration_s(),
            Shape::Circle(t) => t.duration_s(),
            Shape::Move(t) => t.duration_s(),
            #[cfg(feature = "alloc")]
            Shape::Recorded(t) => t.duration_s(),
        }
    }

    fn motion(&self, t_s: f64) -> Motion {
        let m = match &self.shape {
            Shape::Sweep(t) => t.motion(t_s),
            Shape::Loop(t) => t.motion(t_s),
            Shape::Circle(t) => t.motion(t_s),
            Shape::Move(t) => t.motion(t_s),
            #[cfg(feature = "alloc")]
            Shape::Recorded(t) => t.motion(t_s),
        };
        match self.mirror_x_mm {
            None => m,
            Some(x_mm) => Motion {
                position: Point::new(2.0 * x_mm - m.position.x_mm, m.position.y_mm),
                velocity_mm_s: Point::new(-m.velocity_mm_s.x_mm, m.velocity_mm_s.y_mm),
                acceleration_mm_s2: Point::new(
                    -m.acceleration_mm_s2.x_mm,
                    m.acceleration_mm_s2.y_mm,
                ),
            },
        }
    }
}

#[cfg(test)]
mod tests;
