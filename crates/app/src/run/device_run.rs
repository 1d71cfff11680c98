//! One run on the device, as every command that moves it has it: the run lock, the emergency
//! stop, the log, the boards brought up, and one motion after another through the run loop
//! ([`Player`]), until [`DeviceRun::close`].

use std::path::PathBuf;

use nurse_controller::assist::{AssistLevel, AssistParams, AssistSummary, ForceEstimator};
use nurse_controller::exercise::{CheckError, CheckedExercise, Exercise, WorkspaceCheck};
use nurse_controller::mode::{ModeMachine, Recorder};
use nurse_controller::safety::{SafetyLimits, Supervisor};
use nurse_kinematics::{Geometry, JointAngles, Point};
use nurse_sim::{Patient, PlantConfig};

use crate::Context;
use crate::config::Config;
use crate::data::data_dir;
use crate::failure::Refusal;
use crate::link::DeviceLink;
use crate::lock::RunLock;
use crate::run::assisted::Interaction;
use crate::run::device::ConnectError;
use crate::run::homing::{RecordPlace, Trust};
use crate::run::{CycleRecord, Device, Player, Stopped};
use crate::runlog::messages::{ModeChange, SafetyEvent};
use crate::runlog::{LogPlace, RunLog, Topic};
use crate::stop::{ESTOP_FILE, EmergencyStop, EstopFile, Watch};

/// One run on the device.
///
/// Between [`DeviceRun::open`] and [`DeviceRun::close`] a run holds the run lock (one device, one
/// run), watches the emergency stop, and owns the device: if the command leaves early on an
/// error, dropping the device stops the motors (see [`Device`]).
pub struct DeviceRun {
    player: Player<DeviceLink>,
    mode: ModeMachine,
    geometry: Geometry,
    check: WorkspaceCheck,
    limits: SafetyLimits,
    /// Bus-monitor violations already reported, so that each motion is judged on its own.
    violations_judged: u64,
    /// Whether a motion has been played in this run.
    moved: bool,
    /// The line [`DeviceRun::plan_line`] accepted last (target, speed), while nothing moved.
    planned: Option<(Point, f64)>,
    _watch: Watch,
    _lock: RunLock,
}

/// Shows a simulated patient who tries (`--sim-patient`) the target, on the simulated
/// device's clock; any other link, and any other patient, has nothing to be shown.
fn show_simulated_patient(link: &mut DeviceLink, target_mm: Point) {
    if let Some(device) = link.simulated_mut() {
        let plant = device.bus_mut().plant_mut();
        let now_s = plant.now_s();
        if let Patient::Trying(patient) = plant.patient_mut() {
            patient.show_target(now_s, target_mm);
        }
    }
}

/// The simulated patient's force on F from the physics; `None` on a real link.
fn simulated_patient_force(link: &DeviceLink) -> Option<Point> {
    link.simulated()
        .map(|device| device.bus().plant().patient_force_n())
}

/// A device that did not connect: not homed (or its record not writable) is refused input,
/// exit 2, nothing energised; the bus failing is a fault.
#[must_use]
pub fn connect_error(e: ConnectError) -> anyhow::Error {
    match e {
        ConnectError::NotHomed(_) | ConnectError::Record(_) => Refusal::new(e.to_string()).into(),
        ConnectError::Driver(e) => anyhow::anyhow!("the device did not come up: {e}"),
        ConnectError::Range(_) => anyhow::anyhow!("{e}"),
    }
}

impl DeviceRun {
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
    pub fn open(global: &Context, config: &Config, run_name: &str) -> anyhow::Result<Self> {
        Self::open_stopped_by(global, config, run_name, EmergencyStop::new())
    }

    /// [`DeviceRun::open`] with a given simulated plant (for the patient model in learning mode).
    ///
    /// # Errors
    /// As [`DeviceRun::open`].
    pub fn open_with(
        global: &Context,
        config: &Config,
        run_name: &str,
        plant: PlantConfig,
    ) -> anyhow::Result<Self> {
        Self::open_inner(
            global,
            config,
            run_name,
            plant,
            EmergencyStop::new(),
            &Topic::ALL,
        )
    }

    /// [`DeviceRun::open_with`], also stopped when `stop` is pressed (as
    /// [`DeviceRun::open_stopped_by`]), with `more_topics` in the log beside [`Topic::ALL`]
    /// (the 5-DoF session's VARONE channels).
    ///
    /// # Errors
    /// As [`DeviceRun::open`].
    pub fn open_with_topics(
        global: &Context,
        config: &Config,
        run_name: &str,
        plant: PlantConfig,
        stop: EmergencyStop,
        more_topics: &[Topic],
    ) -> anyhow::Result<Self> {
        let topics: Vec<Topic> = Topic::ALL.iter().chain(more_topics).copied().collect();
        Self::open_inner(global, config, run_name, plant, stop, &topics)
    }

