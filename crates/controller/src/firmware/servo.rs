//! One PIC-SERVO SC axis, tick by tick: the operating modes of datasheet §4.4 layered on the
//! profile generator, the PID filter, current limiting and the status flags.
//!
//! The emulator owns time and pins. It decodes a command packet into a call here
//! ([`Servo::load_trajectory`], [`Servo::stop`], …), and once per servo tick passes the encoder
//! count and the CUR_SENSE reading to [`Servo::tick`] and drives the amplifier with the
//! returned PWM, DIR and enable.
//!
//! Within a tick the order is: read the encoder; advance the command position (profile, path
//! or hold); compute the error; trip on |e| > EL or run the filter; apply current limiting.

use super::command::{StopCommand, StopMode, TrajectoryCommand, TrajectoryMode};
use super::current_limit::CurrentLimiter;
use super::path::{PathError, PathInterpolator};
use super::pid::{Drive, Gains, Pid, PositionErrorTrip};
use super::profile::{ProfileGenerator, Ramp};
use super::status::{AuxStatus, StatusFlags};
use super::units::{AccelerationWord, VelocityWord};

/// What the chip reads at the start of a tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TickInput {
    /// The 32-bit encoder counter, counts.
    pub position_counts: i32,
    /// The CUR_SENSE A/D reading, 0 (0 V) ..= 255 (5 V).
    pub current_sense: u8,
}

/// What the chip drives at the end of a tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TickOutput {
    /// PWM magnitude (after current limiting) and DIR.
    pub drive: Drive,
    /// The amplifier ENABLE output as last set by Stop Motor bit 0.
    pub amplifier_enable: bool,
}

/// The operating mode: which layer generates the command position.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    /// Servo off: raw PWM output; the command position follows the motor.
    Off { drive: Drive },
    /// Servo holding the command position still.
    Hold,
    /// Trapezoidal profile toward the stored goal.
    Trapezoidal,
    /// Velocity profile toward ± the stored velocity.
    Velocity { reverse: bool },
    /// Decelerating to rest at the stored acceleration.
    SmoothStop,
    /// Interpolating buffered path points.
    Path,
}

/// The firmware state of one axis.
#[derive(Clone, Debug)]
pub struct Servo {
    gains: Gains,
    pid: Pid,
    profile: ProfileGenerator,
    path: PathInterpolator,
    current_limiter: CurrentLimiter,
    mode: Mode,
    /// Stored trapezoidal goal, counts (64-bit so relative moves never overflow).
    goal_counts: i64,
    velocity: VelocityWord,
    acceleration: AccelerationWord,
    /// The Load Trajectory waiting for Start Motion.
    pending: Option<TrajectoryCommand>,
    amplifier_enabled: bool,
    fast_path: bool,
    position_error_latched: bool,
    overcurrent_latched: bool,
    accelerating: bool,
    slewing: bool,
    last_position_counts: i32,
    last_velocity_counts_per_tick: i32,
    /// The output asked for last tick, before current limiting.
    last_demand: Drive,
    last_trip: Option<PositionErrorTrip>,
}

impl Default for Servo {
    fn default() -> Self {
        Self::new()
    }
}

impl Servo {
    /// The power-up state: servo off, PWM 0, gains reset, amplifier disabled, position 0,
    /// `MOVE_DONE` and `POS_ERR` set.
    pub const fn new() -> Self {
        Self {
            gains: Gains::RESET,
            pid: Pid::new(),
            profile: ProfileGenerator::at(0),
            path: PathInterpolator::new(),
            current_limiter: CurrentLimiter::new(),
            mode: Mode::Off { drive: Drive::OFF },
            goal_counts: 0,
            velocity: VelocityWord::ZERO,
            acceleration: AccelerationWord::ZERO,
            pending: None,
            amplifier_enabled: false,
            fast_path: false,
            position_error_latched: true,
            overcurrent_latched: false,
            accelerating: false,
            slewing: false,
            last_position_counts: 0,
            last_velocity_counts_per_tick: 0,
            last_demand: Drive::OFF,
            last_trip: None,
        }
    }

    // ----- commands -------------------------------------------------------------------------

    /// Set Gain. Takes effect on the next tick; a lower IL clamps the integral then.
    pub const fn set_gains(&mut self, gains: Gains) {
        self.gains = gains;
    }

    /// The gains in force.
    pub const fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The fast-path option of I/O Control (bit 6). It decides how path words added from now
    /// on are read; points already buffered keep the rate they were decoded with (choice).
    pub const fn set_fast_path(&mut self, fast_path: bool) {
        self.fast_path = fast_path;
    }

