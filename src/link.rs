//! Where the bytes go: the serial port of the RS-485 adapter (`--port`), or the simulated
//! device, which is two emulated PIC-SERVO SC boards driving the physics. Both are the same
//! [`Transport`] and [`Clock`] to everything above.

use std::time::Duration;

use anyhow::Context as _;
use nurse_kinematics::JointAngles;
use nurse_picservo::driver::{Clock, POWER_UP_BAUD, SerialTransport, Transport, TransportError};
use nurse_sim::{CommandLimits, FaultPlan, PlantConfig, SimulatedDevice};

/// The device link of one run.
pub enum DeviceLink {
    /// A real bus, in wall time.
    Serial(SerialTransport),
    /// The simulated device, in virtual time, behind its bus monitor.
    Simulated(Box<SimulatedDevice>),
}

impl DeviceLink {
    /// Opens `port` at the boards' power-up speed, or builds the simulated device with its
    /// linkage at `home` when there is no port: every command it takes checked against
    /// `limits`, and `faults` striking it.
    ///
    /// # Errors
    /// The port cannot be opened, or the simulated device cannot be built.
    pub fn open(
        port: Option<&str>,
        plant: PlantConfig,
        home: JointAngles,
        limits: CommandLimits,
        faults: &FaultPlan,
    ) -> anyhow::Result<Self> {
        match port {
            Some(path) => Ok(Self::Serial(
                SerialTransport::open(path, POWER_UP_BAUD)
                    .with_context(|| format!("cannot open the serial port {path}"))?,
            )),
            None => Ok(Self::Simulated(Box::new(
                SimulatedDevice::new(plant, home, limits, faults)
                    .context("cannot build the simulated device")?,
            ))),
        }
    }

    /// The simulated device, if this is one.
    #[must_use]
    pub fn simulated(&self) -> Option<&SimulatedDevice> {
        match self {
            Self::Simulated(bus) => Some(bus),
            Self::Serial(_) => None,
        }
    }

    /// The simulated device, mutably.
    pub fn simulated_mut(&mut self) -> Option<&mut SimulatedDevice> {
        match self {
            Self::Simulated(bus) => Some(bus),
            Self::Serial(_) => None,
        }
    }
}

impl Transport for DeviceLink {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        match self {
            Self::Serial(t) => t.write_all(bytes),
            Self::Simulated(t) => t.write_all(bytes),
        }
    }

    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        match self {
            Self::Serial(t) => t.read(buf, timeout),
            Self::Simulated(t) => t.read(buf, timeout),
        }
    }

    fn set_baud(&mut self, bits_per_second: u32) -> Result<(), TransportError> {
        match self {
            Self::Serial(t) => t.set_baud(bits_per_second),
            Self::Simulated(t) => t.set_baud(bits_per_second),
        }
    }

    fn clear_input(&mut self) -> Result<(), TransportError> {
        match self {
            Self::Serial(t) => t.clear_input(),
            Self::Simulated(t) => t.clear_input(),
        }
    }

    fn delay(&mut self, duration: Duration) {
        match self {
            Self::Serial(t) => t.delay(duration),
            Self::Simulated(t) => t.delay(duration),
        }
    }
}

impl Clock for DeviceLink {
    fn now(&self) -> Duration {
        match self {
            Self::Serial(t) => t.now(),
            Self::Simulated(t) => t.now(),
        }
    }
}
