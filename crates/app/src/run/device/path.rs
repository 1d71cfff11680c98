//! Path mode on the two boards (datasheet 4.4.5): a path begun from where both boards' command
//! positions are, points appended to each board's buffer, one group Start Path, and the
//! bookkeeping that makes a lost reply harmless.
//!
//! Add Path Points and Start Path cannot simply be sent again when their reply is lost: the
//! board may have taken them, and a second batch would run the path twice. The driver therefore
//! does not repeat them ([`DriverError::NotRetried`]); this module asks the board instead (a No
//! Op, which may be repeated) and decides from the points left whether the batch arrived: the
//! host knows how many points it added, and when each segment began (one every
//! [`Device::path_segment`] from the start), so the two possible counts differ by the batch.
//!
//! When each segment began is known only where the link's clock is exact (the in-process
//! simulated device, [`Clock::timing_exact`]). On a serial port a reply arrives up to 16 ms
//! late, by a varying amount, which can miscount the segments begun by one: a batch sent
//! twice or skipped. There, a lost reply before the path starts is still resolved (nothing
//! has been played, so the count is exact); one after the start is resolved from the board's
//! status alone (the points left and its command position, `batch_arrived_by_position`), and
//! when those cannot tell, ends the run in the smooth stop with the motors off
//! ([`DriverError::Undecided`]).

use std::collections::VecDeque;
use std::time::Duration;

use nurse_picservo::codec::{
    AccelerationWord, AuxStatus, CommandCode, Counts, LoadTrajectory, PathError, PathPoint,
    PathPoints, PathRate, PathWord, TrajectoryFlags, VelocityWord,
};
use nurse_picservo::driver::{Clock, DriverError, SERVO_TICK, Sampled, Transport, wire_time};

use super::{Device, Readout};

/// How close to a segment boundary a status sample must not be for the points-left count to
/// tell whether a batch arrived: the sample instant is known to a servo tick on the simulator,
/// to the adapter's latency on a real port.
const BOUNDARY_MARGIN: Duration = Duration::from_millis(2);

/// Why a lost Add Path Points reply ends the run on a link whose timing is not exact.
const UNDECIDED_ON_A_REAL_PORT: &str = "the path is playing on a link whose timing is not exact (a serial port: the adapter's latency varies by up to 16 ms, a path segment is 8 or 16 ms), and the board's command position lies on the segment it would be playing either way";

/// How many times one batch of points is sent before the exchange counts as failed.
const BATCH_ATTEMPTS: u32 = 3;

/// The path being loaded or played.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PathLoad {
    /// Where each board's last buffered point lies, counts (the path's origin at first).
    last_counts: [i32; 2],
    /// Points added to each board since the path began.
    added: [u32; 2],
    /// When the group Start Path ran on the boards (link clock), once it did.
    started_at: Option<Duration>,
    /// The latest points of each board, counts, absolute: point `first[axis] + i` is
    /// `recent[axis][i]` (point 0, the origin; at most [`RECENT_POINTS`] kept).
    recent: [VecDeque<i32>; 2],
    first: [u32; 2],
}

/// How many of the latest points are kept for telling a lost batch from the command position:
/// a full buffer and a batch, twice over.
const RECENT_POINTS: usize = 2 * (128 + PathPoints::MAX);

impl PathLoad {
    /// Point `index` of `axis`, counts, if it is still kept.
    fn point(&self, axis: usize, index: u32) -> Option<i32> {
        let i = index.checked_sub(self.first[axis])?;
        self.recent[axis].get(usize::try_from(i).ok()?).copied()
    }

    fn push(&mut self, axis: usize, counts: i32) {
        self.recent[axis].push_back(counts);
        if self.recent[axis].len() > RECENT_POINTS {
            self.recent[axis].pop_front();
            self.first[axis] += 1;
        }
    }

    /// Whether `command` (a board's command position, counts) lies on segment `k` (from
    /// point k - 1 to point k, as the board interpolates it), to a count; `None` if the
    /// segment is not kept.
    fn on_segment(&self, axis: usize, k: u32, command: i32) -> Option<bool> {
        let a = self.point(axis, k.checked_sub(1)?)?;
        let b = self.point(axis, k)?;
        Some((a.min(b) - 1..=a.max(b) + 1).contains(&command))
    }
}

impl<T: Transport + Clock> Device<T> {
    /// Whether the boards run the fast-path option (120 Hz points).
    pub(super) fn fast_path(&self) -> bool {
        self.settings.path_rate == PathRate::Hz120
    }

    /// How long one path segment takes on the boards: 32 servo ticks at 60 Hz, 16 at 120 Hz.
    #[must_use]
    pub fn path_segment(&self) -> Duration {
        SERVO_TICK * self.settings.path_rate.segment_ticks()
    }

    /// When the group Start Path of the current path ran on the boards, link clock.
    #[must_use]
    pub fn path_started_at(&self) -> Option<Duration> {
        self.path.as_ref().and_then(|p| p.started_at)
    }

