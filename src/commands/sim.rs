//! `sim serve`: the simulated device in real time behind a pseudo-terminal, so that any serial
//! client (this program with `--port`, Kerr's library, a terminal) can drive it.
//!
//! It is one robot for as long as it runs, not a fresh start per host: the linkage's pose, the
//! boards' counters, addresses and rates stay as the last host left them when it closes the
//! port, and the next host to open it finds them so. Born at the home pose with the boards
//! powered up there. SIGUSR1 cuts and restores the boards' logic supply; SIGUSR2 has an
//! operator move the arm by hand to the home alignment mark; `--pose-file` reports the
//! linkage's true pose from the physics.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::Subcommand;
use nurse_kinematics::{Geometry, JointAngles};
use nurse_picservo::driver::{Faults, LineNoise};
use nurse_picservo::emulator::{EmulatorError, serve_pty_with};
use nurse_sim::{
    HandMove, OperatorRng, PlantConfig, SimulatedBus, cut_logic_supply, near_home_mark,
    simulated_bus,
};
use serde::Serialize;
use serialport::SerialPort as _;

use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::failure::Refusal;

/// `sim` subcommands.
#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Runs the simulated device (two emulated PIC-SERVO SC boards on one bus, paced to the
    /// wall clock) behind a pseudo-terminal until Ctrl-C; prints the port's path.
    ///
    /// One robot for as long as it runs: born at the home pose with the boards powered up
    /// there, it keeps the linkage's pose and the boards' counters, addresses and rates from
    /// one host connection to the next. SIGUSR1: the boards' logic supply is cut and restored
    /// (they come up as at power-on, the linkage stays where it is). SIGUSR2: an operator
    /// switches the motors off and moves the arm by hand to the home alignment mark, within
    /// 1.5 deg per motor (drawn from --seed); the encoders count the motion.
    Serve {
        /// Also make PATH a symbolic link to the port (replacing an old link there).
        #[arg(long, value_name = "PATH")]
        link: Option<PathBuf>,
        /// Write the linkage's true pose from the physics (not from the boards) to PATH as
        /// JSON {"theta1_deg", "theta2_deg", "x_mm", "y_mm"} (F in the device frame), at
        /// least every 0.5 s and at exit, replacing the file atomically.
        #[arg(long, value_name = "PATH")]
        pose_file: Option<PathBuf>,
        /// The seed of the operator's errors when SIGUSR2 has the arm moved to the home mark.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Runs an emulated VARONE handgrip behind a pseudo-terminal: a simulated patient follows
    /// the prescribed motion, the simulated IMU's samples go out in real time as the
    /// handgrip's frames (docs/handgrip.md) once a host sends the start byte, with faults to
    /// inject by sequence number. Prints the port's path; ends when every sample is sent, the
    /// link is pulled with --pull close, or on Ctrl-C.
    Handgrip(super::handgrip::HandgripArgs),
}

#[derive(Serialize)]
struct Serving {
    port: String,
    link: Option<String>,
}

/// Runs a `sim` subcommand.
pub fn run(cmd: &SimCommand, config: &Config, global: &Context) -> anyhow::Result<()> {
    let (link, pose_file, seed) = match cmd {
        SimCommand::Serve {
            link,
            pose_file,
            seed,
        } => (link, pose_file, *seed),
        SimCommand::Handgrip(args) => return super::handgrip::run(args, global),
    };
    if global.sim_patient.is_some() {
        // A patient who tries follows the target the run shows them, every cycle; the host
        // of a served device is on the other side of a serial line, which carries the boards'
        // commands and no target. Following the boards' set-point instead would have the
        // patient chase the admittance that follows them: no assisted run could progress.
        return Err(Refusal::new(
            "--sim-patient acts on the in-process simulated device only (exercise run without --port): the served device's patient cannot be shown the host's target over the serial line",
        )
        .into());
    }
    let latency = served_latency(global)?;
    let plant = PlantConfig {
        geometry: config.geometry,
        ..PlantConfig::default()
    };
    let mut bus =
        simulated_bus(plant, config.run.home).context("cannot build the simulated device")?;
    let (mut master, slave) =
        serialport::TTYPort::pair().context("cannot open a pseudo-terminal")?;
    let port = slave.name().context("the pseudo-terminal has no name")?;
    if let Some(path) = link {
        claim_link(path, &port)?;
    }
    let serving = Serving {
        port: port.clone(),
        link: link.as_ref().map(|p| p.display().to_string()),
    };
    if global.json {
        println!("{}", serde_json::to_string(&serving)?);
    } else {
        println!(
            "simulated NURSE on {port}{}",
            link.as_ref()
                .map_or(String::new(), |l| format!(" ({})", l.display()))
        );
        eprintln!("drive it with: nurse-ctl --port {port} ...; stop with Ctrl-C");
    }
    // Ctrl-C, SIGTERM and SIGHUP end the serving (see `nurse_app::stop`).
    let stop = nurse_app::stop::signal_flag();
    let mut outside = Outside::new(config.geometry, config.run.home, seed, pose_file.clone())?;
    outside.write_pose(&bus)?;
    // The slave stays open here, so a client closing its end does not hang up the master, and
    // the bus (boards, counters, linkage) carries on from one host to the next.
    let result = serve_pty_with(&mut bus, &mut master, stop, latency, |bus| {
        outside.each(bus)
    });
    drop(slave);
    let written = outside.finish(&bus);
    if let Some(path) = link {
        release_link(path, &port);
    }
    result.context("the simulated device's port failed")?;
    written
}

