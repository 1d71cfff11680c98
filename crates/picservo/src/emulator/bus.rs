//! Boards daisy-chained on one RS-485 bus, a plant, and a virtual clock.
//!
//! # Timing model
//! - Time is an integer count of nanoseconds from power-up; nothing reads the wall clock.
//! - Every byte takes 10 bit times (8N1) at the sender's rate: host bytes queue back to back
//!   on the command pair from the moment they are written; a board receives a byte when its
//!   stop bit has arrived.
//! - Every board ticks at 1953.125 Hz, all in phase, at exact multiples of 0.512 ms. A packet
//!   completed during a cycle executes at the end of that cycle, and the reply starts then: the
//!   datasheet's latency of at most 0.51 ms (0.25 ms on average) after the last byte.
//! - The plant steps at its own period (default: one servo tick), with every board's output
//!   held since its last tick.
//! - When events coincide, host bytes arrive first, then the plant steps, then the boards tick
//!   (reading the stepped plant) and execute what they received.

use std::collections::VecDeque;
use std::time::Duration;

use super::board::{Board, BoardInputs};
use super::error::EmulatorError;
use super::monitor::{BusMonitor, CommandRecord};
use super::plant::{AxisDrive, Plant};
use super::status_line::StatusLine;
use super::wire::{SERVO_TICK_NS, byte_end_ns};
use crate::codec::BaudRate;

/// How a bus runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BusConfig {
    /// Time between plant steps.
    pub plant_step: Duration,
}

impl BusConfig {
    /// One plant step per servo tick (0.512 ms).
    pub const DEFAULT: Self = Self {
        plant_step: Duration::from_nanos(SERVO_TICK_NS),
    };
}

impl Default for BusConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A host byte on the command pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct HostByte {
    end_ns: u64,
    byte: u8,
    bits_per_second: u32,
}

/// PIC-SERVO SC boards daisy-chained on one bus, driving one plant, in virtual time.
///
/// Board 0 is nearest the host; board `i`'s ADDR_IN is board `i + 1`'s ADDR_OUT, and the last
/// board's ADDR_IN is tied low, so after power-up only the last board listens and it becomes
/// address 1. Board `i` drives plant axis `i`. The host side is the [`Transport`] impl
/// (`crate::driver::Transport`).
///
/// [`Transport`]: crate::driver::Transport
pub struct Bus<P: Plant> {
    now_ns: u64,
    boards: Vec<Board>,
    plant: P,
    drives: Vec<AxisDrive>,
    plant_step_ns: u64,
    next_plant_ns: u64,
    next_tick_ns: u64,
    host_bits_per_second: u32,
    host_tx: VecDeque<HostByte>,
    host_tx_free_ns: u64,
    status_line: StatusLine,
    host_rx: VecDeque<u8>,
    monitor: Option<Box<dyn BusMonitor + Send>>,
    /// Boards whose transmitter is dead: they obey but never answer.
    muted: Vec<bool>,
}

impl<P: Plant> Bus<P> {
    /// `board_count` boards fresh from power-up on `plant`, with the default configuration.
    ///
    /// # Errors
    /// No boards, or fewer plant axes than boards.
    pub fn new(plant: P, board_count: usize) -> Result<Self, EmulatorError> {
        let boards = (0..board_count).map(|_| Board::new()).collect();
        Self::with_boards(plant, boards, BusConfig::DEFAULT)
    }

