//! The commands of the PIC-SERVO SC, one small type per command.
//!
//! Each type implements [`CommandData`]: its code, and the encoder and decoder of its data
//! bytes. [`Command`] is the sum of them all and [`Request`] a command with its destination:
//! what one packet on the command pair carries. Where one code has several forms told apart by
//! the data length (Add Path Points and Start Path, Hard Reset and the configuration reset),
//! each form is its own type.

/// A command without data bytes: its unit type and a [`CommandData`] that writes nothing and
/// refuses any data (`Name`, sent with the code of its own name, or `Name = Code` for a form
/// that shares another command's code).
macro_rules! no_data_command {
    ($(#[$meta:meta])* $name:ident) => {
        no_data_command! { $(#[$meta])* $name = $name }
    };
    ($(#[$meta:meta])* $name:ident = $code:ident) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
        pub struct $name;

        impl $crate::codec::command::CommandData for $name {
            const CODE: $crate::codec::command::CommandCode =
                $crate::codec::command::CommandCode::$code;

            fn encode_data(&self, _data: &mut [u8]) -> Result<usize, $crate::codec::Error> {
                Ok(0)
            }

            fn decode_data(data: &[u8]) -> Result<Self, $crate::codec::Error> {
                if data.is_empty() {
                    Ok(Self)
                } else {
                    Err($crate::codec::Error::BadLength {
                        code: Self::CODE,
                        data_len: data.len(),
                    })
                }
            }
        }
    };
}

mod code;
mod hard_reset;
mod io_control;
mod load_trajectory;
mod path_points;
mod reset_position;
mod set_address;
mod set_baud;
mod set_gain;
mod set_homing;
mod simple;
mod status_select;
mod stop_motor;

pub use code::CommandCode;
pub use hard_reset::{ConfigurationReset, HardReset};
pub use io_control::IoControl;
pub use load_trajectory::LoadTrajectory;
pub use path_points::{AddPathPoints, StartPath};
pub use reset_position::ResetPosition;
pub use set_address::SetAddress;
pub use set_baud::SetBaud;
pub use set_gain::{Gains, SetGain};
pub use set_homing::SetHoming;
pub use simple::{ClearBits, NoOp, SaveAsHome, StartMotion};
pub use status_select::{DefineStatus, ReadStatus};
pub use stop_motor::StopMotor;

use super::bytes::Writer;
use super::frame::{self, CmdByte, MAX_DATA_LEN, Packet};
use super::{Address, Error, StatusItems};

/// One command's code and the encoding of its data bytes (the packet around them is the
/// same for every command and lives in [`Request`]).
pub trait CommandData: Sized {
    /// The command code this type is sent with.
    const CODE: CommandCode;

    /// Writes the data bytes to the front of `data` and returns how many there are (at most
    /// [`MAX_DATA_LEN`]), or [`Error::ShortBuffer`] if `data` is too small.
    fn encode_data(&self, data: &mut [u8]) -> Result<usize, Error>;

    /// Reads the command from exactly its data bytes.
    fn decode_data(data: &[u8]) -> Result<Self, Error>;
}

/// Encodes the single control byte of a one-byte command.
fn encode_control(control: u8, data: &mut [u8]) -> Result<usize, Error> {
    let mut writer = Writer::new(data);
    writer.u8(control);
    writer.finish()
}

/// Decodes the single control byte of a one-byte command.
fn decode_control(code: CommandCode, data: &[u8]) -> Result<u8, Error> {
    match *data {
        [control] => Ok(control),
        _ => Err(Error::BadLength {
            code,
            data_len: data.len(),
        }),
    }
}

/// Any command of the SC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Command {
    /// Code 0x0, see [`ResetPosition`].
    ResetPosition(ResetPosition),
    /// Code 0x1, see [`SetAddress`].
    SetAddress(SetAddress),
    /// Code 0x2, see [`DefineStatus`].
    DefineStatus(DefineStatus),
    /// Code 0x3, see [`ReadStatus`].
    ReadStatus(ReadStatus),
    /// Code 0x4, see [`LoadTrajectory`].
    LoadTrajectory(LoadTrajectory),
    /// Code 0x5, see [`StartMotion`].
    StartMotion(StartMotion),
    /// Code 0x6, see [`SetGain`].
    SetGain(SetGain),
    /// Code 0x7, see [`StopMotor`].
    StopMotor(StopMotor),
    /// Code 0x8, see [`IoControl`].
    IoControl(IoControl),
    /// Code 0x9, see [`SetHoming`].
    SetHoming(SetHoming),
    /// Code 0xA, see [`SetBaud`].
    SetBaud(SetBaud),
    /// Code 0xB, see [`ClearBits`].
    ClearBits(ClearBits),
    /// Code 0xC, see [`SaveAsHome`].
    SaveAsHome(SaveAsHome),
    /// Code 0xD with points, see [`AddPathPoints`].
    AddPathPoints(AddPathPoints),
    /// Code 0xD without data, see [`StartPath`].
    StartPath(StartPath),
    /// Code 0xE, see [`NoOp`].
    NoOp(NoOp),
    /// Code 0xF without data, see [`HardReset`].
    HardReset(HardReset),
    /// Code 0xF with a control byte, see [`ConfigurationReset`].
    ConfigurationReset(ConfigurationReset),
}

/// Implements `From<T> for Command` and dispatches a method over every variant.
macro_rules! command_variants {
    ($($variant:ident),+ $(,)?) => {
        $(
            impl From<$variant> for Command {
                fn from(command: $variant) -> Self {
                    Self::$variant(command)
                }
            }
        )+

        impl Command {
            /// The command code.
            pub const fn code(&self) -> CommandCode {
                match self {
                    $(Self::$variant(_) => <$variant as CommandData>::CODE,)+
                }
            }

            /// Writes the data bytes to the front of `data`; see [`CommandData::encode_data`].
            pub fn encode_data(&self, data: &mut [u8]) -> Result<usize, Error> {
                match self {
                    $(Self::$variant(command) => command.encode_data(data),)+
                }
            }
        }
    };
}

command_variants!(
    ResetPosition,
    SetAddress,
    DefineStatus,
    ReadStatus,
    LoadTrajectory,
    StartMotion,
    SetGain,
    StopMotor,
    IoControl,
    SetHoming,
    SetBaud,
    ClearBits,
    SaveAsHome,
    AddPathPoints,
    StartPath,
    NoOp,
    HardReset,
    ConfigurationReset,
);

impl Command {
    /// Reads the command announced by `code` from exactly its data bytes.
    pub fn decode_data(code: CommandCode, data: &[u8]) -> Result<Self, Error> {
        use CommandCode as C;
        Ok(match code {
            C::ResetPosition => ResetPosition::decode_data(data)?.into(),
            C::SetAddress => SetAddress::decode_data(data)?.into(),
            C::DefineStatus => DefineStatus::decode_data(data)?.into(),
            C::ReadStatus => ReadStatus::decode_data(data)?.into(),
            C::LoadTrajectory => LoadTrajectory::decode_data(data)?.into(),
            C::StartMotion => StartMotion::decode_data(data)?.into(),
            C::SetGain => SetGain::decode_data(data)?.into(),
            C::StopMotor => StopMotor::decode_data(data)?.into(),
            C::IoControl => IoControl::decode_data(data)?.into(),
            C::SetHoming => SetHoming::decode_data(data)?.into(),
            C::SetBaud => SetBaud::decode_data(data)?.into(),
            C::ClearBits => ClearBits::decode_data(data)?.into(),
            C::SaveAsHome => SaveAsHome::decode_data(data)?.into(),
            C::AddPathPoints if data.is_empty() => StartPath.into(),
            C::AddPathPoints => AddPathPoints::decode_data(data)?.into(),
            C::NoOp => NoOp::decode_data(data)?.into(),
            C::HardReset if data.is_empty() => HardReset.into(),
            C::HardReset => ConfigurationReset::decode_data(data)?.into(),
        })
    }

    /// The items of the status reply this command draws from a module whose defined items are
    /// `defined`, or `None` if the command is never answered.
    ///
    /// Define Status takes effect in its own reply; Read Status answers with its items once;
    /// Hard Reset, the configuration reset and Set Baud are never answered. This holds for a
    /// command sent to the module's own address, or to a group the module leads; other
    /// members of a group stay silent whatever the command.
    pub const fn reply_items(&self, defined: StatusItems) -> Option<StatusItems> {
        match self {
            Self::DefineStatus(command) => Some(command.items),
            Self::ReadStatus(command) => Some(command.items),
            Self::HardReset(_) | Self::ConfigurationReset(_) | Self::SetBaud(_) => None,
            _ => Some(defined),
        }
    }
}

/// A command with its destination: the content of one command packet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Request {
    /// The module, group, or universal address the packet is sent to.
    pub address: Address,
    /// The command.
    pub command: Command,
}

impl Request {
    /// `command` for `address`.
    pub fn new(address: Address, command: impl Into<Command>) -> Self {
        Self {
            address,
            command: command.into(),
        }
    }

    /// Writes the whole packet to the front of `buf` and returns its length, or
    /// [`Error::ShortBuffer`] if it does not fit. [`frame::MAX_PACKET_LEN`] always suffices.
    pub fn encode(&self, buf: &mut [u8]) -> Result<usize, Error> {
        let mut data = [0u8; MAX_DATA_LEN];
        let data_len = self.command.encode_data(&mut data)?;
        // `encode_data` already refused more than MAX_DATA_LEN bytes, so this cannot fail.
        let cmd = CmdByte::new(self.command.code(), data_len).ok_or(Error::ShortBuffer {
            needed: data_len,
            got: MAX_DATA_LEN,
        })?;
        let data = data.get(..data_len).unwrap_or(&[]);
        let sum =
            frame::checksum(&[self.address.get(), cmd.get()]).wrapping_add(frame::checksum(data));
        let mut writer = Writer::new(buf);
        writer.u8(frame::HEADER);
        writer.u8(self.address.get());
        writer.u8(cmd.get());
        writer.bytes(data);
        writer.u8(sum);
        writer.finish()
    }

    /// The length of the encoded packet.
    pub fn encoded_len(&self) -> usize {
        let mut data = [0u8; MAX_DATA_LEN];
        // A command's data always fits in MAX_DATA_LEN bytes.
        frame::OVERHEAD_LEN + self.command.encode_data(&mut data).unwrap_or(MAX_DATA_LEN)
    }

    /// Reads a request from `bytes`, which must hold exactly one packet.
    pub fn decode(bytes: &[u8]) -> Result<Self, Error> {
        let packet = Packet::new_checked(bytes)?;
        if bytes.len() != packet.total_len() {
            return Err(Error::TrailingBytes {
                expected: packet.total_len(),
                got: bytes.len(),
            });
        }
        Self::decode_packet(&packet)
    }

    /// Reads a request from a checked packet view, verifying its checksum first.
    pub fn decode_packet<T: AsRef<[u8]>>(packet: &Packet<T>) -> Result<Self, Error> {
        packet.verify_checksum()?;
        Ok(Self {
            address: packet.address(),
            command: Command::decode_data(packet.cmd().code(), packet.data())?,
        })
    }
}

/// Checks a command against a byte-for-byte test vector, in both directions.
#[cfg(test)]
pub(crate) mod vector {
    use super::*;

    /// Asserts that `command` to `address` encodes to `bytes` and that `bytes` decodes back.
    pub(crate) fn check(address: u8, command: impl Into<Command>, bytes: &[u8]) {
        let request = Request::new(Address::new(address), command);
        let mut buf = [0u8; frame::MAX_PACKET_LEN];
        let len = request
            .encode(&mut buf)
            .expect("fits in the largest packet");
        assert_eq!(&buf[..len], bytes, "encoding of {request:?}");
        assert_eq!(request.encoded_len(), len);
        assert_eq!(
            Request::decode(bytes),
            Ok(request),
            "decoding of {bytes:02X?}"
        );
    }

    /// Decodes one packet.
    pub(crate) fn decode(bytes: &[u8]) -> Result<Request, Error> {
        Request::decode(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn no_op(address: u8) -> Request {
        Request::new(Address::new(address), NoOp)
    }

    #[test]
    fn encode_refuses_a_short_buffer() {
        let mut buf = [0u8; 3];
        assert_eq!(
            no_op(1).encode(&mut buf),
            Err(Error::ShortBuffer { needed: 4, got: 3 })
        );
    }

    #[test]
    fn decode_refuses_trailing_bytes_and_bad_checksums() {
        assert_eq!(
            Request::decode(&[0xAA, 0x01, 0x0E, 0x0F, 0x00]),
            Err(Error::TrailingBytes {
                expected: 4,
                got: 5
            })
        );
        assert_eq!(
            Request::decode(&[0xAA, 0x01, 0x0E, 0x0E]),
            Err(Error::BadChecksum {
                expected: 0x0F,
                got: 0x0E
            })
        );
    }

    #[test]
    fn reply_items_follow_the_command() {
        let defined = StatusItems::POSITION;
        let read = Command::from(ReadStatus {
            items: StatusItems::DEVICE_ID,
        });
        assert_eq!(read.reply_items(defined), Some(StatusItems::DEVICE_ID));
        assert_eq!(Command::from(NoOp).reply_items(defined), Some(defined));
        assert_eq!(Command::from(HardReset).reply_items(defined), None);
        let baud = Command::from(SetBaud {
            rate: crate::codec::BaudRate::B115200,
        });
        assert_eq!(baud.reply_items(defined), None);
    }

    /// What the driver encodes, the emulator's packet view reads back.
    #[test]
    fn encoding_is_a_valid_view() {
        let mut buf = [0u8; frame::MAX_PACKET_LEN];
        let len = no_op(0x81).encode(&mut buf).expect("fits");
        let packet = Packet::new_checked(&buf[..len]).expect("complete");
        assert_eq!(packet.address(), Address::new(0x81));
        assert_eq!(packet.verify_checksum(), Ok(()));
    }
}
