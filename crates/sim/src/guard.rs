//! The bus monitor on the device side: every command a board takes is checked against the
//! joint limits and the speed and acceleration limits, whatever the host believed it sent.
//! Path points are judged as the path they make: every point inside the joint limits, the
//! speed of each segment and the change of speed from one segment to the next (over a
//! segment) inside the rate limits, and a buffer never asked to hold more than its 128
//! points.
//! It judges positions with the plant's own state (where each rotor is, what each board's
//! counter reads), so it shares none of the host's angle-to-count conversions and catches
//! their mistakes too; speeds and accelerations go through the codec's fixed-point words.

use std::fmt;
use std::time::Duration;

use nurse_controller::firmware::path::PATH_BUFFER_CAPACITY;
use nurse_picservo::codec::{
    Command, IoFlags, PathPoints, PathRate, StopFlags, StopMotor, TrajectoryFlags,
};
use nurse_picservo::driver::SERVO_TICK;
use nurse_picservo::emulator::{CommandRecord, ReceivedCommand};

use crate::wiring::{BOARD_AXES, SimulatedBus};

/// Slack on the joint limits for the encoder's resolution: the guard maps counts to angles
/// through a floored encoder count, one count off at most; two counts is 22 micro-radians.
const POSITION_SLACK_COUNTS: f64 = 2.0;

/// Relative slack on the speed and acceleration limits for their 16.16 fixed-point words.
const RATE_SLACK: f64 = 1e-3;

/// The limits no command may break.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandLimits {
    /// Lowest motor angle a goal may have, rad.
    pub joint_min_rad: f64,
    /// Highest motor angle a goal may have, rad.
    pub joint_max_rad: f64,
    /// Highest speed a trajectory may ask for, rad/s at the joint.
    pub max_rate_rad_s: f64,
    /// Highest acceleration a trajectory may ask for, rad/s^2 at the joint.
    pub max_accel_rad_s2: f64,
}

/// One command that broke a limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// Bus time the board took it.
    pub time: Duration,
    /// The board (chain order).
    pub board: usize,
    /// What was wrong.
    pub kind: ViolationKind,
}

/// What a command asked for that it must not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ViolationKind {
    /// A goal outside the joint limits.
    Position {
        /// The goal, as a motor angle, rad.
        goal_rad: f64,
    },
    /// A speed above the limit.
    Speed {
        /// The speed asked for, rad/s.
        rate_rad_s: f64,
    },
    /// An acceleration above the limit.
    Acceleration {
        /// The acceleration asked for, rad/s^2.
        accel_rad_s2: f64,
    },
    /// Raw PWM with the servo off: no limit can be checked, so none is allowed.
    RawPwm {
        /// The duty asked for, of 255.
        pwm: u8,
    },
    /// More path points than the board's buffer has room for (the board refuses the batch).
    PathOverfill {
        /// Points the buffer would have held.
        points: u32,
    },
    /// A motion with no goal to check (velocity mode): it could run a joint through its
    /// limit, and the run loop never sends one.
    Unbounded {
        /// What was sent.
        what: &'static str,
    },
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let t = self.time.as_secs_f64();
        let b = self.board;
        match self.kind {
            ViolationKind::Position { goal_rad } => write!(
                f,
                "board {b} was sent a goal at {:.3} deg at t = {t:.3} s, outside the joint limits",
                goal_rad.to_degrees()
            ),
            ViolationKind::Speed { rate_rad_s } => write!(
                f,
                "board {b} was sent a speed of {:.1} deg/s at t = {t:.3} s, above the limit",
                rate_rad_s.to_degrees()
            ),
            ViolationKind::Acceleration { accel_rad_s2 } => write!(
                f,
                "board {b} was sent an acceleration of {:.1} deg/s^2 at t = {t:.3} s, above the limit",
                accel_rad_s2.to_degrees()
            ),
            ViolationKind::PathOverfill { points } => write!(
                f,
                "board {b} was sent path points at t = {t:.3} s that would fill its buffer to {points} of {PATH_BUFFER_CAPACITY}"
            ),
            ViolationKind::RawPwm { pwm } => {
                write!(f, "board {b} was sent raw PWM {pwm} at t = {t:.3} s")
            }
            ViolationKind::Unbounded { what } => {
                write!(
                    f,
                    "board {b} was sent {what} at t = {t:.3} s, a motion with no goal to check"
                )
            }
        }
    }
}

/// Checks commands as the boards take them.
#[derive(Debug, Clone)]
pub struct CommandGuard {
    limits: CommandLimits,
    /// Each board's path as loaded so far (chain order).
    paths: Vec<PathWatch>,
    checked: u64,
    violation_count: u64,
    violations: Vec<Violation>,
}

/// The violations kept in full; later ones are only counted.
const KEPT_VIOLATIONS: usize = 16;

