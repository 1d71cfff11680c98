//! Errors of the emulator: building a bus, serving it on a pseudo-terminal.

use thiserror::Error;

/// Why a bus could not be built or served.
#[derive(Debug, Error)]
pub enum EmulatorError {
    /// The mechanism has fewer axes than there are boards to drive them.
    #[error("{boards} boards need {boards} axes, the mechanism has {axes}")]
    TooFewAxes {
        /// Boards on the bus.
        boards: usize,
        /// Axes of the mechanism.
        axes: usize,
    },
    /// A bus needs at least one board.
    #[error("a bus needs at least one board")]
    NoBoards,
    /// The pseudo-terminal failed.
    #[error("pseudo-terminal: {0}")]
    Io(#[from] std::io::Error),
}
