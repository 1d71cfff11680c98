//! The two boards seen as one device: set-points in, measured joint state out, in the
//! units of the layers above (radians, seconds, amperes).

use std::time::Duration;

use nurse_controller::safety::Measured;
use nurse_kinematics::{Encoder, EncoderError, JointAngles};
use nurse_picservo::codec::{
    CommandCode, Counts, IoFlags, LoadTrajectory, SetGain, StatusItems, StatusReply, StopFlags,
    StopMotor,
};
use nurse_picservo::driver::{
    Clock, DriverError, LinkStats, Network, NetworkConfig, Sampled, Timing, Transport,
};

use super::homing::{self, BusSeen, Keeper, NotHomed, RecordError, Trust};
use super::settings::{Motion, RunSettings};

mod path;

pub use path::PathLoad;

/// The share of its lag behind the set-point that an axis makes up in one cycle (stream mode,
/// [`Device::command`]; path mode plans its points instead, `path_feed`). All of it (1)
/// overshoots and rings where the set-point decelerates; on the simulated device 0.7 tracked
/// the figure eight best (0.62 mm RMS at F, against 0.74 at 0.55, and over-current ringing
/// from 0.85 on at three times the size).
pub const LAG_CORRECTION: f64 = 0.7;

/// How far beyond its reported command position each board's goal lies, in cycles at the
/// commanded velocity, before the braking distance is added. The report is about a cycle old
/// when the next command goes out, so this leaves half a cycle of slack.
///
/// Measured alternatives, left for a later change: a goal 1.5 cycles beyond the *next
/// set-point* instead tracks the figure eight to 0.20 mm RMS at F (0.62 mm now) and rides out
/// late cycles better, but its overshoot at the end of point-to-point moves locked the
/// simulated linkage near ISO position A with 0.2 degrees of gearhead backlash (current
/// trip), which this lead does not.
pub const LEAD_CYCLES: f64 = 1.5;

/// What one cycle's replies said about both axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Readout {
    /// Encoder positions, counts.
    pub counts: [i32; 2],
    /// Each board's command position (encoder plus position error), counts.
    pub command_counts: [i32; 2],
    /// When each board took the status it reported, on the link's clock: the reply's arrival
    /// less its own wire time.
    pub sampled_at: [Duration; 2],
    /// Joint state for the supervisor.
    pub measured: Measured,
    /// The raw replies, for the log.
    pub replies: [StatusReply; 2],
}

/// NURSE's two boards.
///
/// A device that is dropped without [`Device::close`] (an error on the host side, I/O
/// included, that leaves a command early; a panic) still stops the way the run loop does:
/// both axes decelerate smoothly if they were driven, then the motors go off and the boards
/// go back to their power-up speed, so that the next program finds them.
pub struct Device<T: Transport + Clock> {
    /// Always there until [`Device::close`] takes it.
    network: Option<Network<T>>,
    /// Whether a servo may be holding or moving (set by enabling or commanding, cleared by
    /// switching the motors off or releasing them).
    energised: bool,
    encoders: [Encoder; 2],
    settings: RunSettings,
    /// Goals sent in the last cycle, counts: the next cycle's velocity is worked out from them.
    last_goal_counts: Option<GoalHistory>,
    /// The lowest and highest goal each board may be sent, counts: the joint limits.
    goal_range_counts: [(i32, i32); 2],
    /// The path being loaded or played (path mode), from [`Device::begin_path`] to the next
    /// stop.
    path: Option<PathLoad>,
    /// The homing record this process holds (a device on a port), written at rest on close.
    keeper: Option<Keeper>,
}

/// Why [`Device::connect`] did not give a device.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// The bus failed.
    #[error("{0}")]
    Driver(#[from] DriverError),
    /// The device is not homed: nothing was energised.
    #[error("{}", .0.refusal_line())]
    NotHomed(NotHomed),
    /// The homing record could not be marked as held: nothing was energised.
    #[error("{0}; free the data folder's disk or fix its permissions, then try again")]
    Record(RecordError),
    /// The joint limits do not fit the counters.
    #[error("joint limits: {0}")]
    Range(EncoderError),
}

