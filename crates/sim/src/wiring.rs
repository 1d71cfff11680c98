//! The plant on the emulated RS-485 bus: the boards drive it exactly as the real boards drive
//! the motors, so the simulated device is reached only through the driver's bytes. The plant
//! is the bus's [`Mechanism`] itself, on the bus's clock.

use std::time::Duration;

use nurse_kinematics::JointAngles;
use nurse_picservo::emulator::{AxisDrive, AxisInputs, BoardInputs, Bus, Mechanism};

use crate::axis::Axis;
use crate::drive::PwmCommand;
use crate::error::SimError;
use crate::plant::{Plant, PlantConfig};

/// Which motor each board drives, in chain order (board 0 is the one nearest the host).
///
/// The datasheet's address chain gives address 1 to the board furthest from the host, and the
/// driver's axis 0 (M1) is address 1, so M1's board is wired last.
pub const BOARD_AXES: [Axis; 2] = [Axis::M2, Axis::M1];

/// Board `i` drives motor `BOARD_AXES[i]`; the plant's time is the bus's (both start at
/// power-up), so the bus runs it up to each servo tick and the physics steps that are due run.
impl Mechanism for Plant {
    fn axis_count(&self) -> usize {
        BOARD_AXES.len()
    }

    fn run_to(&mut self, _from: Duration, to: Duration, drives: &[AxisDrive]) {
        for (board, drive) in drives.iter().enumerate() {
            let axis = BOARD_AXES[board];
            self.set_amplifier_enabled(axis, drive.amplifier_enabled);
            self.set_pwm(
                axis,
                PwmCommand {
                    magnitude: drive.pwm,
                    reverse: drive.reverse,
                },
            );
        }
        self.run_until(to);
    }

    fn inputs(&self, board: usize) -> BoardInputs {
        let axis = BOARD_AXES[board];
        BoardInputs {
            encoder_counts: self.encoder_counts(axis),
            current_sense: self.current_adc(axis),
            pins: AxisInputs {
                index: self.encoder_index(axis),
                ..AxisInputs::default()
            },
        }
    }
}

/// The simulated device: two emulated PIC-SERVO SC boards on one bus, driving the physics.
pub type SimulatedBus = Bus<Plant>;

/// Builds the simulated device with the linkage assembled at `q0`.
///
/// # Errors
/// A configuration the physics refuses, or a bus that cannot be built.
pub fn simulated_bus(config: PlantConfig, q0: JointAngles) -> Result<SimulatedBus, SimError> {
    let plant = Plant::new(config, q0)?;
    Bus::new(plant, BOARD_AXES.len()).map_err(|e| SimError::Wiring(e.to_string()))
}
