//! Home capture (Set Homing): the armed conditions, checked once per servo tick.
//!
//! The datasheet: homing looks for "any change in the state of LIMIT1, LIMIT2 or the
//! ENC_INDEX pin", or fires "whenever the POS_ERROR or OVERCURRENT flag is set"; on the first
//! condition it stores the current position in the Home register, disarms, and optionally
//! stops.

use nurse_controller::firmware::{StopCommand, StopMode};

use super::mechanism::AxisInputs;
use crate::codec::HomingFlags;

/// What the chip sees this tick that a homing condition can fire on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HomingInputs {
    /// The limit and index pin levels.
    pub pins: AxisInputs,
    /// The latched `POS_ERR` flag.
    pub position_error: bool,
    /// The latched `OVERCURRENT` flag.
    pub overcurrent: bool,
}

/// The armed homing conditions and the pin levels they compare against.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Homing {
    armed: HomingFlags,
    /// Pin levels at the previous tick (or at arming), for "a change of" conditions.
    last_pins: AxisInputs,
}

impl Homing {
    /// Nothing armed.
    pub const fn new() -> Self {
        Self {
            armed: HomingFlags::empty(),
            last_pins: AxisInputs {
                limit1: false,
                limit2: false,
                index: false,
            },
        }
    }

    /// Set Homing: arms `flags` (empty cancels), comparing pin changes against `pins`.
    pub fn arm(&mut self, flags: HomingFlags, pins: AxisInputs) {
        self.armed = flags;
        self.last_pins = pins;
    }

    /// Whether a capture is armed: `HOME_IN_PROG`.
    ///
    /// Choice: a Set Homing with only stop-action bits and no condition arms nothing.
    pub fn in_progress(&self) -> bool {
        self.armed.intersects(Self::CONDITIONS)
    }

    const CONDITIONS: HomingFlags = HomingFlags::ON_LIMIT1
        .union(HomingFlags::ON_LIMIT2)
        .union(HomingFlags::ON_INDEX)
        .union(HomingFlags::ON_POSITION_ERROR)
        .union(HomingFlags::ON_CURRENT_LIMIT);

    /// One tick: returns `Some(stop)` if a condition fired, with the stop to perform (if the
    /// armed flags ask for one), and disarms. The caller stores the position as home.
    ///
    /// Choice: with several stop actions armed, motor off wins over abrupt over smooth, as the
    /// firmware decides for Stop Motor. `amplifier_enable` is the present enable, kept.
    pub fn check(
        &mut self,
        inputs: HomingInputs,
        amplifier_enable: bool,
    ) -> Option<Option<StopCommand>> {
        let pins = inputs.pins;
        let last = core::mem::replace(&mut self.last_pins, pins);
        if !self.in_progress() {
            return None;
        }
        let armed = |flag| self.armed.contains(flag);
        let fired = (armed(HomingFlags::ON_LIMIT1) && pins.limit1 != last.limit1)
            || (armed(HomingFlags::ON_LIMIT2) && pins.limit2 != last.limit2)
            || (armed(HomingFlags::ON_INDEX) && pins.index != last.index)
            || (armed(HomingFlags::ON_POSITION_ERROR) && inputs.position_error)
            || (armed(HomingFlags::ON_CURRENT_LIMIT) && inputs.overcurrent);
        if !fired {
            return None;
        }
        let mode = if armed(HomingFlags::MOTOR_OFF) {
            Some(StopMode::MotorOff)
        } else if armed(HomingFlags::STOP_ABRUPT) {
            Some(StopMode::Abrupt)
        } else if armed(HomingFlags::STOP_SMOOTH) {
            Some(StopMode::Smooth)
        } else {
            None
        };
        self.armed = HomingFlags::empty();
        Some(mode.map(|mode| StopCommand {
            amplifier_enable,
            mode,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn index(level: bool) -> HomingInputs {
        HomingInputs {
            pins: AxisInputs {
                index: level,
                ..AxisInputs::default()
            },
            ..HomingInputs::default()
        }
    }

    #[test]
    fn index_change_fires_once_with_the_stop_asked_for() {
        let mut homing = Homing::new();
        homing.arm(
            HomingFlags::ON_INDEX | HomingFlags::STOP_ABRUPT,
            AxisInputs::default(),
        );
        assert!(homing.in_progress());
        assert_eq!(homing.check(index(false), true), None);
        let fired = homing.check(index(true), true);
        assert_eq!(
            fired,
            Some(Some(StopCommand {
                amplifier_enable: true,
                mode: StopMode::Abrupt
            }))
        );
        assert!(!homing.in_progress());
        assert_eq!(homing.check(index(false), true), None, "disarmed");
    }

    #[test]
    fn latched_flags_fire_at_once_and_unarmed_conditions_do_not() {
        let mut homing = Homing::new();
        homing.arm(HomingFlags::ON_POSITION_ERROR, AxisInputs::default());
        let overcurrent = HomingInputs {
            overcurrent: true,
            ..HomingInputs::default()
        };
        assert_eq!(homing.check(overcurrent, false), None);
        let position_error = HomingInputs {
            position_error: true,
            ..HomingInputs::default()
        };
        assert_eq!(homing.check(position_error, false), Some(None));
    }

    #[test]
    fn stop_bits_alone_arm_nothing() {
        let mut homing = Homing::new();
        homing.arm(HomingFlags::STOP_SMOOTH, AxisInputs::default());
        assert!(!homing.in_progress());
    }
}
