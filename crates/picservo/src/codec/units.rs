//! Values with units, as the chip counts them.
//!
//! Positions are quadrature encoder counts (4 per encoder line); time is the servo tick of
//! 1/1953.125 s; velocity and acceleration are 16.16 fixed-point words per tick and per tick².
//!
//! The tick rate, the 16.16 words and their one conversion from counts per second are the
//! firmware's ([`nurse_controller::firmware::units`]): build a [`Velocity`] or an
//! [`Acceleration`] from a [`VelocityWord`] or an [`AccelerationWord`]. The wire words here
//! only add what the wire needs, a word outside the documented range.

use nurse_controller::firmware::{AccelerationWord, VelocityWord};

/// Servo ticks per second: the SC's fixed PID rate (0.512 ms per tick). The firmware's
/// constant, so the codec, the driver and the emulator share one tick.
pub use nurse_controller::firmware::SERVO_TICK_HZ;

/// A 32-bit position in encoder counts (signed, wraps at ±2³¹ on the chip).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Counts(i32);

impl Counts {
    /// The position `counts`.
    pub const fn new(counts: i32) -> Self {
        Self(counts)
    }

    /// The position in counts.
    pub const fn get(self) -> i32 {
        self.0
    }
}

/// A 16-bit signed count, as in the position-error status item.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct ShortCounts(i16);

impl ShortCounts {
    /// The value `counts`.
    pub const fn new(counts: i16) -> Self {
        Self(counts)
    }

    /// The value in counts.
    pub const fn get(self) -> i16 {
        self.0
    }
}

/// The actual-velocity status item: whole counts per servo tick, signed.
///
/// The datasheet says this item "has no integer component"; read here as "has no fractional
/// part", which is the only reading that fits a 16-bit signed value. Unconfirmed on hardware.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct TickVelocity(i16);

impl TickVelocity {
    /// The velocity `counts_per_tick`.
    pub const fn from_counts_per_tick(counts_per_tick: i16) -> Self {
        Self(counts_per_tick)
    }

    /// The velocity in counts per servo tick.
    pub const fn counts_per_tick(self) -> i16 {
        self.0
    }

    /// The velocity in counts per second (exact).
    pub fn counts_per_second(self) -> f64 {
        f64::from(self.0) * SERVO_TICK_HZ
    }
}

/// A velocity register word as it travels on the wire: counts per servo tick in unsigned
/// 16.16 fixed point.
///
/// Why this is not the firmware's [`VelocityWord`]: that type only holds the range the chip
/// documents (0..=83,886,080), while a host can put any 32-bit word in a Load Trajectory and
/// the codec must decode it as sent. [`Self::word`] is the one place where a wire word becomes
/// the firmware's; the emulator uses nothing else.
///
/// The direction is not part of the word: velocity mode takes it from
/// [`TrajectoryFlags::REVERSE`](super::TrajectoryFlags::REVERSE).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Velocity(u32);

impl Velocity {
    /// The largest word the SC accepts: 1280 counts per tick, about 2.5 M counts/s.
    pub const MAX_RAW: u32 = VelocityWord::MAX.raw();

    /// The word `raw` as sent on the wire (not range-checked; see [`Self::MAX_RAW`]).
    pub const fn from_raw(raw: u32) -> Self {
        Self(raw)
    }

    /// The word as sent on the wire.
    pub const fn raw(self) -> u32 {
        self.0
    }

    /// Whether the word is within the chip's documented range.
    pub const fn is_in_range(self) -> bool {
        VelocityWord::from_raw(self.0).is_ok()
    }

    /// The firmware's word for this wire word.
    ///
    /// Choice (the datasheet gives the range but not what the chip does beyond it): a word
    /// above [`Self::MAX_RAW`] saturates to the maximum velocity.
    pub const fn word(self) -> VelocityWord {
        match VelocityWord::from_raw(self.0) {
            Ok(word) => word,
            Err(_) => VelocityWord::MAX,
        }
    }
}

impl From<VelocityWord> for Velocity {
    fn from(word: VelocityWord) -> Self {
        Self(word.raw())
    }
}

/// An acceleration register word as it travels on the wire: counts per servo tick² in
/// unsigned 16.16 fixed point.
///
/// Not the firmware's [`AccelerationWord`] for the same reason as [`Velocity`]: the wire can
/// carry words above the documented 2³¹ − 1. [`Self::word`] converts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Acceleration(u32);

impl Acceleration {
    /// The largest word the SC accepts (2³¹ − 1).
    pub const MAX_RAW: u32 = AccelerationWord::MAX.raw();

    /// The word `raw` as sent on the wire (not range-checked; see [`Self::MAX_RAW`]).
    pub const fn from_raw(raw: u32) -> Self {
        Self(raw)
    }

    /// The word as sent on the wire.
    pub const fn raw(self) -> u32 {
        self.0
    }

    /// Whether the word is within the chip's documented range.
    pub const fn is_in_range(self) -> bool {
        AccelerationWord::from_raw(self.0).is_ok()
    }

    /// The firmware's word for this wire word. Choice: a word above [`Self::MAX_RAW`]
    /// (a negative number to the chip's signed arithmetic) saturates to the maximum.
    pub const fn word(self) -> AccelerationWord {
        match AccelerationWord::from_raw(self.0) {
            Ok(word) => word,
            Err(_) => AccelerationWord::MAX,
        }
    }
}

impl From<AccelerationWord> for Acceleration {
    fn from(word: AccelerationWord) -> Self {
        Self(word.raw())
    }
}

/// An 8-bit PWM magnitude (0 = off, 255 = full); the direction is a control bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Pwm(u8);

impl Pwm {
    /// Full output.
    pub const FULL: Self = Self(u8::MAX);

    /// The magnitude `duty` out of 255.
    pub const fn new(duty: u8) -> Self {
        Self(duty)
    }

    /// The magnitude out of 255.
    pub const fn get(self) -> u8 {
        self.0
    }
}

/// An 8-bit A/D reading of the CUR_SENSE pin: 0–5 V maps to 0–255.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct AdcReading(u8);

impl AdcReading {
    /// The reading `raw`.
    pub const fn new(raw: u8) -> Self {
        Self(raw)
    }

    /// The raw reading.
    pub const fn get(self) -> u8 {
        self.0
    }

    /// The pin voltage in volts (exact: 5 V full scale over 255 steps).
    pub fn volts(self) -> f32 {
        f32::from(self.0) * 5.0 / 255.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The wire carries any word; the firmware sees the documented range.
    #[test]
    fn out_of_range_words_saturate_for_the_firmware() {
        assert_eq!(Velocity::from_raw(u32::MAX).word(), VelocityWord::MAX);
        assert_eq!(Velocity::from_raw(100_000).word().raw(), 100_000);
        assert_eq!(
            Acceleration::from_raw(1 << 31).word(),
            AccelerationWord::MAX
        );
        assert!(Acceleration::from_raw(i32::MAX as u32).is_in_range());
        assert_eq!(Velocity::from(VelocityWord::MAX).raw(), Velocity::MAX_RAW);
        assert!(!Velocity::from_raw(Velocity::MAX_RAW + 1).is_in_range());
    }

    #[test]
    fn adc_full_scale_is_five_volts() {
        assert_eq!(AdcReading::new(255).volts(), 5.0);
        assert_eq!(
            TickVelocity::from_counts_per_tick(-2).counts_per_second(),
            -3906.25
        );
    }
}