    /// These boards, in chain order (index 0 nearest the host), on `plant`.
    ///
    /// # Errors
    /// No boards, fewer plant axes than boards, or a zero plant step.
    pub fn with_boards(
        plant: P,
        boards: Vec<Board>,
        config: BusConfig,
    ) -> Result<Self, EmulatorError> {
        if boards.is_empty() {
            return Err(EmulatorError::NoBoards);
        }
        if plant.axis_count() < boards.len() {
            return Err(EmulatorError::TooFewAxes {
                boards: boards.len(),
                axes: plant.axis_count(),
            });
        }
        let mut boards = boards;
        for (index, board) in boards.iter_mut().enumerate() {
            board.power_up_at(plant.encoder_counts(index));
        }
        let plant_step_ns = u64::try_from(config.plant_step.as_nanos()).unwrap_or(u64::MAX);
        if plant_step_ns == 0 {
            return Err(EmulatorError::ZeroPlantStep);
        }
        Ok(Self {
            now_ns: 0,
            drives: vec![AxisDrive::default(); boards.len()],
            muted: vec![false; boards.len()],
            boards,
            plant,
            plant_step_ns,
            next_plant_ns: plant_step_ns,
            next_tick_ns: SERVO_TICK_NS,
            host_bits_per_second: BaudRate::POWER_UP.bits_per_second(),
            host_tx: VecDeque::new(),
            host_tx_free_ns: 0,
            status_line: StatusLine::new(),
            host_rx: VecDeque::new(),
            monitor: None,
        })
    }

    // ----- accessors ------------------------------------------------------------------------

    /// Bus time since power-up.
    pub fn now(&self) -> Duration {
        Duration::from_nanos(self.now_ns)
    }

    /// The boards, in chain order (0 nearest the host).
    pub fn boards(&self) -> &[Board] {
        &self.boards
    }

    /// One board, to inject a fault into it (a brown-out, a lost motor supply).
    pub fn board_mut(&mut self, index: usize) -> Option<&mut Board> {
        self.boards.get_mut(index)
    }

