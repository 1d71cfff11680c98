//! Boards daisy-chained on one RS-485 bus, the mechanism they drive, and the bus's clock.
//!
//! # Timing model
//! - Time is a [`Duration`] since power-up on the bus's own clock, the one clock of the whole
//!   emulated device; nothing reads the wall clock.
//! - Every byte takes 10 bit times (8N1) at the sender's rate: host bytes queue back to back
//!   on the command pair from the moment they are written; a board receives a byte when its
//!   stop bit has arrived.
//! - Every board ticks at 1953.125 Hz, all in phase, at exact multiples of 0.512 ms. A packet
//!   completed during a cycle executes at the end of that cycle, and the reply starts then: the
//!   datasheet's latency of at most 0.51 ms (0.25 ms on average) after the last byte.
//! - At every tick the mechanism is first run up to the tick with every board's output held
//!   since the last one ([`Mechanism::run_to`]), then the boards read it.
//! - When events coincide, host bytes arrive first, then the mechanism runs, then the boards
//!   tick and execute what they received.

use std::collections::VecDeque;
use std::time::Duration;

use super::board::Board;
use super::error::EmulatorError;
use super::mechanism::{AxisDrive, Mechanism};
use super::monitor::CommandRecord;
use super::status_line::StatusLine;
use super::wire::byte_end;
use crate::codec::BaudRate;
use crate::driver::SERVO_TICK;

/// A host byte on the command pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct HostByte {
    end: Duration,
    byte: u8,
    /// The rate it was sent at, or the two it may have been sent at (the same one twice when
    /// it is known).
    bits_per_second: [u32; 2],
}

/// PIC-SERVO SC boards daisy-chained on one bus, driving one mechanism, in virtual time.
///
/// Board 0 is nearest the host; board `i`'s ADDR_IN is board `i + 1`'s ADDR_OUT, and the last
/// board's ADDR_IN is tied low, so after power-up only the last board listens and it becomes
/// address 1. Board `i` drives axis `i` of the mechanism. The host side is the [`Transport`]
/// impl (`crate::driver::Transport`).
///
/// [`Transport`]: crate::driver::Transport
pub struct Bus<M: Mechanism> {
    now: Duration,
    boards: Vec<Board>,
    plant: M,
    drives: Vec<AxisDrive>,
    /// Bus time the mechanism has been run to.
    plant_ran_to: Duration,
    next_tick: Duration,
    host_bits_per_second: u32,
    host_tx: VecDeque<HostByte>,
    host_tx_free: Duration,
    status_line: StatusLine,
    host_rx: VecDeque<u8>,
    /// Every packet the boards took since the log was last taken, if it is kept.
    commands: Option<Vec<CommandRecord>>,
    /// Boards whose transmitter is dead: they obey but never answer.
    muted: Vec<bool>,
}

impl<M: Mechanism> Bus<M> {
    /// `board_count` boards fresh from power-up on `plant`.
    ///
    /// # Errors
    /// No boards, or fewer axes of the mechanism than boards.
    pub fn new(plant: M, board_count: usize) -> Result<Self, EmulatorError> {
        if board_count == 0 {
            return Err(EmulatorError::NoBoards);
        }
        if plant.axis_count() < board_count {
            return Err(EmulatorError::TooFewAxes {
                boards: board_count,
                axes: plant.axis_count(),
            });
        }
        let boards = (0..board_count)
            .map(|index| {
                let mut board = Board::new();
                board.power_up_at(plant.inputs(index).encoder_counts);
                board
            })
            .collect();
        Ok(Self {
            now: Duration::ZERO,
            drives: vec![AxisDrive::default(); board_count],
            muted: vec![false; board_count],
            boards,
            plant,
            plant_ran_to: Duration::ZERO,
            next_tick: SERVO_TICK,
            host_bits_per_second: BaudRate::POWER_UP.bits_per_second(),
            host_tx: VecDeque::new(),
            host_tx_free: Duration::ZERO,
            status_line: StatusLine::new(),
            host_rx: VecDeque::new(),
            commands: None,
        })
    }

    // ----- accessors ------------------------------------------------------------------------

    /// Bus time since power-up.
    pub const fn now(&self) -> Duration {
        self.now
    }

    /// The boards, in chain order (0 nearest the host).
    pub fn boards(&self) -> &[Board] {
        &self.boards
    }

    /// One board, to inject a fault into it (a brown-out, a lost motor supply).
    pub fn board_mut(&mut self, index: usize) -> Option<&mut Board> {
        self.boards.get_mut(index)
    }

    /// Cuts the boards' logic supply and restores it: every board restarts as at power-up
    /// ([`Board::power_cycle`]: address 0, 19200 baud, servo off, default settings, its
    /// position counter at 0 wherever its motor stands). The mechanism is not touched.
    pub fn power_cycle_boards(&mut self) {
        for board in &mut self.boards {
            board.power_cycle();
        }
    }

    /// Kills or restores the transmitter of board `index` (out of range: nothing): a muted
    /// board still receives and obeys commands, but its replies never reach the status pair.
    pub fn set_board_muted(&mut self, index: usize, muted: bool) {
        if let Some(m) = self.muted.get_mut(index) {
            *m = muted;
        }
    }

