//! The simulated device as the host reaches it: the emulated bus with its plant, every
//! command the boards take checked against the limits, faults struck on schedule and noise on
//! the wire. This is the [`Transport`] and [`Clock`] `nurse-ctl` drives when it has no serial
//! port; the bytes go from here straight onto the bus, whose boards drive the plant.

use std::collections::VecDeque;
use std::time::Duration;

use nurse_kinematics::{JointAngles, Point};
use nurse_picservo::codec::frame::{CMD_OFFSET, HEADER};
use nurse_picservo::codec::{CmdByte, CommandCode};
use nurse_picservo::driver::{Clock, LineNoise, Transport, TransportError};

use crate::error::SimError;
use crate::faults::{DeviceFault, FaultPlan, FiredFault, ScheduledFault};
use crate::guard::{CommandGuard, CommandLimits};
use crate::patient::{Patient, SpringDamperHand};
use crate::plant::PlantConfig;
use crate::wiring::{SimulatedBus, simulated_bus};

/// The obstacle of [`DeviceFault::ArmBlocked`]: far stiffer than the motors are strong (they
/// push F with a few newtons), and strong enough never to give way.
const OBSTACLE: SpringDamperHand = SpringDamperHand::holding(Point::ORIGIN, 20.0, 0.2, 400.0);

/// Below this joint speed the linkage counts as at rest, rad/s (0.57 deg/s): above the
/// count-by-count hunting of a servo holding its goal, far below any motion.
const REST_RATE_RAD_S: f64 = 1e-2;

/// Once a fault has struck, time passes in steps no longer than this, so the moments the
/// device comes to rest and loses its drive are caught to within a millisecond.
const WATCH_STEP: Duration = Duration::from_millis(1);

/// The simulated NURSE: its bus, the monitor of the commands its boards take, and what goes
/// wrong with it. Every byte the driver writes is damaged by the noise, then (unless the cable
/// is out) queued on the bus; time passes on the bus's clock, in pieces no longer than the
/// next scheduled fault, and after every piece the commands the boards took are checked and
/// the faults due are struck.
pub struct SimulatedDevice {
    bus: SimulatedBus,
    guard: CommandGuard,
    noise: LineNoise,
    pending: VecDeque<ScheduledFault>,
    fired: Vec<FiredFault>,
    cable_pulled: bool,
    /// [`DeviceFault::PathReplyLost`] has struck and waits for an Add Path Points packet.
    path_reply_armed: bool,
    /// The reply to the packet just written is lost: the next read returns nothing.
    swallow_reply: bool,
}

impl SimulatedDevice {
    /// The plant of `config` assembled at `q0`, on two emulated boards, every command checked
    /// against `limits`, suffering `plan`.
    ///
    /// # Errors
    /// A configuration the physics refuses.
    pub fn new(
        config: PlantConfig,
        q0: JointAngles,
        limits: CommandLimits,
        plan: &FaultPlan,
    ) -> Result<Self, SimError> {
        let mut config = config;
        if let Some(patient) = &plan.patient {
            config.patient = patient.clone();
        }
        let mut bus = simulated_bus(config, q0)?;
        bus.log_commands();
        let mut pending: Vec<ScheduledFault> = plan.faults.clone();
        pending.sort_by_key(|f| f.at);
        Ok(Self {
            bus,
            guard: CommandGuard::new(limits),
            noise: LineNoise::new(plan.noise, plan.seed),
            pending: pending.into(),
            fired: Vec::new(),
            cable_pulled: false,
            path_reply_armed: false,
            swallow_reply: false,
        })
    }

    /// The emulated bus and its plant.
    #[must_use]
    pub const fn bus(&self) -> &SimulatedBus {
        &self.bus
    }

    /// The emulated bus and its plant, mutably (to place a patient's hand).
    pub fn bus_mut(&mut self) -> &mut SimulatedBus {
        &mut self.bus
    }

    /// The bus monitor: commands checked and limits broken.
    #[must_use]
    pub const fn guard(&self) -> &CommandGuard {
        &self.guard
    }

    /// The faults that have struck so far, with the state the device is in since.
    #[must_use]
    pub fn fired(&self) -> &[FiredFault] {
        &self.fired
    }

    /// The faults still to strike (the run may end before they are due).
    #[must_use]
    pub fn pending(&self) -> Vec<ScheduledFault> {
        self.pending.iter().copied().collect()
    }

    /// Bytes the noise has damaged so far.
    #[must_use]
    pub const fn damaged_bytes(&self) -> u64 {
        self.noise.damaged()
    }

    /// Strikes every fault due by now, checks the commands the boards took, and notes the
    /// safe state of faults that wait for it.
    fn settle(&mut self) {
        let now = self.bus.now();
        // The commands first: the boards took them before any fault due now, and the guard
        // judges them with the counters and rotors as they are (a reset zeroes a counter).
        for record in &self.bus.take_commands() {
            self.guard.check(record, &self.bus);
        }
        while self.pending.front().is_some_and(|f| f.at <= now) {
            let scheduled = self.pending.pop_front().expect("checked above");
            self.strike(scheduled.fault);
            self.fired.push(FiredFault {
                scheduled,
                undriven_since: None,
                at_rest_since: None,
            });
        }
        if !self.fired.is_empty() {
            let (undriven, at_rest) = self.state();
            for fired in &mut self.fired {
                fired.undriven_since = undriven.then(|| fired.undriven_since.unwrap_or(now));
                fired.at_rest_since = at_rest.then(|| fired.at_rest_since.unwrap_or(now));
            }
        }
    }

