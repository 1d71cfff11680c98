//! What happens to the robot from outside its bus, for the simulated device served in real
//! time (`nurse-ctl sim serve`): the boards' logic supply cut and restored, and an operator
//! who switches the motors off and moves the arm by hand to the home alignment mark. Both act
//! on the one [`SimulatedBus`], whose boards and physics carry on as the real ones would: the
//! power cut restarts the boards, not the linkage; the hand moves the linkage through the
//! physics, so the encoders count the motion as real ones do.

use std::time::Duration;

use nurse_kinematics::{Geometry, JointAngles, Point};
use rand_core::{Rng as _, SeedableRng as _};
use rand_xoshiro::SplitMix64;

use crate::error::SimError;
use crate::patient::{Patient, SpringDamperHand};
use crate::wiring::SimulatedBus;

/// How far from the home alignment mark an operator may leave each motor, deg: a human's
/// error lining the arm up by eye.
pub const HAND_ERROR_DEG: f64 = 1.5;

/// The share of [`HAND_ERROR_DEG`] the aim is drawn within: the rest is room for where the
/// hand lets go short of its aim (the table's friction against the hand's spring).
const AIM_SHARE: f64 = 0.8;

/// The operator's hand on F: a stiff grip (it leaves F a fraction of a millimetre short of its
/// aim against the wheels' friction), damped near critically, pushing with at most what a hand
/// pushes with.
const HAND_STIFFNESS_N_PER_MM: f64 = 20.0;
const HAND_DAMPING_N_S_PER_MM: f64 = 0.2;
const HAND_MAX_FORCE_N: f64 = 40.0;

/// The hand lets go once F is this close to its aim, mm...
const LET_GO_WITHIN_MM: f64 = 1.0;

/// ...and slower than this, mm/s.
const LET_GO_BELOW_MM_S: f64 = 0.5;

/// A hand that has not arrived by then lets go anyway.
const HAND_TIMEOUT: Duration = Duration::from_secs(20);

/// Cuts the boards' logic supply and restores it: every board comes up as at power-on
/// (address 0, 19200 baud, counter 0, servo off, default settings); the linkage stays where it
/// is.
pub fn cut_logic_supply(bus: &mut SimulatedBus) {
    bus.power_cycle_boards();
}

/// Where an operator lines the arm up when asked to put it at the home alignment mark `home`:
/// within a human's error of it, each motor off by up to [`HAND_ERROR_DEG`] times
/// [`AIM_SHARE`], drawn from `rng`.
pub fn near_home_mark(home: JointAngles, rng: &mut OperatorRng) -> JointAngles {
    let mut off = || {
        let unit = (rng.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        (2.0 * unit - 1.0) * HAND_ERROR_DEG * AIM_SHARE
    };
    let (d1, d2) = (off(), off());
    JointAngles::new(
        home.theta1_rad + d1.to_radians(),
        home.theta2_rad + d2.to_radians(),
    )
}

/// The operator's errors, drawn from a seed so that a rehearsal can be replayed.
#[derive(Debug, Clone)]
pub struct OperatorRng(SplitMix64);

impl OperatorRng {
    /// The errors of `seed`.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self(SplitMix64::seed_from_u64(seed))
    }
}

/// An operator's hand moving the arm, from [`HandMove::start`] until it lets go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandMove {
    aim: JointAngles,
    aim_f_mm: Point,
    deadline: Duration,
}

impl HandMove {
    /// The operator switches both motors off (Stop Motor with motor off and the amplifier
    /// disabled: the windings open, the motors free) and takes F towards the pose `aim`.
    ///
    /// # Errors
    /// An `aim` the linkage cannot take.
    pub fn start(
        bus: &mut SimulatedBus,
        geometry: &Geometry,
        aim: JointAngles,
    ) -> Result<Self, SimError> {
        let aim_f_mm = geometry.forward_f(aim)?;
        for index in 0..bus.boards().len() {
            if let Some(board) = bus.board_mut(index) {
                board.switch_motor_off();
            }
        }
        bus.plant_mut()
            .set_patient(Patient::SpringDamper(SpringDamperHand::holding(
                aim_f_mm,
                HAND_STIFFNESS_N_PER_MM,
                HAND_DAMPING_N_S_PER_MM,
                HAND_MAX_FORCE_N,
            )));
        Ok(Self {
            aim,
            aim_f_mm,
            deadline: bus.now() + HAND_TIMEOUT,
        })
    }

