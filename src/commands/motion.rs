//! What every command that moves the device shares: opening the link (serial port or the
//! simulated device), bringing the boards up, the run log, the emergency stop, and playing
//! one motion after another through the run loop.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use nurse_controller::exercise::{CheckError, CheckedExercise, Exercise, WorkspaceCheck};
use nurse_controller::mode::{ModeMachine, Recorder};
use nurse_controller::safety::{SafetyLimits, Supervisor};
use nurse_kinematics::{Geometry, JointAngles, Point};
use nurse_sim::{CommandLimits, PlantConfig};

use crate::cli::GlobalOptions;
use crate::config::Config;
use crate::data::new_log_path;
use crate::failure::Refusal;
use crate::link::DeviceLink;
use crate::run::{CycleRecord, Device, Player, RunSettings, Stopped};
use crate::runlog::RunLog;
use crate::runlog::messages::{ModeChange, SafetyEvent};

/// The process-wide emergency stop: set by Ctrl-C, polled by the run loop every cycle.
fn estop_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let handler_flag = Arc::clone(&flag);
        // If a handler cannot be installed (one already is), Ctrl-C falls back to the default
        // and kills the process; the boards' position-error limit then stops the motors.
        let _ = ctrlc::set_handler(move || handler_flag.store(true, Ordering::SeqCst));
        flag
    })
    .clone()
}

/// One run on the device.
pub struct Motion {
    player: Player<DeviceLink>,
    mode: ModeMachine,
    geometry: Geometry,
    check: WorkspaceCheck,
    limits: SafetyLimits,
    /// Bus-monitor violations already reported, so that each motion is judged on its own.
    violations_judged: u64,
    _watcher: EstopWatcher,
}

/// Watches the data folder's emergency-stop file (`nurse-ctl estop` touches it) and presses
/// the run's emergency stop when it changes after the run began. Stops when dropped.
struct EstopWatcher {
    done: Arc<AtomicBool>,
}

/// How often the file is looked at: a few times per control cycle.
const ESTOP_POLL: std::time::Duration = std::time::Duration::from_millis(10);

impl EstopWatcher {
    fn start(path: PathBuf, estop: Arc<AtomicBool>) -> Self {
        let done = Arc::new(AtomicBool::new(false));
        let stop_watching = Arc::clone(&done);
        let modified = |p: &std::path::Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
        let baseline = modified(&path);
        std::thread::spawn(move || {
            while !stop_watching.load(Ordering::Relaxed) {
                let now = modified(&path);
                if now.is_some() && now != baseline {
                    estop.store(true, Ordering::SeqCst);
                    return;
                }
                std::thread::sleep(ESTOP_POLL);
            }
        });
        Self { done }
    }
}

impl Drop for EstopWatcher {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Relaxed);
    }
}

impl Motion {
    /// Opens the device (`--port`, or the simulated device), brings the boards up, and starts
    /// the run's log (`--log`, or a new file in the data folder) named after `run_name`.
    ///
    /// # Errors
    /// The device does not come up or the log cannot be created.
    pub fn open(global: &GlobalOptions, config: &Config, run_name: &str) -> anyhow::Result<Self> {
        Self::open_with(
            global,
            config,
            run_name,
            PlantConfig {
                geometry: config.geometry,
                ..PlantConfig::default()
            },
        )
    }

    /// [`Motion::open`] with a given simulated plant (for the patient model in learning mode).
    ///
    /// # Errors
    /// As [`Motion::open`].
    pub fn open_with(
        global: &GlobalOptions,
        config: &Config,
        run_name: &str,
        plant: PlantConfig,
    ) -> anyhow::Result<Self> {
        let settings = config.run.clone();
        let geometry = config.geometry;
        refuse_short_cycle(&settings, global.baud)?;
        let log_path = global
            .log
            .clone()
            .unwrap_or_else(|| new_log_path(global, run_name));
        refuse_unwritable_log(&log_path, global.log.is_some())?;
        let link = open_link(global, config, plant)?;
        let simulated = link.simulated().is_some();
        let params = geometry.params();
        let device = Device::connect(link, global.baud, settings.clone())
            .map_err(|e| anyhow::anyhow!("the device did not come up: {e}"))?
            .with_joint_range(params.joint_min_rad, params.joint_max_rad)
            .map_err(|e| anyhow::anyhow!("joint limits: {e}"))?;
        let mut metadata = config.metadata();
        metadata.insert("run".into(), run_name.into());
        metadata.insert(
            "device".into(),
            if simulated {
                "simulated".into()
            } else {
                global.port.clone().unwrap_or_default()
            },
        );
        metadata.insert("baud".into(), global.baud.to_string());
        let log = RunLog::create(&log_path, &metadata)?;
        let supervisor = Supervisor::new(&geometry, settings.limits)
            .map_err(|e| anyhow::anyhow!("safety limits: {e}"))?;
        let estop = estop_flag();
        estop.store(false, Ordering::SeqCst);
        let watcher = EstopWatcher::start(crate::data::estop_path(global), Arc::clone(&estop));
        let mut player = Player::new(device, geometry, supervisor, Some(log), estop);
        let here = player
            .device()
            .read()
            .map_err(|e| anyhow::anyhow!("the device does not answer: {e}"))?
            .measured
            .angles;
        let mode = ModeMachine::new(geometry, here, settings.limits.max_accel_rad_s2)
            .map_err(|e| anyhow::anyhow!("mode machine: {e}"))?;
        Ok(Self {
            player,
            mode,
            geometry,
            check: WorkspaceCheck::with_margin(settings.limits.joint_margin_rad),
            limits: settings.limits,
            violations_judged: 0,
            _watcher: watcher,
        })
    }