/// The last two goals sent, for telling where each board's command position should be at the
/// moment it reported it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct GoalHistory {
    /// The set-point of the cycle in which `last` was sent.
    before: [i32; 2],
    /// The set-point sent last, due one cycle after `issued_at`.
    last: [i32; 2],
    /// When `last` was sent.
    issued_at: Duration,
}

impl<T: Transport + Clock> Device<T> {
    /// Brings up the bus on `transport` as a previous process left it (`Network::find`: no
    /// Hard Reset, the counters kept), judges the counters by `trust` before anything is
    /// energised, then sets the gains and switches the servos on where the motors are.
    ///
    /// # Errors
    /// A bus that does not come up, a board that does not take its gains, or (with
    /// [`Trust::Record`]) a device that is not homed or whose record cannot be written: then
    /// nothing was energised and the boards are left with their motors off.
    /// If a step fails after the bus came up, the boards are left as [`Device::close`] leaves
    /// them (motors off, power-up speed), not half set up.
    pub fn connect(
        transport: T,
        baud: u32,
        settings: RunSettings,
        trust: Trust,
    ) -> Result<Self, ConnectError> {
        let mut config = NetworkConfig {
            bits_per_second: baud,
            ..NetworkConfig::NURSE
        };
        if settings.motion == Motion::Path {
            // The host keeps the path buffers topped up from this item of every reply.
            config.status_items |= StatusItems::PATH_POINTS_LEFT;
        }
        // The in-process simulated device is built for this run at home, and is born homed:
        // brought up and zeroed exactly as every simulated run and golden figure was measured
        // (Network::init, then each counter zeroed below). A device on a port is found as it
        // is, its counters kept, and judged by its record.
        let born_homed = matches!(trust, Trust::BornHomed);
        let up = if born_homed {
            Network::init(transport, &config, Timing::default()).map(|network| (network, true))
        } else {
            homing::find_bus(transport, &config)
        };
        let (network, fresh) = match up {
            Ok(up) => up,
            Err(e) => return Err(homing::refuse_failed_bring_up(&trust, e)),
        };
        let mut device = Self {
            network: Some(network),
            energised: false,
            encoders: settings.encoders(),
            settings,
            last_goal_counts: None,
            goal_range_counts: [(i32::MIN, i32::MAX); 2],
            path: None,
            keeper: None,
        };
        if let Trust::Record {
            place,
            joint_min_rad,
            joint_max_rad,
        } = trust
        {
            let read = device.read().map(|r| r.counts).and_then(|counts| {
                let home = homing::procedure::read_home_positions(device.net())?;
                Ok((counts, home))
            });
            let (counts, home_positions) = match read {
                Ok(read) => read,
                Err(e) => {
                    let trust = Trust::Record {
                        place,
                        joint_min_rad,
                        joint_max_rad,
                    };
                    return Err(homing::refuse_failed_bring_up(&trust, e));
                }
            };
            let range = homing::range_counts(&device.encoders, joint_min_rad, joint_max_rad)
                .map_err(ConnectError::Range)?;
            let seen = BusSeen {
                fresh,
                boards: homing::procedure::recorded_boards(device.net_ref()),
                counts,
                home_positions,
            };
            let homed = homing::check(&place, &seen, range).map_err(ConnectError::NotHomed)?;
            if let Some(pid) = homed.run_not_closed {
                eprintln!(
                    "notice: the last run on {} (pid {pid}) did not close the bus; the boards \
                     stayed powered and kept their counters, so the arm's position stands",
                    place.port()
                );
            }
            device.keeper = Some(Keeper::hold(place, homed, counts).map_err(ConnectError::Record)?);
        }
        let fast_path = device.fast_path();
        for axis in 0..2 {
            let gains = device.settings.gains;
            let mut a = device.net().axis(axis)?;
            if fast_path {
                a.io_control(IoFlags::FAST_PATH)?;
            }
            a.set_gains(gains)?;
            if born_homed {
                a.reset_position()?;
            }
            a.clear_bits()?;
        }
        device.enable()?;
        Ok(device)
    }