    /// Kills or restores the transmitter of board `index` (out of range: nothing): a muted
    /// board still receives and obeys commands, but its replies never reach the status pair.
    pub fn set_board_muted(&mut self, index: usize, muted: bool) {
        if let Some(m) = self.muted.get_mut(index) {
            *m = muted;
        }
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The plant, to change it between steps (place a load, flip a switch).
    pub fn plant_mut(&mut self) -> &mut P {
        &mut self.plant
    }

    /// The host UART's bit rate.
    pub const fn host_bits_per_second(&self) -> u32 {
        self.host_bits_per_second
    }

    /// Replies that collided on the status pair since power-up.
    pub const fn collisions(&self) -> u64 {
        self.status_line.collisions()
    }

    /// Reply bytes dropped because the host pre-empted them, since power-up.
    pub const fn preempted_reply_bytes(&self) -> u64 {
        self.status_line.preempted_bytes()
    }

    /// Installs `monitor`, replacing any other; it sees every packet every board takes.
    pub fn set_monitor(&mut self, monitor: impl BusMonitor + Send + 'static) {
        self.monitor = Some(Box::new(monitor));
    }

    // ----- the host side --------------------------------------------------------------------

    /// Queues `bytes` on the command pair at the host's rate, after any bytes still being sent.
    ///
    /// Choice: each byte keeps the rate the host UART had when it was written.
    pub fn send(&mut self, bytes: &[u8]) {
        let start_ns = self.host_tx_free_ns.max(self.now_ns);
        for (index, &byte) in bytes.iter().enumerate() {
            let end_ns = byte_end_ns(start_ns, index, self.host_bits_per_second);
            self.host_tx.push_back(HostByte {
                end_ns,
                byte,
                bits_per_second: self.host_bits_per_second,
            });
            self.host_tx_free_ns = end_ns;
        }
    }

    /// Moves the reply bytes that have arrived by now into `buf`; returns how many.
    pub fn take_received(&mut self, buf: &mut [u8]) -> usize {
        self.deliver();
        let count = buf.len().min(self.host_rx.len());
        for (slot, byte) in buf.iter_mut().zip(self.host_rx.drain(..count)) {
            *slot = byte;
        }
        count
    }

    /// Sets the host UART's rate (bytes already received keep the old one).
    pub fn set_host_bits_per_second(&mut self, bits_per_second: u32) {
        self.deliver();
        self.host_bits_per_second = bits_per_second;
    }

    /// Throws away the reply bytes received and not yet taken (not those still in flight).
    pub fn clear_received(&mut self) {
        self.deliver();
        self.host_rx.clear();
    }

    /// Whether received bytes wait to be taken.
    pub fn has_received(&mut self) -> bool {
        self.deliver();
        !self.host_rx.is_empty()
    }

    fn deliver(&mut self) {
        self.status_line
            .deliver(self.now_ns, self.host_bits_per_second, &mut self.host_rx);
    }

    // ----- time -----------------------------------------------------------------------------

    /// Lets `duration` pass.
    pub fn advance(&mut self, duration: Duration) {
        let duration_ns = u64::try_from(duration.as_nanos()).unwrap_or(u64::MAX);
        self.advance_to_ns(self.now_ns.saturating_add(duration_ns));
    }

    /// Lets time pass until `time` since power-up (nothing happens if that is not later).
    pub fn advance_to(&mut self, time: Duration) {
        self.advance_to_ns(u64::try_from(time.as_nanos()).unwrap_or(u64::MAX));
    }

    /// Bus time since power-up, in nanoseconds.
    pub(super) const fn clock_ns(&self) -> u64 {
        self.now_ns
    }

    /// The time of the next event (a host byte arriving, a plant step, a tick, a reply byte
    /// completing), in nanoseconds.
    pub(super) fn next_event_ns(&self) -> u64 {
        let host_byte = self.host_tx.front().map_or(u64::MAX, |byte| byte.end_ns);
        let reply_byte = self.status_line.next_end_ns().unwrap_or(u64::MAX);
        host_byte
            .min(reply_byte)
            .min(self.next_plant_ns)
            .min(self.next_tick_ns)
    }

    pub(super) fn advance_to_ns(&mut self, target_ns: u64) {
        loop {
            let host_byte = self.host_tx.front().map_or(u64::MAX, |byte| byte.end_ns);
            let next_ns = host_byte.min(self.next_plant_ns).min(self.next_tick_ns);
            if next_ns > target_ns {
                break;
            }
            self.now_ns = next_ns;
            while let Some(byte) = self.host_tx.front().copied() {
                if byte.end_ns != self.now_ns {
                    break;
                }
                self.host_tx.pop_front();
                self.host_byte_arrives(byte);
            }
            if self.next_plant_ns == self.now_ns {
                self.plant
                    .step(Duration::from_nanos(self.plant_step_ns), &self.drives);
                self.next_plant_ns += self.plant_step_ns;
            }
            if self.next_tick_ns == self.now_ns {
                self.tick_boards();
                self.next_tick_ns += SERVO_TICK_NS;
            }
        }
        self.now_ns = self.now_ns.max(target_ns);
    }

    /// A host byte reaches every board: replies stop, and each board whose ADDR_IN is low
    /// receives it, framed if it is at the byte's rate.
    fn host_byte_arrives(&mut self, byte: HostByte) {
        self.status_line.preempt(self.now_ns);
        let last = self.boards.len() - 1;
        for index in 0..self.boards.len() {
            let addr_in_low = index == last || self.boards[index + 1].addr_out_low();
            if !addr_in_low {
                continue;
            }
            let board = &mut self.boards[index];
            if board.baud().bits_per_second() == byte.bits_per_second {
                board.receive_byte(byte.byte);
            } else {
                board.receive_unframed();
            }
        }
    }

    fn tick_boards(&mut self) {
        for (axis, board) in self.boards.iter_mut().enumerate() {
            let inputs = BoardInputs {
                encoder_counts: self.plant.encoder_counts(axis),
                current_sense: self.plant.current_sense(axis),
                pins: self.plant.axis_inputs(axis),
            };
            let report = board.tick(inputs);
            self.drives[axis] = report.drive;
            if let (Some(command), Some(monitor)) = (report.command, self.monitor.as_mut()) {
                monitor.on_command(&CommandRecord {
                    time: Duration::from_nanos(self.now_ns),
                    board: axis,
                    command,
                });
            }
            if let Some(reply) = report.reply
                && !self.muted[axis]
            {
                self.status_line.transmit(
                    self.now_ns,
                    board.baud().bits_per_second(),
                    reply.bytes(),
                );
            }
        }
    }
}
