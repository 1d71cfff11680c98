//! Time on the wire as the boards and the status pair see it: when each byte of a burst has
//! arrived. The byte's length and the servo tick are the driver's
//! ([`wire_time_ceil`], [`SERVO_TICK`](crate::driver::SERVO_TICK)): one timing model on both ends of the wire.

use std::time::Duration;

use crate::driver::wire_time_ceil;

/// When byte `index` (0-based) of a burst sent back to back from `start` has fully arrived,
/// stop bit included, at `bits_per_second`.
///
/// Measured from the start of the burst so that no rounding accumulates within it; rounded up
/// to the next nanosecond (a byte is never early).
pub fn byte_end(start: Duration, index: usize, bits_per_second: u32) -> Duration {
    start + wire_time_ceil(index + 1, bits_per_second)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_byte_at_19200_takes_520_833_ns_rounded_up() {
        let ns = Duration::from_nanos;
        assert_eq!(byte_end(Duration::ZERO, 0, 19_200), ns(520_834));
        // 17 bytes: 17 × 10 / 19200 s = 8.854166… ms, one rounding for the whole burst.
        assert_eq!(byte_end(Duration::ZERO, 16, 19_200), ns(8_854_167));
        assert_eq!(byte_end(ns(1_000), 0, 115_200), ns(1_000 + 86_806));
    }
}
