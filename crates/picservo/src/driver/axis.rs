//! One motor's board: gains, enabling, trajectories, stops and status.

use crate::codec::{
    AddPathPoints, Address, ClearBits, Counts, HomingFlags, IoControl, IoFlags, LoadTrajectory,
    NoOp, PathPoints, ReadStatus, Request, ResetPosition, SetGain, SetHoming, StatusItems,
    StatusReply, StopFlags, StopMotor,
};

use super::error::DriverError;
use super::network::Network;
use super::transport::Transport;

/// A handle on the board of one axis of a [`Network`] (the simulator's `Axis` names the motor
/// itself). Every method is one exchange and returns the board's reply with the network's
/// status items.
pub struct BoardHandle<'n, T: Transport> {
    network: &'n mut Network<T>,
    address: Address,
}

impl<'n, T: Transport> BoardHandle<'n, T> {
    pub(super) fn new(network: &'n mut Network<T>, address: Address) -> Self {
        Self { network, address }
    }

    /// The board's address.
    #[must_use]
    pub const fn address(&self) -> Address {
        self.address
    }

    fn send(
        &mut self,
        command: impl Into<crate::codec::Command>,
    ) -> Result<StatusReply, DriverError> {
        let items = self.network.items;
        self.network
            .link
            .exchange(&Request::new(self.address, command), items)
    }

    /// Set Gain.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn set_gains(&mut self, gains: SetGain) -> Result<StatusReply, DriverError> {
        self.send(gains)
    }

    /// Turns the servo on where the motor is: amplifier on with the motor off, then an abrupt
    /// stop, which switches the servo on at the current position (the datasheet's enable
    /// sequence), so enabling never makes the motor jump.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn enable(&mut self) -> Result<StatusReply, DriverError> {
        self.stop(StopMotor::new(StopFlags::AMP_ENABLE | StopFlags::MOTOR_OFF))?;
        self.stop(StopMotor::new(StopFlags::AMP_ENABLE | StopFlags::ABRUPT))
    }

    /// Servo off and PWM 0, amplifier still enabled.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn motor_off(&mut self) -> Result<StatusReply, DriverError> {
        self.stop(StopMotor::new(StopFlags::AMP_ENABLE | StopFlags::MOTOR_OFF))
    }

    /// Stop Motor with the given flags.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn stop(&mut self, stop: StopMotor) -> Result<StatusReply, DriverError> {
        self.send(stop)
    }

    /// Load Trajectory (started at once if its mode has START_NOW, else on Start Motion).
    ///
    /// # Errors
    /// A failed exchange.
    pub fn load_trajectory(
        &mut self,
        trajectory: LoadTrajectory,
    ) -> Result<StatusReply, DriverError> {
        self.send(trajectory)
    }

    /// Add Path Points: one to seven points appended to the board's path buffer (start the
    /// path with [`Network::start_path_group`]). Not repeated after a lost reply, since the
    /// board may have taken them: the caller finds out from the points left.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn add_path_points(&mut self, points: PathPoints) -> Result<StatusReply, DriverError> {
        self.send(AddPathPoints { points })
    }

    /// I/O Control: every option at once (those not in `flags` are switched off), for
    /// instance [`IoFlags::FAST_PATH`] for 60 or 120 Hz path points.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn io_control(&mut self, flags: IoFlags) -> Result<StatusReply, DriverError> {
        self.send(IoControl { flags })
    }

    /// Start Motion to this board alone.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn start(&mut self) -> Result<StatusReply, DriverError> {
        self.send(crate::codec::StartMotion)
    }

    /// Sets the position counter (and the command position) to zero.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn reset_position(&mut self) -> Result<StatusReply, DriverError> {
        self.send(ResetPosition::ToZero)
    }

    /// Loads the position counter with `position` (Reset Position, set to a value). Send it
    /// with the motor off: the command position is not moved with it.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn set_position(&mut self, position: Counts) -> Result<StatusReply, DriverError> {
        self.send(ResetPosition::To(position))
    }

    /// Clears the latched status bits.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn clear_bits(&mut self) -> Result<StatusReply, DriverError> {
        self.send(ClearBits)
    }

    /// No Op: the board's defined status, now.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn status(&mut self) -> Result<StatusReply, DriverError> {
        self.send(NoOp)
    }

    /// Set Homing: arms the capture of the position into the Home register on the first of
    /// `flags`' conditions (a change of a limit or index pin, a position error, current
    /// limiting), with the stop it asks for; HOME_IN_PROG is set until it fires. The empty set
    /// cancels. It moves nothing: a motion towards the trigger must follow.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn set_homing(&mut self, flags: HomingFlags) -> Result<StatusReply, DriverError> {
        self.send(SetHoming { flags })
    }

    /// Read Status: `items` once, whatever the defined set is.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn read_status(&mut self, items: StatusItems) -> Result<StatusReply, DriverError> {
        self.network
            .link
            .exchange(&Request::new(self.address, ReadStatus { items }), items)
    }
}
