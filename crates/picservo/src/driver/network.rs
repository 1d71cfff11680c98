//! The bus as a whole: start-up and addressing down the daisy chain, the bus speed, the
//! coordination group, and the per-axis handles.

use std::time::Duration;

use crate::codec::{
    Address, BaudRate, ClearBits, DefineStatus, DeviceId, GroupAddress, HardReset, LoadTrajectory,
    NoOp, ReadStatus, Request, SetAddress, SetBaud, StartMotion, StatusItems, StatusReply,
    StopFlags, StopMotor,
};

use super::axis::BoardHandle;
use super::error::DriverError;
use super::find::assign_address;
use super::link::{Link, LinkStats};
use super::timing::{Timing, wire_time};
use super::transport::{Clock, Transport};

/// Speed of every board after power-up or reset.
pub const POWER_UP_BAUD: u32 = 19_200;

/// The highest individual address the library hands out; the chain is searched up to here.
pub const MAX_BOARDS: u8 = 32;

/// How the network is brought up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NetworkConfig {
    /// How many boards must answer (NURSE: 2, one per motor).
    pub axes: usize,
    /// Bus speed after initialisation.
    pub bits_per_second: u32,
    /// Status items every reply carries from then on.
    pub status_items: StatusItems,
    /// The group every board joins, led by the first axis, for coordinated starts.
    pub group: GroupAddress,
}

impl NetworkConfig {
    /// Two axes at 115200 baud, each reply carrying position, current, velocity, auxiliary
    /// status and position error (12 bytes).
    pub const NURSE: NetworkConfig = NetworkConfig {
        axes: 2,
        bits_per_second: 115_200,
        status_items: StatusItems::POSITION
            .union(StatusItems::CURRENT_SENSE)
            .union(StatusItems::VELOCITY)
            .union(StatusItems::AUX_STATUS)
            .union(StatusItems::POSITION_ERROR),
        group: match GroupAddress::new(0x80) {
            Some(g) => g,
            None => unreachable!(),
        },
    };
}

/// A board found on the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BoardInfo {
    /// Its individual address (1 is the board furthest from the host).
    pub address: Address,
    /// Module type and firmware version it reported.
    pub device: DeviceId,
}

/// An initialised PIC-SERVO network. Axis i is the board at address i + 1: the datasheet's
/// chain hands address 1 to the board furthest from the host, so wire M1's board last.
pub struct Network<T: Transport> {
    pub(super) link: Link<T>,
    boards: Vec<BoardInfo>,
    pub(super) items: StatusItems,
    group: GroupAddress,
    /// Whether the boards have left group 0xFF for `group`.
    grouped: bool,
}

impl<T: Transport> Network<T> {
    /// Brings up the bus as the datasheet and Kerr's `NmcInit` do: nulls to resynchronise,
    /// Hard Reset to every board, addresses 1, 2, ... handed down the chain until nobody
    /// answers, each board's type checked, then the bus speed raised, every board put in the
    /// coordination group (first axis leading) and the status items defined.
    ///
    /// `transport` must be at 19200 baud, the boards' power-up speed.
    ///
    /// # Errors
    /// A link failure, the wrong number of boards, a board that is not a PIC-SERVO SC, or an
    /// unsupported speed.
    pub fn init(transport: T, config: &NetworkConfig, timing: Timing) -> Result<Self, DriverError> {
        let target = BaudRate::from_bits_per_second(config.bits_per_second).ok_or(
            DriverError::UnsupportedBaud {
                bits_per_second: config.bits_per_second,
            },
        )?;
        let mut link = Link::new(transport, POWER_UP_BAUD, timing);
        let everyone = Address::UNIVERSAL;
        link.resync(HardReset.into_code(), everyone.get())?;
        link.send_unanswered(&Request::new(everyone, HardReset))?;
        link.transport_mut().delay(timing.reset_settle);
        link.resync(HardReset.into_code(), everyone.get())?;

        let mut boards = Self::address_chain(&mut link)?;
        if boards.len() != config.axes {
            Self::reset_at_other_speeds(&mut link, timing)?;
            boards = Self::address_chain(&mut link)?;
        }
        if boards.len() != config.axes {
            return Err(DriverError::BoardCount {
                expected: config.axes,
                found: boards.len(),
            });
        }
        let mut network = Self {
            link,
            boards,
            items: StatusItems::empty(),
            group: config.group,
            grouped: false,
        };
        network.set_bus_speed(target)?;
        network.form_group()?;
        network.define_status(config.status_items)?;
        Ok(network)
    }

