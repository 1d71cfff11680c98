//! One command, one reply: framing, checksums, timeouts, resynchronisation and bounded
//! retries over a [`Transport`].

use crate::codec::{
    self, Command, CommandCode, Request, ResetPosition, StatusFlags, StatusItems, StatusReply,
    TrajectoryFlags,
};

use super::error::DriverError;
use super::timing::{Timing, wire_time};
use super::transport::Transport;
use crate::codec::status::MAX_REPLY_LEN;

/// Nulls sent to resynchronise: enough to complete the longest half-received packet (the
/// library sends 30), which every board then discards or answers with a checksum error.
const RESYNC_NULLS: [u8; 30] = [0; 30];

/// Counters of what the link has had to do, for logs and benchmarks.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Exchanges that ended with a good reply.
    pub exchanges: u64,
    /// Commands sent again after a failed attempt.
    pub retries: u64,
    /// Resynchronisations (nulls, wait, flush).
    pub resyncs: u64,
    /// Bytes written.
    pub bytes_out: u64,
    /// Bytes read.
    pub bytes_in: u64,
}

/// The bus seen one exchange at a time.
pub struct Link<T: Transport> {
    transport: T,
    bits_per_second: u32,
    timing: Timing,
    stats: LinkStats,
}

/// Why one attempt failed.
enum AttemptError {
    Timeout { got: usize, expected: usize },
    BadReply(codec::Error),
    Rejected(StatusFlags),
    Link(DriverError),
}

impl<T: Transport> Link<T> {
    /// A link over `transport`, which is set to `bits_per_second`.
    pub fn new(transport: T, bits_per_second: u32, timing: Timing) -> Self {
        Self {
            transport,
            bits_per_second,
            timing,
            stats: LinkStats::default(),
        }
    }

    /// The bit rate the host side uses now.
    #[must_use]
    pub const fn bits_per_second(&self) -> u32 {
        self.bits_per_second
    }

    /// The timing policy.
    #[must_use]
    pub const fn timing(&self) -> &Timing {
        &self.timing
    }

    /// What the link has done so far.
    #[must_use]
    pub const fn stats(&self) -> LinkStats {
        self.stats
    }

    /// The transport.
    #[must_use]
    pub const fn transport(&self) -> &T {
        &self.transport
    }