    /// The workspace check every motion of this run passes before it moves.
    #[must_use]
    pub const fn check(&self) -> &WorkspaceCheck {
        &self.check
    }

    /// The geometry.
    #[must_use]
    pub const fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The run's log file.
    pub fn log_path(&mut self) -> Option<PathBuf> {
        self.player.log().map(|log| log.path().to_path_buf())
    }

    /// The motor angles now.
    ///
    /// # Errors
    /// The device does not answer.
    pub fn measured(&mut self) -> anyhow::Result<JointAngles> {
        Ok(self
            .player
            .device()
            .read()
            .map_err(|e| anyhow::anyhow!("the device does not answer: {e}"))?
            .measured
            .angles)
    }

    /// The device (for the simulated plant's read-outs in tests and learning mode).
    pub fn device(&mut self) -> &mut Device<DeviceLink> {
        self.player.device()
    }

    fn note_mode(&mut self, mode: &str, reason: &str) -> anyhow::Result<()> {
        let t_s = self.player.t_s();
        if let Some(log) = self.player.log() {
            log.write(
                crate::runlog::Topic::Mode,
                std::time::Duration::from_secs_f64(t_s),
                &ModeChange {
                    t_s,
                    mode: mode.into(),
                    reason: reason.into(),
                },
            )?;
        }
        Ok(())
    }

    /// The straight line from where F is now to `target`, its peak speed `speed_mm_s`, checked
    /// against the workspace (with the joint margin) and the supervisor's rate and acceleration
    /// limits.
    ///
    /// # Errors
    /// A [`Refusal`] naming the first sample that breaks a limit.
    pub fn plan_line(&mut self, target: Point, speed_mm_s: f64) -> anyhow::Result<CheckedExercise> {
        let here = self.measured()?;
        let from = self
            .geometry
            .forward_f(here)
            .map_err(|e| anyhow::anyhow!("the encoders give no pose: {e}"))?;
        let refuse = |what: String| -> anyhow::Error {
            Refusal::new(format!(
                "move from ({:.1}, {:.1}) to ({}, {}) mm: {what}",
                from.x_mm, from.y_mm, target.x_mm, target.y_mm
            ))
            .into()
        };
        let line =
            Exercise::line_move(from, target, speed_mm_s).map_err(|e| refuse(e.to_string()))?;
        let checked = line
            .check(&self.geometry, &self.check)
            .map_err(|e| match e {
                CheckError::Refused(r) => refuse(format!(
                    "leaves the workspace at F = ({:.1}, {:.1}) mm: {}",
                    r.point.x_mm, r.point.y_mm, r.reason
                )),
                other => refuse(other.to_string()),
            })?;
        check_pace(&checked, &self.limits)?;
        Ok(checked)
    }

    /// Moves F in a straight line to `target` at peak speed `speed_mm_s`, after
    /// [`Motion::plan_line`] has accepted it.
    ///
    /// # Errors
    /// A refused line, or a failure to write the log.
    pub fn move_to(
        &mut self,
        target: Point,
        speed_mm_s: f64,
        record: impl FnMut(&CycleRecord),
    ) -> anyhow::Result<Stopped> {
        // The mode machine checks the workspace again; the plan adds the pace check and the
        // refusal that names the sample.
        self.plan_line(target, speed_mm_s)?;
        let now = self.player.t_s();
        self.mode
            .start_cartesian(now, target, speed_mm_s, &self.check)
            .map_err(|e| anyhow::anyhow!("move to ({}, {}) mm: {e}", target.x_mm, target.y_mm))?;
        self.note_mode("cartesian", "move")?;
        let stopped = self.player.play(&mut self.mode, None, record)?;
        let stopped = self.judged(stopped)?;
        self.note_mode("idle", stopped.word())?;
        Ok(stopped)
    }