    /// Begins a path from `from`'s command positions (encoder plus position error, the exact
    /// integer command position of a board at rest) and programs on each board the
    /// acceleration a smooth stop mid-path decelerates at (the supervisor's limit), with a
    /// trapezoidal move to where it already is: the firmware model's conservative reading is
    /// that only a started trajectory programs it (`protocol.md`).
    ///
    /// # Errors
    /// A failed exchange.
    pub fn begin_path(&mut self, from: &Readout) -> Result<(), DriverError> {
        let accel_counts_s2 = self.encoders[0].counts_per_s(self.settings.limits.max_accel_rad_s2);
        let acceleration = AccelerationWord::from_counts_per_s2(accel_counts_s2)
            .map_err(|e| self.encode_error(0, CommandCode::LoadTrajectory, e.into()))?;
        self.energised = true;
        for axis in 0..2 {
            let hold = LoadTrajectory {
                flags: TrajectoryFlags::SERVO_ON | TrajectoryFlags::START_NOW,
                position: Some(Counts::new(from.command_counts[axis])),
                velocity: Some(VelocityWord::ZERO.into()),
                acceleration: Some(acceleration.into()),
                pwm: None,
            };
            self.net().axis(axis)?.load_trajectory(hold)?;
        }
        self.last_goal_counts = None;
        self.path = Some(PathLoad {
            last_counts: from.command_counts,
            added: [0; 2],
            started_at: None,
            recent: from.command_counts.map(|c| VecDeque::from([c])),
            first: [0; 2],
        });
        Ok(())
    }

    /// Appends `targets` (absolute positions of both boards, counts, one per path point in
    /// path order) to the buffers, at most seven points a packet, and returns the status each
    /// board reported with its last batch. With no targets it only reads the status.
    ///
    /// # Errors
    /// No path begun; a difference that does not fit a path word (a joint faster than the
    /// word allows); a failed exchange.
    pub fn add_path_points(&mut self, targets: &[[i32; 2]]) -> Result<Readout, DriverError> {
        let Some(mut load) = self.path.clone() else {
            return Err(self.encode_error(
                0,
                CommandCode::AddPathPoints,
                nurse_picservo::codec::Error::BadLength {
                    code: CommandCode::AddPathPoints,
                    data_len: 0,
                },
            ));
        };
        if targets.is_empty() {
            return self.read();
        }
        let rate = self.settings.path_rate;
        let fast_path = self.fast_path();
        let mut replies = [None, None];
        for axis in 0..2 {
            for batch in targets.chunks(PathPoints::MAX) {
                let mut words = [PathWord::default(); PathPoints::MAX];
                let mut last = load.last_counts[axis];
                for (word, target) in words.iter_mut().zip(batch) {
                    let delta_counts = target[axis].wrapping_sub(last);
                    let point = i16::try_from(delta_counts)
                        .map_err(|_| PathError::DeltaOutOfRange { delta_counts, rate })
                        .and_then(|delta| PathWord::new(PathPoint::new(delta, rate), fast_path));
                    *word = point.map_err(|e| {
                        self.encode_error(axis, CommandCode::AddPathPoints, e.into())
                    })?;
                    last = target[axis];
                }
                let points = PathPoints::new(&words[..batch.len()]).expect("1 to 7 points");
                let count = u32::try_from(batch.len()).unwrap_or(u32::MAX);
                for target in batch {
                    load.push(axis, target[axis]);
                }
                let reply = self.add_batch(axis, points, load.added[axis], count, &load)?;
                load.added[axis] += count;
                load.last_counts[axis] = last;
                replies[axis] = Some(reply);
            }
        }
        self.path = Some(load);
        let [Some(a), Some(b)] = replies else {
            unreachable!("at least one batch per axis");
        };
        Ok(self.readout([a, b]))
    }

    /// One batch to one board; a lost reply is resolved from the points left, and a batch
    /// that did not arrive is sent again, up to [`BATCH_ATTEMPTS`] times in all.
    fn add_batch(
        &mut self,
        axis: usize,
        points: PathPoints,
        added_before: u32,
        count: u32,
        load: &PathLoad,
    ) -> Result<Sampled, DriverError> {
        let mut sent = self.net().sampled(axis, |a| a.add_path_points(points));
        for _ in 1..BATCH_ATTEMPTS {
            let lost = match sent {
                Err(e @ DriverError::NotRetried { .. }) => e,
                other => return other,
            };
            let decided = if load.started_at.is_some() && !self.net_ref().transport().timing_exact()
            {
                let decided = self.batch_arrived_by_position(axis, added_before, count, load)?;
                if decided.is_none() {
                    return Err(DriverError::Undecided {
                        command: CommandCode::AddPathPoints,
                        address: self.address_of(axis),
                        why: UNDECIDED_ON_A_REAL_PORT,
                    });
                }
                decided
            } else {
                self.batch_arrived(axis, added_before, count, load)?
            };
            match decided {
                Some((true, reply)) => return Ok(reply),
                // Lost on the way: send it again, as a fresh exchange.
                Some((false, _)) => {
                    sent = self.net().sampled(axis, |a| a.add_path_points(points));
                }
                None => return Err(lost),
            }
        }
        sent
    }

