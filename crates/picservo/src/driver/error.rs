//! What can go wrong talking to the boards. Every error names the command and the address it
//! was sent to, and says what came back, so that a log line is enough to diagnose the bus.

use thiserror::Error;

use crate::codec::{self, CommandCode, DeviceId, StatusFlags};

use super::transport::TransportError;

/// A failed exchange or network operation.
#[derive(Debug, Error)]
pub enum DriverError {
    /// The link itself failed.
    #[error("{command} to {address:#04x}: {source}")]
    Transport {
        /// The command being sent or answered.
        command: CommandCode,
        /// Where it was sent.
        address: u8,
        /// The link's error.
        #[source]
        source: TransportError,
    },
    /// No complete reply arrived in time, even after the allowed retries.
    #[error(
        "{command} to {address:#04x}: no reply after {attempts} attempt(s) (last time {got} of {expected} bytes arrived)"
    )]
    Timeout {
        /// The command.
        command: CommandCode,
        /// Where it was sent.
        address: u8,
        /// How many times it was sent.
        attempts: u32,
        /// Bytes of the last reply that did arrive.
        got: usize,
        /// Bytes the reply should have had.
        expected: usize,
    },
    /// A reply arrived but did not add up, even after the allowed retries.
    #[error("{command} to {address:#04x}: corrupt reply after {attempts} attempt(s): {reason}")]
    BadReply {
        /// The command.
        command: CommandCode,
        /// Where it was sent.
        address: u8,
        /// How many times it was sent.
        attempts: u32,
        /// What was wrong with the last reply.
        reason: codec::Error,
    },
    /// The board answered that our packet arrived with a bad checksum, every time it was sent.
    #[error(
        "{command} to {address:#04x}: the board reported a checksum error on every one of {attempts} attempt(s) (status {status:?})"
    )]
    RejectedByBoard {
        /// The command.
        command: CommandCode,
        /// Where it was sent.
        address: u8,
        /// How many times it was sent.
        attempts: u32,
        /// The status byte the board sent.
        status: StatusFlags,
    },
    /// The exchange failed once and repeating the command could have done it twice (a relative
    /// move, path points, an address change), so the driver did not retry.
    #[error(
        "{command} to {address:#04x}: {first}; not retried because the command is not idempotent"
    )]
    NotRetried {
        /// The command.
        command: CommandCode,
        /// Where it was sent.
        address: u8,
        /// What went wrong the first time.
        first: Box<DriverError>,
    },
    /// A reply to a command that must not be sent twice was lost, and whether the board took
    /// the command cannot be told safely (path points on a link whose timing is not exact):
    /// the caller stops rather than guess.
    #[error(
        "{command} to {address:#04x}: the reply was lost and {why}; stopped rather than risk sending it twice or not at all"
    )]
    Undecided {
        /// The command.
        command: CommandCode,
        /// Where it was sent.
        address: u8,
        /// Why it cannot be told.
        why: &'static str,
    },
    /// A request that the codec cannot encode (a value out of the wire's range).
    #[error("{command} to {address:#04x}: cannot encode: {reason}")]
    Encode {
        /// The command.
        command: CommandCode,
        /// Where it was to go.
        address: u8,
        /// The codec's reason.
        reason: codec::Error,
    },
    /// Fewer (or more) boards answered during initialisation than the device has.
    #[error(
        "found {found} PIC-SERVO board(s) on the bus, expected {expected}: check the cable, the power and the ADDR_IN/ADDR_OUT chain"
    )]
    BoardCount {
        /// Boards the caller asked for.
        expected: usize,
        /// Boards that answered.
        found: usize,
    },
    /// A Set Address to the board at the power-up address lost its reply every time, and no
    /// board answers at the new address.
    #[error(
        "Set Address to {address:#04x}: no board answers at the new address after {attempts} attempt(s): check the cable and the ADDR_IN/ADDR_OUT chain"
    )]
    AddressNotTaken {
        /// The address handed out.
        address: u8,
        /// How many times it was sent.
        attempts: u32,
    },
    /// A board that is not a PIC-SERVO SC.
    #[error("board {address:#04x} is not a PIC-SERVO SC: device type {}, version {}", device.device_type.get(), device.version)]
    WrongModule {
        /// Its address.
        address: u8,
        /// What it reported.
        device: DeviceId,
    },
    /// A baud rate the boards do not support.
    #[error(
        "{bits_per_second} baud is not a PIC-SERVO SC rate (9600, 19200, 57600, 115200, 230400)"
    )]
    UnsupportedBaud {
        /// The rate asked for.
        bits_per_second: u32,
    },
    /// An axis index the network does not have.
    #[error("axis {axis} does not exist (the network has {axes})")]
    NoSuchAxis {
        /// The index asked for.
        axis: usize,
        /// How many there are.
        axes: usize,
    },
}

impl DriverError {
    /// Whether the link itself is gone (as opposed to one bad exchange).
    #[must_use]
    pub fn is_link_failure(&self) -> bool {
        match self {
            DriverError::Transport { .. } => true,
            DriverError::NotRetried { first, .. } => first.is_link_failure(),
            _ => false,
        }
    }
}
