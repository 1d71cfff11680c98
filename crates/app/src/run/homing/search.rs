//! `nurse-ctl home`'s index search: each motor's zero, set at the home alignment mark by hand,
//! refined to the encoder's index pulse with the board's own capture (Set Homing on
//! ENC_INDEX).
//!
//! The index comes once per motor turn, 360/71 = 5.07 deg apart at the joint; the hand puts
//! the arm at the mark within 1.5 deg. So the index nearest the angle recorded at
//! commissioning is the only one within half a turn of it, and one slow pass over the turn
//! centred there captures it: from half a turn below to half a turn above, at under one count
//! per servo tick (the datasheet's advice for an exact capture). The motor moves at most one
//! turn plus the hand's error from the mark, far inside the joint limits.

use std::time::Duration;

use nurse_picservo::codec::{
    Counts, HomingFlags, LoadTrajectory, StatusFlags, StatusItems, StatusReply, StopFlags,
    StopMotor, TrajectoryFlags,
};
use nurse_picservo::driver::{Clock, DriverError, Network, Transport};

/// The gearhead's ratio (maxon 438494: 71:1): the encoder on the motor shaft gives one index
/// pulse per motor turn, `counts_per_rev / 71` counts apart at the joint.
pub const GEARHEAD_RATIO: u32 = 71;

/// Speed of the capture pass, counts per second: 0.26 counts per servo tick at 1953 Hz, well
/// under the one count per tick at which the capture is exact. (At 1000 counts/s the simulated
/// device's 1 ms physics step moved the shaft a count per step, and a step that the servo's
/// overshoot made two counts long jumped the one-count index pulse.)
pub const SEARCH_COUNTS_S: f64 = 500.0;

/// Speed of the moves to the start of the pass and back to home, counts per second (2.5 deg/s
/// at the joint).
pub const TRAVEL_COUNTS_S: f64 = 2000.0;

/// Acceleration of every homing move, counts per second squared (25 deg/s^2 at the joint).
pub const HOMING_ACCEL_COUNTS_S2: f64 = 20_000.0;

/// Following error at which the arm counts as moving against resistance, counts (0.25 deg at
/// the joint: a slow free move lags by a few counts).
pub const RESISTANCE_FOLLOWING_COUNTS: i32 = 200;

/// Motor current at which the arm counts as moving against resistance, A (a slow free move
/// draws a tenth of it).
pub const RESISTANCE_CURRENT_A: f64 = 1.0;

/// How often the boards are asked how the search goes.
const POLL: Duration = Duration::from_millis(10);

/// Longest a homing move may take beyond its planned time before it is given up.
const MOVE_SLACK: Duration = Duration::from_secs(3);

/// Why a search stopped.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// The bus failed.
    #[error("M{motor}: {source}")]
    Driver {
        /// 1 or 2.
        motor: usize,
        /// What failed.
        source: DriverError,
    },
    /// No index pulse within the turn searched.
    #[error(
        "M{motor}: no encoder index pulse between {from} and {to} counts from the mark: check \
         the encoder's cable (its index channel) and that the arm stood at the mark"
    )]
    NoIndex {
        /// 1 or 2.
        motor: usize,
        /// Start of the pass, counts.
        from: i32,
        /// End of the pass, counts.
        to: i32,
    },
    /// The arm moved against resistance.
    #[error("M{motor}: the arm moves against resistance ({what}): free it and home again")]
    Resistance {
        /// 1 or 2.
        motor: usize,
        /// What was measured.
        what: String,
    },
    /// A move did not end in time.
    #[error("M{motor}: the move to {goal} counts did not end in time")]
    Timeout {
        /// 1 or 2.
        motor: usize,
        /// Its goal.
        goal: i32,
    },
    /// The emergency stop was pressed.
    #[error("emergency stop")]
    Stopped,
}

/// How the search runs.
#[derive(Debug, Clone, Copy)]
pub struct SearchSettings {
    /// Counts between two index pulses at the joint (one motor turn).
    pub index_spacing_counts: i32,
    /// Motor current per CUR_SENSE count, A.
    pub amps_per_adc_count: f64,
}

impl SearchSettings {
    /// For an encoder of `counts_per_rev` at the joint.
    #[must_use]
    pub fn new(counts_per_rev: u32, amps_per_adc_count: f64) -> Self {
        let spacing = counts_per_rev / GEARHEAD_RATIO;
        Self {
            index_spacing_counts: i32::try_from(spacing).unwrap_or(i32::MAX),
            amps_per_adc_count,
        }
    }
}

/// Watches the boards during a homing move.
struct Mover<'n, T: Transport + Clock> {
    network: &'n mut Network<T>,
    settings: SearchSettings,
    stopped: &'n dyn Fn() -> bool,
}

