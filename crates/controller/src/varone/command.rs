//! The electromagnet command and the per-patient resistance levels mapped onto it.

use super::error::VaroneError;
use crate::varone::WristJoint;

/// The electromagnet drive of one joint: 0 off, 1 the coil's full rated current. A duty cycle
/// (PWM on the coil), checked on construction.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Default)]
pub struct ElectromagnetCommand(f64);

impl ElectromagnetCommand {
    /// Coil off.
    pub const OFF: ElectromagnetCommand = ElectromagnetCommand(0.0);
    /// Full rated current.
    pub const FULL: ElectromagnetCommand = ElectromagnetCommand(1.0);

    /// A command from a duty cycle in [0, 1].
    ///
    /// # Errors
    /// [`VaroneError::BadCommand`] outside [0, 1] or for NaN.
    pub fn from_duty(duty: f64) -> Result<Self, VaroneError> {
        if (0.0..=1.0).contains(&duty) {
            Ok(Self(duty))
        } else {
            Err(VaroneError::BadCommand { value: duty })
        }
    }

    /// The duty cycle, 0..=1.
    #[must_use]
    pub const fn duty(self) -> f64 {
        self.0
    }
}

/// A therapist's resistance scale: levels 0 (coils off, only the bearings' drag) to
/// `max_level`. The brake torque of both principles grows with the square of the coil current
/// (see [`resistance`](super::resistance)), so level `l` drives the coil at
/// `sqrt(l / max_level)`: equal steps of level are equal steps of torque, which is what a
/// patient feels and a therapist prescribes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LevelScale {
    max_level: u8,
}

impl LevelScale {
    /// The project's default: ten steps above off (0..=10), the granularity of the usual
    /// clinical resistance settings; not from the paper, which gives no scale.
    pub const DEFAULT: LevelScale = LevelScale { max_level: 10 };

    /// A scale 0..=`max_level`.
    ///
    /// # Errors
    /// [`VaroneError::BadParameter`] for a scale with no level above 0.
    pub fn new(max_level: u8) -> Result<Self, VaroneError> {
        if max_level == 0 {
            return Err(VaroneError::BadParameter {
                what: "resistance scale top level",
                value: 0.0,
            });
        }
        Ok(Self { max_level })
    }

    /// The highest level.
    #[must_use]
    pub const fn max_level(self) -> u8 {
        self.max_level
    }

    /// The coil command for `level`.
    ///
    /// # Errors
    /// [`VaroneError::BadLevel`] above the top level.
    pub fn command(self, level: u8) -> Result<ElectromagnetCommand, VaroneError> {
        if level > self.max_level {
            return Err(VaroneError::BadLevel {
                level,
                max: self.max_level,
            });
        }
        let duty = libm::sqrt(f64::from(level) / f64::from(self.max_level));
        ElectromagnetCommand::from_duty(duty)
    }
}

impl Default for LevelScale {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// One patient's prescription: a level per joint on one scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PatientResistance {
    /// The scale the levels are on.
    pub scale: LevelScale,
    /// Levels for `[pronosupination, deviation, flexion]`.
    pub levels: [u8; 3],
}

impl PatientResistance {
    /// The same `level` on every joint of the default scale.
    ///
    /// # Errors
    /// [`VaroneError::BadLevel`] above the default scale's top.
    pub fn uniform(level: u8) -> Result<Self, VaroneError> {
        let scale = LevelScale::DEFAULT;
        scale.command(level)?;
        Ok(Self {
            scale,
            levels: [level; 3],
        })
    }

    /// The level of one joint.
    #[must_use]
    pub const fn level(&self, joint: WristJoint) -> u8 {
        self.levels[joint.index()]
    }

    /// The three coil commands.
    ///
    /// # Errors
    /// [`VaroneError::BadLevel`] if a level is above the scale's top.
    pub fn commands(&self) -> Result<[ElectromagnetCommand; 3], VaroneError> {
        let mut out = [ElectromagnetCommand::OFF; 3];
        for (c, &l) in out.iter_mut().zip(&self.levels) {
            *c = self.scale.command(l)?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_are_checked() {
        assert!(ElectromagnetCommand::from_duty(0.5).is_ok());
        assert!(ElectromagnetCommand::from_duty(-0.1).is_err());
        assert!(ElectromagnetCommand::from_duty(1.1).is_err());
        assert!(ElectromagnetCommand::from_duty(f64::NAN).is_err());
    }

    #[test]
    fn levels_map_to_square_root_duty_and_the_top_is_full_current() {
        let s = LevelScale::DEFAULT;
        assert_eq!(s.command(0).unwrap(), ElectromagnetCommand::OFF);
        assert_eq!(s.command(10).unwrap(), ElectromagnetCommand::FULL);
        assert!((s.command(5).unwrap().duty() - 0.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(
            s.command(11),
            Err(VaroneError::BadLevel { level: 11, max: 10 })
        );
        assert!(LevelScale::new(0).is_err());
        let p = PatientResistance {
            scale: s,
            levels: [2, 4, 6],
        };
        assert_eq!(p.level(WristJoint::Flexion), 6);
        assert!(PatientResistance::uniform(12).is_err());
    }
}
