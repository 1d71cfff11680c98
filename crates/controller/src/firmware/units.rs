//! Units of the PIC-SERVO SC: servo ticks, and the 16.16 fixed-point velocity and acceleration
//! words of Load Trajectory.
//!
//! Positions are plain encoder counts (`i32` on the wire, `_counts` in names). Velocities and
//! accelerations are counts per tick and counts per tick² with 16 fractional bits; inside the
//! profile generators they are carried as signed `i64` values whose names end in `_q16`.

use core::fmt;

/// Servo ticks per second: the chip runs its PID and profile once per tick.
pub const SERVO_TICK_HZ: f64 = 1953.125;

/// Length of one servo tick in nanoseconds (exactly 0.512 ms).
pub const SERVO_TICK_NS: u32 = 512_000;

/// Number of fractional bits in velocity, acceleration and internal position values.
pub const FRACTION_BITS: u32 = 16;

/// One count (or one count per tick) in 16.16 fixed point.
pub const ONE_Q16: i64 = 1 << FRACTION_BITS;

/// A value that does not fit the range the datasheet allows for a Load Trajectory field.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UnitError {
    /// Velocity word above 83,886,080 (1280 counts/tick), or a negative velocity.
    VelocityOutOfRange,
    /// Acceleration word above 2³¹ − 1, or a negative acceleration.
    AccelerationOutOfRange,
    /// The physical value was NaN or infinite.
    NotFinite,
}

impl fmt::Display for UnitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::VelocityOutOfRange => {
                f.write_str("velocity outside 0..=83886080 (16.16 counts/tick)")
            }
            Self::AccelerationOutOfRange => {
                f.write_str("acceleration outside 0..=2147483647 (16.16 counts/tick²)")
            }
            Self::NotFinite => f.write_str("value is not a finite number"),
        }
    }
}

/// Rounds a non-negative finite float to the nearest integer (ties away from zero).
///
/// `f64::round` lives in `std`; for non-negative values adding one half and truncating is the
/// same thing, and the `as` cast saturates instead of wrapping.
fn round_non_negative(value: f64) -> u64 {
    (value + 0.5) as u64
}

/// A velocity magnitude as the chip stores it: counts per tick × 65536 (16.16), 0 ..= 83,886,080.
///
/// The direction is never part of the word: velocity mode takes it from the reverse bit and
/// trapezoidal mode from the sign of the remaining distance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VelocityWord(u32);

impl VelocityWord {
    /// Zero velocity (the power-up value).
    pub const ZERO: Self = Self(0);
    /// The largest velocity the datasheet allows: 1280 counts/tick, 2.5 M counts/s.
    pub const MAX: Self = Self(83_886_080);

    /// Takes a raw 16.16 word as sent in Load Trajectory.
    pub const fn from_raw(raw: u32) -> Result<Self, UnitError> {
        if raw > Self::MAX.0 {
            Err(UnitError::VelocityOutOfRange)
        } else {
            Ok(Self(raw))
        }
    }

    /// A whole number of counts per tick; exact.
    pub const fn from_counts_per_tick(counts_per_tick: u32) -> Result<Self, UnitError> {
        if counts_per_tick > Self::MAX.0 >> FRACTION_BITS {
            Err(UnitError::VelocityOutOfRange)
        } else {
            Self::from_raw(counts_per_tick << FRACTION_BITS)
        }
    }

    /// Counts per second, rounded to the nearest word, halves up (1 word ≈ 0.0298
    /// counts/s): the project's one conversion of a speed into the chip's word.
    ///
    /// A speed the word cannot hold is refused, never saturated: negative (the direction is a
    /// control bit), above [`Self::MAX`], NaN or infinite. Every caller is a host choosing a
    /// motion (the run loop, the tools, tests and benchmarks), and for each a speed the chip
    /// cannot run is a mistake better reported than replaced by another speed: a saturated
    /// word would move the arm at a speed nobody asked for, and NaN read as 0 would start a
    /// move that never ends. The run loop's speeds are clamped to settings that are checked
    /// against this range when loaded, so there it fails only on a bug. Words that arrive
    /// out of range on the wire are another matter, decided where the emulator reads them.
    pub fn from_counts_per_s(counts_per_s: f64) -> Result<Self, UnitError> {
        if !counts_per_s.is_finite() {
            return Err(UnitError::NotFinite);
        }
        if counts_per_s < 0.0 {
            return Err(UnitError::VelocityOutOfRange);
        }
        let raw = round_non_negative(counts_per_s / SERVO_TICK_HZ * ONE_Q16 as f64);
        u32::try_from(raw)
            .map_err(|_| UnitError::VelocityOutOfRange)
            .and_then(Self::from_raw)
    }

    /// The raw 16.16 word.
    pub const fn raw(self) -> u32 {
        self.0
    }

    /// The velocity in counts per tick (exact in `f64`).
    pub fn counts_per_tick(self) -> f64 {
        f64::from(self.0) / ONE_Q16 as f64
    }