impl<'n, T: Transport + Clock> Mover<'n, T> {
    fn new(
        network: &'n mut Network<T>,
        settings: SearchSettings,
        stopped: &'n dyn Fn() -> bool,
    ) -> Self {
        Self {
            network,
            settings,
            stopped,
        }
    }

    fn driver(axis: usize) -> impl Fn(DriverError) -> SearchError {
        move |source| SearchError::Driver {
            motor: axis + 1,
            source,
        }
    }

    fn status(&mut self, axis: usize) -> Result<StatusReply, SearchError> {
        self.network
            .axis(axis)
            .and_then(|mut a| a.status())
            .map_err(Self::driver(axis))
    }

    /// Starts a trapezoidal move of `axis` to `goal` at `speed`, its latched status bits
    /// cleared first (a servo that was off reads as a position error until then).
    fn start(&mut self, axis: usize, goal: i32, speed: f64) -> Result<(), SearchError> {
        let mut trajectory = LoadTrajectory::trapezoidal(goal, speed, HOMING_ACCEL_COUNTS_S2)
            .expect("homing speeds fit the boards' words");
        trajectory.flags |= TrajectoryFlags::START_NOW;
        self.network
            .axis(axis)
            .and_then(|mut a| {
                a.clear_bits()?;
                a.load_trajectory(trajectory)
            })
            .map_err(Self::driver(axis))?;
        Ok(())
    }

    /// Polls `axis` until its move is done or `until` says the search has what it wanted;
    /// stops the move smoothly on resistance, a timeout or the emergency stop.
    fn follow(
        &mut self,
        axis: usize,
        goal: i32,
        speed: f64,
        mut until: impl FnMut(&StatusReply) -> bool,
    ) -> Result<StatusReply, SearchError> {
        let from = self.status(axis)?.position.map_or(0, Counts::get);
        let distance = f64::from((goal - from).unsigned_abs());
        let planned = Duration::from_secs_f64(
            distance / speed + speed / HOMING_ACCEL_COUNTS_S2 + POLL.as_secs_f64(),
        );
        let deadline = self.network.transport().now() + planned + MOVE_SLACK;
        self.start(axis, goal, speed)?;
        loop {
            self.network.transport_mut().delay(POLL);
            let reply = self.status(axis)?;
            let failure = if (self.stopped)() {
                Some(SearchError::Stopped)
            } else {
                self.resistance(axis, &reply)
                    .map(|what| SearchError::Resistance {
                        motor: axis + 1,
                        what,
                    })
                    .or_else(|| {
                        (self.network.transport().now() > deadline).then_some(
                            SearchError::Timeout {
                                motor: axis + 1,
                                goal,
                            },
                        )
                    })
            };
            if let Some(failure) = failure {
                return Err(failure);
            }
            if until(&reply) || reply.status.contains(StatusFlags::MOVE_DONE) {
                return Ok(reply);
            }
        }
    }

    /// What in `reply` says the arm is held back, if anything.
    fn resistance(&self, _axis: usize, reply: &StatusReply) -> Option<String> {
        let following = reply.position_error.map_or(0, |e| i32::from(e.get()));
        let current_a = reply.current_sense.map_or(0.0, |c| {
            f64::from(c.get()) * self.settings.amps_per_adc_count
        });
        if reply.status.contains(StatusFlags::POS_ERROR)
            || following.abs() > RESISTANCE_FOLLOWING_COUNTS
        {
            Some(format!(
                "following error {following} counts, limit {RESISTANCE_FOLLOWING_COUNTS}"
            ))
        } else if reply.status.contains(StatusFlags::OVERCURRENT)
            || current_a > RESISTANCE_CURRENT_A
        {
            Some(format!(
                "motor current {current_a:.2} A, limit {RESISTANCE_CURRENT_A} A"
            ))
        } else {
            None
        }
    }
}

/// Where one motor's index was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IndexFound {
    /// The index pulse, counts from the zero the search started from.
    pub index_counts: i32,
}