/// The link's latency the served robot's replies are held back by (`--sim-fault delay=` and
/// `jitter=`, the faults of a USB adapter, with `--sim-fault seed=`), if any. The other faults
/// act on the in-process simulated device alone and are refused here.
fn served_latency(global: &Context) -> Result<Option<LineNoise>, Refusal> {
    let plan = nurse_app::sim_faults::parse_plan(&global.sim_fault)?;
    let latency = Faults {
        delay: plan.noise.delay,
        jitter: plan.noise.jitter,
        ..Faults::NONE
    };
    if plan.noise != latency
        || !plan.faults.is_empty()
        || plan.patient.is_some()
        || nurse_app::sim_faults::monitor_scale(&global.sim_fault) < 1.0
    {
        return Err(Refusal::new(
            "sim serve takes --sim-fault delay=MS, jitter=MS and seed=N only (the adapter's latency); the other faults act on the in-process simulated device: leave out --port there instead of serving",
        ));
    }
    Ok((latency != Faults::NONE).then(|| LineNoise::new(latency, plan.seed)))
}

/// How often the pose file is rewritten: twice as often as promised (0.5 s).
const POSE_EVERY: Duration = Duration::from_millis(250);

/// The linkage's true pose, as the pose file holds it.
#[derive(Serialize)]
struct TruePose {
    theta1_deg: f64,
    theta2_deg: f64,
    x_mm: f64,
    y_mm: f64,
}

/// What happens to the served robot from outside its bus: the signals, the operator's hand,
/// and the pose file.
struct Outside {
    geometry: Geometry,
    home: JointAngles,
    rng: OperatorRng,
    power_cut: Arc<AtomicBool>,
    to_home_mark: Arc<AtomicBool>,
    hand: Option<HandMove>,
    pose_writer: Option<PoseWriter>,
    pose_written: Option<Instant>,
}

impl Outside {
    fn new(
        geometry: Geometry,
        home: JointAngles,
        seed: u64,
        pose_file: Option<PathBuf>,
    ) -> anyhow::Result<Self> {
        let power_cut = Arc::new(AtomicBool::new(false));
        let to_home_mark = Arc::new(AtomicBool::new(false));
        signal_hook::flag::register(signal_hook::consts::SIGUSR1, Arc::clone(&power_cut))
            .context("cannot catch SIGUSR1")?;
        signal_hook::flag::register(signal_hook::consts::SIGUSR2, Arc::clone(&to_home_mark))
            .context("cannot catch SIGUSR2")?;
        Ok(Self {
            geometry,
            home,
            rng: OperatorRng::new(seed),
            power_cut,
            to_home_mark,
            hand: None,
            pose_writer: pose_file.map(PoseWriter::new),
            pose_written: None,
        })
    }

    /// One turn of the serving loop.
    fn each(&mut self, bus: &mut SimulatedBus) -> Result<(), EmulatorError> {
        if self.power_cut.swap(false, Ordering::AcqRel) {
            cut_logic_supply(bus);
        }
        if self.to_home_mark.swap(false, Ordering::AcqRel) {
            let aim = near_home_mark(self.home, &mut self.rng);
            // The home mark is always a pose the linkage takes; a refusal leaves the arm alone.
            self.hand = HandMove::start(bus, &self.geometry, aim).ok();
        }
        if self.hand.is_some_and(|hand| hand.poll(bus)) {
            self.hand = None;
        }
        if self
            .pose_written
            .is_none_or(|at| at.elapsed() >= POSE_EVERY)
        {
            self.pose_written = Some(Instant::now());
            if let Some(writer) = &mut self.pose_writer {
                writer
                    .send(true_pose(bus))
                    .map_err(|e| EmulatorError::Io(std::io::Error::other(format!("{e:#}"))))?;
            }
        }
        Ok(())
    }

    /// Writes the pose file (if asked for) with the linkage's pose now, and waits until it is
    /// written: before the serving starts, so that a reader finds the file once the link is
    /// there.
    fn write_pose(&mut self, bus: &SimulatedBus) -> anyhow::Result<()> {
        self.pose_written = Some(Instant::now());
        match &self.pose_writer {
            Some(writer) => write_pose_file(&writer.path, &true_pose(bus)),
            None => Ok(()),
        }
    }

