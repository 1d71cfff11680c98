//! The four operation modes of the design paper (section 6.2) as one state machine that yields
//! the motors' set-point at every tick.
//!
//! ```text
//!            start_joint / start_cartesian / start_exercise / start_learning
//!   Idle ---------------------------------------------------------------> a mode
//!    ^  ^                                                                  |
//!    |  +------------- motion complete (or finish_learning) ---------------+
//!    |                                                                     | stop
//!    +--- rest reached ---- Stopping <-------------------------------------+
//!   reset
//!    |
//!   Fault <------------------------- fault (from any state) ----------------
//! ```
//!
//! A mode starts only from Idle: no switching while moving. Stop brings any motion to rest on a
//! [`StopPlan`] first. A fault (a supervisor trip) turns the motors off and needs a reset.
//! Joint and Cartesian displacements are minimum-jerk strokes at a requested peak rate or
//! speed; the Cartesian one is a straight line checked against the workspace like any exercise.
//!
//! An assisted exercise (`start_assisted`, assist as needed: `docs/assist.md`) is one more
//! mode: its set-point is not a function of time but of what was measured, so each tick is
//! [`ModeMachine::tick_assisted`] with the cycle's measurements, the assist law's set-point
//! coming back through the geometry; it returns to Idle when the law has come to rest
//! (completed, or its smooth stop with a reason).

mod error;
mod joint_move;
#[cfg(feature = "alloc")]
mod learning;

use nurse_kinematics::{Geometry, JointAngles, Point, Unreachable};

use crate::assist::{
    AssistInput, AssistLaw, AssistLevel, AssistOutput, AssistParams, AssistState, AssistSummary,
    Outcome,
};
use crate::exercise::{CheckedExercise, Exercise, JointSetpoint, WorkspaceCheck};
use crate::safety::{JointState, SafetyError, StopPlan, Trip};
pub use error::{ModeError, ModeName};
use joint_move::JointMove;
#[cfg(feature = "alloc")]
pub use learning::{LearningError, Recorder, Smoothing};

/// What the motors must do this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Servo to this set-point.
    Track(JointSetpoint),
    /// Amplifiers on, no servo goal: the therapist moves the arm (learning).
    Free,
    /// Amplifiers off (fault).
    Off,
}

// The assisted state carries the law and its path by value: the crate builds without an
// allocator (no `Box`), and there is one machine per run, so its size costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
enum State {
    Idle,
    Joint(JointMove),
    Cartesian {
        start_s: f64,
        play: CheckedExercise,
    },
    Exercise {
        start_s: f64,
        play: CheckedExercise,
    },
    /// The patient leads: the law's set-point each tick, through the narrowed geometry.
    Assisted {
        law: AssistLaw<Exercise>,
        narrowed: Geometry,
        /// The set-point of the last tick (held by [`ModeMachine::tick`]).
        last: JointSetpoint,
    },
    #[cfg(feature = "alloc")]
    Learning(Recorder),
    Stopping(StopPlan),
    Fault(Trip),
}

/// The operation-mode state machine.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeMachine {
    geometry: Geometry,
    stop_decel_rad_s2: f64,
    state: State,
    /// Where Idle holds.
    hold: JointAngles,
    /// How the last assisted exercise ended, and its work.
    assisted: Option<(Outcome, AssistSummary)>,
    /// The work of the last assisted exercise when it was left, however it ended (a trip, a
    /// stop, the law's own end).
    assist_summary: Option<AssistSummary>,
}

/// One tick of an assisted exercise ([`ModeMachine::tick_assisted`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssistTick {
    /// What the motors must do.
    pub command: Command,
    /// What the law gave: its set-point in F, the robot's force, the target shown.
    pub output: AssistOutput,
}

impl ModeMachine {
    /// Idle, holding `current`; stops decelerate at `stop_decel_rad_s2`.
    pub fn new(
        geometry: Geometry,
        current: JointAngles,
        stop_decel_rad_s2: f64,
    ) -> Result<Self, ModeError> {
        positive("stop deceleration (rad/s^2)", stop_decel_rad_s2)?;
        Ok(Self {
            geometry,
            stop_decel_rad_s2,
            state: State::Idle,
            hold: current,
            assisted: None,
            assist_summary: None,
        })
    }

    /// The current state's name.
    #[must_use]
    pub fn mode(&self) -> ModeName {
        match self.state {
            State::Idle => ModeName::Idle,
            State::Joint(_) => ModeName::Joint,
            State::Cartesian { .. } => ModeName::Cartesian,
            State::Exercise { .. } => ModeName::Exercise,
            State::Assisted { .. } => ModeName::Assisted,
            #[cfg(feature = "alloc")]
            State::Learning(_) => ModeName::Learning,
            State::Stopping(_) => ModeName::Stopping,
            State::Fault(_) => ModeName::Fault,
        }
    }

    /// The trip that put the machine in Fault, if it is there.
    #[must_use]
    pub fn fault(&self) -> Option<Trip> {
        match self.state {
            State::Fault(trip) => Some(trip),
            _ => None,
        }
    }