impl CommandGuard {
    /// A guard for `limits`.
    #[must_use]
    pub const fn new(limits: CommandLimits) -> Self {
        Self {
            limits,
            paths: Vec::new(),
            checked: 0,
            violation_count: 0,
            violations: Vec::new(),
        }
    }

    /// The limits.
    #[must_use]
    pub const fn limits(&self) -> &CommandLimits {
        &self.limits
    }

    /// Commands checked so far.
    #[must_use]
    pub const fn checked(&self) -> u64 {
        self.checked
    }

    /// Violations found so far, all of them.
    #[must_use]
    pub const fn violation_count(&self) -> u64 {
        self.violation_count
    }

    /// The first violations (at most 16).
    #[must_use]
    pub fn violations(&self) -> &[Violation] {
        &self.violations
    }

    /// Judges `record`, which a board of `bus` has just taken. Maps the board's counts to a
    /// motor angle through the plant: the rotor's angle now, less what the board's counter
    /// reads now, is the angle of count zero.
    pub fn check(&mut self, record: &CommandRecord, bus: &SimulatedBus) {
        let ReceivedCommand::Executed { request, .. } = record.command else {
            return;
        };
        let board = record.board;
        if self.paths.len() <= board {
            self.paths.resize(board + 1, PathWatch::default());
        }
        let lt = match request.command {
            Command::LoadTrajectory(lt) => {
                if lt.flags.contains(TrajectoryFlags::START_NOW) {
                    self.paths[board] = PathWatch::default();
                }
                lt
            }
            Command::AddPathPoints(add) => {
                self.checked += 1;
                self.check_path_points(record, bus, add.points);
                return;
            }
            Command::StartPath(_) => {
                if let Some(state) = bus.boards().get(board) {
                    let fast = state.io_flags().contains(IoFlags::FAST_PATH);
                    self.paths[board].start(record.time, fast);
                }
                return;
            }
            // Every stop but the amplifier-only one ends the path and empties the buffer.
            Command::StopMotor(StopMotor { flags, here })
                if here.is_some() || flags.intersects(!StopFlags::AMP_ENABLE) =>
            {
                self.paths[board] = PathWatch::default();
                return;
            }
            Command::StartMotion(_) | Command::ResetPosition(_) | Command::HardReset(_) => {
                self.paths[board] = PathWatch::default();
                return;
            }
            _ => return,
        };
        self.checked += 1;
        let Some(state) = bus.boards().get(board) else {
            return;
        };
        let axis = BOARD_AXES[board];
        let plant = bus.plant();
        let counts_per_rad =
            plant.drive_params(axis).counts_per_output_rev() / core::f64::consts::TAU;
        let mut found = Vec::new();
        if !lt.flags.contains(TrajectoryFlags::SERVO_ON) {
            if let Some(pwm) = lt.pwm.filter(|p| p.get() > 0) {
                found.push(ViolationKind::RawPwm { pwm: pwm.get() });
            }
        } else {
            let velocity_mode = lt.flags.contains(TrajectoryFlags::VELOCITY_MODE);
            if velocity_mode && lt.velocity.is_some_and(|v| v.raw() != 0) {
                found.push(ViolationKind::Unbounded {
                    what: "a velocity-mode move",
                });
            }
            if let (Some(goal), false) = (lt.position, velocity_mode) {
                let here = f64::from(state.position_counts());
                // A relative goal counts from the command position (encoder plus error).
                let command = here + f64::from(state.servo().position_error_counts());
                let goal_counts = if lt.flags.contains(TrajectoryFlags::RELATIVE) {
                    command + f64::from(goal.get())
                } else {
                    f64::from(goal.get())
                };
                let zero_rad = plant.rotor_angle_rad(axis) - here / counts_per_rad;
                let goal_rad = zero_rad + goal_counts / counts_per_rad;
                let slack = POSITION_SLACK_COUNTS / counts_per_rad;
                if goal_rad < self.limits.joint_min_rad - slack
                    || goal_rad > self.limits.joint_max_rad + slack
                {
                    found.push(ViolationKind::Position { goal_rad });
                }
            }
            if let Some(v) = lt.velocity {
                // The speed the chip runs: a word beyond its range saturates there.
                let rate_rad_s = v.word().counts_per_s() / counts_per_rad;
                if rate_rad_s > self.limits.max_rate_rad_s * (1.0 + RATE_SLACK) {
                    found.push(ViolationKind::Speed { rate_rad_s });
                }
            }
            if let Some(a) = lt.acceleration {
                let accel_rad_s2 = a.word().counts_per_s2() / counts_per_rad;
                if accel_rad_s2 > self.limits.max_accel_rad_s2 * (1.0 + RATE_SLACK) {
                    found.push(ViolationKind::Acceleration { accel_rad_s2 });
                }
            }
        }
        for kind in found {
            self.found(record, kind);
        }
    }