    /// Sends the Hard Reset at every speed but the power-up one, then returns to it: boards
    /// that a host left at another speed without closing the bus (a killed process, a computer
    /// that lost power mid-run) hear nothing at 19200 baud, and may still hold their last goal
    /// with the servo on. A reset switches their motors off and brings them back to address 0
    /// at 19200 baud. Kerr's `NmcInit` resets at 19200 only; this runs only when fewer or
    /// more boards than expected answered there (some may be at another speed).
    fn reset_at_other_speeds(link: &mut Link<T>, timing: Timing) -> Result<(), DriverError> {
        let everyone = Address::UNIVERSAL;
        let reset = HardReset.into_code();
        for rate in BaudRate::ALL {
            if rate == BaudRate::POWER_UP {
                continue;
            }
            link.set_bits_per_second(rate.bits_per_second(), reset)?;
            link.resync(reset, everyone.get())?;
            link.send_unanswered(&Request::new(everyone, HardReset))?;
            link.transport_mut().delay(timing.reset_settle);
        }
        // And once more at the power-up speed, for the boards that did answer there: the
        // address chain starts again from all of them at address 0.
        link.set_bits_per_second(POWER_UP_BAUD, reset)?;
        link.resync(reset, everyone.get())?;
        link.send_unanswered(&Request::new(everyone, HardReset))?;
        link.transport_mut().delay(timing.reset_settle);
        link.resync(reset, everyone.get())
    }

    /// Hands out addresses 1, 2, ... to whichever board is at the power-up address 0 (each
    /// Set Address lowers ADDR_OUT and so enables the next board), until nobody answers. A
    /// damaged reply to a Set Address is settled by reading the new address back
    /// ([`assign_address`]), never by sending it again blindly.
    fn address_chain(link: &mut Link<T>) -> Result<Vec<BoardInfo>, DriverError> {
        let mut boards = Vec::new();
        for number in 1..=MAX_BOARDS {
            let address = Address::new(number);
            // After a reset only the status byte is defined, so the reply is 2 bytes.
            if !assign_address(link, address, StatusItems::empty(), true)? {
                break;
            }
            let id = link.exchange(
                &Request::new(
                    address,
                    ReadStatus {
                        items: StatusItems::DEVICE_ID,
                    },
                ),
                StatusItems::DEVICE_ID,
            )?;
            let device = id.device.expect("a DEVICE_ID reply carries the device id");
            if !device.is_picservo_sc() {
                return Err(DriverError::WrongModule {
                    address: number,
                    device,
                });
            }
            boards.push(BoardInfo { address, device });
        }
        Ok(boards)
    }

    /// Moves the whole bus to `rate`: [`Network::switch_bus_speed`], then a No Op to each
    /// board to prove it followed.
    fn set_bus_speed(&mut self, rate: BaudRate) -> Result<(), DriverError> {
        if self.switch_bus_speed(rate)? {
            for board in self.boards.clone() {
                self.link
                    .exchange(&Request::new(board.address, NoOp), self.items)?;
            }
        }
        Ok(())
    }

