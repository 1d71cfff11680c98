//! Wire codec: bytes to typed values and back, for both directions of the bus.
//!
//! Two kinds of type live here, in the manner of smoltcp's `wire` module:
//!
//! - *views* ([`Packet`], [`StatusPacket`]) wrap a byte buffer, check its length once in
//!   `new_checked`, and then read fields at named offsets without any further check;
//! - *representations* ([`Request`], [`Command`], [`StatusReply`]) hold only values the wire
//!   can carry, and `encode` into a caller's buffer or `decode` from one.
//!
//! Every command of the SC is its own small type in [`command`] implementing
//! [`CommandData`]; [`Command`] is the sum of them. Decoding checks structure (header, length,
//! checksum, control bytes that must agree with the data that follows), not the numeric ranges
//! the datasheet recommends: those limits are exposed as constants for the driver to enforce,
//! so that the emulator can still accept whatever a real chip would.
//!
//! Nothing here allocates, and no function panics on any input.

mod address;
mod baud;
mod bytes;
pub mod command;
mod error;
mod flags;
pub mod frame;
mod path;
pub mod status;
mod units;

pub use address::{Address, GroupAddress};
pub use baud::BaudRate;
pub use command::{
    AddPathPoints, ClearBits, Command, CommandCode, CommandData, ConfigurationReset, DefineStatus,
    Gains, HardReset, IoControl, LoadTrajectory, NoOp, ReadStatus, Request, ResetPosition,
    SaveAsHome, SetAddress, SetBaud, SetGain, SetHoming, StartMotion, StartPath, StopMotor,
};
pub use error::Error;
pub use flags::{EepromFlags, HomingFlags, IoFlags};
pub use frame::{CmdByte, Packet, checksum};
/// The chip's words and flag sets that the servo firmware defines and the wire carries as they
/// are: the Load Trajectory and Stop Motor control bits, the two status bytes, and the 16.16
/// velocity and acceleration words with their one conversion from counts per second.
pub use nurse_controller::firmware::{
    AccelerationWord, AuxStatus, StatusFlags, StopFlags, TrajectoryFlags, UnitError, VelocityWord,
};
pub use path::{PathError, PathPoint, PathPoints, PathRate, PathWord};
pub use status::{
    DeviceId, DeviceType, MAX_REPLY_LEN, StatusItem, StatusItems, StatusPacket, StatusReply,
};
pub use units::{
    Acceleration, AdcReading, Counts, Pwm, SERVO_TICK_HZ, ShortCounts, TickVelocity, Velocity,
};
