//! Watching the bus: every packet a board takes, decoded, with its time and board.
//!
//! A safety check (no command may ask for an unsafe position) or a protocol log asks the bus
//! to keep them with [`Bus::log_commands`](super::Bus::log_commands) and takes them with
//! [`Bus::take_commands`](super::Bus::take_commands).

use std::time::Duration;

use super::board::ReceivedCommand;

/// One packet taken by one board at the end of a servo cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CommandRecord {
    /// Bus time of the servo tick that executed it.
    pub time: Duration,
    /// Index of the board on the bus (0 is nearest the host).
    pub board: usize,
    /// What the board made of it.
    pub command: ReceivedCommand,
}