    /// Set Baud to every board at once (nobody answers), the wait, the host port switched and
    /// its input flushed. Returns whether the speed changed.
    fn switch_bus_speed(&mut self, rate: BaudRate) -> Result<bool, DriverError> {
        if rate.bits_per_second() == self.link.bits_per_second() {
            return Ok(false);
        }
        let command = SetBaud { rate };
        self.link
            .send_unanswered(&Request::new(self.everyone(), command))?;
        self.link
            .set_bits_per_second(rate.bits_per_second(), command.into_code())?;
        self.link
            .transport_mut()
            .clear_input()
            .map_err(|source| DriverError::Transport {
                command: command.into_code(),
                address: self.everyone().get(),
                source,
            })?;
        Ok(true)
    }

    /// The address every board obeys without answering: group 0xFF until the coordination
    /// group is formed; after that the group itself, whose leader does not answer Set Baud.
    fn everyone(&self) -> Address {
        if self.grouped {
            Address::from(self.group)
        } else {
            Address::from(GroupAddress::ALL)
        }
    }

    /// A network of `boards` that are at `config`'s rate with its status items defined, in
    /// group 0xFF: what [`Network::find`] has brought them to.
    pub(super) fn from_found(
        link: Link<T>,
        boards: Vec<BoardInfo>,
        config: &NetworkConfig,
    ) -> Self {
        Self {
            link,
            boards,
            items: config.status_items,
            group: config.group,
            grouped: false,
        }
    }

    /// Puts every board in the coordination group, the first axis's board as its leader, so
    /// that a group command reaches all of them and exactly one answers. Each Set Address
    /// keeps the board's own address, so it is safe to repeat after a lost reply.
    pub(super) fn form_group(&mut self) -> Result<(), DriverError> {
        for (i, board) in self.boards.clone().iter().enumerate() {
            let join = SetAddress {
                address: board.address,
                group: self.group,
                leader: i == 0,
            };
            self.link
                .exchange(&Request::new(board.address, join), self.items)?;
        }
        self.grouped = true;
        Ok(())
    }