    /// Whether both motors are without drive, and whether the linkage is at rest (in that
    /// order).
    fn state(&self) -> (bool, bool) {
        let undriven = self
            .bus
            .boards()
            .iter()
            .all(|b| b.drive().pwm == 0 || !b.drive().amplifier_enabled);
        let at_rest = self
            .bus
            .plant()
            .joint_rates_rad_s()
            .iter()
            .all(|r| r.abs() < REST_RATE_RAD_S);
        (undriven, at_rest)
    }

    fn strike(&mut self, fault: DeviceFault) {
        match fault {
            DeviceFault::CablePulled => self.cable_pulled = true,
            DeviceFault::BoardMute { board } => self.bus.set_board_muted(board, true),
            DeviceFault::BoardReset { board } => {
                if let Some(b) = self.bus.board_mut(board) {
                    b.power_cycle();
                }
            }
            DeviceFault::SupplyLost { board } => {
                for index in 0..self.bus.boards().len() {
                    if board.is_none_or(|b| b == index)
                        && let Some(b) = self.bus.board_mut(index)
                    {
                        b.set_motor_supply(false);
                    }
                }
            }
            DeviceFault::ArmBlocked => {
                let plant = self.bus.plant_mut();
                let here = plant.f_mm();
                plant.set_patient(Patient::SpringDamper(SpringDamperHand {
                    centre_mm: here,
                    ..OBSTACLE
                }));
            }
            DeviceFault::EncoderJump { axis, counts } => {
                self.bus.plant_mut().jump_encoder(axis, counts);
            }
            DeviceFault::PathReplyLost => self.path_reply_armed = true,
        }
    }

    /// How long time may pass before something must be looked at: the next fault, or the
    /// watch step while a struck fault waits for its safe state.
    fn horizon(&self, wanted: Duration) -> Duration {
        let now = self.bus.now();
        let mut step = wanted;
        if let Some(next) = self.pending.front() {
            step = step.min(next.at.saturating_sub(now));
        }
        if !self.fired.is_empty() {
            step = step.min(WATCH_STEP);
        }
        step
    }

    /// Waits up to `timeout` for reply bytes off the bus (none while the cable is out),
    /// settling after every piece of time.
    fn read_wire(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        if buf.is_empty() {
            return Ok(0);
        }
        let end = self.bus.now() + timeout;
        loop {
            self.settle();
            // A fault due now has a zero horizon; `settle` strikes it on the next turn.
            let step = self.horizon(end.saturating_sub(self.bus.now()));
            let n = if self.cable_pulled {
                self.bus.delay(step);
                0
            } else {
                self.bus.read(buf, step)?
            };
            if n > 0 || self.bus.now() >= end {
                self.settle();
                return Ok(n);
            }
        }
    }

    /// Lets `duration` pass on the bus, settling after every piece of time.
    fn wait(&mut self, duration: Duration) {
        let end = self.bus.now() + duration;
        loop {
            self.settle();
            let left = end.saturating_sub(self.bus.now());
            if left.is_zero() {
                return;
            }
            let step = self.horizon(left);
            if step.is_zero() {
                // A fault is due now: `settle` strikes it on the next turn.
                continue;
            }
            self.bus.delay(step);
        }
    }
}

impl Transport for SimulatedDevice {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        if self.noise.silent_at(self.bus.now()) {
            return Ok(());
        }
        let damaged = self.noise.damage(bytes);
        self.settle();
        if !self.cable_pulled {
            self.bus.write_all(&damaged)?;
        }
        self.settle();
        if self.path_reply_armed && is_add_path_points(bytes) {
            self.path_reply_armed = false;
            self.swallow_reply = true;
        }
        Ok(())
    }

    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        let delay = self.noise.read_delay();
        if !delay.is_zero() {
            self.wait(delay);
        }
        if self.swallow_reply {
            // The board answers within a millisecond; the whole reply is gone by the timeout.
            self.swallow_reply = false;
            self.wait(timeout);
            self.settle();
            self.bus.clear_input()?;
            return Ok(0);
        }
        if self.noise.silent_at(self.bus.now()) {
            self.wait(timeout);
            return Ok(0);
        }
        let n = self.read_wire(buf, timeout)?;
        Ok(self.noise.damage_read(buf, n))
    }

    fn set_baud(&mut self, bits_per_second: u32) -> Result<(), TransportError> {
        self.bus.set_baud(bits_per_second)
    }

    fn clear_input(&mut self) -> Result<(), TransportError> {
        self.settle();
        self.bus.clear_input()
    }

    fn delay(&mut self, duration: Duration) {
        self.wait(duration);
    }
}

impl Clock for SimulatedDevice {
    fn now(&self) -> Duration {
        self.bus.now()
    }

    /// Exact in virtual time, unless `delay=` or `jitter=` holds reads back: then a reply's
    /// arrival is late, as on a USB adapter.
    fn timing_exact(&self) -> bool {
        !self.noise.delays_reads()
    }
}

/// Whether `bytes` is an Add Path Points packet (to any board) as the host wrote it.
fn is_add_path_points(bytes: &[u8]) -> bool {
    bytes.first() == Some(&HEADER)
        && bytes
            .get(CMD_OFFSET)
            .is_some_and(|&cmd| CmdByte::from_byte(cmd).code() == CommandCode::AddPathPoints)
}