    /// The mechanism the boards drive.
    pub const fn plant(&self) -> &M {
        &self.plant
    }

    /// The mechanism, to change it between ticks (place a load, flip a switch).
    pub fn plant_mut(&mut self) -> &mut M {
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

    /// Starts keeping a log of every packet every board takes (a group command appears once
    /// per board it reaches), in bus-time order, for [`Bus::take_commands`].
    pub fn log_commands(&mut self) {
        self.commands.get_or_insert_with(Vec::new);
    }

    /// The packets taken since the log was last taken (none unless [`Bus::log_commands`] was
    /// called); the log starts again empty.
    pub fn take_commands(&mut self) -> Vec<CommandRecord> {
        self.commands
            .as_mut()
            .map(std::mem::take)
            .unwrap_or_default()
    }

    // ----- the host side --------------------------------------------------------------------

    /// Queues `bytes` on the command pair at the host's rate, after any bytes still being sent.
    ///
    /// Choice: each byte keeps the rate the host UART had when it was written.
    pub fn send(&mut self, bytes: &[u8]) {
        self.send_at(bytes, [self.host_bits_per_second; 2]);
    }

    /// [`Bus::send`] for bytes that were sent at the host's rate or at `other_bits_per_second`,
    /// it is not known which: each is framed by a board at either, and timed at the slower.
    ///
    /// Choice, for a host port whose rate changed among bytes read together (a pseudo-terminal
    /// says that its setting changed, not where among the bytes it did): the bytes of that
    /// one read may be the last at the old rate (a Set Baud the server was late to read) or
    /// the first at the new one (a host that writes at once after switching). The slower
    /// rate's spacing keeps what follows a late Set Baud out of the servo tick in which it
    /// runs as far as the two rates allow (the gap the host left after it is lost in the late
    /// read); bytes that arrive in that tick break the Set Baud.
    pub fn send_at_either(&mut self, bytes: &[u8], other_bits_per_second: u32) {
        self.send_at(bytes, [self.host_bits_per_second, other_bits_per_second]);
    }

    fn send_at(&mut self, bytes: &[u8], bits_per_second: [u32; 2]) {
        let start = self.host_tx_free.max(self.now);
        let timing = bits_per_second[0].min(bits_per_second[1]);
        for (index, &byte) in bytes.iter().enumerate() {
            let end = byte_end(start, index, timing);
            self.host_tx.push_back(HostByte {
                end,
                byte,
                bits_per_second,
            });
            self.host_tx_free = end;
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
            .deliver(self.now, self.host_bits_per_second, &mut self.host_rx);
    }

    // ----- time -----------------------------------------------------------------------------

    /// Lets `duration` pass.
    pub fn advance(&mut self, duration: Duration) {
        self.advance_to(self.now.saturating_add(duration));
    }

    /// The time of the next event: a host byte arriving, a tick, a reply byte completing.
    pub(super) fn next_event(&self) -> Duration {
        let host_byte = self.host_tx.front().map_or(Duration::MAX, |byte| byte.end);
        let reply_byte = self.status_line.next_end().unwrap_or(Duration::MAX);
        host_byte.min(reply_byte).min(self.next_tick)
    }

    /// Lets time pass until `time` since power-up (nothing happens if that is not later).
    pub fn advance_to(&mut self, time: Duration) {
        loop {
            let host_byte = self.host_tx.front().map_or(Duration::MAX, |byte| byte.end);
            let next = host_byte.min(self.next_tick);
            if next > time {
                break;
            }
            self.now = next;
            while let Some(byte) = self.host_tx.front().copied() {
                if byte.end != self.now {
                    break;
                }
                self.host_tx.pop_front();
                self.host_byte_arrives(byte);
            }
            if self.next_tick == self.now {
                self.plant.run_to(self.plant_ran_to, self.now, &self.drives);
                self.plant_ran_to = self.now;
                self.tick_boards();
                self.next_tick += SERVO_TICK;
            }
        }
        self.now = self.now.max(time);
    }

    /// A host byte reaches every board: replies stop, and each board whose ADDR_IN is low
    /// receives it, framed if it is at the byte's rate.
    fn host_byte_arrives(&mut self, byte: HostByte) {
        self.status_line.preempt(self.now);
        let last = self.boards.len() - 1;
        for index in 0..self.boards.len() {
            let addr_in_low = index == last || self.boards[index + 1].addr_out_low();
            if !addr_in_low {
                continue;
            }
            let board = &mut self.boards[index];
            if byte
                .bits_per_second
                .contains(&board.baud().bits_per_second())
            {
                board.receive_byte(byte.byte);
            } else {
                board.receive_unframed();
            }
        }
    }

    fn tick_boards(&mut self) {
        for (axis, board) in self.boards.iter_mut().enumerate() {
            let report = board.tick(self.plant.inputs(axis));
            self.drives[axis] = report.drive;
            if let (Some(command), Some(log)) = (report.command, self.commands.as_mut()) {
                log.push(CommandRecord {
                    time: self.now,
                    board: axis,
                    command,
                });
            }
            if let Some(reply) = report.reply
                && !self.muted[axis]
            {
                self.status_line
                    .transmit(self.now, board.baud().bits_per_second(), reply.bytes());
            }
        }
    }
}