/// Finds `axis`'s index pulse nearest `expected_counts` (counts on the board's counter): a
/// move to half a turn below it, the capture armed, a slow pass to half a turn above, stopped
/// where the capture fires. The servo of `axis` must be on; the other axis holds.
///
/// `stopped` is asked at every poll (the emergency stop).
///
/// # Errors
/// No index in the pass, resistance, a move that does not end, the emergency stop, the bus.
/// The caller stops the motors smoothly.
pub fn find_index<T: Transport + Clock>(
    network: &mut Network<T>,
    axis: usize,
    expected_counts: i32,
    settings: SearchSettings,
    stopped: &dyn Fn() -> bool,
) -> Result<IndexFound, SearchError> {
    let half = settings.index_spacing_counts / 2;
    let (from, to) = (expected_counts - half, expected_counts + half);
    let mut mover = Mover::new(network, settings, stopped);
    mover.follow(axis, from, TRAVEL_COUNTS_S, |_| false)?;
    let driver = Mover::<T>::driver(axis);
    mover
        .network
        .axis(axis)
        .and_then(|mut a| {
            a.clear_bits()?;
            a.set_homing(HomingFlags::ON_INDEX)
        })
        .map_err(&driver)?;
    let end = mover.follow(axis, to, SEARCH_COUNTS_S, |r| {
        !r.status.contains(StatusFlags::HOME_IN_PROGRESS)
    })?;
    let captured = !end.status.contains(StatusFlags::HOME_IN_PROGRESS);
    let stop = StopMotor::new(StopFlags::AMP_ENABLE | StopFlags::SMOOTH);
    let home = mover
        .network
        .axis(axis)
        .and_then(|mut a| {
            if !captured {
                a.set_homing(HomingFlags::empty())?;
            }
            a.stop(stop)?;
            a.read_status(StatusItems::HOME)
        })
        .map_err(&driver)?;
    match (captured, home.home) {
        (true, Some(index)) => Ok(IndexFound {
            index_counts: index.get(),
        }),
        _ => Err(SearchError::NoIndex {
            motor: axis + 1,
            from,
            to,
        }),
    }
}

/// Moves `axis` to `goal` counts at travel speed and waits for it (with the same watch as the
/// search).
///
/// # Errors
/// As [`find_index`].
pub fn travel<T: Transport + Clock>(
    network: &mut Network<T>,
    axis: usize,
    goal: i32,
    settings: SearchSettings,
    stopped: &dyn Fn() -> bool,
) -> Result<(), SearchError> {
    let mut mover = Mover::new(network, settings, stopped);
    mover
        .follow(axis, goal, TRAVEL_COUNTS_S, |_| false)
        .map(drop)
}

#[cfg(test)]
mod tests {
    use nurse_picservo::codec::{Gains, SetGain};
    use nurse_picservo::driver::NetworkConfig;
    use nurse_picservo::emulator::{Bus, IdealAxisParameters, IdealPlant};

    use super::*;

    /// The ideal plant's encoder: an index pulse every 2000 counts, at count 0 as it powers up.
    const SPACING: SearchSettings = SearchSettings {
        index_spacing_counts: 2000,
        amps_per_adc_count: 1.0 / 39.0,
    };

    fn ready(plant: IdealPlant) -> Network<Bus<IdealPlant>> {
        let bus = Bus::new(plant, 2).unwrap();
        let mut network = Network::init(
            bus,
            &NetworkConfig::NURSE,
            nurse_picservo::driver::Timing::default(),
        )
        .unwrap();
        let gains = SetGain {
            gains: Gains {
                ki: 0,
                integration_limit: 0,
                ..Gains::EXAMPLE
            },
            step_multiplier: Some(1),
        };
        for axis in 0..2 {
            let mut a = network.axis(axis).unwrap();
            a.set_gains(gains).unwrap();
            a.enable().unwrap();
        }
        network
    }

    /// A hand that left the zero 300 counts off: the counter reads 300 where the index is.
    fn zeroed_off_by(network: &mut Network<Bus<IdealPlant>>, axis: usize, counts: i32) {
        let mut a = network.axis(axis).unwrap();
        a.motor_off().unwrap();
        a.set_position(Counts::new(counts)).unwrap();
        a.enable().unwrap();
    }

    #[test]
    fn the_board_captures_the_index_nearest_the_expected_count() {
        let mut network = ready(IdealPlant::new(2));
        zeroed_off_by(&mut network, 0, 300);
        let found = find_index(&mut network, 0, 0, SPACING, &|| false).unwrap();
        assert!(
            (found.index_counts - 300).abs() <= 1,
            "captured at {}",
            found.index_counts
        );
        // The other motor held still meanwhile.
        let other = network.axis(1).unwrap().status().unwrap();
        assert!(other.position.unwrap().get().abs() <= 2, "{other:?}");
    }

    #[test]
    fn a_pass_without_an_index_stops_with_the_motor_named() {
        let no_index = IdealAxisParameters {
            index_period_counts: 0,
            ..IdealAxisParameters::DEFAULT
        };
        let mut network = ready(IdealPlant::with_parameters(vec![no_index; 2]));
        let err = find_index(&mut network, 1, 0, SPACING, &|| false).unwrap_err();
        assert!(
            matches!(
                err,
                SearchError::NoIndex {
                    motor: 2,
                    from: -1000,
                    to: 1000
                }
            ),
            "{err}"
        );
        // The capture is disarmed.
        let status = network.axis(1).unwrap().status().unwrap().status;
        assert!(!status.contains(StatusFlags::HOME_IN_PROGRESS));
    }

    #[test]
    fn the_emergency_stop_ends_the_search() {
        let mut network = ready(IdealPlant::new(2));
        let err = find_index(&mut network, 0, 0, SPACING, &|| true).unwrap_err();
        assert!(matches!(err, SearchError::Stopped), "{err}");
    }
}