    /// The velocity in counts per second (exact in `f64`).
    pub fn counts_per_s(self) -> f64 {
        self.counts_per_tick() * SERVO_TICK_HZ
    }
}

/// An acceleration magnitude as the chip stores it: counts per tick² × 65536 (16.16),
/// 0 ..= 2³¹ − 1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct AccelerationWord(u32);

impl AccelerationWord {
    /// Zero acceleration (the power-up value).
    pub const ZERO: Self = Self(0);
    /// The largest acceleration the datasheet allows.
    pub const MAX: Self = Self(i32::MAX as u32);

    /// Takes a raw 16.16 word as sent in Load Trajectory.
    pub const fn from_raw(raw: u32) -> Result<Self, UnitError> {
        if raw > Self::MAX.0 {
            Err(UnitError::AccelerationOutOfRange)
        } else {
            Ok(Self(raw))
        }
    }

    /// Counts per second², rounded to the nearest word, halves up (1 word ≈ 58.2
    /// counts/s²); refused, never saturated, outside the word's range, for the reasons given
    /// at [`VelocityWord::from_counts_per_s`].
    pub fn from_counts_per_s2(counts_per_s2: f64) -> Result<Self, UnitError> {
        if !counts_per_s2.is_finite() {
            return Err(UnitError::NotFinite);
        }
        if counts_per_s2 < 0.0 {
            return Err(UnitError::AccelerationOutOfRange);
        }
        let per_tick2 = counts_per_s2 / (SERVO_TICK_HZ * SERVO_TICK_HZ);
        let raw = round_non_negative(per_tick2 * ONE_Q16 as f64);
        u32::try_from(raw)
            .map_err(|_| UnitError::AccelerationOutOfRange)
            .and_then(Self::from_raw)
    }

    /// The raw 16.16 word.
    pub const fn raw(self) -> u32 {
        self.0
    }

    /// The acceleration in counts per tick² (exact in `f64`).
    pub fn counts_per_tick2(self) -> f64 {
        f64::from(self.0) / ONE_Q16 as f64
    }

    /// The acceleration in counts per second² (exact in `f64`).
    pub fn counts_per_s2(self) -> f64 {
        self.counts_per_tick2() * SERVO_TICK_HZ * SERVO_TICK_HZ
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn datasheet_velocity_example_rounds_to_67109() {
        // DS §4.4.7: 2000 counts/rev at 1 rev/s is 1.024 counts/tick, programmed as 67,109.
        let v = VelocityWord::from_counts_per_s(2000.0).unwrap();
        assert_eq!(v.raw(), 67_109);
        assert!((v.counts_per_s() - 2000.0).abs() < 0.03);
    }

    #[test]
    fn datasheet_acceleration_example_rounds_to_137() {
        // DS §4.4.7: 4 rev/s² with 2000 counts/rev is about 137.
        let a = AccelerationWord::from_counts_per_s2(8000.0).unwrap();
        assert_eq!(a.raw(), 137);
    }

    #[test]
    fn velocity_range_is_checked() {
        assert_eq!(
            VelocityWord::from_counts_per_tick(1280).unwrap(),
            VelocityWord::MAX
        );
        assert_eq!(
            VelocityWord::from_counts_per_tick(1281),
            Err(UnitError::VelocityOutOfRange)
        );
        assert_eq!(
            VelocityWord::from_raw(83_886_081),
            Err(UnitError::VelocityOutOfRange)
        );
        assert_eq!(
            VelocityWord::from_counts_per_s(-1.0),
            Err(UnitError::VelocityOutOfRange)
        );
        assert_eq!(
            VelocityWord::from_counts_per_s(f64::NAN),
            Err(UnitError::NotFinite)
        );
        assert_eq!(
            VelocityWord::from_counts_per_s(3.0e6),
            Err(UnitError::VelocityOutOfRange)
        );
    }

    #[test]
    fn acceleration_range_is_checked() {
        assert_eq!(
            AccelerationWord::from_raw(1 << 31),
            Err(UnitError::AccelerationOutOfRange)
        );
        assert_eq!(
            AccelerationWord::from_counts_per_s2(f64::INFINITY),
            Err(UnitError::NotFinite)
        );
        assert_eq!(AccelerationWord::from_raw(5).unwrap().raw(), 5);
    }

    #[test]
    fn conversions_round_to_nearest() {
        // 1.5 words per tick worth of counts/s rounds up, 1.4 rounds down.
        let word_in_counts_per_s = SERVO_TICK_HZ / ONE_Q16 as f64;
        assert_eq!(
            VelocityWord::from_counts_per_s(1.5 * word_in_counts_per_s)
                .unwrap()
                .raw(),
            2
        );
        assert_eq!(
            VelocityWord::from_counts_per_s(1.4 * word_in_counts_per_s)
                .unwrap()
                .raw(),
            1
        );
    }
}
