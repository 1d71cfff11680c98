//! What every command that moves the device shares: opening the link (serial port or the
//! simulated device), bringing the boards up, the run log, the emergency stop, and playing
//! one motion after another through the run loop.

use std::path::PathBuf;

use nurse_controller::exercise::{CheckError, CheckedExercise, Exercise, WorkspaceCheck};
use nurse_controller::mode::{ModeMachine, Recorder};
use nurse_controller::safety::{SafetyLimits, Supervisor};
use nurse_kinematics::{Geometry, JointAngles, Point};
use nurse_sim::{CommandLimits, PlantConfig};

use crate::cli::GlobalOptions;
use crate::config::Config;
use crate::data::data_dir;
use crate::failure::Refusal;
use crate::link::DeviceLink;
use crate::lock::RunLock;
use crate::run::{CycleRecord, Device, Player, RunSettings, Stopped};
use crate::runlog::messages::{ModeChange, SafetyEvent};
use crate::runlog::{LogPlace, RunLog};
use crate::stop::{ESTOP_FILE, EmergencyStop, EstopFile, Watch};

/// One run on the device.
///
/// Between [`Motion::open`] and [`Motion::close`] a run holds the run lock (one device, one
/// run), watches the emergency stop, and owns the device: if the command leaves early on an
/// error, dropping the device stops the motors (see [`Device`]).
pub struct Motion {
    player: Player<DeviceLink>,
    mode: ModeMachine,
    geometry: Geometry,
    check: WorkspaceCheck,
    limits: SafetyLimits,
    /// Bus-monitor violations already reported, so that each motion is judged on its own.
    violations_judged: u64,
    /// Whether a motion has been played in this run.
    moved: bool,
    _watch: Watch,
    _lock: RunLock,
}

impl Motion {
    /// Opens the device (`--port`, or the simulated device), brings the boards up, and starts
    /// the run's log (`--log`, or a new file in the data folder) named after `run_name`.
    ///
    /// Everything that can be refused is refused before the boards are brought up: another run
    /// under way on the data folder or the port, an emergency stop that could not be pressed
    /// or watched, a log that exists already or cannot be written. An emergency stop pressed
    /// at any time since the command started stops the run at its first motion.
    ///
    /// # Errors
    /// A [`Refusal`] as above; a device that does not come up.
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
        let folder = data_dir(global);
        let lock = RunLock::acquire(&folder)?;
        let stop = EmergencyStop::new();
        let mut estop_file = EstopFile::since_command_start(folder.join(ESTOP_FILE));
        estop_file.prepare(&stop)?;
        let link = open_link(global, config, plant)?;
        let simulated = link.simulated().is_some();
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
        let supervisor = Supervisor::new(&geometry, settings.limits)
            .map_err(|e| anyhow::anyhow!("safety limits: {e}"))?;
        let place = match &global.log {
            Some(path) => LogPlace::Given(path.clone()),
            None => LogPlace::InFolder {
                folder: folder.join("logs"),
                run_name: run_name.to_owned(),
            },
        };
        let log = RunLog::create(&place, &metadata)?;
        let watch = estop_file.watch(stop.clone());
        let params = geometry.params();
        let device = Device::connect(link, global.baud, settings.clone())
            .map_err(|e| anyhow::anyhow!("the device did not come up: {e}"))
            .and_then(|d| {
                d.with_joint_range(params.joint_min_rad, params.joint_max_rad)
                    .map_err(|e| anyhow::anyhow!("joint limits: {e}"))
            });
        let device = match device {
            Ok(d) => d,
            Err(e) => {
                // Nothing was logged: a log of no run is no record.
                let path = log.path().to_path_buf();
                drop(log);
                let _ = std::fs::remove_file(path);
                return Err(e);
            }
        };
        let mut player = Player::new(device, geometry, supervisor, Some(log), stop);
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
            moved: false,
            _watch: watch,
            _lock: lock,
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

    /// Logs a change of mode. A log that cannot be written is failed, and the next motion
    /// (or the close) makes that a fault.
    fn note_mode(&mut self, mode: &str, reason: &str) {
        let t_s = self.player.t_s();
        if let Some(log) = self.player.log() {
            let _ = log.write(
                crate::runlog::Topic::Mode,
                std::time::Duration::from_secs_f64(t_s),
                &ModeChange {
                    t_s,
                    mode: mode.into(),
                    reason: reason.into(),
                },
            );
        }
    }

    /// The straight line from where F is now to `target`, its peak speed `speed_mm_s`, checked
    /// against the workspace (with the joint margin) and the supervisor's rate and acceleration
    /// limits.
    ///
    /// # Errors
    /// A [`Refusal`] naming the first sample that breaks a limit.
    /// A refusal before the run's first motion also removes the run's log, which then holds
    /// nothing: a refused command leaves no trace (the device stops when the motion drops).
    pub fn plan_line(&mut self, target: Point, speed_mm_s: f64) -> anyhow::Result<CheckedExercise> {
        let planned = self.plan_line_unlogged(target, speed_mm_s);
        if planned.is_err() && !self.moved {
            self.player.discard_log();
        }
        planned
    }