    /// Load Trajectory: runs at once if `start_now`, otherwise replaces the buffered command.
    ///
    /// Choice: a start-now command leaves any buffered command in place for a later Start
    /// Motion.
    pub fn load_trajectory(&mut self, command: TrajectoryCommand) {
        if command.start_now {
            self.apply_trajectory(command);
        } else {
            self.pending = Some(command);
        }
    }

    /// The Load Trajectory waiting for Start Motion, if any.
    pub const fn pending_trajectory(&self) -> Option<&TrajectoryCommand> {
        self.pending.as_ref()
    }

    /// Start Motion: runs the buffered Load Trajectory. Choice: the buffer is consumed, and a
    /// Start Motion with nothing buffered does nothing.
    pub fn start_motion(&mut self) {
        if let Some(command) = self.pending.take() {
            self.apply_trajectory(command);
        }
    }

    /// Stop Motor. The amplifier enable is applied on every call.
    ///
    /// Choices: abrupt stop holds the current *command* position (datasheet §4.4.2: "the PID
    /// control filter servos to the current command position"); abrupt, smooth and Stop Here
    /// switch the servo on if it was off, starting from the tracked actual position and
    /// velocity; every stop except amplifier-only ends path mode and empties the path buffer.
    ///
    /// Choice (the datasheet is silent on a smooth stop mid-path): "the current programmed
    /// acceleration" is that of the last trajectory that was *started* (one loaded and never
    /// started does not count), and the ramp starts from the path's command velocity. With no
    /// acceleration programmed (zero: nothing started since power-up) a smooth stop would never
    /// slow down, so it stops as the abrupt stop does, holding the command position: the host
    /// must program its stop acceleration before it starts a path.
    pub fn stop(&mut self, command: StopCommand) {
        self.amplifier_enabled = command.amplifier_enable;
        match command.mode {
            StopMode::AmplifierOnly => {}
            StopMode::MotorOff => self.disable_servo(Drive::OFF),
            StopMode::Abrupt => {
                self.enable_servo(Mode::Hold);
                self.profile.halt();
            }
            StopMode::Smooth if self.mode == Mode::Path && self.acceleration.raw() == 0 => {
                self.enable_servo(Mode::Hold);
                self.profile.halt();
            }
            StopMode::Smooth => self.enable_servo(Mode::SmoothStop),
            StopMode::Here { position_counts } => {
                self.enable_servo(Mode::Hold);
                self.profile.jump_to(i64::from(position_counts));
            }
        }
    }

    /// Add Path Points with data: appends path words read in the current fast-path mode.
    pub fn add_path_points(&mut self, words: &[u16]) -> Result<(), PathError> {
        self.path.add_words(words, self.fast_path)
    }

    /// Add Path Points with no data: starts the path from the current integer command position
    /// (any fraction is dropped, and the command velocity is zeroed: the host plans the path
    /// from position + position error, which is that integer).
    ///
    /// Choice: with the servo off this does nothing; `PATH_MODE` stays clear and the points
    /// stay buffered.
    pub fn start_path(&mut self) {
        if matches!(self.mode, Mode::Off { .. }) {
            return;
        }
        self.profile.halt();
        self.mode = Mode::Path;
        self.path.start();
    }

    /// Path points waiting in the buffer.
    pub const fn path_points_buffered(&self) -> u8 {
        self.path.points_buffered()
    }

    /// Reset Position / Set Position: the caller sets its encoder counter to
    /// `new_position_counts`; the command position is set to the same value so the motor does
    /// not jump.
    ///
    /// Choice: any profile or path under way ends; a servo that was on holds the new position.
    pub fn reset_position(&mut self, new_position_counts: i32) {
        self.last_position_counts = new_position_counts;
        self.last_velocity_counts_per_tick = 0;
        if matches!(self.mode, Mode::Off { .. }) {
            self.profile.track(new_position_counts, 0);
        } else {
            self.path.stop();
            self.mode = Mode::Hold;
            self.profile.jump_to(i64::from(new_position_counts));
            self.pid.reset(0);
        }
    }

    /// Clear Bits: clears the latched `OVERCURRENT` and `POS_ERR`.
    pub const fn clear_latched(&mut self) {
        self.overcurrent_latched = false;
        self.position_error_latched = false;
    }

    // ----- the tick -------------------------------------------------------------------------