    /// Plays a checked exercise from where F is (the caller has moved it to the start).
    ///
    /// # Errors
    /// Only a failure to write the log.
    pub fn play(
        &mut self,
        play: CheckedExercise,
        record: impl FnMut(&CycleRecord),
    ) -> anyhow::Result<Stopped> {
        let name = play.exercise().name();
        let now = self.player.t_s();
        self.mode
            .start_exercise(now, play)
            .map_err(|e| anyhow::anyhow!("exercise {name}: {e}"))?;
        self.note_mode("exercise", name)?;
        let stopped = self.player.play(&mut self.mode, None, record)?;
        let stopped = self.judged(stopped)?;
        self.note_mode("idle", stopped.word())?;
        Ok(stopped)
    }

    /// Moves the joints to `target` with the faster motor peaking at `peak_rate_rad_s`.
    ///
    /// # Errors
    /// Only a failure to write the log.
    pub fn move_joints(
        &mut self,
        target: JointAngles,
        peak_rate_rad_s: f64,
        record: impl FnMut(&CycleRecord),
    ) -> anyhow::Result<Stopped> {
        let now = self.player.t_s();
        self.mode
            .start_joint(now, target, peak_rate_rad_s)
            .map_err(|e| anyhow::anyhow!("joint move: {e}"))?;
        self.note_mode("joint", "move")?;
        let stopped = self.player.play(&mut self.mode, None, record)?;
        let stopped = self.judged(stopped)?;
        self.note_mode("idle", stopped.word())?;
        Ok(stopped)
    }

    /// Holds the pose for `duration_s` (to let the arm settle before a measurement).
    ///
    /// # Errors
    /// Only a failure to write the log.
    pub fn hold(&mut self, duration_s: f64) -> anyhow::Result<Stopped> {
        let deadline = self.player.t_s() + duration_s;
        let stopped = self.player.play(&mut self.mode, Some(deadline), |_| {})?;
        self.judged(stopped)
    }

    /// Learning mode for `duration_s`: the motors are released and their positions recorded
    /// while the arm is moved by hand; then the servos come back on where the arm was left.
    ///
    /// # Errors
    /// Only a failure to write the log, or a mode machine that is not idle.
    pub fn learn(&mut self, duration_s: f64) -> anyhow::Result<(Stopped, Recorder)> {
        self.mode
            .start_learning()
            .map_err(|e| anyhow::anyhow!("learning mode: {e}"))?;
        self.note_mode("learning", "record")?;
        let deadline = self.player.t_s() + duration_s;
        let stopped = self.player.play(&mut self.mode, Some(deadline), |_| {})?;
        let stopped = self.judged(stopped)?;
        let here = self.measured()?;
        let recorder = self
            .mode
            .finish_learning(here)
            .map_err(|e| anyhow::anyhow!("learning mode: {e}"))?;
        if stopped == Stopped::Completed {
            self.player
                .device()
                .enable()
                .map_err(|e| anyhow::anyhow!("re-enabling the servos: {e}"))?;
        }
        self.note_mode("idle", stopped.word())?;
        Ok((stopped, recorder))
    }

    /// A motion's end as the simulated device's bus monitor sees it: a command that broke a
    /// joint, speed or acceleration limit turns a completed motion into a fault, logged as a
    /// `bus_monitor` safety event. On the real device there is no monitor.
    fn judged(&mut self, stopped: Stopped) -> anyhow::Result<Stopped> {
        let Some(device) = self.player.device().transport().simulated() else {
            return Ok(stopped);
        };
        let guard = device.guard();
        let count = guard.violation_count();
        if count == self.violations_judged {
            return Ok(stopped);
        }
        let new = usize::try_from(self.violations_judged).unwrap_or(usize::MAX);
        let message = guard.violations().get(new).map_or_else(
            || format!("bus monitor: {count} command(s) out of limits in all"),
            |first| {
                format!(
                    "bus monitor: {first} ({} command(s) out of limits in this motion)",
                    count - self.violations_judged
                )
            },
        );
        self.violations_judged = count;
        self.safety_note("bus_monitor", &message, "none")?;
        Ok(match stopped {
            Stopped::Completed => Stopped::Fault(message),
            other => other,
        })
    }

