//! The assist-as-needed law: one step per host cycle, from what was measured to the next
//! set-point (an admittance: the patient's estimated force moves a virtual mass-damper whose
//! state is the set-point) and the force the robot means to put on the patient.

use core::fmt;

use nurse_kinematics::Point;

use super::level::AssistLevel;
use super::no_progress::ProgressWatch;
use super::params::{AssistParams, ParamError};
use crate::path::{Motion, Trajectory};

/// How far back and ahead of its last progress the nearest path point is looked for, s of
/// pace: a patient cannot cover more in one cycle, and a local search keeps the figure eight's
/// crossing from being taken for the other lobe.
const SEARCH_BACK_S: f64 = 0.25;
const SEARCH_AHEAD_S: f64 = 0.4;
/// Samples of the coarse search, and refinement steps after it.
const SEARCH_SAMPLES: u32 = 24;
const REFINE_STEPS: u32 = 24;
/// Span of the difference that gives the path's direction, s of pace.
const TANGENT_SPAN_S: f64 = 0.05;
/// Cycles of the patient's force kept for the spasm rule (`AssistParams::spasm_cycles` is at
/// most this).
pub const FORCE_HISTORY: usize = 8;
/// The target slows from full pace to a stop over this much of its lead, s.
const TARGET_BRAKE_S: f64 = 0.5;

/// What one cycle measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssistInput {
    /// Time, s (any origin; the law counts from its first step).
    pub t_s: f64,
    /// F from the measured angles, mm.
    pub measured_f_mm: Point,
    /// F's measured velocity, mm/s.
    pub measured_v_mm_s: Point,
    /// The patient's estimated force on F, N.
    pub patient_force_n: Point,
    /// Whether the estimate resolves the force (`ForceEstimate::resolved`).
    pub force_resolved: bool,
}

/// Why a repetition stopped before its end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopReason {
    /// F went farther from the path than the channel's edge.
    LeftChannel {
        /// How far, mm.
        distance_mm: f64,
    },
    /// The patient's force rose faster and higher than a voluntary movement's.
    SpasmLikePull {
        /// The force when the pull was recognised, N.
        force_n: f64,
    },
    /// A current at the estimate's ceiling: the force can no longer be told.
    ForceBeyondEstimate,
    /// The arm did not advance along the path for `no_progress_s` while the robot's help could
    /// grow no more: held still against the robot, or caught on something.
    NoProgress {
        /// How long it had not advanced, s.
        held_s: f64,
    },
    /// The repetition took longer than its allowance.
    Stalled {
        /// How long it had run, s.
        elapsed_s: f64,
    },
}

impl StopReason {
    /// The reason's stable name, for logs and reports.
    #[must_use]
    pub const fn name(&self) -> &'static str {
        match self {
            StopReason::LeftChannel { .. } => "left_channel",
            StopReason::SpasmLikePull { .. } => "spasm_like_pull",
            StopReason::ForceBeyondEstimate => "force_beyond_estimate",
            StopReason::NoProgress { .. } => "no_progress",
            StopReason::Stalled { .. } => "stalled",
        }
    }
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StopReason::LeftChannel { distance_mm } => {
                write!(f, "F left the channel: {distance_mm:.1} mm from the path")
            }
            StopReason::SpasmLikePull { force_n } => {
                write!(f, "a spasm-like pull of {force_n:.1} N")
            }
            StopReason::ForceBeyondEstimate => {
                write!(f, "a motor current beyond what the force estimate resolves")
            }
            StopReason::NoProgress { held_s } => write!(
                f,
                "no progress along the path for {held_s:.1} s with all the help the level gives"
            ),
            StopReason::Stalled { elapsed_s } => {
                write!(f, "the repetition stalled ({elapsed_s:.1} s)")
            }
        }
    }
}

/// How a repetition ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// F reached the path's end.
    Completed,
    /// Stopped early.
    Stopped(StopReason),
}

/// Where the law is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AssistState {
    /// The patient is moving along the path.
    Running,
    /// The set-point is decelerating to rest (smoothly, at `stop_decel_mm_s2`).
    Stopping(Outcome),
    /// At rest; the repetition is over.
    Finished(Outcome),
}

