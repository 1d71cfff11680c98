//! How long the bus takes, from the datasheet's timing (`docs/protocol.md`), so that every
//! wait has a bound and nothing hangs.

use std::time::Duration;

use nurse_controller::firmware::units::SERVO_TICK_NS;

/// Bits per byte on the wire: start, 8 data, stop (8N1).
pub const BITS_PER_BYTE: u32 = 10;

/// One servo cycle of the chip, 0.512 ms (exact): every board ticks at this period.
pub const SERVO_TICK: Duration = Duration::from_nanos(SERVO_TICK_NS as u64);

/// Longest time from a command's last byte to the start of its reply: the command runs at the
/// end of the servo cycle in which it completes.
pub const REPLY_LATENCY: Duration = SERVO_TICK;

/// How long the bytes of `len` take at `bits_per_second`, rounded down to the nanosecond.
#[must_use]
pub fn wire_time(len: usize, bits_per_second: u32) -> Duration {
    let (bits_ns, rate) = wire_bits(len, bits_per_second);
    Duration::from_nanos(bits_ns / rate)
}

/// How long the bytes of `len` take at `bits_per_second`, rounded up to the nanosecond: when
/// the last of them has fully arrived, stop bit included (a byte is never early).
#[must_use]
pub fn wire_time_ceil(len: usize, bits_per_second: u32) -> Duration {
    let (bits_ns, rate) = wire_bits(len, bits_per_second);
    Duration::from_nanos(bits_ns.div_ceil(rate))
}

/// The bits of `len` bytes times a second in nanoseconds, and the rate to divide them by.
fn wire_bits(len: usize, bits_per_second: u32) -> (u64, u64) {
    let bits = len as u64 * u64::from(BITS_PER_BYTE);
    (bits * 1_000_000_000, u64::from(bits_per_second.max(1)))
}

/// The driver's timing policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Timing {
    /// Added to the computed wire time and latency of every reply before giving up on it:
    /// room for USB-serial adapters, which deliver in frames of a millisecond or more.
    pub reply_slack: Duration,
    /// How often a command is sent in all before the exchange fails (1 = no retry).
    pub attempts: u32,
    /// Wait after a command nobody answers (group commands without a leader, Set Baud): the
    /// datasheet asks for at least 0.51 ms before the next command.
    pub unanswered_gap: Duration,
    /// Wait after Hard Reset before the boards listen again.
    pub reset_settle: Duration,
}

impl Default for Timing {
    fn default() -> Self {
        Self {
            reply_slack: Duration::from_millis(20),
            attempts: 3,
            unanswered_gap: Duration::from_millis(2),
            reset_settle: Duration::from_millis(100),
        }
    }
}

impl Timing {
    /// How long to wait for a `reply_len`-byte reply to a `request_len`-byte command that has
    /// just been written: the command's own wire time (the port may still be sending it), the
    /// reply latency, the reply's wire time and the slack.
    #[must_use]
    pub fn reply_timeout(
        &self,
        request_len: usize,
        reply_len: usize,
        bits_per_second: u32,
    ) -> Duration {
        wire_time(request_len + reply_len, bits_per_second) + REPLY_LATENCY + self.reply_slack
    }
}

/// Bytes of a full trapezoidal Load Trajectory packet (header, address, command, control,
/// position, velocity, acceleration, checksum).
pub const LOAD_TRAJECTORY_LEN: usize = 17;

/// Bytes of a Start Motion packet.
pub const START_MOTION_LEN: usize = 4;

/// The longest one coordinated update of `axes` axes can take at `bits_per_second`: a Load
/// Trajectory to each axis and one group Start Motion, each answered with a `reply_len`-byte
/// status, at the datasheet's worst reply latency.
#[must_use]
pub fn coordinated_update_time(axes: usize, reply_len: usize, bits_per_second: u32) -> Duration {
    let exchanges = axes + 1;
    let bytes = axes * LOAD_TRAJECTORY_LEN + START_MOTION_LEN + exchanges * reply_len;
    wire_time(bytes, bits_per_second) + REPLY_LATENCY * u32::try_from(exchanges).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_time_of_a_load_trajectory() {
        // 17 bytes at 19200 baud: 170 bits, 8.854 ms.
        assert_eq!(wire_time(17, 19_200), Duration::from_nanos(8_854_166));
        assert_eq!(wire_time(17, 115_200), Duration::from_nanos(1_475_694));
        assert_eq!(wire_time_ceil(17, 19_200), Duration::from_nanos(8_854_167));
        assert_eq!(wire_time_ceil(1, 19_200), Duration::from_nanos(520_834));
        // One rounding for the whole burst, not one per byte.
        assert_eq!(wire_time_ceil(4, 19_200), Duration::from_nanos(2_083_334));
    }

    #[test]
    fn a_coordinated_update_of_two_axes() {
        // 38 bytes out and 36 back at 115200 baud, plus three worst-case latencies.
        let t = coordinated_update_time(2, 12, 115_200);
        assert_eq!(t, wire_time(74, 115_200) + 3 * REPLY_LATENCY);
        assert!((t.as_secs_f64() - 7.96e-3).abs() < 0.01e-3);
    }

    #[test]
    fn timeout_covers_both_packets_latency_and_slack() {
        let t = Timing::default();
        let timeout = t.reply_timeout(17, 12, 115_200);
        assert_eq!(
            timeout,
            wire_time(29, 115_200) + REPLY_LATENCY + Duration::from_millis(20)
        );
    }
}
