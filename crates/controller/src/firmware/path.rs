//! Path control mode (datasheet §4.4.5 and Add Path Points): a buffer of differential path
//! points and their linear interpolation at tick rate.
//!
//! Segment lengths are an inference: the datasheet only says "30 Hz", "60 Hz" and "120 Hz", but
//! the path word puts the difference at bit 2, 3 or 4, and the masked word shifted left by 8 is
//! then exactly the per-tick velocity in 16.16 for segments of 64, 32 and 16 ticks (30.5, 61.0
//! and 122.1 Hz). We use those lengths; with them every segment ends exactly on its point, with
//! no fraction left over.

use core::fmt;

use super::units::FRACTION_BITS;

/// How many path points the buffer holds (datasheet: 128 on the SC).
pub const PATH_BUFFER_CAPACITY: usize = 128;

/// Segment rate of one path point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PathRate {
    /// Nominal 30 Hz: 64 ticks (F = 1, normal mode).
    Hz30,
    /// Nominal 60 Hz: 32 ticks (F = 0 normal mode, F = 1 fast-path mode).
    Hz60,
    /// Nominal 120 Hz: 16 ticks (F = 0, fast-path mode only).
    Hz120,
}

impl PathRate {
    /// Length of a segment at this rate, in servo ticks.
    pub const fn segment_ticks(self) -> u32 {
        1 << self.segment_ticks_log2()
    }

    const fn segment_ticks_log2(self) -> u32 {
        match self {
            Self::Hz30 => 6,
            Self::Hz60 => 5,
            Self::Hz120 => 4,
        }
    }

    /// Bit position of the difference in the path word.
    const fn data_shift(self) -> u32 {
        match self {
            Self::Hz30 => 2,
            Self::Hz60 => 3,
            Self::Hz120 => 4,
        }
    }

    /// The F bit that selects this rate, or `None` if the rate is not available in this mode.
    const fn frequency_bit(self, fast_path: bool) -> Option<bool> {
        match (self, fast_path) {
            (Self::Hz30, false) | (Self::Hz60, true) => Some(true),
            (Self::Hz60, false) | (Self::Hz120, true) => Some(false),
            (Self::Hz30, true) | (Self::Hz120, false) => None,
        }
    }
}

/// Why path points were refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PathError {
    /// The batch does not fit; nothing from it was added.
    BufferFull {
        /// Points that would still fit.
        free_points: u8,
    },
    /// The difference does not fit the path word at this rate.
    DeltaOutOfRange {
        /// The difference that was asked for.
        delta_counts: i32,
        /// The rate it was asked at.
        rate: PathRate,
    },
    /// 30 Hz needs normal mode and 120 Hz needs fast-path mode.
    RateUnavailable {
        /// The rate that was asked for.
        rate: PathRate,
        /// Whether fast-path mode was selected.
        fast_path: bool,
    },
}

impl fmt::Display for PathError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BufferFull { free_points } => write!(
                f,
                "path buffer full: room for {free_points} more of {PATH_BUFFER_CAPACITY} points"
            ),
            Self::DeltaOutOfRange { delta_counts, rate } => write!(
                f,
                "path difference {delta_counts} counts does not fit a {rate:?} path word"
            ),
            Self::RateUnavailable { rate, fast_path } => write!(
                f,
                "{rate:?} path points are not available with fast path {}",
                if *fast_path { "on" } else { "off" }
            ),
        }
    }
}

/// One path point: the difference from the previous point and the time to cover it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PathPoint {
    delta_counts: i16,
    rate: PathRate,
}

impl PathPoint {
    /// A point `delta_counts` away from the previous one, reached at `rate`.
    pub const fn new(delta_counts: i16, rate: PathRate) -> Self {
        Self { delta_counts, rate }
    }

    /// Decodes a path word (bit 0 D = reverse, bit 1 F = rate, difference above), read in the
    /// mode set by I/O Control's fast-path bit.
    pub const fn from_word(word: u16, fast_path: bool) -> Self {
        let reverse = word & 0b01 != 0;
        let frequency_bit = word & 0b10 != 0;
        let rate = match (fast_path, frequency_bit) {
            (false, true) => PathRate::Hz30,
            (false, false) | (true, true) => PathRate::Hz60,
            (true, false) => PathRate::Hz120,
        };
        // At most 14 bits, so it fits an i16 either way round.
        let magnitude = (word >> rate.data_shift()) as i16;
        Self {
            delta_counts: if reverse { -magnitude } else { magnitude },
            rate,
        }
    }