/// One step's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssistOutput {
    /// The set-point of F for the boards: the virtual point's position, velocity and
    /// acceleration.
    pub setpoint: Motion,
    /// The force the robot means to put on the patient, N (help, resistance, walls, drag),
    /// never more than `assist_force_n`.
    pub robot_force_n: Point,
    /// The part of it that helps along the path, N: at most the level's share of
    /// `assist_force_n`.
    pub help_force_n: Point,
    /// The target the patient is shown, mm.
    pub target_mm: Point,
    /// The patient's progress along the path, 0 to 1.
    pub progress: f64,
    /// Where the law is.
    pub state: AssistState,
}

/// The work along the path so far.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AssistSummary {
    /// The patient's positive work on F, J.
    pub patient_work_j: f64,
    /// The positive work of the robot's help along the path on F, J.
    pub robot_work_j: f64,
    /// The largest force the robot meant to put on the patient, N.
    pub peak_robot_force_n: f64,
    /// How long the law has run, s.
    pub elapsed_s: f64,
}

impl AssistSummary {
    /// The patient's share of the positive work done on F, 0 to 1 (0 when nobody did any).
    #[must_use]
    pub fn patient_work_share(&self) -> f64 {
        // Under a millijoule nobody moved F (tremor and noise do about that much).
        let total = self.patient_work_j + self.robot_work_j;
        if total > 1e-3 {
            self.patient_work_j / total
        } else {
            0.0
        }
    }
}

/// The law for one repetition of a path.
#[derive(Debug, Clone, PartialEq)]
pub struct AssistLaw<T> {
    path: T,
    params: AssistParams,
    level: AssistLevel,
    started_at_s: Option<f64>,
    last_t_s: f64,
    /// The virtual point: the set-point.
    x_mm: Point,
    v_mm_s: Point,
    a_mm_s2: Point,
    /// Pace time of the path point nearest the virtual point.
    progress_s: f64,
    /// Pace time of the target.
    target_s: f64,
    state: AssistState,
    /// The patient's force magnitude over the last cycles, newest at `force_slot`.
    force_history_n: [f64; FORCE_HISTORY],
    force_slot: usize,
    /// The no-progress rule's watch over the measured arm.
    progress_watch: ProgressWatch,
    summary: AssistSummary,
}

/// Why a law could not be built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LawError {
    /// Level 100 is passive guidance: the exercise plays its own path, no interaction law.
    Passive,
    /// A parameter out of range.
    Param(ParamError),
}

impl fmt::Display for LawError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LawError::Passive => write!(
                f,
                "assist level 100 is passive guidance: play the exercise's path, not the assist law"
            ),
            LawError::Param(e) => e.fmt(f),
        }
    }
}

impl core::error::Error for LawError {}

fn unit(v: Point) -> Option<Point> {
    let n = v.norm();
    (n > 1e-9).then(|| v * (1.0 / n))
}

fn clamp_norm(v: Point, max: f64) -> Point {
    let n = v.norm();
    if n > max { v * (max / n) } else { v }
}

/// 0 below 0, 1 above 1, a smooth cubic between.
fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

impl<T: Trajectory> AssistLaw<T> {
    /// The law for one repetition of `path` at `level`.
    ///
    /// # Errors
    /// [`LawError::Passive`] at level 100, or a parameter out of range.
    pub fn new(path: T, level: AssistLevel, params: AssistParams) -> Result<Self, LawError> {
        if level.is_passive() {
            return Err(LawError::Passive);
        }
        params.validate().map_err(LawError::Param)?;
        let start = path.position(0.0);
        Ok(Self {
            path,
            params,
            level,
            started_at_s: None,
            last_t_s: 0.0,
            x_mm: start,
            v_mm_s: Point::ORIGIN,
            a_mm_s2: Point::ORIGIN,
            progress_s: 0.0,
            target_s: 0.0,
            state: AssistState::Running,
            force_history_n: [0.0; FORCE_HISTORY],
            force_slot: 0,
            progress_watch: ProgressWatch::default(),
            summary: AssistSummary::default(),
        })
    }

