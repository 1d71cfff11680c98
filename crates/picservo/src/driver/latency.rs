//! The link's reply latency as the host sees it: how long an exchange takes beyond its bytes'
//! time on the wire. The boards answer within [`REPLY_LATENCY`] (a servo tick); what is more
//! is the adapter's: an FTDI USB-serial adapter holds received bytes up to its latency timer
//! (16 ms by default, 1 ms with the package's udev rule) before the computer sees them. Every
//! exchange of the streamed mode's cycle waits for it (`docs/install.md`, "The adapter").

use std::time::Duration;

use super::error::DriverError;
use super::network::Network;
use super::timing::{REPLY_LATENCY, wire_time};
use super::transport::{Clock, Transport};
use crate::codec::StatusItems;

/// How long the host waited for replies beyond their bytes' time on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReplyLatency {
    /// The longest of the exchanges timed.
    pub worst: Duration,
    /// Their mean.
    pub mean: Duration,
    /// How many exchanges were timed.
    pub exchanges: u32,
}

impl ReplyLatency {
    /// Whether `exchanges_per_cycle` such waits take more than half of `cycle`: the streamed
    /// mode's cycle (a Load Trajectory per axis and a Start Motion) would then run late.
    #[must_use]
    pub fn too_high_for(&self, exchanges_per_cycle: u32, cycle: Duration) -> bool {
        self.worst * exchanges_per_cycle > cycle / 2
    }

    /// What the boards themselves take at most: the rest is the adapter's.
    pub const BOARDS: Duration = REPLY_LATENCY;
}

impl<T: Transport + Clock> Network<T> {
    /// Times `rounds` Read Status exchanges with every board (no status items: the shortest
    /// reply) on the transport's clock, less each exchange's time on the wire. Moves nothing.
    ///
    /// # Errors
    /// An exchange failed.
    pub fn reply_latency(&mut self, rounds: u32) -> Result<ReplyLatency, DriverError> {
        let mut worst = Duration::ZERO;
        let mut total = Duration::ZERO;
        let mut exchanges = 0u32;
        for _ in 0..rounds {
            for axis in 0..self.boards().len() {
                let before = self.link_stats();
                let started = self.transport().now();
                self.axis(axis)?.read_status(StatusItems::empty())?;
                let took = self.transport().now().saturating_sub(started);
                let after = self.link_stats();
                let bytes =
                    (after.bytes_out - before.bytes_out) + (after.bytes_in - before.bytes_in);
                let wire = wire_time(
                    usize::try_from(bytes).unwrap_or(usize::MAX),
                    self.bits_per_second(),
                );
                let beyond = took.saturating_sub(wire);
                worst = worst.max(beyond);
                total += beyond;
                exchanges += 1;
            }
        }
        Ok(ReplyLatency {
            worst,
            mean: total.checked_div(exchanges).unwrap_or(Duration::ZERO),
            exchanges,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_16_ms_adapter_is_too_slow_for_a_20_ms_stream_and_1_ms_is_not() {
        let at = |ms| ReplyLatency {
            worst: Duration::from_millis(ms),
            mean: Duration::from_millis(ms),
            exchanges: 4,
        };
        let cycle = Duration::from_millis(20);
        assert!(at(16).too_high_for(3, cycle));
        assert!(!at(1).too_high_for(3, cycle));
    }
}