    /// Makes every reply from now on carry `items`. Define Status takes effect in its own
    /// reply.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn define_status(&mut self, items: StatusItems) -> Result<(), DriverError> {
        for board in self.boards.clone() {
            self.link
                .exchange(&Request::new(board.address, DefineStatus { items }), items)?;
        }
        self.items = items;
        Ok(())
    }

    /// The boards, axis 0 first.
    #[must_use]
    pub fn boards(&self) -> &[BoardInfo] {
        &self.boards
    }

    /// The status items every reply carries.
    #[must_use]
    pub const fn status_items(&self) -> StatusItems {
        self.items
    }

    /// The bus speed now.
    #[must_use]
    pub const fn bits_per_second(&self) -> u32 {
        self.link.bits_per_second()
    }

    /// What the link has done so far (exchanges, retries, bytes).
    #[must_use]
    pub const fn link_stats(&self) -> LinkStats {
        self.link.stats()
    }

    /// The transport underneath (its clock, on a simulated bus its plant).
    #[must_use]
    pub const fn transport(&self) -> &T {
        self.link.transport()
    }

    /// The transport underneath, mutably.
    pub fn transport_mut(&mut self) -> &mut T {
        self.link.transport_mut()
    }

    /// A handle on axis `axis` (0 = motor M1).
    ///
    /// # Errors
    /// [`DriverError::NoSuchAxis`].
    pub fn axis(&mut self, axis: usize) -> Result<BoardHandle<'_, T>, DriverError> {
        let address = self
            .boards
            .get(axis)
            .ok_or(DriverError::NoSuchAxis {
                axis,
                axes: self.boards.len(),
            })?
            .address;
        Ok(BoardHandle::new(self, address))
    }

    /// Loads one trajectory per axis without starting it (START_NOW is cleared), then starts
    /// them all with one group Start Motion, so both motors begin in the same servo tick.
    /// Returns each axis's reply to its load (its status just before the start), axis 0 first.
    ///
    /// # Errors
    /// A failed exchange, or a trajectory count different from the axis count.
    pub fn move_together(
        &mut self,
        trajectories: &[LoadTrajectory],
    ) -> Result<Vec<StatusReply>, DriverError> {
        self.move_together_then(trajectories, |_, reply| reply)
    }

    /// [`Network::move_together`], turning each load's reply into `R` as it arrives.
    fn move_together_then<R>(
        &mut self,
        trajectories: &[LoadTrajectory],
        mut each: impl FnMut(&Self, StatusReply) -> R,
    ) -> Result<Vec<R>, DriverError> {
        if trajectories.len() != self.boards.len() {
            return Err(DriverError::NoSuchAxis {
                axis: trajectories.len(),
                axes: self.boards.len(),
            });
        }
        let mut replies = Vec::with_capacity(trajectories.len());
        for (axis, trajectory) in trajectories.iter().enumerate() {
            let mut buffered = *trajectory;
            buffered
                .flags
                .remove(crate::codec::TrajectoryFlags::START_NOW);
            let reply = self.axis(axis)?.load_trajectory(buffered)?;
            replies.push(each(self, reply));
        }
        self.start_group()?;
        Ok(replies)
    }

    /// Group Start Motion: every board runs its buffered trajectory; the leader answers.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn start_group(&mut self) -> Result<StatusReply, DriverError> {
        self.link.exchange(
            &Request::new(Address::from(self.group), StartMotion),
            self.items,
        )
    }

    /// Group Start Path (Add Path Points with no points): every board starts its buffered path
    /// in the same servo tick; the leader answers. Not repeated after a lost reply.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn start_path_group(&mut self) -> Result<StatusReply, DriverError> {
        self.link.exchange(
            &Request::new(Address::from(self.group), crate::codec::StartPath),
            self.items,
        )
    }

    /// Turns every motor off (servo off, PWM 0, amplifier kept enabled so the board still
    /// answers). Tries every axis even if one fails, and reports the first failure.
    ///
    /// # Errors
    /// The first axis that could not be reached.
    pub fn all_motors_off(&mut self) -> Result<(), DriverError> {
        let mut first_error = None;
        for axis in 0..self.boards.len() {
            let result = self.axis(axis).and_then(|mut a| a.motor_off().map(drop));
            if let Err(e) = result {
                first_error.get_or_insert(e);
            }
        }
        first_error.map_or(Ok(()), Err)
    }

    /// The position counter of every board, axis 0 first (Read Status, whatever items the
    /// network defines).
    ///
    /// # Errors
    /// A failed exchange.
    pub fn read_positions(&mut self) -> Result<Vec<i32>, DriverError> {
        (0..self.boards.len())
            .map(|axis| {
                let reply = self.axis(axis)?.read_status(StatusItems::POSITION)?;
                Ok(reply.position.map_or(0, |p| p.get()))
            })
            .collect()
    }

    /// Clears the latched status bits of every board.
    ///
    /// # Errors
    /// A failed exchange.
    pub fn clear_all(&mut self) -> Result<(), DriverError> {
        for board in self.boards.clone() {
            self.link
                .exchange(&Request::new(board.address, ClearBits), self.items)?;
        }
        Ok(())
    }

    /// Gives the transport back and leaves the boards exactly as they are, motors included: what
    /// a process killed now leaves behind (for tests of [`Network::find`]), or a bus handed to
    /// another owner.
    #[must_use]
    pub fn into_transport(self) -> T {
        self.link.into_transport()
    }

    /// Leaves the bus as the library recommends: motors off, every board back at 19200 baud
    /// (so the next program finds them), and returns the transport.
    ///
    /// # Errors
    /// The motors could not be turned off; the baud change is attempted anyway.
    pub fn close(mut self) -> Result<T, (DriverError, T)> {
        let off = self.all_motors_off();
        let slow = BaudRate::from_bits_per_second(POWER_UP_BAUD).expect("19200 is a board rate");
        // No No Op check on the way out: the next program finds the boards at 19200 or resets them.
        let back = self.switch_bus_speed(slow).map(drop);
        let transport = self.link.into_transport();
        match off.and(back) {
            Ok(()) => Ok(transport),
            Err(e) => Err((e, transport)),
        }
    }

    /// Turns the motors off with a smooth stop first: each axis decelerates at its programmed
    /// acceleration, the driver waits until both report MOVE_DONE (or `timeout` passes on the
    /// transport's clock), then the motors are switched off. The safe way down after a fault.
    ///
    /// # Errors
    /// A failed exchange; the motors are switched off in any case where the bus still answers.
    pub fn stop_smoothly(&mut self, timeout: Duration) -> Result<(), DriverError> {
        let smooth = StopMotor::new(StopFlags::AMP_ENABLE | StopFlags::SMOOTH);
        let mut result = Ok(());
        for axis in 0..self.boards.len() {
            if let Err(e) = self.axis(axis).and_then(|mut a| a.stop(smooth).map(drop)) {
                result = Err(e);
            }
        }
        if result.is_ok() {
            result = self.wait_all_done(timeout);
        }
        let off = self.all_motors_off();
        result.and(off)
    }

    /// Polls every axis until all report MOVE_DONE or `timeout` passes.
    fn wait_all_done(&mut self, timeout: Duration) -> Result<(), DriverError> {
        let poll = Duration::from_millis(5);
        let mut waited = Duration::ZERO;
        loop {
            let mut all_done = true;
            for axis in 0..self.boards.len() {
                all_done &= self
                    .axis(axis)?
                    .status()?
                    .status
                    .contains(crate::codec::StatusFlags::MOVE_DONE);
            }
            if all_done || waited >= timeout {
                return Ok(());
            }
            self.link.transport_mut().delay(poll);
            waited += poll;
        }
    }
}

