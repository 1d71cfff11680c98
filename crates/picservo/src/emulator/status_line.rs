//! The status pair shared by every board: reply bytes in flight, pre-emption by the host, and
//! collisions between boards.

use std::collections::VecDeque;
use std::time::Duration;

use super::wire::byte_end;

/// One reply byte on the status pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct LineByte {
    start: Duration,
    end: Duration,
    byte: u8,
    bits_per_second: u32,
}

/// The status pair: what is being sent toward the host, and when each byte completes.
#[derive(Clone, Debug, Default)]
pub(super) struct StatusLine {
    bytes: VecDeque<LineByte>,
    collisions: u64,
    preempted_bytes: u64,
}

impl StatusLine {
    /// An idle line.
    pub(super) fn new() -> Self {
        Self::default()
    }

    /// A board starts sending `reply` at `now` at `bits_per_second`.
    ///
    /// Choice: if another reply is still on the line, the two drivers fight: every byte of
    /// the old reply not yet complete and every byte of the new one that overlaps it are lost
    /// (the host sees a short, failing reply), and the collision is counted.
    pub(super) fn transmit(&mut self, now: Duration, bits_per_second: u32, reply: &[u8]) {
        let busy_until = self.bytes.back().map_or(Duration::ZERO, |last| last.end);
        let collided = busy_until > now;
        if collided {
            self.collisions += 1;
            self.bytes.retain(|byte| byte.end <= now);
        }
        let mut start = now;
        for (index, &byte) in reply.iter().enumerate() {
            let end = byte_end(now, index, bits_per_second);
            if !collided || start >= busy_until {
                self.bytes.push_back(LineByte {
                    start,
                    end,
                    byte,
                    bits_per_second,
                });
            }
            start = end;
        }
    }

    /// A host byte arrived at `now`: every board stops replying.
    ///
    /// Choice: a byte already in the transmit shift register finishes; the bytes not yet
    /// started are dropped.
    pub(super) fn preempt(&mut self, now: Duration) {
        let before = self.bytes.len();
        self.bytes.retain(|byte| byte.start < now);
        self.preempted_bytes += (before - self.bytes.len()) as u64;
    }

    /// Moves every byte complete by `now` to `host_rx`, if the host's UART is at the rate it
    /// was sent at.
    ///
    /// Choice: a byte at another rate is lost (the host UART cannot frame it), rather than
    /// turned into some garbage byte no model could predict.
    pub(super) fn deliver(
        &mut self,
        now: Duration,
        host_bits_per_second: u32,
        host_rx: &mut VecDeque<u8>,
    ) {
        while let Some(byte) = self.bytes.front().copied() {
            if byte.end > now {
                break;
            }
            self.bytes.pop_front();
            if byte.bits_per_second == host_bits_per_second {
                host_rx.push_back(byte.byte);
            }
        }
    }

    /// When the next byte completes, if any is in flight.
    pub(super) fn next_end(&self) -> Option<Duration> {
        self.bytes.front().map(|byte| byte.end)
    }

    /// Replies that collided since the bus started.
    pub(super) const fn collisions(&self) -> u64 {
        self.collisions
    }

    /// Reply bytes dropped by host pre-emption since the bus started.
    pub(super) const fn preempted_bytes(&self) -> u64 {
        self.preempted_bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NS: fn(u64) -> Duration = Duration::from_nanos;
    const END: Duration = Duration::MAX;

    #[test]
    fn preemption_keeps_the_byte_in_progress() {
        let mut line = StatusLine::new();
        line.transmit(NS(0), 19_200, &[1, 2, 3]);
        // Byte 0 occupies 0 ..= 520_834 ns, byte 1 starts there.
        line.preempt(NS(600_000));
        let mut rx = VecDeque::new();
        line.deliver(END, 19_200, &mut rx);
        assert_eq!(rx, [1, 2]);
        assert_eq!(line.preempted_bytes(), 1);
    }

    #[test]
    fn bytes_arrive_at_their_time_and_only_at_the_right_rate() {
        let mut line = StatusLine::new();
        line.transmit(NS(1_000), 19_200, &[7, 8]);
        let mut rx = VecDeque::new();
        line.deliver(NS(520_833), 19_200, &mut rx);
        assert!(rx.is_empty());
        line.deliver(NS(521_834), 19_200, &mut rx);
        assert_eq!(rx, [7]);
        line.deliver(END, 115_200, &mut rx);
        assert_eq!(rx, [7], "a byte at another rate is not framed");
        assert_eq!(line.next_end(), None);
    }

    #[test]
    fn overlapping_replies_collide() {
        let mut line = StatusLine::new();
        line.transmit(NS(0), 19_200, &[1, 2]);
        line.transmit(NS(600_000), 19_200, &[3, 4, 5]);
        let mut rx = VecDeque::new();
        line.deliver(END, 19_200, &mut rx);
        // Byte 1 (done at 520 834 ns) got through; byte 2 and the new reply's first byte,
        // which overlapped it, are lost.
        assert_eq!(rx, [1, 4, 5]);
        assert_eq!(line.collisions(), 1);
    }
}
