//! Load Trajectory (0x4): position, velocity, acceleration and PWM, and the profile mode.

use bitflags::bitflags;

use super::{CommandCode, CommandData};
use crate::codec::bytes::{Reader, Writer};
use crate::codec::{
    Acceleration, AccelerationWord, Counts, Error, Pwm, TrajectoryFlags, UnitError, Velocity,
    VelocityWord,
};
use nurse_controller::firmware::TrajectoryCommand;

bitflags! {
    /// Control bits 0–3: which fields follow the control byte. The wire's own business, so
    /// defined here rather than with the mode bits in [`TrajectoryFlags`].
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    struct Fields: u8 {
        /// A 4-byte position follows.
        const POSITION = 0x01;
        /// A 4-byte velocity follows.
        const VELOCITY = 0x02;
        /// A 4-byte acceleration follows.
        const ACCELERATION = 0x04;
        /// A 1-byte PWM follows.
        const PWM = 0x08;
    }
}

impl Fields {
    /// The number of data bytes, control byte included, that these fields take.
    const fn data_len(self) -> usize {
        let mut len = 1;
        if self.contains(Self::POSITION) {
            len += 4;
        }
        if self.contains(Self::VELOCITY) {
            len += 4;
        }
        if self.contains(Self::ACCELERATION) {
            len += 4;
        }
        if self.contains(Self::PWM) {
            len += 1;
        }
        len
    }
}

/// Load Trajectory: `[ctrl][position i32]?[velocity u32]?[acceleration u32]?[pwm u8]?`.
///
/// Each field is sent only if present, always in this order; the control byte's bits 0–3 are
/// derived from which fields are present, so they cannot disagree with the data. Fields left
/// out keep their previous value on the chip. Without [`TrajectoryFlags::START_NOW`] the data
/// waits in a buffer for Start Motion, and a second Load Trajectory overwrites it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct LoadTrajectory {
    /// Servo, profile, direction and start bits.
    pub flags: TrajectoryFlags,
    /// Goal position (trapezoidal mode), absolute or relative per the mode.
    pub position: Option<Counts>,
    /// Maximum (trapezoidal) or goal (velocity mode) speed.
    pub velocity: Option<Velocity>,
    /// Acceleration, also used for deceleration.
    pub acceleration: Option<Acceleration>,
    /// PWM magnitude, used in PWM mode (servo off).
    pub pwm: Option<Pwm>,
}

impl LoadTrajectory {
    /// A trapezoidal move to `position` (absolute), cruising at up to `velocity_counts_per_s`
    /// and accelerating at `acceleration_counts_per_s2`, servo on, buffered until Start Motion
    /// (add [`TrajectoryFlags::START_NOW`] to `flags` to start it on arrival).
    ///
    /// # Errors
    /// A speed or acceleration that does not fit its word.
    pub fn trapezoidal(
        position: i32,
        velocity_counts_per_s: f64,
        acceleration_counts_per_s2: f64,
    ) -> Result<Self, UnitError> {
        Ok(Self {
            flags: TrajectoryFlags::SERVO_ON,
            position: Some(Counts::new(position)),
            velocity: Some(VelocityWord::from_counts_per_s(velocity_counts_per_s)?.into()),
            acceleration: Some(
                AccelerationWord::from_counts_per_s2(acceleration_counts_per_s2)?.into(),
            ),
            pwm: None,
        })
    }

    /// The fields present.
    fn fields(&self) -> Fields {
        let mut fields = Fields::empty();
        fields.set(Fields::POSITION, self.position.is_some());
        fields.set(Fields::VELOCITY, self.velocity.is_some());
        fields.set(Fields::ACCELERATION, self.acceleration.is_some());
        fields.set(Fields::PWM, self.pwm.is_some());
        fields
    }

    /// The control byte: the mode bits with the field bits of the present fields.
    pub fn control(&self) -> u8 {
        self.flags.bits() | self.fields().bits()
    }
}

/// What the servo firmware runs for this command: the mode and start bits read by the
/// firmware's own decoder, the fields as sent (wire words saturated to the documented range by
/// [`Velocity::word`] and [`Acceleration::word`]).
impl From<LoadTrajectory> for TrajectoryCommand {
    fn from(command: LoadTrajectory) -> Self {
        Self {
            position_counts: command.position.map(Counts::get),
            velocity: command.velocity.map(Velocity::word),
            acceleration: command.acceleration.map(Acceleration::word),
            pwm: command.pwm.map(Pwm::get),
            ..Self::from_flags(command.flags)
        }
    }
}

impl CommandData for LoadTrajectory {
    const CODE: CommandCode = CommandCode::LoadTrajectory;

    fn encode_data(&self, data: &mut [u8]) -> Result<usize, Error> {
        let mut writer = Writer::new(data);
        writer.u8(self.control());
        if let Some(position) = self.position {
            writer.i32(position.get());
        }
        if let Some(velocity) = self.velocity {
            writer.u32(velocity.raw());
        }
        if let Some(acceleration) = self.acceleration {
            writer.u32(acceleration.raw());
        }
        if let Some(pwm) = self.pwm {
            writer.u8(pwm.get());
        }
        writer.finish()
    }