/// The code of a command value, for error messages before it is wrapped in a request.
trait IntoCode {
    fn into_code(self) -> crate::codec::CommandCode;
}

/// A board's reply, and when the board took the status it reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampled {
    /// The reply.
    pub reply: StatusReply,
    /// When the board sampled it, on the transport's clock: the reply's arrival less its own
    /// time on the wire.
    pub at: Duration,
}

impl<T: Transport + Clock> Network<T> {
    /// When a reply that has just arrived was sampled by its board.
    fn sampled_now(&self) -> Duration {
        let on_the_wire = wire_time(self.items.reply_len(), self.bits_per_second());
        self.link.transport().now().saturating_sub(on_the_wire)
    }

    /// One exchange with `axis` (`exchange` sends a command through its handle), with when
    /// the board sampled the status it replied with.
    ///
    /// # Errors
    /// A failed exchange, or no such axis.
    pub fn sampled(
        &mut self,
        axis: usize,
        exchange: impl FnOnce(&mut BoardHandle<'_, T>) -> Result<StatusReply, DriverError>,
    ) -> Result<Sampled, DriverError> {
        let reply = exchange(&mut self.axis(axis)?)?;
        Ok(Sampled {
            reply,
            at: self.sampled_now(),
        })
    }

    /// The status of `axis` (No Op), with when the board sampled it.
    ///
    /// # Errors
    /// A failed exchange, or no such axis.
    pub fn status_sampled(&mut self, axis: usize) -> Result<Sampled, DriverError> {
        self.sampled(axis, |board| board.status())
    }

    /// [`Network::move_together`], with when each board sampled the status it replied with.
    ///
    /// # Errors
    /// As [`Network::move_together`].
    pub fn move_together_sampled(
        &mut self,
        trajectories: &[LoadTrajectory],
    ) -> Result<Vec<Sampled>, DriverError> {
        self.move_together_then(trajectories, |network, reply| Sampled {
            reply,
            at: network.sampled_now(),
        })
    }
}

impl<C: Into<crate::codec::Command>> IntoCode for C {
    fn into_code(self) -> crate::codec::CommandCode {
        self.into().code()
    }
}
