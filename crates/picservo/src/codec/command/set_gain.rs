//! Set Gain (0x6): PID gains and operating limits.

use super::{CommandCode, CommandData};
use crate::codec::Error;
use crate::codec::bytes::{Reader, Writer};

/// Data bytes of the SC's Set Gain (CMD `F6`).
const SC_LEN: usize = 15;
/// Data bytes of the older PIC-SERVOs' Set Gain (CMD `E6`, no step multiplier).
const LEGACY_LEN: usize = 14;

/// The PID gains and limits common to every PIC-SERVO, in wire order: the firmware's own
/// type, so a decoded Set Gain goes to the emulated servo unchanged.
///
/// The datasheet's ranges (0–32767 for the 16-bit words, [`Gains::MAX_GAIN`]) are not checked:
/// the codec carries any value and leaves the check to the driver, so that an emulator sees
/// exactly what a chip would. The SR byte is the field `derivative_lookback_ticks`, after what
/// it does on the SC.
pub use nurse_controller::firmware::Gains;

/// Set Gain: the [`Gains`] and, in the SC's 15-byte form, the step multiplier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct SetGain {
    /// The gains and limits.
    pub gains: Gains,
    /// Step rate multiplier SM, 1–255, for Step & Direction mode. `None` is the 14-byte form of
    /// earlier PIC-SERVOs, which the SC accepts without touching SM (1 after reset).
    pub step_multiplier: Option<u8>,
}

impl SetGain {
    /// NURSE's boards: the project's gains ([`Gains::NURSE`]) in the SC's 15-byte form, step
    /// multiplier 1.
    pub const NURSE: Self = Self {
        gains: Gains::NURSE,
        step_multiplier: Some(1),
    };

    /// NURSE's boards while the patient leads (assist levels below 100): [`Gains::ASSIST`],
    /// the project's gains without the integral term.
    pub const ASSIST: Self = Self {
        gains: Gains::ASSIST,
        step_multiplier: Some(1),
    };
}

impl CommandData for SetGain {
    const CODE: CommandCode = CommandCode::SetGain;

    fn encode_data(&self, data: &mut [u8]) -> Result<usize, Error> {
        let gains = &self.gains;
        let mut writer = Writer::new(data);
        writer.u16(gains.kp);
        writer.u16(gains.kd);
        writer.u16(gains.ki);
        writer.u16(gains.integration_limit);
        writer.u8(gains.output_limit);
        writer.u8(gains.current_limit);
        writer.u16(gains.position_error_limit_counts);
        writer.u8(gains.derivative_lookback_ticks);
        writer.u8(gains.deadband);
        if let Some(step_multiplier) = self.step_multiplier {
            writer.u8(step_multiplier);
        }
        writer.finish()
    }

    fn decode_data(data: &[u8]) -> Result<Self, Error> {
        let bad_length = Error::BadLength {
            code: Self::CODE,
            data_len: data.len(),
        };
        if data.len() != SC_LEN && data.len() != LEGACY_LEN {
            return Err(bad_length);
        }
        let mut reader = Reader::new(data);
        let mut decode = || {
            let gains = Gains {
                kp: reader.u16()?,
                kd: reader.u16()?,
                ki: reader.u16()?,
                integration_limit: reader.u16()?,
                output_limit: reader.u8()?,
                current_limit: reader.u8()?,
                position_error_limit_counts: reader.u16()?,
                derivative_lookback_ticks: reader.u8()?,
                deadband: reader.u8()?,
            };
            let step_multiplier = reader.u8();
            Some(Self {
                gains,
                step_multiplier,
            })
        };
        decode().ok_or(bad_length)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::command::vector::check;

    #[test]
    fn datasheet_gains() {
        let command = SetGain {
            gains: Gains {
                kp: 100,
                kd: 1000,
                ki: 50,
                integration_limit: 200,
                output_limit: 255,
                current_limit: 53,
                position_error_limit_counts: 4000,
                derivative_lookback_ticks: 1,
                deadband: 0,
            },
            step_multiplier: Some(5),
        };
        check(
            0x01,
            command,
            &[
                0xAA, 0x01, 0xF6, 0x64, 0x00, 0xE8, 0x03, 0x32, 0x00, 0xC8, 0x00, 0xFF, 0x35, 0xA0,
                0x0F, 0x01, 0x00, 0x05, 0x29,
            ],
        );
    }

    /// Computed from the rules: Kerr's Linux example gains, SM = 1.
    #[test]
    fn kerr_linux_example_gains() {
        let command = SetGain {
            gains: Gains {
                kp: 100,
                kd: 1000,
                output_limit: 255,
                position_error_limit_counts: 4000,
                derivative_lookback_ticks: 1,
                ..Gains::default()
            },
            step_multiplier: Some(1),
        };
        check(
            0x01,
            command,
            &[
                0xAA, 0x01, 0xF6, 0x64, 0x00, 0xE8, 0x03, 0x00, 0x00, 0x00, 0x00, 0xFF, 0x00, 0xA0,
                0x0F, 0x01, 0x00, 0x01, 0xF6,
            ],
        );
    }

    /// The 14-byte form of earlier PIC-SERVOs (CMD `E6`) decodes without a step multiplier.
    #[test]
    fn legacy_form() {
        let command = SetGain {
            gains: Gains {
                kp: 100,
                kd: 1000,
                output_limit: 255,
                position_error_limit_counts: 4000,
                derivative_lookback_ticks: 1,
                ..Gains::default()
            },
            step_multiplier: None,
        };
        check(
            0x01,
            command,
            &[
                0xAA, 0x01, 0xE6, 0x64, 0x00, 0xE8, 0x03, 0x00, 0x00, 0x00, 0x00, 0xFF, 0x00, 0xA0,
                0x0F, 0x01, 0x00, 0xE5,
            ],
        );
    }

    #[test]
    fn other_lengths_are_refused() {
        assert_eq!(
            SetGain::decode_data(&[0; 13]),
            Err(Error::BadLength {
                code: CommandCode::SetGain,
                data_len: 13
            })
        );
    }
}