    fn decode_data(data: &[u8]) -> Result<Self, Error> {
        let bad_length = Error::BadLength {
            code: Self::CODE,
            data_len: data.len(),
        };
        let mut reader = Reader::new(data);
        let control = reader.u8().ok_or(bad_length)?;
        let fields = Fields::from_bits_truncate(control);
        if data.len() != fields.data_len() {
            return Err(bad_length);
        }
        // The length matches the control byte, so every read below succeeds; `ok_or` keeps the
        // decoder free of panics all the same.
        let present = |field| fields.contains(field);
        let position = match present(Fields::POSITION) {
            true => Some(Counts::new(reader.i32().ok_or(bad_length)?)),
            false => None,
        };
        let velocity = match present(Fields::VELOCITY) {
            true => Some(Velocity::from_raw(reader.u32().ok_or(bad_length)?)),
            false => None,
        };
        let acceleration = match present(Fields::ACCELERATION) {
            true => Some(Acceleration::from_raw(reader.u32().ok_or(bad_length)?)),
            false => None,
        };
        let pwm = match present(Fields::PWM) {
            true => Some(Pwm::new(reader.u8().ok_or(bad_length)?)),
            false => None,
        };
        Ok(Self {
            flags: TrajectoryFlags::from_bits_truncate(control),
            position,
            velocity,
            acceleration,
            pwm,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::command::vector::{check, decode};

    #[test]
    fn datasheet_trapezoidal_move_to_minus_1024() {
        let command = LoadTrajectory {
            flags: TrajectoryFlags::SERVO_ON | TrajectoryFlags::START_NOW,
            position: Some(Counts::new(-1024)),
            velocity: Some(Velocity::from_raw(100_000)),
            acceleration: Some(Acceleration::from_raw(100)),
            pwm: None,
        };
        assert_eq!(command.control(), 0x97);
        check(
            0x01,
            command,
            &[
                0xAA, 0x01, 0xD4, 0x97, 0x00, 0xFC, 0xFF, 0xFF, 0xA0, 0x86, 0x01, 0x00, 0x64, 0x00,
                0x00, 0x00, 0xF1,
            ],
        );
    }

    #[test]
    fn datasheet_velocity_mode_reverse() {
        let command = LoadTrajectory {
            flags: TrajectoryFlags::SERVO_ON
                | TrajectoryFlags::VELOCITY_MODE
                | TrajectoryFlags::REVERSE
                | TrajectoryFlags::START_NOW,
            velocity: Some(Velocity::from_raw(100_000)),
            ..LoadTrajectory::default()
        };
        check(
            0x01,
            command,
            &[0xAA, 0x01, 0x54, 0xF2, 0xA0, 0x86, 0x01, 0x00, 0x6E],
        );
    }

    #[test]
    fn datasheet_pwm_mode_with_velocity_and_acceleration() {
        let command = LoadTrajectory {
            flags: TrajectoryFlags::START_NOW,
            velocity: Some(Velocity::from_raw(100_000)),
            acceleration: Some(Acceleration::from_raw(100)),
            pwm: Some(Pwm::new(0)),
            ..LoadTrajectory::default()
        };
        check(
            0x01,
            command,
            &[
                0xAA, 0x01, 0xA4, 0x8E, 0xA0, 0x86, 0x01, 0x00, 0x64, 0x00, 0x00, 0x00, 0x00, 0xBE,
            ],
        );
    }

    /// Computed from the rules (not printed in the datasheet): to 2000 at v = 10000, a = 100.
    #[test]
    fn move_to_2000() {
        let command = LoadTrajectory {
            flags: TrajectoryFlags::SERVO_ON | TrajectoryFlags::START_NOW,
            position: Some(Counts::new(2000)),
            velocity: Some(Velocity::from_raw(10_000)),
            acceleration: Some(Acceleration::from_raw(100)),
            pwm: None,
        };
        check(
            0x01,
            command,
            &[
                0xAA, 0x01, 0xD4, 0x97, 0xD0, 0x07, 0x00, 0x00, 0x10, 0x27, 0x00, 0x00, 0x64, 0x00,
                0x00, 0x00, 0xDE,
            ],
        );
    }

    #[test]
    fn maps_onto_the_firmware_command() {
        use nurse_controller::firmware::{TrajectoryMode, VelocityWord};
        let command = LoadTrajectory {
            flags: TrajectoryFlags::SERVO_ON | TrajectoryFlags::START_NOW,
            position: Some(Counts::new(-1024)),
            velocity: Some(Velocity::from_raw(u32::MAX)),
            acceleration: Some(Acceleration::from_raw(100)),
            pwm: None,
        };
        let firmware = TrajectoryCommand::from(command);
        assert_eq!(
            firmware.mode,
            TrajectoryMode::Trapezoidal { relative: false }
        );
        assert!(firmware.start_now);
        assert_eq!(firmware.position_counts, Some(-1024));
        assert_eq!(firmware.velocity, Some(VelocityWord::MAX));
        assert_eq!(firmware.acceleration.map(|a| a.raw()), Some(100));
        assert_eq!(firmware.pwm, None);
    }

    #[test]
    fn length_must_match_the_control_byte() {
        // Control 0x97 announces 13 bytes; only the velocity is sent.
        assert_eq!(
            decode(&[0xAA, 0x01, 0x54, 0x97, 0xA0, 0x86, 0x01, 0x00, 0x13]),
            Err(Error::BadLength {
                code: CommandCode::LoadTrajectory,
                data_len: 5
            })
        );
        assert_eq!(
            LoadTrajectory::decode_data(&[]),
            Err(Error::BadLength {
                code: CommandCode::LoadTrajectory,
                data_len: 0
            })
        );
    }

    #[test]
    fn all_fields_take_fourteen_bytes() {
        let command = LoadTrajectory {
            flags: TrajectoryFlags::all(),
            position: Some(Counts::new(i32::MIN)),
            velocity: Some(Velocity::from_raw(u32::MAX)),
            acceleration: Some(Acceleration::from_raw(1)),
            pwm: Some(Pwm::FULL),
        };
        let mut data = [0u8; 15];
        assert_eq!(command.encode_data(&mut data), Ok(14));
        assert_eq!(LoadTrajectory::decode_data(&data[..14]), Ok(command));
    }
}