    /// Writes one safety event, stamped now.
    fn safety_note(&mut self, kind: &str, message: &str, action: &str) -> anyhow::Result<()> {
        let t_s = self.player.t_s();
        if let Some(log) = self.player.log() {
            log.write(
                crate::runlog::Topic::Safety,
                std::time::Duration::from_secs_f64(t_s),
                &SafetyEvent {
                    t_s,
                    kind: kind.into(),
                    message: message.into(),
                    action: action.into(),
                },
            )?;
        }
        Ok(())
    }

    /// Where F really is: on the simulated device the physics' own end-effector (what an
    /// external measuring instrument would see, backlash and compliance included); on the
    /// real device, forward kinematics of the encoders.
    ///
    /// # Errors
    /// The device does not answer, or the encoders give no pose.
    pub fn true_f(&mut self) -> anyhow::Result<(Point, &'static str)> {
        if let Some(device) = self.player.device().transport().simulated() {
            return Ok((device.bus().plant().plant().f_mm(), "simulated_plant"));
        }
        let q = self.measured()?;
        let f = self
            .geometry
            .forward_f(q)
            .map_err(|e| anyhow::anyhow!("the encoders give no pose: {e}"))?;
        Ok((f, "encoders"))
    }

    /// Ends the run: motors off, the bus back to 19200 baud, the log finished. Returns the
    /// log's path.
    ///
    /// If the motors could not be switched off (the bus stopped answering after the last
    /// motion), that is a `communication` safety event in the log, and a run that had
    /// `Completed` ends as a fault instead: a servo may still be holding its goal.
    ///
    /// # Errors
    /// The log cannot be finished.
    pub fn close(mut self, stopped: &mut Stopped) -> anyhow::Result<PathBuf> {
        let epoch = self
            .player
            .device()
            .now()
            .saturating_sub(std::time::Duration::from_secs_f64(self.player.t_s()));
        let end_s = self.player.t_s();
        let (device, log) = self.player.into_parts();
        let (mut transport, closing_error) = match device.close() {
            Ok(t) => (t, None),
            Err((e, t)) => (t, Some(e)),
        };
        if let Some(e) = &closing_error
            && *stopped == Stopped::Completed
        {
            *stopped = Stopped::Fault(format!(
                "device: the motors could not be switched off at the end ({e}); a servo may still hold its goal: use the emergency stop"
            ));
        }
        let Some(mut log) = log else {
            return Ok(PathBuf::new());
        };
        if let Some(e) = closing_error {
            log.write(
                crate::runlog::Topic::Safety,
                std::time::Duration::from_secs_f64(end_s),
                &SafetyEvent {
                    t_s: end_s,
                    kind: "communication".into(),
                    message: format!("closing the bus: {e}"),
                    action: "bus_unreachable".into(),
                },
            )?;
        }
        if let Some(simulated) = transport.simulated_mut() {
            crate::sim_faults::log_injected_faults(simulated, epoch, &mut log)?;
        }
        log.finish()
    }
}

/// Opens `--port` (or the configuration's port), or builds the simulated device (with the
/// `--sim-fault` plan, and its bus monitor set to the configuration's limits). A port that
/// cannot be opened (a path that does not exist, a device that is not a serial port, one
/// another program holds) is refused input: nothing has been sent to the boards yet.
///
/// # Errors
/// A [`Refusal`] for a port that cannot be opened; a failure to build the simulated device.
pub fn open_link(
    global: &GlobalOptions,
    config: &Config,
    plant: PlantConfig,
) -> anyhow::Result<DeviceLink> {
    let faults = crate::sim_faults::parse_plan(&global.sim_fault)?;
    if global.port.is_some() && !faults.is_empty() {
        return Err(Refusal::new(
            "--sim-fault acts on the simulated device only: leave out --port (and the configuration's [device] port)",
        )
        .into());
    }
    let params = config.geometry.params();
    let limits = CommandLimits {
        joint_min_rad: params.joint_min_rad,
        joint_max_rad: params.joint_max_rad,
        max_rate_rad_s: config.run.limits.max_rate_rad_s,
        max_accel_rad_s2: config.run.limits.max_accel_rad_s2,
    };
    let home = config.run.home;
    DeviceLink::open(global.port.as_deref(), plant, home, limits, &faults).map_err(
        |e| match &global.port {
            Some(_) => Refusal::new(format!(
                "{e:#}; check --port or [device] port in the configuration"
            ))
            .into(),
            None => e,
        },
    )
}

