//! Hard Reset (0xF): back to the power-up state, optionally writing the EEPROM first.
//!
//! Neither form is answered. A software reset restores from the EEPROM only the 3-phase or
//! antiphase output mode; the rest is reloaded at the next hardware reset.

use super::{CommandCode, CommandData};
use crate::codec::{EepromFlags, Error};

no_data_command! {
    /// The simple Hard Reset (CMD `0F`), normally sent to
    /// [`Address::UNIVERSAL`](crate::codec::Address::UNIVERSAL), which every SC obeys for this
    /// command whatever its group.
    HardReset
}

/// The configuration reset (CMD `1F`): save the configuration and these power-up options to
/// the EEPROM ([`EepromFlags::SAVE`]) or erase it, then reset. Sent to one module.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ConfigurationReset {
    /// What to save, and what to restore at power-up.
    pub flags: EepromFlags,
}

impl CommandData for ConfigurationReset {
    const CODE: CommandCode = CommandCode::HardReset;

    fn encode_data(&self, data: &mut [u8]) -> Result<usize, Error> {
        super::encode_control(self.flags.bits(), data)
    }

    fn decode_data(data: &[u8]) -> Result<Self, Error> {
        super::decode_control(Self::CODE, data).map(|control| Self {
            flags: EepromFlags::from_bits_truncate(control),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::command::vector::check;

    #[test]
    fn datasheet_simple_reset_of_all_modules() {
        check(0xFF, HardReset, &[0xAA, 0xFF, 0x0F, 0x0E]);
    }

    #[test]
    fn datasheet_save_for_step_and_direction_with_three_phase() {
        let command = ConfigurationReset {
            flags: EepromFlags::SAVE
                | EepromFlags::RESTORE_ADDRESSES
                | EepromFlags::AMP_ENABLE
                | EepromFlags::SERVO_ON
                | EepromFlags::STEP_DIRECTION
                | EepromFlags::THREE_PHASE,
        };
        check(0x01, command, &[0xAA, 0x01, 0x1F, 0x5F, 0x7F]);
    }

    #[test]
    fn datasheet_erase_configuration() {
        let command = ConfigurationReset {
            flags: EepromFlags::empty(),
        };
        check(0x01, command, &[0xAA, 0x01, 0x1F, 0x00, 0x20]);
    }
}