    fn net(&mut self) -> &mut Network<T> {
        self.network
            .as_mut()
            .expect("a device is open until closed")
    }

    fn net_ref(&self) -> &Network<T> {
        self.network
            .as_ref()
            .expect("a device is open until closed")
    }

    /// Keeps every goal sent from now on between the motor angles `min_rad` and `max_rad`
    /// (the joint limits), and every speed towards a limit low enough to stop before it at
    /// the acceleration limit. The set-points stay inside by the safety margin already; this
    /// bounds the lead a goal carries beyond its set-point, so that a board left alone by a
    /// silent host does not drive a joint past its limit.
    ///
    /// # Errors
    /// A limit whose count does not fit the boards' position register.
    pub fn with_joint_range(mut self, min_rad: f64, max_rad: f64) -> Result<Self, EncoderError> {
        self.goal_range_counts = homing::range_counts(&self.encoders, min_rad, max_rad)?;
        Ok(self)
    }

    /// The lowest and highest goal each board may be sent, counts: the joint limits (the
    /// whole register until [`Device::with_joint_range`]).
    #[must_use]
    pub const fn goal_range_counts(&self) -> [(i32, i32); 2] {
        self.goal_range_counts
    }

    /// The encoders (count zero at home).
    #[must_use]
    pub const fn encoders(&self) -> &[Encoder; 2] {
        &self.encoders
    }

    /// The settings the device was connected with.
    #[must_use]
    pub const fn settings(&self) -> &RunSettings {
        &self.settings
    }

    /// Time on the link's clock.
    #[must_use]
    pub fn now(&self) -> Duration {
        self.net_ref().transport().now()
    }

    /// Lets time pass on the link's clock until `t`.
    pub fn wait_until(&mut self, t: Duration) {
        let now = self.now();
        if t > now {
            self.net().transport_mut().delay(t - now);
        }
    }

    /// The link's counters: exchanges, retries, bytes each way.
    #[must_use]
    pub fn link_stats(&self) -> LinkStats {
        self.net_ref().link_stats()
    }

    /// The bus speed, bits per second.
    #[must_use]
    pub fn bits_per_second(&self) -> u32 {
        self.net_ref().bits_per_second()
    }

    /// The transport (on the simulator: the bus and its plant).
    #[must_use]
    pub fn transport(&self) -> &T {
        self.net_ref().transport()
    }

    /// The transport, mutably (on the simulator: to set the patient's hand, say).
    pub fn transport_mut(&mut self) -> &mut T {
        self.net().transport_mut()
    }