    /// [`DeviceRun::open`], also stopped when `stop` is pressed: the interface's button and
    /// dead man press it in memory, so the run stops even where the emergency-stop file cannot
    /// be written (a full disk).
    ///
    /// # Errors
    /// As [`DeviceRun::open`].
    pub fn open_stopped_by(
        global: &Context,
        config: &Config,
        run_name: &str,
        stop: EmergencyStop,
    ) -> anyhow::Result<Self> {
        let plant = PlantConfig {
            geometry: config.geometry,
            ..PlantConfig::default()
        };
        Self::open_inner(global, config, run_name, plant, stop, &Topic::ALL)
    }

    fn open_inner(
        global: &Context,
        config: &Config,
        run_name: &str,
        plant: PlantConfig,
        stop: EmergencyStop,
        topics: &[Topic],
    ) -> anyhow::Result<Self> {
        let settings = config.run.clone();
        let geometry = config.geometry;
        crate::preflight::refuse_short_cycle(&settings, global.baud)?;
        let folder = data_dir(global);
        let lock = RunLock::acquire(&folder)?;
        let mut estop_file = EstopFile::since_command_start(folder.join(ESTOP_FILE));
        estop_file.prepare(&stop)?;
        let link = crate::link::open_link(global, config, plant)?;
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
        let log = RunLog::create_with_topics(&place, &metadata, topics)?;
        let watch = estop_file.watch(stop.clone());
        let params = geometry.params();
        let trust = match &global.port {
            Some(port) if !simulated => Trust::Record {
                place: RecordPlace::new(&folder, port),
                joint_min_rad: params.joint_min_rad,
                joint_max_rad: params.joint_max_rad,
            },
            _ => Trust::BornHomed,
        };
        let device = Device::connect(link, global.baud, settings.clone(), trust)
            .map_err(connect_error)
            .and_then(|d| {
                d.with_joint_range(params.joint_min_rad, params.joint_max_rad)
                    .map_err(|e| anyhow::anyhow!("joint limits: {e}"))
            });
        let device = match device {
            Ok(d) => d,
            Err(e) => {
                log.discard();
                return Err(e);
            }
        };
        let mut player = Player::new(device, geometry, supervisor, Some(log), stop);
        player.set_patient_view(Some(show_simulated_patient));
        player.set_patient_truth(Some(simulated_patient_force));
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
            planned: None,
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

    /// Writes a metadata record `name` into the run's log, if it has one. A log that cannot
    /// be written is failed, which the run's next write reports as a fault.
    ///
    /// # Errors
    /// The log cannot be written.
    pub fn log_metadata(
        &mut self,
        name: &str,
        metadata: std::collections::BTreeMap<String, String>,
    ) -> anyhow::Result<()> {
        match self.player.log() {
            Some(log) => log.write_metadata(name, metadata),
            None => Ok(()),
        }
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

    /// Sets (or removes) what else each recorded cycle of the motions to come writes into
    /// the log: see [`Companion`](crate::run::player::Companion).
    pub fn set_companion(&mut self, companion: Option<crate::run::player::Companion>) {
        self.player.set_companion(companion);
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

    /// Removes the run's log, before the run's first motion (after it, the log is kept: it
    /// says what moved). For a run refused once the device is up, as [`Self::plan_line`] does.
    pub fn discard_log_unmoved(&mut self) {
        if !self.moved {
            self.player.discard_log();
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
        match &planned {
            Ok(_) => self.planned = Some((target, speed_mm_s)),
            Err(_) if !self.moved => self.player.discard_log(),
            Err(_) => {}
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
        crate::preflight::refuse_pace(&checked, &self.limits).map_err(|r| {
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
    /// [`DeviceRun::plan_line`] has accepted it.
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
        // refusal that names the sample. A plan the caller made just before, with nothing
        // moved since, stands: planning again would cost another exchange with the boards.
        if self.planned.take() != Some((target, speed_mm_s)) {
            self.plan_line(target, speed_mm_s)?;
            self.planned = None;
        }
        let now = self.player.t_s();
        self.mode
            .start_cartesian(now, target, speed_mm_s, &self.check)
            .map_err(|e| anyhow::anyhow!("move to ({}, {}) mm: {e}", target.x_mm, target.y_mm))?;
        Ok(self.play_started("cartesian", "move", record))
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
        Ok(self.play_started("exercise", name, record))
    }

    /// Plays a checked exercise with the patient leading at `level` (assist as needed,
    /// `docs/assist.md`), from where F is (the caller has moved it to the start): the boards
    /// on the soft assist gains (`SetGain::ASSIST`) from its start, the assist law's set-point
    /// streamed every cycle from the force `estimator` gives from the boards' replies, every
    /// supervisor rule judging each cycle as in any motion. Completed, the motors go off for
    /// an instant and come back on where the arm is on the configuration's gains, so that the
    /// stiff servo takes over without a jump. Ended by the law's smooth stop (its reason in
    /// [`DeviceRun::assisted`]), the set-point at rest, the motors go off and stay off, the
    /// gains set back: a motion after it needs the servos on again (`Device::enable`). After a
    /// trip, the estop or a bus failure (motors already off), the gains are set back as far as
    /// the bus lets.
    ///
    /// # Errors
    /// A law the mode machine refuses (its channel out of the workspace, a parameter out of
    /// range), or a failure to write the log.
    pub fn play_assisted(
        &mut self,
        play: CheckedExercise,
        level: AssistLevel,
        params: AssistParams,
        estimator: ForceEstimator,
        record: impl FnMut(&CycleRecord),
    ) -> anyhow::Result<Stopped> {
        let name = play.exercise().name();
        let normal = self.player.device().settings().gains;
        self.mode
            .start_assisted(play, level, params)
            .map_err(|e| anyhow::anyhow!("exercise {name}: {e}"))?;
        if let Err(e) = self.player.device().set_gains(Interaction::GAINS) {
            let _ = self.player.device().stop_smoothly();
            let _ = self.player.device().set_gains(normal);
            return Ok(Stopped::Fault(format!(
                "device: setting the assist gains: {e}"
            )));
        }
        self.player
            .set_interaction(Some(Interaction::new(estimator)));
        let stopped = self.play_started("assisted", name, record);
        self.player.set_interaction(None);
        // Completed: the servos come back on, stiff, where the arm is. The law's smooth stop
        // (the patient left the channel, pulled like a spasm, beyond the estimate, or
        // stalled) ends like a trip's stop: the set-point has come to rest, and the motors stay
        // off, so that a patient who may still be pulling is not held by the stiff servo.
        let law_stopped = matches!(
            self.mode.assisted(),
            Some((nurse_controller::assist::Outcome::Stopped(_), _))
        );
        let holding = stopped == Stopped::Completed && !law_stopped;
        let device = self.player.device();
        let restored = if holding {
            device
                .motors_off()
                .and_then(|()| device.set_gains(normal))
                .and_then(|()| device.enable())
                .and_then(|()| device.read())
                .map(|r| Some(r.measured.angles))
        } else if stopped == Stopped::Completed {
            device
                .motors_off()
                .and_then(|()| device.set_gains(normal))
                .map(|()| None)
        } else {
            device.set_gains(normal).map(|()| None)
        };
        match restored {
            Ok(Some(here)) => {
                self.mode
                    .hold_at(here)
                    .map_err(|e| anyhow::anyhow!("exercise {name}: {e}"))?;
                Ok(stopped)
            }
            Ok(None) => Ok(stopped),
            Err(e) if stopped == Stopped::Completed => {
                let _ = self.player.device().motors_off();
                Ok(Stopped::Fault(format!(
                    "device: back to the configuration's gains after the assisted exercise: {e}"
                )))
            }
            Err(_) => Ok(stopped),
        }
    }

    /// How the last assisted exercise ended (the law's outcome) and its work, once it has.
    #[must_use]
    pub fn assisted(&self) -> Option<(nurse_controller::assist::Outcome, AssistSummary)> {
        self.mode.assisted()
    }

    /// The work and peak force of the last assisted exercise (or of the one running).
    #[must_use]
    pub fn assist_summary(&self) -> Option<AssistSummary> {
        self.mode.assist_summary()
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
        Ok(self.play_started("joint", "move", record))
    }

    /// Holds the pose for `duration_s` (to let the arm settle before a measurement).
    ///
    /// # Errors
    /// Only a failure to write the log.
    pub fn hold(&mut self, duration_s: f64) -> anyhow::Result<Stopped> {
        let deadline = self.player.t_s() + duration_s;
        self.moved = true;
        self.planned = None;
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
        self.planned = None;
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

    /// Plays the motion the mode machine was just started on, noting the change of mode
    /// before and after, and judges its end.
    fn play_started(
        &mut self,
        mode: &str,
        reason: &str,
        record: impl FnMut(&CycleRecord),
    ) -> Stopped {
        self.note_mode(mode, reason);
        self.moved = true;
        self.planned = None;
        let stopped = self.player.play(&mut self.mode, None, record);
        let stopped = self.judged(stopped);
        self.note_mode("idle", stopped.word());
        stopped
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