    /// The level.
    #[must_use]
    pub const fn level(&self) -> AssistLevel {
        self.level
    }

    /// The parameters.
    #[must_use]
    pub const fn params(&self) -> &AssistParams {
        &self.params
    }

    /// The work and peak force so far.
    #[must_use]
    pub const fn summary(&self) -> &AssistSummary {
        &self.summary
    }

    /// Where the law is.
    #[must_use]
    pub const fn state(&self) -> AssistState {
        self.state
    }

    /// The pace time of the path point nearest `x`, searched around `around_s`.
    fn nearest(&self, around_s: f64, x: Point) -> f64 {
        let end = self.path.duration_s();
        let lo = (around_s - SEARCH_BACK_S).max(0.0);
        let hi = (around_s + SEARCH_AHEAD_S).min(end);
        let step = (hi - lo) / f64::from(SEARCH_SAMPLES);
        let dist = |s: f64| self.path.position(s).distance(x);
        let mut best = (around_s.clamp(lo, hi), dist(around_s.clamp(lo, hi)));
        for i in 0..=SEARCH_SAMPLES {
            let s = lo + step * f64::from(i);
            let d = dist(s);
            if d < best.1 {
                best = (s, d);
            }
        }
        // Golden-section refinement within a sample either side.
        let (mut a, mut b) = ((best.0 - step).max(lo), (best.0 + step).min(hi));
        let g = 0.618_033_988_749_895;
        for _ in 0..REFINE_STEPS {
            let c = b - g * (b - a);
            let d = a + g * (b - a);
            if dist(c) < dist(d) {
                b = d;
            } else {
                a = c;
            }
        }
        0.5 * (a + b)
    }

    /// The path's forward direction at pace time `s`.
    fn tangent(&self, s: f64) -> Point {
        let end = self.path.duration_s();
        let here = self.path.position(s);
        let ahead = self.path.position((s + TANGENT_SPAN_S).min(end)) - here;
        unit(ahead)
            .or_else(|| unit(here - self.path.position((s - TANGENT_SPAN_S).max(0.0))))
            .or_else(|| unit(self.path.motion(s).velocity_mm_s))
            .unwrap_or(Point::ORIGIN)
    }

    /// One cycle: what was measured in, the set-point and the robot's force out.
    pub fn step(&mut self, input: &AssistInput) -> AssistOutput {
        let p = self.params;
        let first = self.started_at_s.is_none();
        let started = *self.started_at_s.get_or_insert(input.t_s);
        if first {
            // The first step: the virtual point starts where F is, at rest.
            self.x_mm = input.measured_f_mm;
            self.last_t_s = input.t_s;
        }
        let dt = (input.t_s - self.last_t_s).clamp(0.0, 2.0 * p.cycle_s);
        self.last_t_s = input.t_s;
        self.summary.elapsed_s = input.t_s - started;
        let end_s = self.path.duration_s();

        self.progress_s = self.nearest(self.progress_s, self.x_mm);
        let path_point = self.path.position(self.progress_s);

        // The target runs at the pace, slowing to wait when it leads by `target_lead_s`.
        let lead_s = self.target_s - self.progress_s;
        let pace = ((p.target_lead_s - lead_s) / TARGET_BRAKE_S).clamp(0.0, 1.0);
        self.target_s = (self.target_s + pace * dt).max(self.progress_s).min(end_s);
        let target_mm = self.path.position(self.target_s);

        let mut robot_force_n = Point::ORIGIN;
        let mut help_n = Point::ORIGIN;
        match self.state {
            AssistState::Running => {
                if let Some(outcome) = self.judge(input, end_s) {
                    self.state = AssistState::Stopping(outcome);
                } else {
                    (robot_force_n, help_n) = self.forces(path_point);
                    self.integrate(input.patient_force_n, robot_force_n, dt);
                }
            }
            AssistState::Stopping(_) | AssistState::Finished(_) => {}
        }
        if let AssistState::Stopping(outcome) = self.state {
            // A held arm does not follow the set-point: coasting on would only stretch the soft
            // servo against what holds it (a caught arm at speed, stopped at the usual
            // deceleration, tripped the supervisor's following error). That stop brakes at the
            // law's own largest acceleration, which the channel's check holds within the joints'
            // limit (`docs/assist.md`).
            let decel_mm_s2 = match outcome {
                Outcome::Stopped(StopReason::NoProgress { .. }) => p.max_accel_mm_s2,
                _ => p.stop_decel_mm_s2,
            };
            self.decelerate(decel_mm_s2, dt);
            if self.v_mm_s == Point::ORIGIN {
                self.state = AssistState::Finished(outcome);
            }
        }

        // Work along the path, from the measured motion: the patient's and the robot's help's
        // (the drag, the resistance and the walls do none of the moving).
        let v = input.measured_v_mm_s;
        let patient_w = input.patient_force_n.dot(v) * 1e-3;
        let robot_w = help_n.dot(v) * 1e-3;
        self.summary.patient_work_j += patient_w.max(0.0) * dt;
        self.summary.robot_work_j += robot_w.max(0.0) * dt;
        self.summary.peak_robot_force_n = self.summary.peak_robot_force_n.max(robot_force_n.norm());
        self.force_slot = (self.force_slot + 1) % FORCE_HISTORY;
        self.force_history_n[self.force_slot] = input.patient_force_n.norm();

        AssistOutput {
            setpoint: Motion {
                position: self.x_mm,
                velocity_mm_s: self.v_mm_s,
                acceleration_mm_s2: self.a_mm_s2,
            },
            robot_force_n,
            help_force_n: help_n,
            target_mm,
            progress: if end_s > 0.0 {
                self.progress_s / end_s
            } else {
                1.0
            },
            state: self.state,
        }
    }

