//! One PIC-SERVO SC chip: its UART and receive state machine, its place in the address chain,
//! its addresses and group, the servo firmware and the status it reports.
//!
//! A [`Board`] does not know the time. Its owner (the [`Bus`](super::Bus)) gives it every byte
//! that arrives while its ADDR_IN is low ([`Board::receive_byte`], or
//! [`Board::receive_unframed`] for a byte sent at another baud rate) and calls
//! [`Board::tick`] every 0.512 ms with what the encoder and the pins read. A complete packet for
//! this board waits for the end of the servo cycle, as on the chip; the tick runs the firmware,
//! then executes the waiting command and returns the status reply, if one is due.

mod execute;
mod status;

use nurse_controller::firmware::{Servo, StopCommand, StopMode, TickInput};

use super::homing::{Homing, HomingInputs};
use super::mechanism::{AxisDrive, BoardInputs};
use super::receiver::{ReceivedPacket, Receiver};
use crate::codec::{
    Address, BaudRate, CmdByte, CommandCode, DeviceId, DeviceType, GroupAddress, IoFlags,
    MAX_REPLY_LEN, StatusFlags, StatusItems,
};

pub use execute::{Addressing, ReceivedCommand};

/// The device-id item this emulator reports: type 0 (PIC-SERVO), version 10.
///
/// Choice: the datasheet sells the SC as "version 10" (parts KAE-T0V10-DP/SO) and Kerr's
/// library treats versions 10–20 as the SC's command set; the byte of later revisions is not
/// documented, so 10 it is.
pub const PIC_SERVO_SC_DEVICE_ID: DeviceId = DeviceId {
    device_type: DeviceType::PIC_SERVO,
    version: 10,
};

/// A status reply ready for the status pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reply {
    bytes: [u8; MAX_REPLY_LEN],
    len: usize,
}

impl Reply {
    /// The reply's bytes, status byte to checksum.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

/// What one servo tick of a board produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TickReport {
    /// The output stage for the next plant steps.
    pub drive: AxisDrive,
    /// The command executed (or refused) at the end of this cycle, if one was waiting.
    pub command: Option<ReceivedCommand>,
    /// The status reply to send now, if the command is answered.
    pub reply: Option<Reply>,
}

/// Whether `cmd` is the simple Hard Reset (`0F`), the one command every SC obeys at the
/// universal address 0xFF whatever its group.
const fn is_simple_hard_reset(cmd: CmdByte) -> bool {
    matches!(cmd.code(), CommandCode::HardReset) && cmd.data_len() == 0
}

/// A complete packet for this board, waiting for the end of the servo cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Pending {
    packet: ReceivedPacket,
    addressing: Addressing,
}

/// One emulated PIC-SERVO SC.
#[derive(Clone, Debug)]
pub struct Board {
    device: DeviceId,
    receiver: Receiver,
    pending: Option<Pending>,
    address: Address,
    group: GroupAddress,
    leader: bool,
    addr_out_low: bool,
    baud: BaudRate,
    defined_items: StatusItems,
    servo: Servo,
    /// Position counter − encoder counter, set by Reset Position.
    position_offset_counts: i32,
    position_counts: i32,
    home_counts: i32,
    homing: Homing,
    io: IoFlags,
    step_multiplier: u8,
    /// The last packet for this board had a bad checksum or a framing error.
    checksum_error: bool,
    position_wrapped: bool,
    last_inputs: BoardInputs,
    drive: AxisDrive,
    /// The motor supply on the amplifier (sensed on VOLT_SENSE, reported as `POWER_ON`).
    supply_on: bool,
}

impl Default for Board {
    fn default() -> Self {
        Self::new()
    }
}

impl Board {
    /// A board at power-up, reporting [`PIC_SERVO_SC_DEVICE_ID`].
    pub fn new() -> Self {
        Self::with_device_id(PIC_SERVO_SC_DEVICE_ID)
    }

