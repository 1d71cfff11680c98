//! The status byte and the auxiliary status byte, defined once for the servo that sets their
//! bits and the codec that carries them.
//!
//! The servo sets the bits it owns ([`Servo::status_flags`], [`Servo::aux_status`]): `MOVE_DONE`,
//! `OVERCURRENT`, `POS_ERROR`, `SERVO_ON`, `ACCEL`, `SLEW` and `PATH_MODE`. The others come
//! from pins or from the communications layer (`CKSUM_ERROR`, `POWER_ON`, `LIMIT1/2`,
//! `HOME_IN_PROGRESS`, `INDEX`, `POS_WRAP`, `SERVO_OVERRUN`) and are the board's to add.
//!
//! [`Servo::status_flags`]: super::Servo::status_flags
//! [`Servo::aux_status`]: super::Servo::aux_status

use bitflags::bitflags;

bitflags! {
    /// The status byte, sent first in every reply.
    ///
    /// OVERCURRENT and POS_ERROR latch until Clear Bits. After power-up MOVE_DONE and
    /// POS_ERROR are set.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
    pub struct StatusFlags: u8 {
        /// Clear during a trapezoidal move or a velocity ramp (or a smooth stop); set
        /// otherwise, including while the servo is off.
        const MOVE_DONE = 0x01;
        /// The last command received had a bad checksum, and was not executed.
        const CKSUM_ERROR = 0x02;
        /// Current limiting occurred (latched).
        const OVERCURRENT = 0x04;
        /// The VOLT_SENSE pin is between 0.9 V and 4.5 V.
        const POWER_ON = 0x08;
        /// The position error exceeded its limit (latched); also set while the servo is off.
        const POS_ERROR = 0x10;
        /// Level of the LIMIT1 input.
        const LIMIT1 = 0x20;
        /// Level of the LIMIT2 input.
        const LIMIT2 = 0x40;
        /// Homing is armed and has not captured yet.
        const HOME_IN_PROGRESS = 0x80;
    }
}

bitflags! {
    /// The auxiliary status byte, an optional item. Bit 7 is unused.
    ///
    /// The SC gives ACCEL and SLEW new meanings; older chips' `ACCEL_DONE`/`SLEW_DONE` names
    /// do not apply.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
    pub struct AuxStatus: u8 {
        /// Level of the encoder index input.
        const INDEX = 0x01;
        /// The 32-bit position counter wrapped (latched).
        const POS_WRAP = 0x02;
        /// The position servo is enabled.
        const SERVO_ON = 0x04;
        /// Set while accelerating, cleared while decelerating, unchanged otherwise.
        const ACCEL = 0x08;
        /// At constant velocity, or standing still under the servo.
        const SLEW = 0x10;
        /// A servo cycle took longer than 0.51 ms (latched).
        const SERVO_OVERRUN = 0x20;
        /// A path motion is running.
        const PATH_MODE = 0x40;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_land_where_the_datasheet_puts_them() {
        let firmware_status =
            StatusFlags::MOVE_DONE | StatusFlags::OVERCURRENT | StatusFlags::POS_ERROR;
        assert_eq!(firmware_status.bits(), 0x15);
        let firmware_aux =
            AuxStatus::SERVO_ON | AuxStatus::ACCEL | AuxStatus::SLEW | AuxStatus::PATH_MODE;
        assert_eq!(firmware_aux.bits(), 0x5C);
        assert_eq!(StatusFlags::all().bits(), 0xFF);
        assert_eq!(AuxStatus::from_bits_truncate(0xFF).bits(), 0x7F);
    }
}