    /// Both axes' status now (No Op), without moving.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn read(&mut self) -> Result<Readout, DriverError> {
        let a = self.net().status_sampled(0)?;
        let b = self.net().status_sampled(1)?;
        Ok(self.readout([a, b]))
    }

    /// Sends both motors towards `goal_counts`, the set-point one cycle from now, loading each
    /// board and starting both with one group Start Motion, and returns the status each board
    /// reported as it took its trajectory.
    ///
    /// A trapezoidal move to exactly the next set-point would brake to rest at the end of every
    /// cycle. Instead each axis is given a velocity, the set-point's own pace plus
    /// [`LAG_CORRECTION`] of the distance its command position (encoder plus position error,
    /// from `from`) lagged behind where the set-points put it at the instant it was sampled,
    /// and a goal [`LEAD_CYCLES`] on at that velocity plus the braking distance: the profile
    /// then cruises through the cycle and never starts to brake before the next command
    /// replaces it. If the host falls silent, each board stops on its own at that
    /// goal, where a stop at the acceleration limit would end anyway. The acceleration is the
    /// supervisor's limit, which a board-side smooth stop also uses.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn command(
        &mut self,
        goal_counts: [i32; 2],
        from: &Readout,
    ) -> Result<Readout, DriverError> {
        let issued_at = self.now();
        let history = self.last_goal_counts.unwrap_or(GoalHistory {
            before: from.command_counts,
            last: from.command_counts,
            issued_at,
        });
        let cycle_s = self.settings.cycle.as_secs_f64();
        let accel_counts_s2 = self.encoders[0].counts_per_s(self.settings.limits.max_accel_rad_s2);
        let max_rate_counts_s = self.encoders[0].counts_per_s(self.settings.limits.max_rate_rad_s);
        // Each set-point is due one cycle after it is issued, so two of them are as far apart
        // in time as their issues: a full cycle normally, less after a late cycle (a retried
        // exchange), when the loop catches up with its schedule. Dividing by the full cycle
        // there would slow the boards down for a cycle and make them surge after it.
        let between_s = if self.last_goal_counts.is_some() {
            issued_at
                .saturating_sub(history.issued_at)
                .as_secs_f64()
                .clamp(0.25 * cycle_s, 2.0 * cycle_s)
        } else {
            cycle_s
        };
        let trajectories = [0, 1].map(|axis| {
            let pace = f64::from(goal_counts[axis] - history.last[axis]) / between_s;
            // Where the set-points put this board when it sampled its status.
            let elapsed = from.sampled_at[axis]
                .saturating_sub(history.issued_at)
                .as_secs_f64();
            let share = (elapsed / cycle_s).clamp(0.0, 2.0);
            let due = f64::from(history.before[axis])
                + f64::from(history.last[axis] - history.before[axis]) * share;
            let lag = due - f64::from(from.command_counts[axis]);
            // Never faster than the supervisor allows: the lag is made up over more cycles.
            let velocity = (pace + LAG_CORRECTION * lag / cycle_s)
                .clamp(-max_rate_counts_s, max_rate_counts_s);
            // Never faster than the board can brake before the joint limit ahead: the goal is
            // clamped to the limit, and a board that arrives too fast overshoots its goal.
            let (lowest, highest) = self.goal_range_counts[axis];
            let command = f64::from(from.command_counts[axis]);
            let room = if velocity > 0.0 {
                f64::from(highest) - command
            } else {
                command - f64::from(lowest)
            };
            let stoppable = (2.0 * accel_counts_s2 * room.max(0.0)).sqrt();
            let velocity = velocity.clamp(-stoppable, stoppable);
            let lead = velocity.abs() * LEAD_CYCLES * cycle_s
                + velocity * velocity / (2.0 * accel_counts_s2);
            let aim =
                (command + velocity.signum() * lead).clamp(f64::from(lowest), f64::from(highest));
            // The settings keep both within the boards' words; refused should they not.
            let goal = aim.round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32;
            LoadTrajectory::trapezoidal(goal, velocity.abs(), accel_counts_s2).map_err(|reason| {
                DriverError::Encode {
                    command: CommandCode::LoadTrajectory,
                    address: self
                        .net_ref()
                        .boards()
                        .get(axis)
                        .map_or(0, |b| b.address.get()),
                    reason: reason.into(),
                }
            })
        });
        let [first, second] = trajectories;
        let trajectories = [first?, second?];
        self.energised = true;
        let replies = self.net().move_together_sampled(&trajectories)?;
        let [a, b] = [replies[0], replies[1]];
        self.last_goal_counts = Some(GoalHistory {
            before: history.last,
            last: goal_counts,
            issued_at,
        });
        Ok(self.readout([a, b]))
    }

    /// Sets both boards' gains (Set Gain) while they run: the soft assist gains for an
    /// assisted exercise, the settings' gains after it.
    ///
    /// # Errors
    /// The bus failed.
    pub fn set_gains(&mut self, gains: SetGain) -> Result<(), DriverError> {
        for axis in 0..2 {
            self.net().axis(axis)?.set_gains(gains)?;
        }
        Ok(())
    }

    /// Decelerates both axes on the boards themselves (so it works even if the host stops
    /// talking), waits for rest within the settings' timeout, then turns both motors off.
    ///
    /// # Errors
    /// The bus failed; every step is still attempted.
    pub fn stop_smoothly(&mut self) -> Result<(), DriverError> {
        self.last_goal_counts = None;
        self.path = None;
        let timeout = self.settings.stop_timeout;
        let result = self.net().stop_smoothly(timeout);
        self.energised = result.is_err();
        result
    }

    /// Switches both servos on where the motors are (after [`Device::release`]).
    ///
    /// # Errors
    /// The bus failed.
    pub fn enable(&mut self) -> Result<(), DriverError> {
        self.last_goal_counts = None;
        self.path = None;
        self.energised = true;
        for axis in 0..2 {
            self.net().axis(axis)?.enable()?;
        }
        Ok(())
    }

    /// Lets both motors turn freely: servo off and the amplifiers disabled, so the bridge
    /// neither drives nor brakes them (learning mode, where the therapist moves the arm).
    ///
    /// # Errors
    /// The bus failed.
    pub fn release(&mut self) -> Result<(), DriverError> {
        self.last_goal_counts = None;
        self.path = None;
        for axis in 0..2 {
            self.net()
                .axis(axis)?
                .stop(StopMotor::new(StopFlags::MOTOR_OFF))?;
        }
        self.energised = false;
        Ok(())
    }

    /// Turns both motors off at once.
    ///
    /// # Errors
    /// The bus failed.
    pub fn motors_off(&mut self) -> Result<(), DriverError> {
        self.last_goal_counts = None;
        self.path = None;
        let result = self.net().all_motors_off();
        self.energised = result.is_err();
        result
    }

    /// Closes the bus as the library recommends (motors off, back to 19200 baud) and returns
    /// the transport.
    ///
    /// # Errors
    /// The motors could not be turned off.
    ///
    /// A device on a port then has its homing record written with the counts read after the
    /// motors went off and the arm settled: what the next process compares its counters with.
    /// If that cannot be done, the record still says a process held the device, which the next
    /// one judges as after a killed run.
    pub fn close(mut self) -> Result<T, (DriverError, T)> {
        self.energised = false;
        let keeper = self.keeper.take();
        let mut network = self.network.take().expect("a device is open until closed");
        let at_rest = keeper.map(|keeper| {
            let off = network.all_motors_off();
            network.transport_mut().delay(homing::SETTLE);
            let counts = homing::procedure::read_counts(&mut network);
            (keeper, off.and(counts))
        });
        let closed = network.close();
        if let (Some((keeper, Ok(counts))), Ok(_)) = (at_rest, &closed)
            && let Err(e) = keeper.at_rest(counts)
        {
            eprintln!("warning: {e}; the next run judges the counters as after a killed run");
        }
        closed
    }

    fn readout(&self, sampled: [Sampled; 2]) -> Readout {
        let replies = sampled.map(|s| s.reply);
        let sampled_at = sampled.map(|s| s.at);
        let counts = replies.map(|r| r.position.map_or(0, Counts::get));
        let command_counts = [0, 1].map(|axis| {
            let error = replies[axis]
                .position_error
                .map_or(0, |e| i32::from(e.get()));
            counts[axis].wrapping_add(error)
        });
        let angles = JointAngles::new(
            self.encoders[0].rad_from_counts(counts[0]),
            self.encoders[1].rad_from_counts(counts[1]),
        );
        let current = |axis: usize| {
            replies[axis].current_sense.map_or(0.0, |c| {
                f64::from(c.get()) * self.settings.amps_per_adc_count
            })
        };
        Readout {
            counts,
            command_counts,
            sampled_at,
            measured: Measured {
                angles,
                // The run loop measures rates from the change of position between samples
                // (`Player::play`): the boards' velocity item resolves one count per servo
                // tick, 2.5 deg/s here.
                rates_rad_s: [0.0; 2],
                current_a: [current(0), current(1)],
                status_t_s: sampled_at[0].max(sampled_at[1]).as_secs_f64(),
            },
            replies,
        }
    }
}

impl<T: Transport + Clock> Drop for Device<T> {
    fn drop(&mut self) {
        let Some(mut network) = self.network.take() else {
            return;
        };
        if self.energised {
            let _ = network.stop_smoothly(self.settings.stop_timeout);
        }
        let _ = network.close();
    }
}