    fn plan_line_unlogged(
        &mut self,
        target: Point,
        speed_mm_s: f64,
    ) -> anyhow::Result<CheckedExercise> {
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
        check_pace(&checked, &self.limits).map_err(|r| {
            let message = r.message.replacen(
                &format!("exercise {}", checked.exercise().name()),
                "the line",
                1,
            );
            Refusal {
                message: format!(
                    "move from ({:.1}, {:.1}) to ({}, {}) mm: {message}",
                    from.x_mm, from.y_mm, target.x_mm, target.y_mm
                ),
                limit: r.limit,
            }
        })?;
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
        self.note_mode("cartesian", "move");
        self.moved = true;
        let stopped = self.player.play(&mut self.mode, None, record);
        let stopped = self.judged(stopped);
        self.note_mode("idle", stopped.word());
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
        self.note_mode("exercise", name);
        self.moved = true;
        let stopped = self.player.play(&mut self.mode, None, record);
        let stopped = self.judged(stopped);
        self.note_mode("idle", stopped.word());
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
        self.note_mode("joint", "move");
        self.moved = true;
        let stopped = self.player.play(&mut self.mode, None, record);
        let stopped = self.judged(stopped);
        self.note_mode("idle", stopped.word());
        Ok(stopped)
    }

    /// Holds the pose for `duration_s` (to let the arm settle before a measurement).
    ///
    /// # Errors
    /// Only a failure to write the log.
    pub fn hold(&mut self, duration_s: f64) -> anyhow::Result<Stopped> {
        let deadline = self.player.t_s() + duration_s;
        self.moved = true;
        let stopped = self.player.play(&mut self.mode, Some(deadline), |_| {});
        Ok(self.judged(stopped))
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
        self.note_mode("learning", "record");
        let deadline = self.player.t_s() + duration_s;
        self.moved = true;
        let stopped = self.player.play(&mut self.mode, Some(deadline), |_| {});
        let stopped = self.judged(stopped);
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
        self.note_mode("idle", stopped.word());
        Ok((stopped, recorder))
    }

    /// A motion's end as the simulated device's bus monitor sees it: a command that broke a
    /// joint, speed or acceleration limit turns a completed motion into a fault, logged as a
    /// `bus_monitor` safety event. On the real device there is no monitor.
    fn judged(&mut self, stopped: Stopped) -> Stopped {
        let Some(device) = self.player.device().transport().simulated() else {
            return stopped;
        };
        let guard = device.guard();
        let count = guard.violation_count();
        if count == self.violations_judged {
            return stopped;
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
        self.safety_note("bus_monitor", &message, "none");
        match stopped {
            Stopped::Completed => Stopped::Fault(message),
            other => other,
        }
    }

    /// Writes one safety event, stamped now (a failed log is the next motion's fault).
    fn safety_note(&mut self, kind: &str, message: &str, action: &str) {
        let t_s = self.player.t_s();
        if let Some(log) = self.player.log() {
            let _ = log.write(
                crate::runlog::Topic::Safety,
                std::time::Duration::from_secs_f64(t_s),
                &SafetyEvent {
                    t_s,
                    kind: kind.into(),
                    message: message.into(),
                    action: action.into(),
                },
            );
        }
    }

    /// Where F really is: on the simulated device the physics' own end-effector (what an
    /// external measuring instrument would see, backlash and compliance included); on the
    /// real device, forward kinematics of the encoders.
    ///
    /// # Errors
    /// The device does not answer, or the encoders give no pose.
    pub fn true_f(&mut self) -> anyhow::Result<(Point, &'static str)> {
        if let Some(device) = self.player.device().transport().simulated() {
            return Ok((device.bus().plant().f_mm(), "simulated_plant"));
        }
        let q = self.measured()?;
        let f = self
            .geometry
            .forward_f(q)
            .map_err(|e| anyhow::anyhow!("the encoders give no pose: {e}"))?;
        Ok((f, "encoders"))
    }

    /// Ends the run: motors off, the bus back to 19200 baud, the log finished. Returns the
    /// log's path. Never fails: what goes wrong here becomes the run's fault.
    ///
    /// If the motors could not be switched off (the bus stopped answering after the last
    /// motion), that is a `communication` safety event in the log, and a run that had
    /// `Completed` ends as a fault instead: a servo may still be holding its goal. A log that
    /// cannot be finished (or failed before) keeps every chunk that reached the disk whole,
    /// and a run that had `Completed` ends as a fault that says so.
    pub fn close(mut self, stopped: &mut Stopped) -> PathBuf {
        let epoch = self
            .player
            .device()
            .now()
            .saturating_sub(std::time::Duration::from_secs_f64(self.player.t_s()));
        let end_s = self.player.t_s();
        let Self { player, .. } = self;
        let (device, log) = player.into_parts();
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
            return PathBuf::new();
        };
        let path = log.path().to_path_buf();
        if let Some(e) = closing_error {
            let _ = log.write(
                crate::runlog::Topic::Safety,
                std::time::Duration::from_secs_f64(end_s),
                &SafetyEvent {
                    t_s: end_s,
                    kind: "communication".into(),
                    message: format!("closing the bus: {e}"),
                    action: "bus_unreachable".into(),
                },
            );
        }
        if let Some(simulated) = transport.simulated_mut() {
            let _ = crate::sim_faults::log_injected_faults(simulated, epoch, &mut log);
        }
        if let Err(e) = log.finish()
            && *stopped == Stopped::Completed
        {
            *stopped = Stopped::Fault(format!("{e:#}; the log keeps what reached the disk"));
        }
        path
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
    if let Some(port) = &global.port {
        crate::lock::refuse_port_in_use(port)?;
    }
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