    /// Whether the batch of `count` points after `added_before` reached `axis`, from the
    /// points left in a status taken away from a segment boundary, with that status; `None`
    /// if the count tells nothing (the path has played past the batch either way) or fits
    /// neither answer (the host's reckoning is off: stop rather than guess, since sending a
    /// batch the board already has would run its points twice).
    ///
    /// The segments begun are reckoned from the start on the link's clock, one every
    /// [`Device::path_segment`]: exact on the simulated device, and on the robot as good as
    /// the host's clock against the boards' crystal over a motion.
    fn batch_arrived(
        &mut self,
        axis: usize,
        added_before: u32,
        count: u32,
        load: &PathLoad,
    ) -> Result<Option<(bool, Sampled)>, DriverError> {
        let segment = self.path_segment().as_nanos();
        let margin = BOUNDARY_MARGIN.as_nanos();
        for _ in 0..4 {
            let Sampled { reply, at } = self.net().status_sampled(axis)?;
            let begun = match load.started_at {
                None => 0,
                Some(start) => {
                    let since = at.saturating_sub(start).as_nanos();
                    let phase = since % segment;
                    if phase < margin || segment - phase < margin {
                        self.wait_until(self.now() + 2 * BOUNDARY_MARGIN);
                        continue;
                    }
                    u32::try_from(since / segment + 1).unwrap_or(u32::MAX)
                }
            };
            let left = u32::from(reply.path_points_left.unwrap_or(0));
            let if_taken = (added_before + count).saturating_sub(begun);
            let if_not = added_before.saturating_sub(begun);
            return Ok(if if_taken == if_not {
                None
            } else if left == if_taken {
                Some((true, Sampled { reply, at }))
            } else if left == if_not {
                Some((false, Sampled { reply, at }))
            } else {
                None
            });
        }
        Ok(None)
    }

    /// Whether the batch of `count` points after `added_before` reached `axis`, from the
    /// board's own status alone, with no clock: the points left say which segment the board
    /// is playing under each answer (the batch there or not, `count` segments apart), and its
    /// command position (position plus position error) must lie on that segment. `None` when
    /// it lies on both or neither (a path at rest, a segment no longer kept, a buffer run dry).
    fn batch_arrived_by_position(
        &mut self,
        axis: usize,
        added_before: u32,
        count: u32,
        load: &PathLoad,
    ) -> Result<Option<(bool, Sampled)>, DriverError> {
        let Sampled { reply, at } = self.net().status_sampled(axis)?;
        let (Some(left), Some(position), Some(error)) =
            (reply.path_points_left, reply.position, reply.position_error)
        else {
            return Ok(None);
        };
        let left = u32::from(left);
        if left == 0 {
            return Ok(None);
        }
        let command = position.get().wrapping_add(i32::from(error.get()));
        let playing = |added: u32| {
            added
                .checked_sub(left)
                .filter(|&k| k >= 1)
                .and_then(|k| load.on_segment(axis, k, command))
        };
        let sampled = Sampled { reply, at };
        Ok(
            match (playing(added_before + count), playing(added_before)) {
                (Some(true), Some(false) | None) => Some((true, sampled)),
                (Some(false) | None, Some(true)) => Some((false, sampled)),
                _ => None,
            },
        )
    }

    /// Starts the buffered path on both boards in the same servo tick (group Start Path) and
    /// returns when it ran, on the link's clock.
    ///
    /// # Errors
    /// No path begun, or a failed exchange.
    pub fn start_path(&mut self) -> Result<Duration, DriverError> {
        let sent_at = self.now();
        let started_at = match self.net().start_path_group() {
            Ok(_) => {
                let network = self.net_ref();
                let reply = wire_time(
                    network.status_items().reply_len(),
                    network.bits_per_second(),
                );
                self.now().saturating_sub(reply)
            }
            Err(lost @ DriverError::NotRetried { .. }) => {
                // Did it start? Both boards say so in PATH_MODE.
                let readout = self.read()?;
                let running = readout
                    .replies
                    .map(|r| r.aux.is_some_and(|a| a.contains(AuxStatus::PATH_MODE)));
                match running {
                    // Somewhere between the send and now; the send is the earlier bound.
                    [true, true] => sent_at,
                    [false, false] => {
                        let at = self.now();
                        self.net().start_path_group()?;
                        at
                    }
                    _ => return Err(lost),
                }
            }
            Err(e) => return Err(e),
        };
        if let Some(load) = self.path.as_mut() {
            load.started_at = Some(started_at);
        }
        Ok(started_at)
    }

    fn encode_error(
        &self,
        axis: usize,
        command: CommandCode,
        reason: nurse_picservo::codec::Error,
    ) -> DriverError {
        DriverError::Encode {
            command,
            address: self.address_of(axis),
            reason,
        }
    }

    /// The bus address of `axis`'s board (0 if there is no such board).
    fn address_of(&self, axis: usize) -> u8 {
        self.net_ref()
            .boards()
            .get(axis)
            .map_or(0, |b| b.address.get())
    }
}