    /// One servo tick.
    pub fn tick(&mut self, input: TickInput) -> TickOutput {
        let actual = input.position_counts;
        let velocity = actual.wrapping_sub(self.last_position_counts);
        self.last_position_counts = actual;
        self.last_velocity_counts_per_tick = velocity;

        let demand = if let Mode::Off { drive } = self.mode {
            self.profile.track(actual, velocity);
            self.accelerating = false;
            self.slewing = false;
            drive
        } else {
            let ramp = self.advance_command();
            self.record_ramp(ramp);
            let error = self.profile.position_counts().wrapping_sub(actual);
            match self.pid.step(&self.gains, error) {
                Ok(output) => output.drive,
                Err(trip) => {
                    self.last_trip = Some(trip);
                    self.disable_servo(Drive::OFF);
                    Drive::OFF
                }
            }
        };

        let limited =
            self.current_limiter
                .apply(self.gains.current_limit, input.current_sense, demand.pwm);
        self.overcurrent_latched |= limited.overcurrent;
        self.last_demand = demand;
        TickOutput {
            drive: Drive {
                pwm: limited.pwm,
                reverse: demand.reverse,
            },
            amplifier_enable: self.amplifier_enabled,
        }
    }

    // ----- read-outs ------------------------------------------------------------------------

    /// The status byte's bits the firmware owns (`MOVE_DONE`, `OVERCURRENT`, `POS_ERROR`);
    /// the others are clear.
    pub fn status_flags(&self) -> StatusFlags {
        let mut flags = StatusFlags::empty();
        flags.set(StatusFlags::MOVE_DONE, self.move_done());
        flags.set(StatusFlags::OVERCURRENT, self.overcurrent_latched);
        flags.set(StatusFlags::POS_ERROR, self.position_error_latched);
        flags
    }

    /// The auxiliary byte's bits the firmware owns (`SERVO_ON`, `ACCEL`, `SLEW`,
    /// `PATH_MODE`); the others are clear.
    pub fn aux_status(&self) -> AuxStatus {
        let mut aux = AuxStatus::empty();
        aux.set(AuxStatus::SERVO_ON, !matches!(self.mode, Mode::Off { .. }));
        aux.set(AuxStatus::ACCEL, self.accelerating);
        aux.set(AuxStatus::SLEW, self.slewing);
        aux.set(AuxStatus::PATH_MODE, self.mode == Mode::Path);
        aux
    }

    /// The command position, counts (32-bit, as the chip holds it).
    pub const fn command_position_counts(&self) -> i32 {
        self.profile.position_counts()
    }

    /// The signed command velocity, 16.16 counts/tick.
    pub const fn command_velocity_q16(&self) -> i64 {
        self.profile.velocity_q16()
    }

    /// Command position − encoder position at the last tick, counts (the status item is this
    /// saturated to 16 bits).
    pub const fn position_error_counts(&self) -> i32 {
        self.profile
            .position_counts()
            .wrapping_sub(self.last_position_counts)
    }

    /// Encoder counts moved during the last tick.
    pub const fn actual_velocity_counts_per_tick(&self) -> i32 {
        self.last_velocity_counts_per_tick
    }

    /// The stored trapezoidal goal, counts.
    pub const fn goal_counts(&self) -> i64 {
        self.goal_counts
    }

    /// The most recent position-error trip, kept after Clear Bits for diagnosis.
    pub const fn last_trip(&self) -> Option<PositionErrorTrip> {
        self.last_trip
    }

    /// The amplifier enable state.
    pub const fn amplifier_enabled(&self) -> bool {
        self.amplifier_enabled
    }

    // ----- internals ------------------------------------------------------------------------

    /// `MOVE_DONE` per datasheet §5.3: clear only during a trapezoidal move or a velocity ramp
    /// (a smooth stop is a ramp to zero); set otherwise, including with the servo off.
    ///
    /// Choices: a trapezoidal move is done when the command position equals the goal on the
    /// final approach (|v| ≤ a, so it stops there on the next step); passing through the goal
    /// faster during an overshoot does not count;
    /// path mode leaves `MOVE_DONE` set (the datasheet lists no path condition; hosts watch
    /// `PATH_MODE`).
    fn move_done(&self) -> bool {
        match self.mode {
            Mode::Off { .. } | Mode::Hold | Mode::Path => true,
            Mode::Trapezoidal => self
                .profile
                .has_arrived_at(self.goal_counts, self.acceleration),
            Mode::Velocity { reverse } => {
                self.profile.velocity_q16() == self.goal_velocity_q16(reverse)
            }
            Mode::SmoothStop => self.profile.velocity_q16() == 0,
        }
    }