    /// Whether this cycle ends the repetition, and how.
    fn judge(&mut self, input: &AssistInput, end_s: f64) -> Option<Outcome> {
        let p = &self.params;
        if !input.force_resolved {
            return Some(Outcome::Stopped(StopReason::ForceBeyondEstimate));
        }
        let measured_s = self.nearest(self.progress_s, input.measured_f_mm);
        let off_mm = self.path.position(measured_s).distance(input.measured_f_mm);
        if off_mm > p.channel_edge_mm {
            return Some(Outcome::Stopped(StopReason::LeftChannel {
                distance_mm: off_mm,
            }));
        }
        let force_n = input.patient_force_n.norm();
        let n = p.spasm_cycles as usize;
        let before_n =
            self.force_history_n[(self.force_slot + 1 + FORCE_HISTORY - n) % FORCE_HISTORY];
        let rise_n_per_s = (force_n - before_n) / (p.cycle_s * n as f64);
        if rise_n_per_s > p.spasm_rate_n_per_s && force_n > p.spasm_force_n {
            return Some(Outcome::Stopped(StopReason::SpasmLikePull { force_n }));
        }
        if self.progress_s >= end_s - 1e-3
            && input.measured_f_mm.distance(self.path.position(end_s)) < p.end_tolerance_mm
        {
            return Some(Outcome::Completed);
        }
        // The help can grow no more: its whole share, or whatever it is once the target waits
        // at the path's end (it cannot lead by more there).
        let help_spent = self.level.help_share() > 0.0
            && (self.target_s - self.progress_s >= p.help_full_s || self.target_s >= end_s);
        if let Some(held_s) = self.progress_watch.observe(
            &self.path,
            input.t_s,
            measured_s,
            help_spent,
            p.no_progress_mm,
            p.no_progress_s,
        ) {
            return Some(Outcome::Stopped(StopReason::NoProgress { held_s }));
        }
        if self.summary.elapsed_s > p.time_allowance * end_s {
            return Some(Outcome::Stopped(StopReason::Stalled {
                elapsed_s: self.summary.elapsed_s,
            }));
        }
        None
    }