    /// The pose the hand aims at.
    #[must_use]
    pub const fn aim(&self) -> JointAngles {
        self.aim
    }

    /// Lets go if F has arrived and come to rest (or the hand has tried long enough); returns
    /// whether it has let go. Call it as time passes on the bus.
    pub fn poll(&self, bus: &mut SimulatedBus) -> bool {
        let plant = bus.plant();
        let arrived = (plant.f_mm() - self.aim_f_mm).norm() < LET_GO_WITHIN_MM
            && plant.f_velocity_mm_s().norm() < LET_GO_BELOW_MM_S;
        if arrived || bus.now() >= self.deadline {
            bus.plant_mut().set_patient(Patient::Absent);
            return true;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::PlantConfig;
    use crate::wiring::simulated_bus;
    use crate::{Axis, BOARD_AXES};
    use nurse_picservo::driver::Transport as _;

    fn home() -> JointAngles {
        JointAngles::new(135f64.to_radians(), 45f64.to_radians())
    }

    #[test]
    fn the_aim_is_within_a_humans_error_and_replays_from_the_seed() {
        let mut a = OperatorRng::new(3);
        let mut b = OperatorRng::new(3);
        for _ in 0..100 {
            let aim = near_home_mark(home(), &mut a);
            assert_eq!(aim, near_home_mark(home(), &mut b));
            for (got, want) in [
                (aim.theta1_rad, home().theta1_rad),
                (aim.theta2_rad, home().theta2_rad),
            ] {
                assert!((got - want).to_degrees().abs() <= HAND_ERROR_DEG * AIM_SHARE);
            }
        }
    }

    #[test]
    fn a_hand_moves_the_free_arm_and_the_encoders_count_it() {
        let geometry = Geometry::prototype();
        let start = JointAngles::new(120f64.to_radians(), 60f64.to_radians());
        let mut bus = simulated_bus(PlantConfig::default(), start).unwrap();
        let before = BOARD_AXES.map(|axis| bus.plant().encoder_counts(axis));
        let hand = HandMove::start(&mut bus, &geometry, home()).unwrap();
        let mut let_go = false;
        for _ in 0..20_000 {
            bus.delay(Duration::from_millis(1));
            if hand.poll(&mut bus) {
                let_go = true;
                break;
            }
        }
        assert!(let_go, "the hand arrived");
        assert!(bus.now() < Duration::from_secs(10), "{:?}", bus.now());
        let q = bus.plant().joint_angles();
        assert!(
            (q.theta1_rad - home().theta1_rad).to_degrees().abs() < 0.3,
            "{q:?}"
        );
        assert!(
            (q.theta2_rad - home().theta2_rad).to_degrees().abs() < 0.3,
            "{q:?}"
        );
        // The boards count what the encoders counted: 284,000 counts a joint turn.
        for (board, axis) in BOARD_AXES.iter().enumerate() {
            let moved_rad = match axis {
                Axis::M1 => q.theta1_rad - start.theta1_rad,
                Axis::M2 => q.theta2_rad - start.theta2_rad,
            };
            let counted = bus.boards()[board].position_counts();
            let expected = moved_rad * 284_000.0 / core::f64::consts::TAU;
            assert!(
                (f64::from(counted) - expected).abs() < 2.0,
                "{axis:?}: counted {counted}, moved {expected:.1} counts"
            );
            assert_eq!(
                counted,
                bus.plant().encoder_counts(*axis) - before[board],
                "{axis:?}"
            );
            assert!(!bus.boards()[board].drive().amplifier_enabled);
        }
    }
}