    /// Encodes the point as a path word for the given mode.
    pub const fn to_word(self, fast_path: bool) -> Result<u16, PathError> {
        let Some(frequency_bit) = self.rate.frequency_bit(fast_path) else {
            return Err(PathError::RateUnavailable {
                rate: self.rate,
                fast_path,
            });
        };
        let shift = self.rate.data_shift();
        let magnitude = self.delta_counts.unsigned_abs();
        if magnitude > u16::MAX >> shift {
            return Err(PathError::DeltaOutOfRange {
                delta_counts: self.delta_counts as i32,
                rate: self.rate,
            });
        }
        Ok((magnitude << shift) | ((frequency_bit as u16) << 1) | (self.delta_counts < 0) as u16)
    }

    /// The difference from the previous point, in counts.
    pub const fn delta_counts(self) -> i16 {
        self.delta_counts
    }

    /// The segment rate.
    pub const fn rate(self) -> PathRate {
        self.rate
    }

    /// The constant per-tick velocity that covers the difference in one segment, 16.16
    /// counts/tick; exact because segments are a power of two ticks long.
    pub const fn velocity_q16(self) -> i64 {
        (self.delta_counts as i64) << (FRACTION_BITS - self.rate.segment_ticks_log2())
    }
}

/// The segment being interpolated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Segment {
    velocity_q16: i64,
    ticks_left: u32,
}

/// The path point buffer and the interpolator that empties it.
///
/// Choices:
/// - a point leaves the buffer count when its segment begins;
/// - a batch that does not fit is refused whole, so the host never has to guess which of its
///   points were kept;
/// - [`stop`](Self::stop) (any Stop Motor, or a new trajectory) empties the buffer: the points
///   left belong to the path that was cut off.
#[derive(Clone, Debug)]
pub struct PathInterpolator {
    points: [PathPoint; PATH_BUFFER_CAPACITY],
    /// Index of the oldest buffered point.
    head: usize,
    len: usize,
    segment: Option<Segment>,
    running: bool,
}

impl Default for PathInterpolator {
    fn default() -> Self {
        Self::new()
    }
}

impl PathInterpolator {
    /// An empty, stopped interpolator.
    pub const fn new() -> Self {
        Self {
            points: [PathPoint::new(0, PathRate::Hz30); PATH_BUFFER_CAPACITY],
            head: 0,
            len: 0,
            segment: None,
            running: false,
        }
    }

    /// Points waiting in the buffer (the Read Status "path points" item).
    pub const fn points_buffered(&self) -> u8 {
        // At most 128.
        self.len as u8
    }

    /// Whether a path is running (the `PATH_MODE` bit).
    pub const fn is_running(&self) -> bool {
        self.running
    }

    /// Appends points, all or none.
    pub fn add(&mut self, new_points: &[PathPoint]) -> Result<(), PathError> {
        let free = PATH_BUFFER_CAPACITY - self.len;
        if new_points.len() > free {
            return Err(PathError::BufferFull {
                free_points: free as u8,
            });
        }
        for &point in new_points {
            self.points[(self.head + self.len) % PATH_BUFFER_CAPACITY] = point;
            self.len += 1;
        }
        Ok(())
    }

    /// Decodes and appends path words, all or none.
    pub fn add_words(&mut self, words: &[u16], fast_path: bool) -> Result<(), PathError> {
        let free = PATH_BUFFER_CAPACITY - self.len;
        if words.len() > free {
            return Err(PathError::BufferFull {
                free_points: free as u8,
            });
        }
        for &word in words {
            self.add(&[PathPoint::from_word(word, fast_path)])?;
        }
        Ok(())
    }

    /// Starts executing the buffered points.
    pub const fn start(&mut self) {
        self.running = true;
    }

    /// Ends path mode and empties the buffer.
    pub const fn stop(&mut self) {
        self.running = false;
        self.segment = None;
        self.head = 0;
        self.len = 0;
    }