    /// The robot's force on the patient this cycle, N: help along the path, resistance, the
    /// channel's walls and the virtual drag, within `assist_force_n`; and the help's part of it.
    fn forces(&self, path_point: Point) -> (Point, Point) {
        let p = &self.params;
        let tangent = self.tangent(self.progress_s);
        let behind_s = self.target_s - self.progress_s;
        let help = self.level.help_share()
            * p.assist_force_n
            * smoothstep((behind_s - p.help_from_s) / (p.help_full_s - p.help_from_s));
        let along_mm_s = self.v_mm_s.dot(tangent);
        let resist = -self.level.resistance_share()
            * p.assist_force_n
            * libm::tanh(along_mm_s / p.resist_speed_mm_s);
        let mut force = tangent * (help + resist) - self.v_mm_s * p.virtual_damping_n_s_per_mm;
        let help = tangent * help;
        let off = self.x_mm - path_point;
        let off_mm = off.norm();
        if off_mm > p.channel_free_mm
            && let Some(out) = unit(off)
        {
            let wall = p.wall_stiffness_n_per_mm * (off_mm - p.channel_free_mm)
                + p.wall_damping_n_s_per_mm * self.v_mm_s.dot(out);
            force = force - out * wall.max(0.0);
        }
        let total = clamp_norm(force, p.assist_force_n);
        // When the total is cut to the limit, the help is cut in the same proportion.
        let cut = if force.norm() > 0.0 {
            total.norm() / force.norm()
        } else {
            1.0
        };
        (total, help * cut)
    }

    /// Moves the virtual point under the patient's and the robot's forces.
    fn integrate(&mut self, patient_n: Point, robot_n: Point, dt: f64) {
        let p = &self.params;
        let a = (patient_n + robot_n) * (1e3 / p.virtual_mass_kg);
        self.a_mm_s2 = clamp_norm(a, p.max_accel_mm_s2);
        let v = clamp_norm(self.v_mm_s + self.a_mm_s2 * dt, p.max_speed_mm_s);
        self.advance_within_channel(v, dt);
    }

    /// Moves the virtual point on at `v` for `dt`, never beyond the channel's edge: the
    /// exercise was checked with the channel's width, so every set-point is one the linkage
    /// reaches. The speed away from the path is held to what the smooth stop's deceleration
    /// (`stop_decel_mm_s2`) brings to rest by the edge (173 mm/s on the path, 141 mm/s at the
    /// free band's edge with the prototype's figures), so that the set-point comes to the edge
    /// gently, its change of velocity in a cycle at most the patient's push plus that
    /// deceleration (a speed cut at the edge in one cycle would be a jump of acceleration the
    /// supervisor trips on). Along the path the speed is not held.
    fn advance_within_channel(&mut self, v: Point, dt: f64) {
        let p = self.params;
        let mut v = v;
        let path_point = self.path.position(self.nearest(self.progress_s, self.x_mm));
        let off = self.x_mm - path_point;
        if let Some(out) = unit(off) {
            let room_mm = (p.channel_edge_mm - off.norm()).max(0.0);
            let stoppable = libm::sqrt(2.0 * p.stop_decel_mm_s2 * room_mm);
            let outward = v.dot(out);
            if outward > stoppable {
                v = v - out * (outward - stoppable);
            }
        }
        if dt > 0.0 {
            self.a_mm_s2 = (v - self.v_mm_s) * (1.0 / dt);
        }
        self.v_mm_s = v;
        self.x_mm = self.x_mm + v * dt;
        let path_point = self.path.position(self.nearest(self.progress_s, self.x_mm));
        let off = self.x_mm - path_point;
        if off.norm() > p.channel_edge_mm
            && let Some(out) = unit(off)
        {
            self.x_mm = path_point + out * p.channel_edge_mm;
        }
    }

    /// One cycle of the smooth stop, at `decel` mm/s^2.
    fn decelerate(&mut self, decel: f64, dt: f64) {
        let speed = self.v_mm_s.norm();
        if speed <= decel * dt || dt == 0.0 {
            self.x_mm = self.x_mm + self.v_mm_s * (0.5 * dt);
            self.v_mm_s = Point::ORIGIN;
            self.a_mm_s2 = Point::ORIGIN;
            return;
        }
        let dir = self.v_mm_s * (1.0 / speed);
        let new_v = self.v_mm_s - dir * (decel * dt);
        self.advance_within_channel(new_v, dt);
    }
}