    /// A board at power-up that reports `device` in the device-id item.
    pub fn with_device_id(device: DeviceId) -> Self {
        Self {
            device,
            receiver: Receiver::new(),
            pending: None,
            address: Address::POWER_UP,
            group: GroupAddress::ALL,
            leader: false,
            addr_out_low: false,
            baud: BaudRate::POWER_UP,
            defined_items: StatusItems::empty(),
            servo: Servo::new(),
            position_offset_counts: 0,
            position_counts: 0,
            home_counts: 0,
            homing: Homing::new(),
            io: IoFlags::empty(),
            step_multiplier: 1,
            checksum_error: false,
            position_wrapped: false,
            last_inputs: BoardInputs::default(),
            drive: AxisDrive::default(),
            supply_on: true,
        }
    }

    /// Powers the board up on an encoder that already reads `encoder_counts` (a motor that is
    /// not at the encoder's zero): like the chip, the position counter starts at 0 wherever
    /// the motor is.
    pub fn power_up_at(&mut self, encoder_counts: i32) {
        self.last_inputs.encoder_counts = encoder_counts;
        self.position_offset_counts = encoder_counts.wrapping_neg();
    }

    /// Hard Reset: every register back to its power-up value; the encoder keeps counting, so
    /// the position counter restarts at 0 from where the motor is.
    ///
    /// Choices: the reset is instantaneous (the chip's restart time is not documented; hosts
    /// wait 100 ms anyway); the EEPROM is not modelled, so a configuration reset restores
    /// nothing.
    fn reset(&mut self) {
        let encoder_counts = self.last_inputs.encoder_counts;
        let last_inputs = self.last_inputs;
        let supply_on = self.supply_on;
        *self = Self::with_device_id(self.device);
        self.position_offset_counts = encoder_counts.wrapping_neg();
        self.last_inputs = last_inputs;
        self.supply_on = supply_on;
    }

    /// A brown-out of the logic supply: the chip restarts with every register at its
    /// power-up value (address 0, 19200 baud, servo off, ADDR_OUT high), exactly as after a
    /// Hard Reset. For fault campaigns.
    pub fn power_cycle(&mut self) {
        self.reset();
    }

    /// Switches the motor off as a Stop Motor with motor off and the amplifier enable bit clear
    /// does: servo off, PWM 0, ENABLE low, so the winding is open and the motor turns freely
    /// (an operator who switches the amplifiers off to move the arm by hand). The encoder
    /// goes on counting.
    pub fn switch_motor_off(&mut self) {
        self.servo.stop(StopCommand {
            amplifier_enable: false,
            mode: StopMode::MotorOff,
        });
    }

    /// Connects or disconnects the motor supply. Without it the amplifier drives nothing
    /// whatever the firmware asks, and the status byte's `POWER_ON` is clear; the firmware
    /// itself keeps running, so its position error grows if the arm is moved meanwhile.
    pub fn set_motor_supply(&mut self, on: bool) {
        self.supply_on = on;
    }

    /// Whether the motor supply is connected.
    pub const fn motor_supply(&self) -> bool {
        self.supply_on
    }

    // ----- the UART -------------------------------------------------------------------------

    /// One correctly framed byte from the command pair. The owner calls this only while the
    /// board's ADDR_IN is low: until then the chip ignores all traffic.
    ///
    /// Choice: a header arriving while a complete packet still waits for the end of the servo
    /// cycle discards the waiting packet, whose buffer the new packet overwrites (the
    /// datasheet's reason for one command at a time).
    pub fn receive_byte(&mut self, byte: u8) {
        let hunting = self.receiver.state() == super::receiver::ReceiveState::Hunting;
        if hunting && byte == crate::codec::frame::HEADER {
            self.pending = None;
        }
        if let Some(packet) = self.receiver.push(byte)
            && let Some(addressing) = self.addressing_of(&packet)
        {
            self.pending = Some(Pending { packet, addressing });
        }
    }

    /// A byte the UART could not frame (sent at another baud rate).
    ///
    /// Choices: while hunting it is noise and ignored, so a board at the wrong rate never sees
    /// a header; inside a packet it is a framing error that abandons the packet (the chip
    /// cannot know how many bytes it lost) and sets `CKSUM_ERROR`, reported with the next reply.
    pub fn receive_unframed(&mut self) {
        if self.receiver.abandon() {
            self.checksum_error = true;
        }
    }

