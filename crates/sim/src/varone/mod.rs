//! The simulated VARONE wrist: three passive joints moved by a simulated hand that follows the
//! prescribed motion, resisted by the electromagnet brakes, integrated from the Lagrangian
//! model of `nurse-kinematics`, and read by a simulated IMU in the handgrip.
//!
//! - [`WristHand`]: the hand as a per-joint spring-damper to the prescription, holding its
//!   own weight.
//! - [`SimulatedWrist`], [`WristSimConfig`]: the state and the fixed, linearly implicit step.
//!   No rapier: a serial three-joint gimbal has no loop to close, and the kinematics crate has
//!   its exact M, V and G, so `M q'' = tau_hand + tau_resist - V - G` is integrated directly.
//!   The step is implicit in the rates because the friction's smooth zero crossing is a very
//!   stiff damper; a millisecond step then stays stable and deterministic.
//! - [`SimulatedImu`], [`ImuNoise`]: orientation and gyro rate, optionally with seeded noise.
//! - [`simulate_wrist`]: a whole exercise, [`WristRun`] with the truth beside each reading;
//!   [`WristStepper`]: the same, stepped from another loop's clock (the 5-DoF session).

mod hand;
mod imu;
mod noise;
mod run;
mod wrist;

pub use hand::WristHand;
pub use imu::{ImuNoise, SimulatedImu};
pub use run::{WristRecord, WristRun, WristRunConfig, WristStepper, simulate_wrist};
pub use wrist::{SimulatedWrist, WristSimConfig, WristState};
