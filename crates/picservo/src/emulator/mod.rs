//! A PIC-SERVO SC chip in software, and a bus of them, so that tests and the simulator sit at
//! the far end of the same wire as real boards.
//!
//! - [`Board`]: one chip. Its receive state machine ([`receiver`]) hunts for the header and
//!   counts the packet from its CMD byte; a packet for it (by individual address, group, or the
//!   universal reset) runs at the end of the servo cycle on the firmware's [`Servo`], and the
//!   reply carries the defined (or, for Read Status, the requested) items. Address chain,
//!   groups and leaders, latched bits, homing ([`homing`]) and baud changes are the chip's.
//! - [`Mechanism`]: the motors and the load of all axes, run together because NURSE's two
//!   motors drive one linkage; [`IdealPlant`] is a frictionless first-order stand-in.
//! - [`Bus`]: boards daisy-chained, the mechanism, and the one clock of the emulated device (a
//!   [`Duration`](std::time::Duration) since power-up): wire time for every byte, the reply
//!   latency of the servo cycle, ticks and the mechanism's run in order, pre-emption and
//!   collisions on the shared status pair. It implements the driver's
//!   [`Transport`](crate::driver::Transport) and [`Clock`](crate::driver::Clock) in virtual
//!   time, and keeps a log of every packet each board takes ([`CommandRecord`]) on request.
//! - [`serve_pty`]: the same bus in real time behind a pseudo-terminal.
//!
//! Every choice made where the datasheet is silent is documented where it is made.
//!
//! [`Servo`]: nurse_controller::firmware::Servo

mod board;
mod bus;
mod error;
pub mod homing;
mod ideal_plant;
mod mechanism;
mod monitor;
mod pty;
pub mod receiver;
mod status_line;
mod transport;
pub mod wire;

pub use board::{Addressing, Board, PIC_SERVO_SC_DEVICE_ID, ReceivedCommand, Reply, TickReport};
pub use bus::Bus;
pub use error::EmulatorError;
pub use ideal_plant::{IdealAxisParameters, IdealPlant};
pub use mechanism::{AxisDrive, AxisInputs, BoardInputs, Mechanism};
pub use monitor::CommandRecord;
pub use pty::{POLL_INTERVAL, serve_pty, serve_pty_with};