    fn require_idle(&self, to: ModeName) -> Result<(), ModeError> {
        match self.state {
            State::Idle => Ok(()),
            _ => Err(ModeError::NotAllowed {
                from: self.mode(),
                to,
            }),
        }
    }

    /// Joint displacement from the held pose to `target`, the farther motor peaking at
    /// `peak_rate_rad_s`.
    pub fn start_joint(
        &mut self,
        now_s: f64,
        target: JointAngles,
        peak_rate_rad_s: f64,
    ) -> Result<(), ModeError> {
        self.require_idle(ModeName::Joint)?;
        positive("peak rate (rad/s)", peak_rate_rad_s)?;
        let f = self.geometry.forward_f(target).map_err(ModeError::Target)?;
        self.geometry.inverse(f).map_err(ModeError::Target)?;
        self.state = State::Joint(JointMove::new(now_s, self.hold, target, peak_rate_rad_s));
        Ok(())
    }

    /// Cartesian displacement of F on a straight line from the held pose to `target`, peaking at
    /// `peak_speed_mm_s`, refused if any sample of the line (at `check`) leaves the workspace.
    pub fn start_cartesian(
        &mut self,
        now_s: f64,
        target: Point,
        peak_speed_mm_s: f64,
        check: &WorkspaceCheck,
    ) -> Result<(), ModeError> {
        self.require_idle(ModeName::Cartesian)?;
        let from = self
            .geometry
            .forward_f(self.hold)
            .map_err(ModeError::Target)?;
        let play = Exercise::line_move(from, target, peak_speed_mm_s)
            .map_err(ModeError::Exercise)?
            .check(&self.geometry, check)
            .map_err(ModeError::Check)?;
        self.state = State::Cartesian {
            start_s: now_s,
            play,
        };
        Ok(())
    }

    /// Plays a checked exercise from `now_s`. The caller should first bring F to the
    /// exercise's start (a Cartesian displacement), or the first set-point is a jump.
    pub fn start_exercise(&mut self, now_s: f64, play: CheckedExercise) -> Result<(), ModeError> {
        self.require_idle(ModeName::Exercise)?;
        self.state = State::Exercise {
            start_s: now_s,
            play,
        };
        Ok(())
    }

    /// Plays a checked exercise with the patient leading (assist as needed, `docs/assist.md`):
    /// from now on each tick's set-point is the assist law's, stepped on what was measured
    /// ([`ModeMachine::tick_assisted`]), starting where the machine holds (the caller first
    /// brings F to the exercise's start). Refused at level 100 (passive guidance is
    /// [`ModeMachine::start_exercise`]), for parameters out of range, and for an exercise
    /// whose channel (the law's `channel_edge_mm` around its path) leaves the workspace.
    pub fn start_assisted(
        &mut self,
        play: CheckedExercise,
        level: AssistLevel,
        params: AssistParams,
    ) -> Result<(), ModeError> {
        self.require_idle(ModeName::Assisted)?;
        params
            .validate()
            .map_err(|e| ModeError::Assist(crate::assist::LawError::Param(e)))?;
        play.check_channel(params.channel_edge_mm)
            .map_err(ModeError::Channel)?;
        let narrowed = play
            .check()
            .narrowed(play.geometry())
            .map_err(ModeError::Check)?;
        let law =
            AssistLaw::new(play.exercise().clone(), level, params).map_err(ModeError::Assist)?;
        let last = self
            .joint_setpoint(JointState {
                angles: self.hold,
                rates_rad_s: [0.0; 2],
            })
            .map_err(ModeError::Target)?;
        self.assisted = None;
        self.assist_summary = None;
        self.state = State::Assisted {
            law,
            narrowed,
            last,
        };
        Ok(())
    }

    /// One tick of an assisted exercise: the law stepped on `input`, its set-point through
    /// the narrowed geometry (inverse kinematics, rates through the Jacobian). When the law
    /// has come to rest (completed, or stopped smoothly with a reason) the machine goes Idle,
    /// holding its last set-point, and [`ModeMachine::assisted`] says how it ended. `None`
    /// outside an assisted exercise.
    ///
    /// # Errors
    /// A set-point the narrowed geometry cannot reach (the channel was checked, so this is
    /// a set-point between its samples): the caller must stop.
    pub fn tick_assisted(
        &mut self,
        input: &AssistInput,
    ) -> Result<Option<AssistTick>, Unreachable> {
        let State::Assisted {
            law,
            narrowed,
            last,
        } = &mut self.state
        else {
            return Ok(None);
        };
        let output = law.step(input);
        let angles = narrowed.inverse(output.setpoint.position)?;
        let dt = law.params().cycle_s;
        let rates_rad_s = narrowed
            .jacobian(angles)
            .joint_rates(output.setpoint.velocity_mm_s)
            .unwrap_or([
                (angles.theta1_rad - last.angles.theta1_rad) / dt,
                (angles.theta2_rad - last.angles.theta2_rad) / dt,
            ]);
        let sp = JointSetpoint {
            f: output.setpoint.position,
            angles,
            rates_rad_s,
        };
        *last = sp;
        if let AssistState::Finished(outcome) = output.state {
            self.assisted = Some((outcome, *law.summary()));
            self.assist_summary = Some(*law.summary());
            self.state = State::Idle;
            self.hold = angles;
        }
        Ok(Some(AssistTick {
            command: Command::Track(sp),
            output,
        }))
    }