    /// The transport, for tests and for the simulator's clock.
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.transport
    }

    /// Gives the transport back.
    pub fn into_transport(self) -> T {
        self.transport
    }

    /// Changes the host side's bit rate.
    ///
    /// # Errors
    /// The port refused the rate.
    pub fn set_bits_per_second(
        &mut self,
        bits_per_second: u32,
        command: CommandCode,
    ) -> Result<(), DriverError> {
        self.transport
            .set_baud(bits_per_second)
            .map_err(|source| DriverError::Transport {
                command,
                address: 0xFF,
                source,
            })?;
        self.bits_per_second = bits_per_second;
        Ok(())
    }

    /// Sends a command that no board answers (Hard Reset, Set Baud, a group command without a
    /// leader), waits until its last byte is on the wire, then leaves the gap the datasheet asks
    /// for. The wait matters before a baud change: switching the port while it still sends
    /// would garble the end of the Set Baud packet itself.
    ///
    /// # Errors
    /// The request cannot be encoded, or the link failed.
    pub fn send_unanswered(&mut self, request: &Request) -> Result<(), DriverError> {
        let len = self.write_request(request)?;
        let on_the_wire = wire_time(len, self.bits_per_second);
        self.transport
            .delay(on_the_wire + self.timing.unanswered_gap);
        Ok(())
    }

    /// Sends `request` and returns the reply, which carries `items`. Retries up to the
    /// timing's attempt count after a timeout, a corrupt reply or a checksum error reported by
    /// the board, resynchronising the bus in between; a command that is not safe to repeat is
    /// retried only when the board said it had not executed it.
    ///
    /// # Errors
    /// The last attempt's failure, naming the command and the address.
    pub fn exchange(
        &mut self,
        request: &Request,
        items: StatusItems,
    ) -> Result<StatusReply, DriverError> {
        self.exchange_with_attempts(request, items, self.timing.attempts.max(1))
    }

    /// One attempt only, with no resynchronisation: for probing the end of the address chain,
    /// where silence is an answer. `Ok(None)` means nothing came back in time.
    ///
    /// # Errors
    /// The link failed, or a reply came back corrupt.
    pub fn probe(
        &mut self,
        request: &Request,
        items: StatusItems,
    ) -> Result<Option<StatusReply>, DriverError> {
        match self.exchange_with_attempts(request, items, 1) {
            Ok(reply) => Ok(Some(reply)),
            Err(DriverError::Timeout { got: 0, .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    fn exchange_with_attempts(
        &mut self,
        request: &Request,
        items: StatusItems,
        attempts: u32,
    ) -> Result<StatusReply, DriverError> {
        let command = request.command.code();
        let address = request.address.get();
        let repeatable = is_repeatable(request);
        let mut last = None;
        for attempt in 1..=attempts {
            if attempt > 1 {
                self.stats.retries += 1;
            }
            let error = match self.attempt(request, items) {
                Ok(reply) => {
                    self.stats.exchanges += 1;
                    return Ok(reply);
                }
                Err(AttemptError::Link(e)) => return Err(e),
                // The board answered, so the bus is in step, and it did not run the command:
                // sending it again is safe whatever the command.
                Err(AttemptError::Rejected(status)) => {
                    last = Some(DriverError::RejectedByBoard {
                        command,
                        address,
                        attempts: attempt,
                        status,
                    });
                    continue;
                }
                Err(AttemptError::Timeout { got, expected }) => DriverError::Timeout {
                    command,
                    address,
                    attempts: attempt,
                    got,
                    expected,
                },
                Err(AttemptError::BadReply(reason)) => DriverError::BadReply {
                    command,
                    address,
                    attempts: attempt,
                    reason,
                },
            };
            if attempts == 1 {
                return Err(error);
            }
            self.resync(command, address)?;
            if !repeatable {
                return Err(DriverError::NotRetried {
                    command,
                    address,
                    first: Box::new(error),
                });
            }
            last = Some(error);
        }
        Err(last.expect("at least one attempt"))
    }

    fn attempt(
        &mut self,
        request: &Request,
        items: StatusItems,
    ) -> Result<StatusReply, AttemptError> {
        let request_len = self.write_request(request).map_err(AttemptError::Link)?;
        let expected = items.reply_len();
        let timeout = self
            .timing
            .reply_timeout(request_len, expected, self.bits_per_second);
        let mut buf = [0u8; MAX_REPLY_LEN];
        let mut got = 0;
        // Each read waits at most `timeout` and returns at least one byte or gives up, so the
        // loop ends after at most `expected` reads.
        while got < expected {
            let n = self
                .transport
                .read(&mut buf[got..expected], timeout)
                .map_err(|source| {
                    AttemptError::Link(DriverError::Transport {
                        command: request.command.code(),
                        address: request.address.get(),
                        source,
                    })
                })?;
            if n == 0 {
                return Err(AttemptError::Timeout { got, expected });
            }
            got += n;
            self.stats.bytes_in += n as u64;
        }
        let reply = StatusReply::decode(&buf[..expected], items).map_err(AttemptError::BadReply)?;
        if reply.status.contains(StatusFlags::CKSUM_ERROR) {
            return Err(AttemptError::Rejected(reply.status));
        }
        Ok(reply)
    }

    fn write_request(&mut self, request: &Request) -> Result<usize, DriverError> {
        let command = request.command.code();
        let address = request.address.get();
        let mut buf = [0u8; codec::frame::MAX_PACKET_LEN];
        let len = request
            .encode(&mut buf)
            .map_err(|reason| DriverError::Encode {
                command,
                address,
                reason,
            })?;
        self.transport
            .write_all(&buf[..len])
            .map_err(|source| DriverError::Transport {
                command,
                address,
                source,
            })?;
        self.stats.bytes_out += len as u64;
        Ok(len)
    }

    /// Brings every board back to hunting for a header: nulls to complete any half-received
    /// packet, a wait for any reply that provokes, and a flush.
    ///
    /// # Errors
    /// The link failed.
    pub fn resync(&mut self, command: CommandCode, address: u8) -> Result<(), DriverError> {
        self.stats.resyncs += 1;
        let link_error = |source| DriverError::Transport {
            command,
            address,
            source,
        };
        self.transport
            .write_all(&RESYNC_NULLS)
            .map_err(link_error)?;
        self.stats.bytes_out += RESYNC_NULLS.len() as u64;
        let settle =
            self.timing
                .reply_timeout(RESYNC_NULLS.len(), MAX_REPLY_LEN, self.bits_per_second);
        self.transport.delay(settle);
        self.transport.clear_input().map_err(link_error)
    }
}

/// Whether sending `request` twice does what sending it once does: [`is_idempotent`], and a
/// Set Address that keeps the board's own address (only its group changes), which the same
/// board takes again with the same effect.
#[must_use]
pub fn is_repeatable(request: &Request) -> bool {
    match &request.command {
        Command::SetAddress(set) => set.address == request.address,
        command => is_idempotent(command),
    }
}

/// Whether sending `command` twice does what sending it once does. A lost reply leaves the
/// driver unsure whether the board ran the command, so only these are repeated blindly.
#[must_use]
pub fn is_idempotent(command: &Command) -> bool {
    match command {
        // The board at the old address has moved on and the next one in the chain took it.
        Command::SetAddress(_) => false,
        // A second batch of points or a second start would run the path twice.
        Command::AddPathPoints(_) | Command::StartPath(_) => false,
        Command::ResetPosition(ResetPosition::RelativeToHome) => false,
        Command::LoadTrajectory(lt) => {
            let trapezoidal = lt.flags.contains(TrajectoryFlags::SERVO_ON)
                && !lt.flags.contains(TrajectoryFlags::VELOCITY_MODE);
            !(trapezoidal && lt.flags.contains(TrajectoryFlags::RELATIVE))
        }
        _ => true,
    }
}
