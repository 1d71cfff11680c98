//! Where the bytes go: the serial port of the RS-485 adapter (`--port`), or the simulated
//! device, which is two emulated PIC-SERVO SC boards driving the physics. Both are the same
//! [`Transport`] and [`Clock`] to everything above.

use std::time::{Duration, Instant};

use anyhow::Context as _;
use nurse_kinematics::JointAngles;
use nurse_picservo::driver::{Clock, POWER_UP_BAUD, SerialTransport, Transport, TransportError};
use nurse_sim::{CommandLimits, FaultPlan, Patient, PlantConfig, SimulatedDevice, TryingPatient};

use crate::Context;
use crate::config::Config;
use crate::failure::Refusal;

/// The device link of one run.
pub enum DeviceLink {
    /// A real bus, in wall time.
    Serial(SerialTransport),
    /// The simulated device, in virtual time, behind its bus monitor; paced to the wall clock
    /// if it has a [`WallPace`].
    Simulated(Box<SimulatedDevice>, Option<WallPace>),
}

/// Holds the simulated device's virtual time back to the wall clock, for runs a person
/// watches (the interface's): after every delay the link sleeps until the wall clock has caught
/// up. The physics computes far faster than real time, so it never falls behind on its own.
#[derive(Debug, Clone, Copy)]
pub struct WallPace {
    wall_start: Instant,
    virtual_start: Duration,
}

impl WallPace {
    /// Pacing from now, when the device's clock reads `virtual_now`.
    #[must_use]
    pub fn from(virtual_now: Duration) -> Self {
        Self {
            wall_start: Instant::now(),
            virtual_start: virtual_now,
        }
    }

    /// Sleeps until the wall clock has run as long as the virtual one has.
    fn keep_up(&self, virtual_now: Duration) {
        let ahead = virtual_now
            .saturating_sub(self.virtual_start)
            .saturating_sub(self.wall_start.elapsed());
        if !ahead.is_zero() {
            std::thread::sleep(ahead);
        }
    }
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
            None => Ok(Self::Simulated(
                Box::new(
                    SimulatedDevice::new(plant, home, limits, faults)
                        .context("cannot build the simulated device")?,
                ),
                None,
            )),
        }
    }

    /// The simulated device, if this is one.
    #[must_use]
    pub fn simulated(&self) -> Option<&SimulatedDevice> {
        match self {
            Self::Simulated(bus, _) => Some(bus),
            Self::Serial(_) => None,
        }
    }

    /// The simulated device, mutably.
    pub fn simulated_mut(&mut self) -> Option<&mut SimulatedDevice> {
        match self {
            Self::Simulated(bus, _) => Some(bus),
            Self::Serial(_) => None,
        }
    }
}

impl Transport for DeviceLink {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        match self {
            Self::Serial(t) => t.write_all(bytes),
            Self::Simulated(t, _) => t.write_all(bytes),
        }
    }

    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        match self {
            Self::Serial(t) => t.read(buf, timeout),
            Self::Simulated(t, _) => t.read(buf, timeout),
        }
    }

    fn set_baud(&mut self, bits_per_second: u32) -> Result<(), TransportError> {
        match self {
            Self::Serial(t) => t.set_baud(bits_per_second),
            Self::Simulated(t, _) => t.set_baud(bits_per_second),
        }
    }

    fn clear_input(&mut self) -> Result<(), TransportError> {
        match self {
            Self::Serial(t) => t.clear_input(),
            Self::Simulated(t, _) => t.clear_input(),
        }
    }

    fn delay(&mut self, duration: Duration) {
        match self {
            Self::Serial(t) => t.delay(duration),
            Self::Simulated(t, pace) => {
                t.delay(duration);
                if let Some(pace) = pace {
                    pace.keep_up(t.now());
                }
            }
        }
    }
}

impl Clock for DeviceLink {
    fn now(&self) -> Duration {
        match self {
            Self::Serial(t) => t.now(),
            Self::Simulated(t, _) => t.now(),
        }
    }

    fn timing_exact(&self) -> bool {
        match self {
            Self::Serial(t) => t.timing_exact(),
            Self::Simulated(t, _) => t.timing_exact(),
        }
    }
}

/// Whether the link [`open_link`] opens for `context` tells exactly when each board sampled its
/// reply: the in-process simulated device, unless `--sim-fault delay=` or `jitter=` holds its
/// reads back. Behind a port the replies arrive a varying while late (a USB adapter's latency).
#[must_use]
pub fn timing_exact(context: &Context) -> bool {
    context.port.is_none()
        && crate::sim_faults::parse_plan(&context.sim_fault)
            .is_ok_and(|plan| plan.noise.delay.is_zero() && plan.noise.jitter.is_zero())
}

/// Opens `--port` (or the configuration's port), or builds the simulated device (with the
/// `--sim-fault` plan, and its bus monitor set to the configuration's limits). A port that
/// cannot be opened (a path that does not exist, a device that is not a serial port, one
/// another program holds) is refused input: nothing has been sent to the boards yet.
///
/// # Errors
/// A [`Refusal`] for a port that cannot be opened; a failure to build the simulated device.
pub fn open_link(
    global: &Context,
    config: &Config,
    plant: PlantConfig,
) -> anyhow::Result<DeviceLink> {
    let mut faults = crate::sim_faults::parse_plan(&global.sim_fault)?;
    let monitor_scale = crate::sim_faults::monitor_scale(&global.sim_fault);
    if let Some(spec) = global.sim_patient {
        if global.port.is_some() {
            return Err(Refusal::new(
                "--sim-patient is a simulated patient on the simulated device only: leave out --port (and the configuration's [device] port)",
            )
            .into());
        }
        if faults.patient.is_some() {
            return Err(Refusal::new(
                "--sim-patient and --sim-fault hand=N both put a hand on F: give one of them",
            )
            .into());
        }
        faults.patient = Some(Patient::Trying(Box::new(TryingPatient::new(spec))));
    }
    if global.port.is_some() && (!faults.is_empty() || monitor_scale < 1.0) {
        return Err(Refusal::new(
            "--sim-fault acts on the simulated device only: leave out --port (and the configuration's [device] port)",
        )
        .into());
    }
    let params = config.geometry.params();
    let limits = CommandLimits {
        joint_min_rad: params.joint_min_rad,
        joint_max_rad: params.joint_max_rad,
        max_rate_rad_s: config.run.limits.max_rate_rad_s * monitor_scale,
        max_accel_rad_s2: config.run.limits.max_accel_rad_s2,
    };
    if let Some(port) = &global.port {
        crate::lock::refuse_port_in_use(port)?;
    }
    let home = config.run.home;
    let mut link =
        DeviceLink::open(global.port.as_deref(), plant, home, limits, &faults).map_err(|e| {
            match &global.port {
                Some(_) => Refusal::new(format!(
                    "{e:#}; check --port or [device] port in the configuration"
                ))
                .into(),
                None => e,
            }
        })?;
    if global.sim_wall_clock
        && let DeviceLink::Simulated(device, pace) = &mut link
    {
        *pace = Some(WallPace::from(device.now()));
    }
    Ok(link)
}