    /// The command velocity for this tick, or `None` when the path has run out (path mode then
    /// ends; the command position is on the last point).
    pub fn next_velocity_q16(&mut self) -> Option<i64> {
        if !self.running {
            return None;
        }
        let segment = match self.segment {
            Some(segment) if segment.ticks_left > 0 => segment,
            _ => match self.pop() {
                Some(point) => Segment {
                    velocity_q16: point.velocity_q16(),
                    ticks_left: point.rate().segment_ticks(),
                },
                None => {
                    self.stop();
                    return None;
                }
            },
        };
        self.segment = Some(Segment {
            ticks_left: segment.ticks_left - 1,
            ..segment
        });
        Some(segment.velocity_q16)
    }

    fn pop(&mut self) -> Option<PathPoint> {
        if self.len == 0 {
            return None;
        }
        let point = self.points[self.head];
        self.head = (self.head + 1) % PATH_BUFFER_CAPACITY;
        self.len -= 1;
        Some(point)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn datasheet_example_words_decode() {
        // Add Path Points example: 60 Hz, reverse 100, 101, 102, 103.
        let words = [0x0321, 0x0329, 0x0331, 0x0339];
        let deltas: [i16; 4] = core::array::from_fn(|i| {
            let point = PathPoint::from_word(words[i], false);
            assert_eq!(point.rate(), PathRate::Hz60);
            point.delta_counts()
        });
        assert_eq!(deltas, [-100, -101, -102, -103]);
        for (word, delta) in words.iter().zip(deltas) {
            assert_eq!(
                PathPoint::new(delta, PathRate::Hz60).to_word(false),
                Ok(*word)
            );
        }
    }

    #[test]
    fn rates_per_mode() {
        assert_eq!(PathPoint::from_word(0b110, false).rate(), PathRate::Hz30);
        assert_eq!(PathPoint::from_word(0b110, true).rate(), PathRate::Hz60);
        assert_eq!(PathPoint::from_word(0b10000, true).rate(), PathRate::Hz120);
        assert_eq!(
            PathPoint::new(1, PathRate::Hz120).to_word(false),
            Err(PathError::RateUnavailable {
                rate: PathRate::Hz120,
                fast_path: false
            })
        );
        assert_eq!(
            PathPoint::new(4096, PathRate::Hz120).to_word(true),
            Err(PathError::DeltaOutOfRange {
                delta_counts: 4096,
                rate: PathRate::Hz120
            })
        );
        assert_eq!(
            PathPoint::new(-4095, PathRate::Hz120).to_word(true),
            Ok(0xFFF1)
        );
    }

    #[test]
    fn segment_velocities_are_exact() {
        assert_eq!(PathPoint::new(64, PathRate::Hz30).velocity_q16(), 1 << 16);
        assert_eq!(
            PathPoint::new(-1, PathRate::Hz60).velocity_q16(),
            -(1 << 11)
        );
        assert_eq!(PathPoint::new(16, PathRate::Hz120).velocity_q16(), 1 << 16);
    }

    #[test]
    fn buffer_is_all_or_nothing() {
        let mut path = PathInterpolator::new();
        path.add(&[PathPoint::new(1, PathRate::Hz60); 125]).unwrap();
        assert_eq!(
            path.add(&[PathPoint::new(1, PathRate::Hz60); 4]),
            Err(PathError::BufferFull { free_points: 3 })
        );
        assert_eq!(path.points_buffered(), 125);
        path.add_words(&[0x08; 3], false).unwrap();
        assert_eq!(path.points_buffered(), 128);
        assert_eq!(
            path.add_words(&[0x08], false),
            Err(PathError::BufferFull { free_points: 0 })
        );
    }

    #[test]
    fn points_leave_the_count_as_their_segment_starts() {
        let mut path = PathInterpolator::new();
        path.add(&[PathPoint::new(16, PathRate::Hz120); 2]).unwrap();
        assert_eq!(path.next_velocity_q16(), None, "not started yet");
        path.start();
        assert_eq!(path.next_velocity_q16(), Some(1 << 16));
        assert_eq!(path.points_buffered(), 1);
        for _ in 1..16 {
            assert_eq!(path.next_velocity_q16(), Some(1 << 16));
        }
        assert_eq!(path.points_buffered(), 1);
        assert_eq!(path.next_velocity_q16(), Some(1 << 16));
        assert_eq!(path.points_buffered(), 0);
        for _ in 1..16 {
            assert!(path.next_velocity_q16().is_some());
        }
        assert!(path.is_running());
        assert_eq!(path.next_velocity_q16(), None);
        assert!(!path.is_running());
    }
}
