//! The motion commands the servo understands, decoded from their control bytes but free of
//! framing: Load Trajectory and Stop Motor.
//!
//! The control bytes' bits are defined here once, as [`TrajectoryFlags`] and [`StopFlags`]:
//! the wire codec (one layer up) carries them in its packets, and the servo reads them through
//! [`TrajectoryMode::from_flags`] and [`StopCommand::from_flags`].

use bitflags::bitflags;

use super::units::{AccelerationWord, VelocityWord};

bitflags! {
    /// Mode bits 4–7 of the Load Trajectory control byte (datasheet §5.2).
    ///
    /// Bits 0–3 say which fields follow and are the codec's to derive from the fields it
    /// sends, so that they can never disagree with the data; `from_bits_truncate` drops them.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
    pub struct TrajectoryFlags: u8 {
        /// Run the PID position servo; clear for raw PWM mode.
        const SERVO_ON = 0x10;
        /// Velocity profile; clear for a trapezoidal profile (ignored in PWM mode).
        const VELOCITY_MODE = 0x20;
        /// Reverse direction in velocity or PWM mode; position relative to the current
        /// *command* position in trapezoidal mode. Also spelled [`Self::REVERSE`] and
        /// [`Self::RELATIVE`].
        const REVERSE_OR_RELATIVE = 0x40;
        /// Start at once instead of waiting for Start Motion.
        const START_NOW = 0x80;
    }
}

impl TrajectoryFlags {
    /// Bit 6 as read in velocity and PWM modes.
    pub const REVERSE: Self = Self::REVERSE_OR_RELATIVE;
    /// Bit 6 as read in trapezoidal mode.
    pub const RELATIVE: Self = Self::REVERSE_OR_RELATIVE;
}

bitflags! {
    /// Stop Motor control byte, bits 0–3 (datasheet §5.2).
    ///
    /// Bit 4 (Stop Here) is not a flag here: it says that a position follows, which is the
    /// codec's business, and the servo learns of it from that position
    /// ([`StopCommand::from_flags`]). Bits 5–7 are ignored by the SC (the older CMC read bit 5
    /// as "advanced features"), so `from_bits_truncate` drops them.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
    pub struct StopFlags: u8 {
        /// Enable the amplifier. Applied on every Stop: leaving it clear disables the amplifier.
        const AMP_ENABLE = 0x01;
        /// Disable the servo and set the PWM output to 0.
        const MOTOR_OFF = 0x02;
        /// Servo to the current command position at once.
        const ABRUPT = 0x04;
        /// Decelerate to rest at the programmed acceleration.
        const SMOOTH = 0x08;
    }
}

/// Which layer a Load Trajectory drives: what [`TrajectoryFlags`] bits 4, 5 and 6 mean
/// together.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TrajectoryMode {
    /// Servo off, raw PWM output (bit 4 clear); `reverse` is bit 6.
    Pwm {
        /// Drive in reverse.
        reverse: bool,
    },
    /// Servo on, velocity profile (bits 4 and 5 set); `reverse` is bit 6.
    Velocity {
        /// Run toward negative positions.
        reverse: bool,
    },
    /// Servo on, trapezoidal profile (bit 4 set, bit 5 clear); `relative` is bit 6.
    Trapezoidal {
        /// The position is relative to the command position at start.
        relative: bool,
    },
}

impl TrajectoryMode {
    /// The mode of bits 4–6; [`TrajectoryFlags::START_NOW`] is not part of it.
    pub const fn from_flags(flags: TrajectoryFlags) -> Self {
        let bit6 = flags.contains(TrajectoryFlags::REVERSE_OR_RELATIVE);
        if !flags.contains(TrajectoryFlags::SERVO_ON) {
            Self::Pwm { reverse: bit6 }
        } else if flags.contains(TrajectoryFlags::VELOCITY_MODE) {
            Self::Velocity { reverse: bit6 }
        } else {
            Self::Trapezoidal { relative: bit6 }
        }
    }

    /// The flags that select this mode (never [`TrajectoryFlags::START_NOW`]).
    pub const fn flags(self) -> TrajectoryFlags {
        let (mode, bit6) = match self {
            Self::Pwm { reverse } => (TrajectoryFlags::empty(), reverse),
            Self::Velocity { reverse } => (
                TrajectoryFlags::SERVO_ON.union(TrajectoryFlags::VELOCITY_MODE),
                reverse,
            ),
            Self::Trapezoidal { relative } => (TrajectoryFlags::SERVO_ON, relative),
        };
        if bit6 {
            mode.union(TrajectoryFlags::REVERSE_OR_RELATIVE)
        } else {
            mode
        }
    }
}

/// One Load Trajectory: the fields that were sent (`None` = keep the stored value) and the
/// mode. It waits in the servo's single buffer until Start Motion unless `start_now` is set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TrajectoryCommand {
    /// The layer to drive and its direction or relative bit.
    pub mode: TrajectoryMode,
    /// Goal position (absolute, or relative in trapezoidal relative mode), counts.
    pub position_counts: Option<i32>,
    /// Maximum (trapezoidal) or goal (velocity mode) velocity.
    pub velocity: Option<VelocityWord>,
    /// Acceleration.
    pub acceleration: Option<AccelerationWord>,
    /// PWM magnitude for PWM mode.
    pub pwm: Option<u8>,
    /// Control bit 7: start at once instead of waiting for Start Motion.
    pub start_now: bool,
}