    /// After the serving: the writer's last pose written, then the pose at exit.
    fn finish(&mut self, bus: &SimulatedBus) -> anyhow::Result<()> {
        if let Some(writer) = self.pose_writer.take() {
            let path = writer.path.clone();
            writer.finish()?;
            write_pose_file(&path, &true_pose(bus))?;
        }
        Ok(())
    }
}

/// The linkage's true pose from the physics.
fn true_pose(bus: &SimulatedBus) -> TruePose {
    let plant = bus.plant();
    let q = plant.joint_angles();
    let f = plant.f_mm();
    TruePose {
        theta1_deg: q.theta1_rad.to_degrees(),
        theta2_deg: q.theta2_rad.to_degrees(),
        x_mm: f.x_mm,
        y_mm: f.y_mm,
    }
}

/// Replaces the file at `path` with `pose`: written to a temporary file beside it, then renamed
/// over it, so a reader never sees half a file.
fn write_pose_file(path: &Path, pose: &TruePose) -> anyhow::Result<()> {
    let mut temp = path.to_path_buf().into_os_string();
    temp.push(".tmp");
    let temp = PathBuf::from(temp);
    std::fs::write(&temp, serde_json::to_vec(pose)?)
        .and_then(|()| std::fs::rename(&temp, path))
        .with_context(|| format!("--pose-file {}: cannot write it", path.display()))
}

/// The pose file's writer, on a thread of its own: the served robot answers its bus as the
/// hardware does, whatever the file system is doing. A rename on a disk busy with other
/// writes can wait on the journal for longer than the host waits for a reply (three attempts,
/// about 65 ms), and the serving loop must never wait on it.
struct PoseWriter {
    path: PathBuf,
    poses: Option<std::sync::mpsc::SyncSender<TruePose>>,
    thread: Option<std::thread::JoinHandle<anyhow::Result<()>>>,
}

impl PoseWriter {
    fn new(path: PathBuf) -> Self {
        // One pose waiting at most: a writer that is behind skips to the newest.
        let (poses, incoming) = std::sync::mpsc::sync_channel::<TruePose>(1);
        let target = path.clone();
        let thread = std::thread::spawn(move || {
            for pose in incoming {
                write_pose_file(&target, &pose)?;
            }
            Ok(())
        });
        Self {
            path,
            poses: Some(poses),
            thread: Some(thread),
        }
    }

    /// Hands `pose` to the writer without waiting; a pose already waiting there is kept and
    /// this one dropped (the next turn brings a newer one). A writer that has failed ends the
    /// serving with its reason.
    fn send(&mut self, pose: TruePose) -> anyhow::Result<()> {
        let Some(poses) = &self.poses else {
            return Ok(());
        };
        match poses.try_send(pose) {
            Ok(()) | Err(std::sync::mpsc::TrySendError::Full(_)) => Ok(()),
            Err(std::sync::mpsc::TrySendError::Disconnected(_)) => self.join(),
        }
    }

    /// Waits for the writer to write what it was given, and reports its error.
    fn finish(mut self) -> anyhow::Result<()> {
        self.join()
    }

    /// Ends the writer once it has written what it was given: its error, if it had one.
    fn join(&mut self) -> anyhow::Result<()> {
        drop(self.poses.take());
        match self.thread.take().map(std::thread::JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(anyhow::anyhow!(
                "--pose-file {}: its writer failed",
                self.path.display()
            )),
            None => Ok(()),
        }
    }
}

/// Makes `link` a symbolic link to `port`, before anything is served: a stale link (to a port
/// that no longer exists) is replaced, but the link of a simulated device still served by
/// another `sim serve` is refused, and anything else at that path is left alone.
pub(crate) fn claim_link(link: &Path, port: &str) -> Result<(), Refusal> {
    let refuse = |why: String| Refusal::new(format!("--link {}: {why}", link.display()));
    if let Ok(meta) = std::fs::symlink_metadata(link)
        && meta.file_type().is_symlink()
    {
        let target = std::fs::read_link(link).unwrap_or_default();
        if std::fs::metadata(link).is_ok() {
            return Err(refuse(format!(
                "is the link to {}, which is still there: another `sim serve` serves it; stop that one or choose another --link",
                target.display()
            )));
        }
        std::fs::remove_file(link)
            .map_err(|e| refuse(format!("cannot replace the stale link: {e}")))?;
    }
    std::os::unix::fs::symlink(port, link)
        .map_err(|e| refuse(format!("cannot make it a link to {port}: {e}")))
}

/// Removes `link` if it is still the link to `port` (another server may have taken it over).
pub(crate) fn release_link(link: &Path, port: &str) {
    if std::fs::read_link(link).is_ok_and(|target| target == Path::new(port)) {
        let _ = std::fs::remove_file(link);
    }
}