    fn goal_velocity_q16(&self, reverse: bool) -> i64 {
        let speed = i64::from(self.velocity.raw());
        if reverse { -speed } else { speed }
    }

    fn advance_command(&mut self) -> Ramp {
        match self.mode {
            Mode::Off { .. } | Mode::Hold => self.profile.step_at_velocity(0),
            Mode::Trapezoidal => {
                self.profile
                    .step_trapezoidal(self.goal_counts, self.velocity, self.acceleration)
            }
            Mode::Velocity { reverse } => self
                .profile
                .step_velocity(self.goal_velocity_q16(reverse), self.acceleration),
            Mode::SmoothStop => {
                let ramp = self.profile.step_velocity(0, self.acceleration);
                if self.profile.velocity_q16() == 0 {
                    self.mode = Mode::Hold;
                }
                ramp
            }
            Mode::Path => match self.path.next_velocity_q16() {
                Some(velocity_q16) => self.profile.step_at_velocity(velocity_q16),
                None => {
                    // The buffer ran dry. Choice (the datasheet: "the motor will stop at the
                    // last specified path point", no more): the command velocity drops to zero
                    // in this tick, with no deceleration ramp, and the servo holds the last
                    // point (every segment ends exactly on its point). A host that goes silent
                    // mid-path therefore stops the arm abruptly at the end of what it buffered.
                    self.mode = Mode::Hold;
                    self.profile.step_at_velocity(0)
                }
            },
        }
    }

    /// `ACCEL` and `SLEW` per datasheet §5.3: `SLEW` at constant velocity or once stopped;
    /// `ACCEL` keeps its value at constant velocity, where the datasheet gives it no meaning.
    fn record_ramp(&mut self, ramp: Ramp) {
        match ramp {
            Ramp::Accelerating => self.accelerating = true,
            Ramp::Decelerating => self.accelerating = false,
            Ramp::Constant => {}
        }
        self.slewing = ramp == Ramp::Constant || self.profile.velocity_q16() == 0;
    }

    /// Merges the sent fields into the stored ones and switches mode.
    ///
    /// Choices: a relative goal is resolved against the command position when the command is
    /// started, not when it is loaded; a relative-mode command without a position keeps the
    /// stored absolute goal; a PWM-mode command without a PWM byte keeps the output last asked
    /// for (the pre-current-limit magnitude, datasheet: "the current output value"); any
    /// started trajectory ends path mode and empties the path buffer.
    fn apply_trajectory(&mut self, command: TrajectoryCommand) {
        if let Some(velocity) = command.velocity {
            self.velocity = velocity;
        }
        if let Some(acceleration) = command.acceleration {
            self.acceleration = acceleration;
        }
        match command.mode {
            TrajectoryMode::Pwm { reverse } => {
                if let Some(position) = command.position_counts {
                    self.goal_counts = i64::from(position);
                }
                let pwm = command.pwm.unwrap_or(self.last_demand.pwm);
                self.disable_servo(Drive { pwm, reverse });
            }
            TrajectoryMode::Velocity { reverse } => {
                if let Some(position) = command.position_counts {
                    self.goal_counts = i64::from(position);
                }
                self.enable_servo(Mode::Velocity { reverse });
            }
            TrajectoryMode::Trapezoidal { relative } => {
                if let Some(position) = command.position_counts {
                    let base = if relative {
                        self.profile.whole_position_counts()
                    } else {
                        0
                    };
                    self.goal_counts = base + i64::from(position);
                }
                self.enable_servo(Mode::Trapezoidal);
            }
        }
    }

    /// Switches to a servo mode, ending any path. Coming from servo off, the filter restarts
    /// with no integral or derivative history (the tracked command position has zero error).
    fn enable_servo(&mut self, mode: Mode) {
        if matches!(self.mode, Mode::Off { .. }) {
            self.pid.reset(0);
        }
        self.path.stop();
        self.mode = mode;
    }

    /// Servo off with this raw output, command position back on the motor.
    ///
    /// Choice: `POS_ERR` latches on every disable (trip, motor off, PWM mode), reading the
    /// datasheet's "also set whenever the position servo is disabled" as an event; Clear Bits
    /// clears it even while the servo stays off.
    fn disable_servo(&mut self, drive: Drive) {
        self.path.stop();
        self.mode = Mode::Off { drive };
        self.position_error_latched = true;
        self.profile.track(
            self.last_position_counts,
            self.last_velocity_counts_per_tick,
        );
    }
}

#[cfg(test)]
mod tests;
