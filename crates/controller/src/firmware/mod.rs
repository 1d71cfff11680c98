//! What runs on a PIC-SERVO SC chip, once per servo tick (1953.125 Hz), in integer arithmetic.
//!
//! The layers follow the datasheet's figure 4, lowest first:
//! - [`pid`]: the PID filter, its output and position-error limits, and the drive it asks for;
//! - [`current_limit`]: the CL rule and the ±2-per-tick output adjustment;
//! - [`profile`]: the command-position generator (velocity and trapezoidal profiles);
//! - [`path`]: the path point buffer and its linear interpolation;
//! - [`servo`]: one axis, composing the above with the operating and stop modes and the status
//!   flags; [`command`] and [`status`] hold what goes in and comes out: the control bytes
//!   and the status bytes as `bitflags` sets, defined here once for the chip model and the
//!   wire codec above it.
//!
//! [`units`] has the tick rate and the 16.16 velocity and acceleration words. Nothing here
//! allocates or needs `std`.

pub mod command;
pub mod current_limit;
pub mod path;
pub mod pid;
pub mod profile;
pub mod servo;
pub mod status;
pub mod units;

pub use command::{
    StopCommand, StopFlags, StopMode, TrajectoryCommand, TrajectoryFlags, TrajectoryMode,
};
pub use path::{PathError, PathPoint, PathRate};
pub use pid::{Drive, Gains, PositionErrorTrip};
pub use servo::{Servo, TickInput, TickOutput};
pub use status::{AuxStatus, StatusFlags};
pub use units::{AccelerationWord, SERVO_TICK_HZ, UnitError, VelocityWord};