    /// How a complete packet concerns this board, or `None` if it does not.
    fn addressing_of(&self, packet: &ReceivedPacket) -> Option<Addressing> {
        let address = packet.address();
        if address == self.address {
            Some(Addressing::Individual)
        } else if address.get() == self.group.get() {
            Some(if self.leader {
                Addressing::GroupLeader
            } else {
                Addressing::GroupMember
            })
        } else if address == Address::UNIVERSAL && is_simple_hard_reset(packet.view().cmd()) {
            Some(Addressing::UniversalReset)
        } else {
            None
        }
    }

    /// Sets the position counter to `position_counts` (Reset Position), and the command
    /// position with it.
    fn set_position(&mut self, position_counts: i32) {
        self.position_offset_counts = position_counts.wrapping_sub(self.last_inputs.encoder_counts);
        self.position_counts = position_counts;
        self.servo.reset_position(position_counts);
    }

    // ----- the servo tick -------------------------------------------------------------------

    /// One servo tick: read the counters and pins, run the firmware, check homing, then execute
    /// the command that completed during this cycle and build its reply.
    pub fn tick(&mut self, inputs: BoardInputs) -> TickReport {
        let position = inputs
            .encoder_counts
            .wrapping_add(self.position_offset_counts);
        let step = i64::from(position) - i64::from(self.position_counts);
        if step.unsigned_abs() > u64::from(u32::MAX / 2) {
            self.position_wrapped = true;
        }
        self.position_counts = position;
        self.last_inputs = inputs;

        let output = self.servo.tick(TickInput {
            position_counts: position,
            current_sense: inputs.current_sense,
        });
        self.drive = AxisDrive {
            pwm: if self.supply_on { output.drive.pwm } else { 0 },
            reverse: output.drive.reverse,
            amplifier_enabled: output.amplifier_enable,
        };

        let status = self.servo.status_flags();
        let homing_inputs = HomingInputs {
            pins: inputs.pins,
            position_error: status.contains(StatusFlags::POS_ERROR),
            overcurrent: status.contains(StatusFlags::OVERCURRENT),
        };
        if let Some(stop) = self
            .homing
            .check(homing_inputs, self.servo.amplifier_enabled())
        {
            self.home_counts = position;
            if let Some(stop) = stop {
                self.servo.stop(stop);
            }
        }

        let (command, reply) = match self.pending.take() {
            Some(pending) => {
                let (command, reply) = self.execute(pending.packet, pending.addressing);
                (Some(command), reply)
            }
            None => (None, None),
        };
        TickReport {
            drive: self.drive,
            command,
            reply,
        }
    }

    // ----- read-outs ------------------------------------------------------------------------

    /// The ADDR_OUT pin: low once a Set Address has been executed since power-up or reset. It
    /// enables the next board in the chain.
    pub const fn addr_out_low(&self) -> bool {
        self.addr_out_low
    }

    /// The individual address.
    pub const fn address(&self) -> Address {
        self.address
    }

    /// The group address and whether this board leads the group.
    pub const fn group(&self) -> (GroupAddress, bool) {
        (self.group, self.leader)
    }

    /// The UART's bit rate.
    pub const fn baud(&self) -> BaudRate {
        self.baud
    }

    /// The items sent with every reply (Define Status).
    pub const fn defined_items(&self) -> StatusItems {
        self.defined_items
    }

    /// The servo firmware, for inspection.
    pub const fn servo(&self) -> &Servo {
        &self.servo
    }

    /// The 32-bit position counter, counts.
    pub const fn position_counts(&self) -> i32 {
        self.position_counts
    }

    /// The Home register, counts.
    pub const fn home_counts(&self) -> i32 {
        self.home_counts
    }

    /// The I/O Control options last set.
    pub const fn io_flags(&self) -> IoFlags {
        self.io
    }

    /// The step multiplier SM of the last 15-byte Set Gain (1 after reset). Stored and
    /// reported only: Step & Direction input is not modelled.
    pub const fn step_multiplier(&self) -> u8 {
        self.step_multiplier
    }

    /// The output stage as of the last tick.
    pub const fn drive(&self) -> AxisDrive {
        self.drive
    }

    /// Whether a complete packet waits for the end of the servo cycle.
    pub const fn has_pending_command(&self) -> bool {
        self.pending.is_some()
    }
}
