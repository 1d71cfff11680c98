//! The one error type of the codec.

use core::fmt;

use super::command::CommandCode;
use super::{PathError, UnitError};

/// Why bytes could not be decoded, or a value could not be encoded.
///
/// Small and `Copy` so that it can travel through a `no_std` driver loop; the std driver wraps
/// it with the axis and the address it was talking to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Error {
    /// The buffer holds fewer bytes than the packet needs (decoding), or has less room than the
    /// encoding takes (encoding).
    ShortBuffer {
        /// Bytes the packet or encoding needs.
        needed: usize,
        /// Bytes the buffer has.
        got: usize,
    },
    /// The buffer holds more bytes than the one packet it should contain.
    TrailingBytes {
        /// Length of the packet.
        expected: usize,
        /// Length of the buffer.
        got: usize,
    },
    /// A command packet did not start with the `0xAA` header.
    BadHeader {
        /// The byte found where the header belongs.
        got: u8,
    },
    /// The checksum byte does not match the bytes it covers.
    BadChecksum {
        /// Checksum computed over the received bytes.
        expected: u8,
        /// Checksum byte received.
        got: u8,
    },
    /// The command cannot carry this many data bytes (or, for Load Trajectory and Stop Motor,
    /// its control byte announces a different number).
    BadLength {
        /// The command.
        code: CommandCode,
        /// Number of data bytes received.
        data_len: usize,
    },
    /// The control byte selects a variant the command does not have, or contradicts the
    /// command byte (for example Stop Here without a position).
    BadControl {
        /// The command.
        code: CommandCode,
        /// The control byte received.
        control: u8,
    },
    /// A Set Baud command carries a rate code that is not in the datasheet's table.
    UnknownBaudCode {
        /// The code received.
        code: u8,
    },
    /// A physical value asked of the chip does not fit its register word (encoding only: the
    /// wire itself carries any word).
    Unit(UnitError),
    /// A path point that does not fit a path word at its rate, or a rate the chip's fast-path
    /// option does not offer (encoding only).
    Path(PathError),
}

impl From<PathError> for Error {
    fn from(reason: PathError) -> Self {
        Self::Path(reason)
    }
}

impl From<UnitError> for Error {
    fn from(reason: UnitError) -> Self {
        Self::Unit(reason)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::ShortBuffer { needed, got } => {
                write!(
                    f,
                    "buffer too short: {needed} bytes needed, {got} available"
                )
            }
            Self::TrailingBytes { expected, got } => {
                write!(f, "{got} bytes given for a {expected}-byte packet")
            }
            Self::BadHeader { got } => write!(f, "bad header byte {got:#04x}, expected 0xaa"),
            Self::BadChecksum { expected, got } => {
                write!(
                    f,
                    "bad checksum: computed {expected:#04x}, received {got:#04x}"
                )
            }
            Self::BadLength { code, data_len } => {
                write!(f, "{code} cannot carry {data_len} data bytes")
            }
            Self::BadControl { code, control } => {
                write!(f, "{code}: control byte {control:#04x} is not valid here")
            }
            Self::UnknownBaudCode { code } => write!(f, "Set Baud: unknown rate code {code}"),
            Self::Unit(reason) => write!(f, "{reason}"),
            Self::Path(reason) => write!(f, "{reason}"),
        }
    }
}

impl core::error::Error for Error {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_the_command_and_the_numbers() {
        let err = Error::BadLength {
            code: CommandCode::SetGain,
            data_len: 3,
        };
        assert_eq!(err.to_string(), "Set Gain cannot carry 3 data bytes");
        let err = Error::BadChecksum {
            expected: 0x1A,
            got: 0x1B,
        };
        assert_eq!(
            err.to_string(),
            "bad checksum: computed 0x1a, received 0x1b"
        );
    }
}
