//! The commands without data: Start Motion, Clear Bits, Save as Home and No Op.
//!
//! Start Motion and Save as Home are usually sent to a group address, so that several axes
//! start (or latch their home position) in the same servo tick.

no_data_command! {
    /// Start Motion (0x05): run the trajectory loaded without `START_NOW`.
    StartMotion
}

no_data_command! {
    /// Clear Bits (0x0B): clear the latched OVERCURRENT, POS_ERROR, POS_WRAP and
    /// SERVO_OVERRUN bits.
    ClearBits
}

no_data_command! {
    /// Save as Home (0x0C): copy the current position into the home register.
    SaveAsHome
}

no_data_command! {
    /// No Op (0x0E): reply with the defined status and do nothing else; the way to poll.
    NoOp
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::Error;
    use crate::codec::command::vector::check;
    use crate::codec::command::{CommandCode, CommandData};

    #[test]
    fn datasheet_start_motion() {
        check(0x01, StartMotion, &[0xAA, 0x01, 0x05, 0x06]);
    }

    #[test]
    fn datasheet_clear_bits() {
        check(0x01, ClearBits, &[0xAA, 0x01, 0x0B, 0x0C]);
    }

    #[test]
    fn datasheet_save_as_home_to_a_group() {
        check(0x81, SaveAsHome, &[0xAA, 0x81, 0x0C, 0x8D]);
    }

    #[test]
    fn datasheet_no_op() {
        check(0x01, NoOp, &[0xAA, 0x01, 0x0E, 0x0F]);
    }

    #[test]
    fn data_is_refused() {
        assert_eq!(
            NoOp::decode_data(&[0]),
            Err(Error::BadLength {
                code: CommandCode::NoOp,
                data_len: 1
            })
        );
    }
}
