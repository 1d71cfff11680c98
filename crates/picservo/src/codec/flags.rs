//! The control bytes that only the wire and the board read, as `bitflags` sets: I/O Control,
//! Set Homing and the configuration reset.
//!
//! The flag sets the servo firmware interprets (Load Trajectory, Stop Motor, the status bytes)
//! are the firmware's, [`nurse_controller::firmware`], and the codec carries those. Each set
//! names only the bits the datasheet gives a meaning; `from_bits_truncate` drops the others,
//! which is what the SC does with bits it calls unused.

use bitflags::bitflags;

bitflags! {
    /// I/O Control control byte (the SC meaning, which differs from v.4/v.5 chips).
    ///
    /// Every I/O Control command rewrites all of these options. Bits 0 and 1 are unused.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
    pub struct IoFlags: u8 {
        /// Limit-switch protection that turns the motor off.
        const LIMIT_MOTOR_OFF = 0x04;
        /// Limit-switch protection that stops abruptly.
        const LIMIT_ABRUPT = 0x08;
        /// 3-phase commutation output.
        const THREE_PHASE = 0x10;
        /// Antiphase PWM output.
        const ANTIPHASE = 0x20;
        /// Fast path: path points at 60/120 Hz instead of 30/60 Hz.
        const FAST_PATH = 0x40;
        /// Step & Direction input.
        const STEP_DIRECTION = 0x80;
    }
}

bitflags! {
    /// Set Homing control byte: capture conditions and what to do once home is captured.
    ///
    /// The empty set cancels homing in progress.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
    pub struct HomingFlags: u8 {
        /// Capture on a change of LIMIT1.
        const ON_LIMIT1 = 0x01;
        /// Capture on a change of LIMIT2.
        const ON_LIMIT2 = 0x02;
        /// Turn the motor off on capture.
        const MOTOR_OFF = 0x04;
        /// Capture on a change of the encoder index.
        const ON_INDEX = 0x08;
        /// Stop abruptly on capture.
        const STOP_ABRUPT = 0x10;
        /// Stop smoothly on capture.
        const STOP_SMOOTH = 0x20;
        /// Capture when a position error occurs.
        const ON_POSITION_ERROR = 0x40;
        /// Capture when current limiting occurs.
        const ON_CURRENT_LIMIT = 0x80;
    }
}

bitflags! {
    /// Configuration-reset control byte: what the EEPROM restores at the next power-up.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
    pub struct EepromFlags: u8 {
        /// Save the configuration (set) or erase it (clear).
        const SAVE = 0x01;
        /// Restore the individual and group addresses.
        const RESTORE_ADDRESSES = 0x02;
        /// Enable the amplifier.
        const AMP_ENABLE = 0x04;
        /// Enable the PID servo.
        const SERVO_ON = 0x08;
        /// Step & Direction input.
        const STEP_DIRECTION = 0x10;
        /// The selected limit-switch protection.
        const LIMIT_PROTECTION = 0x20;
        /// 3-phase commutation.
        const THREE_PHASE = 0x40;
        /// Antiphase PWM.
        const ANTIPHASE = 0x80;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{StopFlags, TrajectoryFlags};

    #[test]
    fn truncation_drops_unnamed_bits() {
        assert_eq!(IoFlags::from_bits_truncate(0xFF).bits(), 0xFC);
        assert_eq!(IoFlags::from_bits(0x01), None);
        assert_eq!(StopFlags::from_bits_truncate(0x31), StopFlags::AMP_ENABLE);
        assert_eq!(TrajectoryFlags::from_bits_truncate(0x97).bits(), 0x90);
    }

    #[test]
    fn set_operations() {
        let mut flags = StopFlags::AMP_ENABLE | StopFlags::SMOOTH;
        assert_eq!(flags.bits(), 0x09);
        assert!(flags.contains(StopFlags::SMOOTH));
        assert!(!flags.contains(StopFlags::SMOOTH | StopFlags::ABRUPT));
        flags.set(StopFlags::SMOOTH, false);
        assert_eq!(flags, StopFlags::AMP_ENABLE);
        assert_eq!((flags - StopFlags::AMP_ENABLE), StopFlags::empty());
    }

    #[test]
    fn debug_lists_names() {
        let flags = TrajectoryFlags::SERVO_ON | TrajectoryFlags::START_NOW;
        assert_eq!(
            format!("{flags:?}"),
            "TrajectoryFlags(SERVO_ON | START_NOW)"
        );
        assert_eq!(format!("{:?}", HomingFlags::empty()), "HomingFlags(0x0)");
    }
}
