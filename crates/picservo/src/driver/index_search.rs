//! A slow search for the encoder index on one axis, with the board's own capture (Set Homing
//! on ENC_INDEX): the step of homing that refines a motor's zero to its index pulse.

use std::time::Duration;

use thiserror::Error;

use crate::codec::{
    AdcReading, AuxStatus, HomingFlags, LoadTrajectory, StatusFlags, StatusItems, StatusReply,
    StopFlags, StopMotor, TrajectoryFlags, UnitError,
};

use super::error::DriverError;
use super::network::Network;
use super::timing::SERVO_TICK;
use super::transport::Transport;

/// What the search reads at every poll: the status byte and these.
const POLL_ITEMS: StatusItems = StatusItems::POSITION
    .union(StatusItems::HOME)
    .union(StatusItems::CURRENT_SENSE)
    .union(StatusItems::AUX_STATUS);

/// How often the search polls the board.
const POLL: Duration = Duration::from_millis(10);

/// How one index search moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IndexSearch {
    /// How far to move from where the motor stands, counts, signed (the direction of the
    /// search). At most one motor turn ([`IndexSearch::counts_per_turn`]): one turn crosses
    /// every index phase once.
    pub span_counts: i32,
    /// Encoder counts per motor turn (4000 on NURSE: a 1000-line encoder in quadrature).
    pub counts_per_turn: u32,
    /// Cruise speed, counts/s. The board looks at the index once per servo cycle, so the
    /// capture is exact below one count per cycle, 1953 counts/s (datasheet, Homing).
    pub speed_counts_per_s: f64,
    /// Acceleration, counts/s^2.
    pub acceleration_counts_per_s2: f64,
    /// The current-sense reading above which the arm is taken to move against resistance.
    pub max_current: AdcReading,
    /// How long the search may take in all before it is stopped, on the transport's delays.
    pub timeout: Duration,
}

/// What an index search found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IndexFound {
    /// The board count of the index pulse (the count at which the pulse begins).
    pub index_counts: i32,
    /// Where the motor stood when the search began, counts.
    pub started_at_counts: i32,
    /// Where it came to rest after the smooth stop, counts.
    pub stopped_at_counts: i32,
}

/// Why an index search stopped without an index. Every one of them has stopped the motor
/// smoothly and switched it off (where the bus still answered).
#[derive(Debug, Error)]
pub enum IndexSearchError {
    /// A search that cannot be run as asked.
    #[error(
        "index search on axis {axis}: {why}: search at most one motor turn, below one count per servo cycle (1953 counts/s)"
    )]
    BadSearch {
        /// The axis.
        axis: usize,
        /// What is wrong.
        why: String,
    },
    /// The whole span was travelled and the index never changed.
    #[error(
        "index search on axis {axis}: no index over {travelled_counts} counts: check the encoder's index wire"
    )]
    NoIndex {
        /// The axis.
        axis: usize,
        /// How far the motor moved, counts.
        travelled_counts: i32,
    },
    /// The motor lagged its command beyond the error limit: the arm moves against resistance.
    #[error(
        "index search on axis {axis}: position error at {at_counts} counts: something holds the arm; stopped"
    )]
    FollowingError {
        /// The axis.
        axis: usize,
        /// Where the motor was, counts.
        at_counts: i32,
    },
    /// The current rose above the limit: the arm moves against resistance.
    #[error(
        "index search on axis {axis}: current reading {reading} above the limit {limit} at {at_counts} counts: something holds the arm; stopped"
    )]
    Overcurrent {
        /// The axis.
        axis: usize,
        /// The reading.
        reading: u8,
        /// The limit.
        limit: u8,
        /// Where the motor was, counts.
        at_counts: i32,
    },
    /// The search took longer than its timeout.
    #[error("index search on axis {axis}: not done after {timeout:?}; stopped")]
    Timeout {
        /// The axis.
        axis: usize,
        /// The timeout.
        timeout: Duration,
    },
    /// The bus failed.
    #[error("index search: {0}")]
    Driver(#[from] DriverError),
}

impl From<UnitError> for IndexSearchError {
    fn from(e: UnitError) -> Self {
        Self::BadSearch {
            axis: usize::MAX,
            why: e.to_string(),
        }
    }
}

