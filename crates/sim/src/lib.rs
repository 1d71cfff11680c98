//! The physical NURSE for simulation: the linkage as rapier2d rigid bodies, two drive trains,
//! the table contact under the ball wheels and the patient's hand, stepped on a virtual
//! clock. A PIC-SERVO board emulator drives it the way a board drives a motor: it sets a
//! PWM command per axis, advances time and reads back the encoder count and the current.
//! No rapier type appears in this API; millimetres, radians, newtons, amps and seconds do.
//!
//! - [`Plant`]: the device. [`Plant::new`] assembles the linkage in the pose of given motor
//!   angles (forward kinematics from `nurse-kinematics`); [`Plant::set_pwm`] /
//!   [`Plant::set_duty`], [`Plant::advance`] / [`Plant::step`]; [`Plant::encoder_counts`],
//!   [`Plant::current_a`], [`Plant::current_adc`]; read-outs for tests and logs
//!   ([`Plant::readout`]).
//! - Linkage: eight moving links (L1, L4 driven; L2, L3; L6 = A-B-C; L8 = B-E; L7 = E-D;
//!   L9 = C-D-F) of solid aluminium bar ([`BarSection`]), eleven revolute impulse joints
//!   closing the five-bar and pantograph loops, no gravity in the table plane.
//! - Drive train ([`DriveParams`]): DC motor with inductance and back-EMF ([`DcMotorParams`]),
//!   71:1 planetary gearhead with efficiency and optional backlash ([`GearheadParams`]),
//!   reflected rotor inertia on the proximal link, a 1000-line quadrature encoder on the
//!   motor shaft with its index pulse once per turn at a phase drawn from the robot's seed
//!   ([`EncoderParams`], [`PlantConfig::encoder_index_seed`]) and an 8-bit current sense
//!   ([`CurrentSenseParams`]).
//! - Table contact ([`ContactParams`]): rolling resistance of the ball wheels under E and F by
//!   default, the design paper's stick-slip law as the worst case, the 37 N arm load on F.
//! - Patient ([`Patient`]): a hand on F, as a spring-damper to a wandering target or a
//!   recorded force series (disturbances), or a patient who tries ([`TryingPatient`],
//!   [`PatientSpec`]): following the target shown, late, within their strength.
//! - Wiring ([`simulated_bus`]): the plant is the `Mechanism` of two emulated PIC-SERVO SC
//!   boards on one bus ([`SimulatedBus`]), which is the driver's `Transport` and `Clock` in
//!   virtual time. This is the only way the rest of the project reaches the simulated device.
//! - The device as the host reaches it ([`SimulatedDevice`]): the driver's bytes, damaged by
//!   the noise on the wire, go straight onto the bus; a monitor ([`CommandGuard`]) checks every
//!   command a board takes against the joint, speed and acceleration limits, and faults strike
//!   on schedule ([`FaultPlan`], [`DeviceFault`]: a pulled cable, a mute or resetting board, a
//!   lost motor supply, a blocked arm, an encoder jump). One path, top-down: driver ->
//!   [`SimulatedDevice`] (noise, faults, monitor) -> bus and boards -> [`Plant`].
//! - Outside the bus ([`cut_logic_supply`], [`HandMove`]): what the mains and an operator do to
//!   the served robot (`nurse-ctl sim serve`): the boards restarted as at power-up with the
//!   linkage where it is, and the arm moved by hand to the home alignment mark through the
//!   physics, with the motors off, so that the encoders count the motion.
//! - VARONE ([`varone`]): the passive wrist on its own, a serial gimbal integrated directly
//!   from its Lagrangian model (no rapier), moved by a simulated hand against the
//!   electromagnet brakes and read by a simulated IMU; it produces the IMU streams the
//!   assessment is tested on.
//! - Time: one clock, the emulated bus's, a `std::time::Duration` since power-up, as in the
//!   driver's `Clock`. The bus runs the plant up to every servo tick and the plant runs the
//!   physics steps that are due ([`Plant::run_until`]); the wall clock is never read, so runs
//!   are bit-for-bit repeatable.
//!
//! The physics runs in `f32` (rapier2d). The pivot gaps come from the iterative joint solver
//! (about 2 um along a brisk figure eight at 1 kHz with the default [`SolverParams`]), not from
//! `f32` rounding (0.06 um at the 0.9 m reach), so `f64` would only cost time.
#![forbid(unsafe_code)]

mod axis;
mod contact;
mod device;
mod drive;
mod encoder;
mod error;
mod faults;
mod gearhead;
mod guard;
mod linkage;
mod model;
mod motor;
mod operator;
mod patient;
mod plant;
mod structure;
mod trying_patient;
pub mod varone;
mod wiring;

pub use axis::Axis;
pub use contact::{ContactParams, StickSlip, TableFriction};
pub use device::SimulatedDevice;
pub use drive::{CurrentSenseParams, DriveParams, PwmCommand};
pub use encoder::EncoderParams;
pub use error::SimError;
pub use faults::{DeviceFault, FaultPlan, FiredFault, ScheduledFault};
pub use gearhead::GearheadParams;
pub use guard::{CommandGuard, CommandLimits, Violation, ViolationKind};
pub use linkage::{ClosureGap, SolverParams};
pub use motor::DcMotorParams;
pub use operator::{HAND_ERROR_DEG, HandMove, OperatorRng, cut_logic_supply, near_home_mark};
pub use patient::{ForceSample, Patient, RecordedForce, SpringDamperHand};
pub use plant::{MAX_DT, PROTOTYPE_INDEX_SEED, Plant, PlantConfig, PlantReadout};
pub use structure::{BarMass, BarSection};
pub use trying_patient::{PatientSpec, PatientSpecError, TryingPatient};
pub use wiring::{BOARD_AXES, SimulatedBus, simulated_bus};
