//! The host side of the bus: everything a program needs to run PIC-SERVO SC boards, over any
//! [`Transport`].
//!
//! - [`Transport`]: the byte link; [`SerialTransport`] is a real serial port (or one end of a
//!   pseudo-terminal), the board emulator's bus and a fault injector are others.
//! - [`Link`]: one command and its reply, with framing, bounded waits from the datasheet's
//!   timing, resynchronisation and retries of what is safe to repeat.
//! - [`FaultInjector`]: a transport that drops, corrupts, duplicates and delays bytes from a
//!   seed ([`LineNoise`]), or falls silent, for resilience tests.
//! - [`ScriptedTransport`]: a far end written as a closure, for tests of the driver logic.
//! - [`Network`]: start-up and addressing down the daisy chain, the bus speed, the group for
//!   coordinated starts, and a [`BoardHandle`] per motor. [`Network::find`] finds the boards
//!   as a previous process left them and keeps their position counters ([`BusFound`]);
//!   [`Network::init`] resets them (for homing only). [`Network::search_index`] finds a
//!   motor's encoder index with the board's own capture ([`IndexSearch`]).
//!   [`Network::reply_latency`] times the link beyond the wire ([`ReplyLatency`]: the USB
//!   adapter's share).

mod axis;
mod error;
mod fault;
mod find;
mod index_search;
mod latency;
mod link;
mod network;
mod scripted;
mod serial;
mod timing;
mod transport;

pub use axis::BoardHandle;
pub use error::DriverError;
pub use fault::{FaultInjector, Faults, LineNoise};
pub use find::{BusFound, FoundBoard};
pub use index_search::{IndexFound, IndexSearch, IndexSearchError};
pub use latency::ReplyLatency;
pub use link::{Link, LinkStats, is_idempotent, is_repeatable};
pub use network::{BoardInfo, MAX_BOARDS, Network, NetworkConfig, POWER_UP_BAUD, Sampled};
pub use scripted::ScriptedTransport;
pub use serial::SerialTransport;
pub use timing::{
    BITS_PER_BYTE, LOAD_TRAJECTORY_LEN, REPLY_LATENCY, SERVO_TICK, START_MOTION_LEN, Timing,
    coordinated_update_time, wire_time, wire_time_ceil,
};
pub use transport::{Clock, Transport, TransportError};