    /// Judges a batch of path points: each point's position, each segment's speed, the change
    /// of speed from the segment before, and the buffer's room.
    fn check_path_points(
        &mut self,
        record: &CommandRecord,
        bus: &SimulatedBus,
        points: PathPoints,
    ) {
        let board = record.board;
        let Some(state) = bus.boards().get(board) else {
            return;
        };
        let axis = BOARD_AXES[board];
        let plant = bus.plant();
        let counts_per_rad =
            plant.drive_params(axis).counts_per_output_rev() / core::f64::consts::TAU;
        let here = f64::from(state.position_counts());
        let zero_rad = plant.rotor_angle_rad(axis) - here / counts_per_rad;
        let fast = state.io_flags().contains(IoFlags::FAST_PATH);
        let watch = &mut self.paths[board];
        if watch.ended_by(record.time) {
            *watch = PathWatch::default();
        }
        let buffered = watch.buffered_at(record.time);
        let count = u32::try_from(points.len()).unwrap_or(u32::MAX);
        let mut found = Vec::new();
        if buffered + count > u32::try_from(PATH_BUFFER_CAPACITY).unwrap_or(u32::MAX) {
            // The board refuses the batch whole: it is not part of the path.
            found.push(ViolationKind::PathOverfill {
                points: buffered + count,
            });
        } else {
            // A new path starts from the board's command position (encoder plus error).
            let (mut position, mut velocity) = watch
                .last
                .unwrap_or((here + f64::from(state.servo().position_error_counts()), 0.0));
            let slack = POSITION_SLACK_COUNTS / counts_per_rad;
            for word in points.iter() {
                let point = word.point(fast);
                let segment_s = (SERVO_TICK * point.rate().segment_ticks()).as_secs_f64();
                position += f64::from(point.delta_counts());
                let next_velocity = f64::from(point.delta_counts()) / segment_s;
                let goal_rad = zero_rad + position / counts_per_rad;
                if goal_rad < self.limits.joint_min_rad - slack
                    || goal_rad > self.limits.joint_max_rad + slack
                {
                    found.push(ViolationKind::Position { goal_rad });
                }
                let rate_rad_s = next_velocity.abs() / counts_per_rad;
                if rate_rad_s > self.limits.max_rate_rad_s * (1.0 + RATE_SLACK) {
                    found.push(ViolationKind::Speed { rate_rad_s });
                }
                let accel_rad_s2 = (next_velocity - velocity).abs() / segment_s / counts_per_rad;
                if accel_rad_s2 > self.limits.max_accel_rad_s2 * (1.0 + RATE_SLACK) {
                    found.push(ViolationKind::Acceleration { accel_rad_s2 });
                }
                velocity = next_velocity;
            }
            watch.last = Some((position, velocity));
            watch.added += count;
            watch.fast = fast;
        }
        for kind in found {
            self.found(record, kind);
        }
    }

    fn found(&mut self, record: &CommandRecord, kind: ViolationKind) {
        self.violation_count += 1;
        if self.violations.len() < KEPT_VIOLATIONS {
            self.violations.push(Violation {
                time: record.time,
                board: record.board,
                kind,
            });
        }
    }
}

/// One board's path as the guard has seen it loaded: the model of its buffer.
///
/// Choice: the buffer's level is worked out from the points added and the segments begun
/// since the group Start Path, at the faster of the two rates of the board's mode (60 Hz, or
/// 120 Hz with the fast-path option; the run loop sends one rate); a point leaves the count as
/// its segment begins, as in the firmware model.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct PathWatch {
    /// Where the last point lies, counts, and the speed of the segment into it, counts/s;
    /// `None` until a path is loaded.
    last: Option<(f64, f64)>,
    /// Points added since the path began.
    added: u32,
    /// When the path started, if it did.
    started: Option<Duration>,
    /// Whether the fast-path option was on (the segment length).
    fast: bool,
}

impl PathWatch {
    fn start(&mut self, at: Duration, fast: bool) {
        self.started = Some(at);
        self.fast = fast;
    }

    fn segment(&self) -> Duration {
        let rate = if self.fast {
            PathRate::Hz120
        } else {
            PathRate::Hz60
        };
        SERVO_TICK * rate.segment_ticks()
    }

    /// Segments begun by `t` (each point leaves the buffer as its segment begins).
    fn begun_by(&self, t: Duration) -> u32 {
        let Some(start) = self.started else {
            return 0;
        };
        let since = t.saturating_sub(start);
        let begun = since.as_nanos() / self.segment().as_nanos() + 1;
        u32::try_from(begun).unwrap_or(u32::MAX).min(self.added)
    }

    fn buffered_at(&self, t: Duration) -> u32 {
        self.added - self.begun_by(t)
    }

    /// Whether the path had run out by `t` (its last segment over): points added after that
    /// begin a new path from wherever the board holds.
    fn ended_by(&self, t: Duration) -> bool {
        self.started
            .is_some_and(|start| t > start + self.segment() * self.added + SERVO_TICK)
    }
}