/// Refuses a log path the run could not create, before the device is brought up: the path
/// must not be a folder, and its folder must exist or be creatable (as the log would create
/// it).
fn refuse_unwritable_log(path: &std::path::Path, given: bool) -> Result<(), Refusal> {
    let what = if given { "--log" } else { "the log" };
    if path.is_dir() {
        return Err(Refusal::new(format!(
            "{what} {} is a folder: name a file such as run.mcap",
            path.display()
        )));
    }
    let advice = if given {
        "choose another --log"
    } else {
        "choose another data folder with --data-dir"
    };
    match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(folder) => std::fs::create_dir_all(folder).map_err(|e| {
            Refusal::new(format!(
                "{what} {}: cannot create its folder {}: {e}; {advice}",
                path.display(),
                folder.display()
            ))
        }),
        None => Ok(()),
    }
}

/// Refuses a target F the linkage cannot reach with the safety margin kept from the joint
/// limits, naming the limit, before anything moves.
///
/// # Errors
/// The [`Refusal`](crate::failure::Refusal).
pub fn refuse_unreachable(config: &Config, target: Point) -> anyhow::Result<()> {
    let margin = config.run.limits.joint_margin_rad;
    let mut params = *config.geometry.params();
    params.joint_min_rad += margin;
    params.joint_max_rad -= margin;
    let narrowed = Geometry::new(params).map_err(|e| anyhow::anyhow!("joint margin: {e}"))?;
    narrowed
        .inverse(target)
        .map(drop)
        .map_err(|why| super::unreachable_point(target, why).into())
}

/// Exit status of a motion: `Ok` if it completed, a [`Fault`](crate::failure::Fault) (exit
/// status 1) otherwise.
///
/// # Errors
/// The fault.
pub fn stopped_to_result(stopped: &Stopped) -> anyhow::Result<()> {
    match stopped {
        Stopped::Completed => Ok(()),
        Stopped::Estop => Err(crate::failure::Fault("emergency stop".into()).into()),
        Stopped::Fault(reason) => Err(crate::failure::Fault(reason.clone()).into()),
    }
}

/// Refuses a motion whose joint rates or accelerations would break the supervisor's limits,
/// before anything moves, naming the first sample that does.
///
/// # Errors
/// The [`Refusal`].
pub fn check_pace(play: &CheckedExercise, limits: &SafetyLimits) -> Result<(), Refusal> {
    let rate_hz = 200.0;
    let samples = (play.duration_s() * rate_hz).ceil() as usize;
    let mut previous: Option<[f64; 2]> = None;
    for i in 0..=samples {
        let t_s = (i as f64 / rate_hz).min(play.duration_s());
        let Ok(sp) = play.setpoint(t_s) else { continue };
        for j in 0..2 {
            let rate = sp.rates_rad_s[j];
            if rate.abs() > limits.max_rate_rad_s {
                return Err(Refusal::limit(
                    format!(
                        "exercise {} needs theta{} at {:.1} deg/s at t = {t_s:.3} s, above the {:.1} deg/s limit: make it longer or smaller",
                        play.exercise().name(),
                        j + 1,
                        rate.abs().to_degrees(),
                        limits.max_rate_rad_s.to_degrees()
                    ),
                    "rate",
                ));
            }
            if let Some(prev) = previous {
                let accel = (rate - prev[j]) * rate_hz;
                if accel.abs() > limits.max_accel_rad_s2 {
                    return Err(Refusal::limit(
                        format!(
                            "exercise {} needs theta{} to accelerate at {:.0} deg/s^2 at t = {t_s:.3} s, above the {:.0} deg/s^2 limit: make it longer or smaller",
                            play.exercise().name(),
                            j + 1,
                            accel.abs().to_degrees(),
                            limits.max_accel_rad_s2.to_degrees()
                        ),
                        "acceleration",
                    ));
                }
            }
        }
        previous = Some(sp.rates_rad_s);
    }
    Ok(())
}

/// Refuses a control cycle shorter than one coordinated update takes on the wire at `baud`
/// (with a quarter to spare for the host), before the device is opened.
///
/// # Errors
/// The [`Refusal`].
pub fn refuse_short_cycle(settings: &RunSettings, baud: u32) -> Result<(), Refusal> {
    let reply_len = nurse_picservo::driver::NetworkConfig::NURSE
        .status_items
        .reply_len();
    let update = nurse_picservo::driver::coordinated_update_time(2, reply_len, baud);
    let needed = update.mul_f64(1.25);
    if settings.cycle < needed {
        return Err(Refusal::new(format!(
            "a {:.1} ms control cycle is too short at {baud} baud: one coordinated update takes up to {:.1} ms on the bus; set [device] cycle_ms to at least {:.0} or use --baud 115200",
            settings.cycle.as_secs_f64() * 1e3,
            update.as_secs_f64() * 1e3,
            (needed.as_secs_f64() * 1e3).ceil()
        )));
    }
    Ok(())
}