impl TrajectoryCommand {
    /// A command in `mode` that sends no fields and waits for Start Motion.
    pub const fn new(mode: TrajectoryMode) -> Self {
        Self {
            mode,
            position_counts: None,
            velocity: None,
            acceleration: None,
            pwm: None,
            start_now: false,
        }
    }

    /// An absolute trapezoidal move to `goal_counts` with all three parameters, starting now
    /// (control byte 0x97, the datasheet's usual move).
    pub const fn move_to(
        goal_counts: i32,
        velocity: VelocityWord,
        acceleration: AccelerationWord,
    ) -> Self {
        Self {
            mode: TrajectoryMode::Trapezoidal { relative: false },
            position_counts: Some(goal_counts),
            velocity: Some(velocity),
            acceleration: Some(acceleration),
            pwm: None,
            start_now: true,
        }
    }

    /// The mode and start bit of `flags`; the fields are given separately because the packet
    /// layout (which fields follow) is the codec's business.
    pub const fn from_flags(flags: TrajectoryFlags) -> Self {
        Self {
            start_now: flags.contains(TrajectoryFlags::START_NOW),
            ..Self::new(TrajectoryMode::from_flags(flags))
        }
    }
}

/// How Stop Motor stops.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StopMode {
    /// No stop bit: only the amplifier enable changes.
    AmplifierOnly,
    /// Servo off, PWM 0 (bit 1).
    MotorOff,
    /// Servo to the current command position at once (bit 2).
    Abrupt,
    /// Decelerate to rest at the programmed acceleration (bit 3).
    Smooth,
    /// Jump, unprofiled, to this command position and hold it (bit 4, CMD 0x57).
    Here {
        /// The new command position, counts.
        position_counts: i32,
    },
}

/// A Stop Motor command.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StopCommand {
    /// Bit 0: the amplifier enable state to apply (applied on every Stop Motor).
    pub amplifier_enable: bool,
    /// The stop to perform.
    pub mode: StopMode,
}

impl StopCommand {
    /// The stop that `flags` ask for, with the position of the Stop Here form if one came.
    ///
    /// Choice: the datasheet says to set at most one stop bit. If several are set, the most
    /// protective wins: motor off, then abrupt, then smooth, then Stop Here (a position with
    /// no stop bit).
    pub const fn from_flags(flags: StopFlags, here_position_counts: Option<i32>) -> Self {
        let mode = if flags.contains(StopFlags::MOTOR_OFF) {
            StopMode::MotorOff
        } else if flags.contains(StopFlags::ABRUPT) {
            StopMode::Abrupt
        } else if flags.contains(StopFlags::SMOOTH) {
            StopMode::Smooth
        } else if let Some(position_counts) = here_position_counts {
            StopMode::Here { position_counts }
        } else {
            StopMode::AmplifierOnly
        };
        Self {
            amplifier_enable: flags.contains(StopFlags::AMP_ENABLE),
            mode,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Control bytes from the datasheet's examples; bits 0–3 (the fields) are dropped.
    fn trajectory(control: u8) -> TrajectoryCommand {
        TrajectoryCommand::from_flags(TrajectoryFlags::from_bits_truncate(control))
    }

    fn stop(control: u8, here: Option<i32>) -> StopCommand {
        StopCommand::from_flags(StopFlags::from_bits_truncate(control), here)
    }

    #[test]
    fn trajectory_control_bytes_from_the_datasheet() {
        // 0x97: position + velocity + acceleration, servo, trapezoidal absolute, start now.
        let cmd = trajectory(0x97);
        assert_eq!(cmd.mode, TrajectoryMode::Trapezoidal { relative: false });
        assert!(cmd.start_now);
        // 0xF2: velocity mode, reverse, start now.
        let cmd = trajectory(0xF2);
        assert_eq!(cmd.mode, TrajectoryMode::Velocity { reverse: true });
        // 0x8E: PWM mode forward, start now.
        assert_eq!(
            trajectory(0x8E).mode,
            TrajectoryMode::Pwm { reverse: false }
        );
        assert!(!trajectory(0x17).start_now);
        for mode in [
            TrajectoryMode::Pwm { reverse: true },
            TrajectoryMode::Velocity { reverse: false },
            TrajectoryMode::Trapezoidal { relative: true },
        ] {
            assert_eq!(TrajectoryMode::from_flags(mode.flags()), mode);
            assert!(!mode.flags().contains(TrajectoryFlags::START_NOW));
        }
        assert_eq!(
            TrajectoryMode::Velocity { reverse: true }.flags().bits(),
            0x70
        );
    }

    #[test]
    fn stop_control_bytes_from_the_datasheet() {
        assert_eq!(
            stop(0x02, None),
            StopCommand {
                amplifier_enable: false,
                mode: StopMode::MotorOff
            }
        );
        assert_eq!(stop(0x09, None).mode, StopMode::Smooth);
        assert_eq!(
            stop(0x11, Some(100)),
            StopCommand {
                amplifier_enable: true,
                mode: StopMode::Here {
                    position_counts: 100
                }
            }
        );
        assert_eq!(stop(0x01, None).mode, StopMode::AmplifierOnly);
        // Several stop bits: the most protective wins, also over a Stop Here position.
        assert_eq!(stop(0x0D, None).mode, StopMode::Abrupt);
        assert_eq!(stop(0x0B, Some(100)).mode, StopMode::MotorOff);
        // Bits 5-7 are dropped.
        assert_eq!(StopFlags::from_bits_truncate(0xE5).bits(), 0x05);
    }
}