impl<T: Transport> Network<T> {
    /// Searches for the encoder index on `axis`, moving it by `search.span_counts` at
    /// `search.speed_counts_per_s` with the servo on, and returns the index's board count.
    ///
    /// The steps, on the datasheet's homing: Clear Bits (a latched position error or
    /// over-current would fire the capture at once); the servo switched on where the motor is;
    /// Set Homing on a change of ENC_INDEX and on a position error, with a smooth stop, so the
    /// board itself stops within a servo cycle of the capture; then a trapezoidal move of the
    /// span. The host polls: HOME_IN_PROG clear with no position error is the index (the Home
    /// register holds the count); a position error, a current reading above
    /// `search.max_current` (the host's own check: the board's current limit may be off), the
    /// whole span travelled with HOME_IN_PROG still set, or the timeout stop the motor smoothly
    /// and switch it off, and are the error. Found, the motor is left holding where it
    /// stopped, servo on.
    ///
    /// Choice: a motor that starts inside the pulse (the auxiliary status's `INDEX` set) sees
    /// the pulse's end first, one count past it in the direction of travel; the count reported
    /// is the pulse's own either way.
    ///
    /// # Errors
    /// [`IndexSearchError`]; the motor is off after any of them but a failed bus.
    pub fn search_index(
        &mut self,
        axis: usize,
        search: IndexSearch,
    ) -> Result<IndexFound, IndexSearchError> {
        if search.span_counts == 0 || search.span_counts.unsigned_abs() > search.counts_per_turn {
            return Err(IndexSearchError::BadSearch {
                axis,
                why: format!(
                    "a span of {} counts, with {} counts a turn",
                    search.span_counts, search.counts_per_turn
                ),
            });
        }
        let one_count_a_cycle = 1.0 / SERVO_TICK.as_secs_f64();
        if !(search.speed_counts_per_s > 0.0 && search.speed_counts_per_s < one_count_a_cycle) {
            return Err(IndexSearchError::BadSearch {
                axis,
                why: format!("a speed of {} counts/s", search.speed_counts_per_s),
            });
        }
        let result = self.run_index_search(axis, search);
        if let Err(e) = &result
            && !matches!(e, IndexSearchError::Driver(_))
        {
            self.stop_axis_and_switch_off(axis, search.timeout)?;
        }
        result
    }

    fn run_index_search(
        &mut self,
        axis: usize,
        search: IndexSearch,
    ) -> Result<IndexFound, IndexSearchError> {
        let mut board = self.axis(axis)?;
        board.clear_bits()?;
        board.enable()?;
        board.clear_bits()?;
        let start = board.read_status(POLL_ITEMS)?;
        let started_at_counts = counts_of(&start);
        let on_index = start.aux.is_some_and(|a| a.contains(AuxStatus::INDEX));
        board.set_homing(
            HomingFlags::ON_INDEX | HomingFlags::ON_POSITION_ERROR | HomingFlags::STOP_SMOOTH,
        )?;
        let goal = started_at_counts.saturating_add(search.span_counts);
        let mut load = LoadTrajectory::trapezoidal(
            goal,
            search.speed_counts_per_s,
            search.acceleration_counts_per_s2,
        )?;
        load.flags |= TrajectoryFlags::START_NOW;
        board.load_trajectory(load)?;
        let mut waited = Duration::ZERO;
        loop {
            self.transport_mut().delay(POLL);
            waited += POLL;
            let reply = self.axis(axis)?.read_status(POLL_ITEMS)?;
            let at_counts = counts_of(&reply);
            if reply.status.contains(StatusFlags::POS_ERROR) {
                return Err(IndexSearchError::FollowingError { axis, at_counts });
            }
            let reading = reply.current_sense.map_or(0, AdcReading::get);
            if reading > search.max_current.get() {
                return Err(IndexSearchError::Overcurrent {
                    axis,
                    reading,
                    limit: search.max_current.get(),
                    at_counts,
                });
            }
            let captured = !reply.status.contains(StatusFlags::HOME_IN_PROGRESS);
            let done = reply.status.contains(StatusFlags::MOVE_DONE);
            if captured && done {
                let home = reply.home.map_or(0, |h| h.get());
                let index_counts = if on_index {
                    home - search.span_counts.signum()
                } else {
                    home
                };
                return Ok(IndexFound {
                    index_counts,
                    started_at_counts,
                    stopped_at_counts: at_counts,
                });
            }
            if done && !captured {
                self.axis(axis)?.set_homing(HomingFlags::empty())?;
                return Err(IndexSearchError::NoIndex {
                    axis,
                    travelled_counts: at_counts - started_at_counts,
                });
            }
            if waited >= search.timeout {
                return Err(IndexSearchError::Timeout {
                    axis,
                    timeout: search.timeout,
                });
            }
        }
    }

    /// A smooth stop of `axis` at its programmed acceleration, a wait for MOVE_DONE (at most
    /// `timeout`), homing cancelled and the motor switched off.
    fn stop_axis_and_switch_off(
        &mut self,
        axis: usize,
        timeout: Duration,
    ) -> Result<(), DriverError> {
        let smooth = StopMotor::new(StopFlags::AMP_ENABLE | StopFlags::SMOOTH);
        let stopped = self.axis(axis).and_then(|mut a| a.stop(smooth).map(drop));
        let mut waited = Duration::ZERO;
        while stopped.is_ok() && waited < timeout {
            let done = self
                .axis(axis)?
                .status()?
                .status
                .contains(StatusFlags::MOVE_DONE);
            if done {
                break;
            }
            self.transport_mut().delay(POLL);
            waited += POLL;
        }
        let mut board = self.axis(axis)?;
        let cancelled = board.set_homing(HomingFlags::empty()).map(drop);
        let off = board.motor_off().map(drop);
        stopped.and(cancelled).and(off)
    }
}

fn counts_of(reply: &StatusReply) -> i32 {
    reply.position.map_or(0, |p| p.get())
}
