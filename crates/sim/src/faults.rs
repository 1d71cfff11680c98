//! Faults the simulated device can be made to suffer, at chosen moments of its virtual time:
//! the reliability campaign's inputs. Damage to the bytes on the wire (drops, flips,
//! duplicates, delays) is the driver's [`LineNoise`](nurse_picservo::driver::LineNoise); what
//! is here happens to the hardware behind it.

use std::fmt;
use std::time::Duration;

use nurse_picservo::driver::Faults;

use crate::axis::Axis;
use crate::patient::Patient;
use crate::wiring::BOARD_AXES;

/// One thing that goes wrong with the device.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeviceFault {
    /// The RS-485 cable comes out: nothing gets through either way from then on.
    CablePulled,
    /// One board's transmitter dies: it still obeys commands but never answers.
    BoardMute {
        /// Board index in chain order (0 nearest the host).
        board: usize,
    },
    /// One board browns out and restarts with its power-up defaults (address 0, 19200 baud,
    /// servo off); the board nearer the host stops listening, as its ADDR_IN follows the
    /// reset board's ADDR_OUT.
    BoardReset {
        /// Board index in chain order (0 nearest the host).
        board: usize,
    },
    /// The motor supply goes: no drive, `POWER_ON` clear: on both boards, or on one (its
    /// fuse blown).
    SupplyLost {
        /// The one board (chain order) that loses it, or `None` for both.
        board: Option<usize>,
    },
    /// Something blocks the arm: F is held by a stiff obstacle where it is.
    ArmBlocked,
    /// The encoder of one motor jumps by `counts` while nothing moves.
    EncoderJump {
        /// The motor.
        axis: Axis,
        /// Size of the jump, counts.
        counts: i32,
    },
    /// The reply to the next Add Path Points any board takes is lost on its way back: the
    /// board has the points, the host cannot know it from that exchange.
    PathReplyLost,
}

impl DeviceFault {
    /// A short name, for logs and reports.
    #[must_use]
    pub const fn name(&self) -> &'static str {
        match self {
            Self::CablePulled => "cable_pulled",
            Self::BoardMute { .. } => "board_mute",
            Self::BoardReset { .. } => "board_reset",
            Self::SupplyLost { .. } => "supply_lost",
            Self::ArmBlocked => "arm_blocked",
            Self::EncoderJump { .. } => "encoder_jump",
            Self::PathReplyLost => "path_reply_lost",
        }
    }
}

impl fmt::Display for DeviceFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::CablePulled => f.write_str("the cable is pulled"),
            Self::BoardMute { board } => {
                write!(f, "the board of {} stops answering", motor_of(*board))
            }
            Self::BoardReset { board } => write!(f, "the board of {} resets", motor_of(*board)),
            Self::SupplyLost { board: None } => f.write_str("the motor supply is lost"),
            Self::SupplyLost { board: Some(board) } => {
                write!(f, "the motor supply of {} is lost", motor_of(*board))
            }
            Self::ArmBlocked => f.write_str("the arm is blocked"),
            Self::EncoderJump { axis, counts } => {
                write!(f, "the encoder of {axis:?} jumps by {counts} counts")
            }
            Self::PathReplyLost => {
                f.write_str("the reply to the next Add Path Points is lost on its way back")
            }
        }
    }
}

/// The motor board `board` (chain order) drives, for messages.
fn motor_of(board: usize) -> String {
    BOARD_AXES
        .get(board)
        .map_or_else(|| format!("board {board}"), |axis| format!("{axis:?}"))
}

/// A fault and when it strikes, on the simulated device's clock (which starts at power-up,
/// a few tenths of a second before the first motion).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ScheduledFault {
    /// When, since power-up.
    pub at: Duration,
    /// What.
    pub fault: DeviceFault,
}

/// A fault that has struck, and the state the device reached after it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FiredFault {
    /// What struck, and when.
    pub scheduled: ScheduledFault,
    /// Since when both motors have been without drive (PWM 0 or amplifier off), if they still
    /// are: `None` while either is driven.
    pub undriven_since: Option<Duration>,
    /// Since when the linkage has been at rest, if it still is.
    pub at_rest_since: Option<Duration>,
}

/// Everything that will go wrong in one run: noise on the wire, scheduled faults, and a
/// patient who does not follow.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultPlan {
    /// Damage to bytes in both directions.
    pub noise: Faults,
    /// Seed of the noise.
    pub seed: u64,
    /// The faults, in any order.
    pub faults: Vec<ScheduledFault>,
    /// A patient's hand disturbing F from the start, instead of the plant's own.
    pub patient: Option<Patient>,
}

impl FaultPlan {
    /// Nothing goes wrong.
    #[must_use]
    pub const fn none() -> Self {
        Self {
            noise: Faults::NONE,
            seed: 0,
            faults: Vec::new(),
            patient: None,
        }
    }

    /// Whether anything will go wrong at all.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.noise == Faults::NONE && self.faults.is_empty() && self.patient.is_none()
    }
}

impl Default for FaultPlan {
    fn default() -> Self {
        Self::none()
    }
}
