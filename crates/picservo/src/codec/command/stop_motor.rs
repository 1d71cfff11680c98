//! Stop Motor (0x7): stop in one of four ways, and enable or disable the amplifier.

use super::{CommandCode, CommandData};
use crate::codec::bytes::Writer;
use crate::codec::{Counts, Error, StopFlags};
use nurse_controller::firmware::StopCommand;

/// Control bit 4: Stop Here, with a 4-byte position (CMD `57` instead of `17`).
const STOP_HERE: u8 = 0x10;

/// Stop Motor: `[ctrl]` (CMD `17`) or `[ctrl | 0x10][position i32]` (CMD `57`).
///
/// Set at most one of the stop bits; with none, the command only enables or disables the
/// amplifier. Remember [`StopFlags::AMP_ENABLE`]: a Stop without it drops the amplifier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct StopMotor {
    /// Amplifier and stop-mode bits.
    pub flags: StopFlags,
    /// Stop Here: servo to this position at once, unprofiled. A jump larger than the position
    /// error limit trips POS_ERROR.
    pub here: Option<Counts>,
}

impl StopMotor {
    /// A stop with these flags and no Stop Here position.
    pub const fn new(flags: StopFlags) -> Self {
        Self { flags, here: None }
    }

    /// Stop Here at `position`, amplifier enabled (control byte `0x11`).
    pub const fn here(position: Counts) -> Self {
        Self {
            flags: StopFlags::AMP_ENABLE,
            here: Some(position),
        }
    }

    /// The control byte.
    pub fn control(&self) -> u8 {
        match self.here {
            Some(_) => self.flags.bits() | STOP_HERE,
            None => self.flags.bits(),
        }
    }
}

/// What the servo firmware runs for this command, read by the firmware's own decoder (which
/// also decides what several stop bits at once mean).
impl From<StopMotor> for StopCommand {
    fn from(command: StopMotor) -> Self {
        Self::from_flags(command.flags, command.here.map(Counts::get))
    }
}

impl CommandData for StopMotor {
    const CODE: CommandCode = CommandCode::StopMotor;

    fn encode_data(&self, data: &mut [u8]) -> Result<usize, Error> {
        let mut writer = Writer::new(data);
        writer.u8(self.control());
        if let Some(position) = self.here {
            writer.i32(position.get());
        }
        writer.finish()
    }

    /// Bits 5–7 are dropped, as the SC ignores them.
    fn decode_data(data: &[u8]) -> Result<Self, Error> {
        let bad_control = |control| Error::BadControl {
            code: Self::CODE,
            control,
        };
        match *data {
            [control] if control & STOP_HERE != 0 => Err(bad_control(control)),
            [control] => Ok(Self::new(StopFlags::from_bits_truncate(control))),
            [control, b0, b1, b2, b3] if control & STOP_HERE != 0 => Ok(Self {
                flags: StopFlags::from_bits_truncate(control),
                here: Some(Counts::new(i32::from_le_bytes([b0, b1, b2, b3]))),
            }),
            [control, ..] if data.len() == 5 => Err(bad_control(control)),
            _ => Err(Error::BadLength {
                code: Self::CODE,
                data_len: data.len(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::command::vector::check;
    use nurse_controller::firmware::StopMode;

    #[test]
    fn datasheet_motor_off_amplifier_disabled() {
        check(
            0x01,
            StopMotor::new(StopFlags::MOTOR_OFF),
            &[0xAA, 0x01, 0x17, 0x02, 0x1A],
        );
    }

    #[test]
    fn datasheet_smooth_stop() {
        check(
            0x01,
            StopMotor::new(StopFlags::AMP_ENABLE | StopFlags::SMOOTH),
            &[0xAA, 0x01, 0x17, 0x09, 0x21],
        );
    }

    #[test]
    fn datasheet_stop_here_at_100() {
        check(
            0x01,
            StopMotor::here(Counts::new(100)),
            &[0xAA, 0x01, 0x57, 0x11, 0x64, 0x00, 0x00, 0x00, 0xCD],
        );
    }

    /// Computed from the rules: the abrupt stop that switches the servo on.
    #[test]
    fn amplifier_and_abrupt_stop() {
        check(
            0x01,
            StopMotor::new(StopFlags::AMP_ENABLE | StopFlags::ABRUPT),
            &[0xAA, 0x01, 0x17, 0x05, 0x1D],
        );
    }

    #[test]
    fn stop_here_bit_must_match_the_length() {
        let code = CommandCode::StopMotor;
        assert_eq!(
            StopMotor::decode_data(&[0x11]),
            Err(Error::BadControl {
                code,
                control: 0x11
            })
        );
        assert_eq!(
            StopMotor::decode_data(&[0x01, 0, 0, 0, 0]),
            Err(Error::BadControl {
                code,
                control: 0x01
            })
        );
        assert_eq!(
            StopMotor::decode_data(&[0x11, 0]),
            Err(Error::BadLength { code, data_len: 2 })
        );
    }

    #[test]
    fn maps_onto_the_firmware_command() {
        assert_eq!(
            StopCommand::from(StopMotor::here(Counts::new(100))),
            StopCommand {
                amplifier_enable: true,
                mode: StopMode::Here {
                    position_counts: 100
                }
            }
        );
        assert_eq!(
            StopCommand::from(StopMotor::new(StopFlags::MOTOR_OFF)),
            StopCommand {
                amplifier_enable: false,
                mode: StopMode::MotorOff
            }
        );
    }

    /// The old CMC's "advanced features" bit 5 is ignored by the SC, so by the decoder.
    #[test]
    fn ignores_bits_5_to_7() {
        assert_eq!(
            StopMotor::decode_data(&[0x25]),
            Ok(StopMotor::new(StopFlags::AMP_ENABLE | StopFlags::ABRUPT))
        );
    }
}