    /// How the last assisted exercise ended and its work (the law's summary), once it has.
    #[must_use]
    pub const fn assisted(&self) -> Option<(Outcome, AssistSummary)> {
        self.assisted
    }

    /// The running assisted exercise's work so far, if one is running.
    #[must_use]
    pub fn assist_summary(&self) -> Option<AssistSummary> {
        match &self.state {
            State::Assisted { law, .. } => Some(*law.summary()),
            _ => self.assist_summary,
        }
    }

    fn keep_assist_summary(&mut self) {
        if let State::Assisted { law, .. } = &self.state {
            self.assist_summary = Some(*law.summary());
        }
    }

    /// Holds `current` from now on, in Idle: after the servos were switched on again where
    /// the arm is (after an assisted exercise, whose soft servo left the arm off its last
    /// set-point).
    pub fn hold_at(&mut self, current: JointAngles) -> Result<(), ModeError> {
        self.require_idle(ModeName::Idle)?;
        self.hold = current;
        Ok(())
    }

    /// Brings any motion to rest from `current` (the last commanded state). From Idle or
    /// Stopping this changes nothing; in Learning use `finish_learning`; in Fault it is refused.
    pub fn stop(&mut self, now_s: f64, current: JointState) -> Result<(), ModeError> {
        match self.state {
            State::Idle | State::Stopping(_) => Ok(()),
            State::Joint(_)
            | State::Cartesian { .. }
            | State::Exercise { .. }
            | State::Assisted { .. } => {
                let plan = StopPlan::new(now_s, current, self.stop_decel_rad_s2)
                    .map_err(ModeError::Safety)?;
                self.keep_assist_summary();
                self.state = State::Stopping(plan);
                Ok(())
            }
            _ => Err(ModeError::NotAllowed {
                from: self.mode(),
                to: ModeName::Stopping,
            }),
        }
    }

    /// A supervisor trip: motors off, whatever the state, until [`ModeMachine::reset`].
    pub fn trip(&mut self, trip: Trip) {
        self.keep_assist_summary();
        self.state = State::Fault(trip);
    }

    /// Leaves Fault for Idle, holding `current` (the measured pose after the motors stopped).
    pub fn reset(&mut self, current: JointAngles) -> Result<(), ModeError> {
        match self.state {
            State::Fault(_) => {
                self.state = State::Idle;
                self.hold = current;
                Ok(())
            }
            _ => Err(ModeError::NotAllowed {
                from: self.mode(),
                to: ModeName::Idle,
            }),
        }
    }

    /// The command for this tick. `measured` is recorded in learning mode. A completed motion
    /// returns to Idle holding where it ended. An exercise or Cartesian sample between two
    /// checked samples that breaks a limit is returned as an error: the caller should stop.
    pub fn tick(&mut self, now_s: f64, measured: JointAngles) -> Result<Command, Unreachable> {
        let (command, finished) = match &mut self.state {
            State::Idle => {
                let s = JointState {
                    angles: self.hold,
                    rates_rad_s: [0.0; 2],
                };
                (self.track(s)?, None)
            }
            State::Joint(m) => {
                let s = m.setpoint(now_s);
                let done = m.is_done(now_s).then(|| m.target());
                (self.track(s)?, done)
            }
            State::Cartesian { start_s, play } | State::Exercise { start_s, play } => {
                let t_s = now_s - *start_s;
                let sp = play.setpoint(t_s)?;
                let done = (t_s >= play.duration_s()).then_some(sp.angles);
                (Command::Track(sp), done)
            }
            State::Assisted { last, .. } => (Command::Track(*last), None),
            #[cfg(feature = "alloc")]
            State::Learning(recorder) => {
                recorder.record(now_s, measured);
                (Command::Free, None)
            }
            State::Stopping(plan) => {
                let s = plan.setpoint(now_s);
                let done = plan.is_done(now_s).then(|| plan.rest());
                (self.track(s)?, done)
            }
            State::Fault(_) => (Command::Off, None),
        };
        #[cfg(not(feature = "alloc"))]
        let _ = measured;
        if let Some(rest) = finished {
            self.state = State::Idle;
            self.hold = rest;
        }
        Ok(command)
    }

    /// A joint-space set-point with its F, by forward kinematics.
    fn track(&self, s: JointState) -> Result<Command, Unreachable> {
        self.joint_setpoint(s).map(Command::Track)
    }

    fn joint_setpoint(&self, s: JointState) -> Result<JointSetpoint, Unreachable> {
        Ok(JointSetpoint {
            f: self.geometry.forward_f(s.angles)?,
            angles: s.angles,
            rates_rad_s: s.rates_rad_s,
        })
    }
}

fn positive(what: &'static str, value: f64) -> Result<f64, ModeError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ModeError::Safety(SafetyError::NotPositive { what, value }))
    }
}

#[cfg(test)]
mod tests;
