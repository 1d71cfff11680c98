//! Playing one exercise on the device as a session of the patient's history: the request
//! (the exercise and its customisation, from the command line, the interface or Python), the
//! checks, the approach to its start, the run and the stored session, and the figures.

use nurse_controller::assist::AssistLevel;
use nurse_controller::exercise::dose::{Dose, DoseChanges, DoseError};
use nurse_controller::exercise::{
    ArmModel, ArmSide, CheckError, CheckedExercise, Exercise, ExerciseKind, ExerciseParams,
};
use nurse_picservo::driver::{BITS_PER_BYTE, LinkStats};
use nurse_sim::PlantConfig;
use serde::Serialize;

pub use super::assisted_exercise::{AssistFigures, AssistRepetition};
use super::assisted_exercise::{
    RepetitionEnd, assist_figures, play_assisted_repetitions, progressed, refuse_channel,
};
use super::fivedof::{RideFigures, RideHandle, VaroneRide};
use super::live::{LiveRun, LiveSample, LiveSink, Phase, RunStarted, repetition_at, wall_ms};
use super::{CycleRecord, DeviceRun, JointFigures, RunStats, Stopped};
use crate::Context;
use crate::config::Config;
use crate::data::{CommandStore, refuse_user_errors};
use crate::failure::{Fault, Refusal};
use crate::runlog::Topic;
use crate::stop::EmergencyStop;
use nurse_store::{Arm, SessionEnd, SessionStart, VaroneFigures};

/// An exercise to play, customised; what is left out comes from the patient's prescription,
/// else from the exercise's defaults.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExerciseRequest {
    /// The exercise's name in the library.
    pub name: String,
    /// What the request changes of the dose (repetitions, scale, centre, repetition time).
    pub changes: DoseChanges,
    /// The patient: arm side and lengths, prescription, and the history the session joins.
    pub patient: Option<String>,
    /// How much the robot does (`--assist`). Left out: the patient's stored level (where the
    /// progression rule left it after their last assisted session), else 100, passive
    /// guidance.
    pub assist: Option<AssistLevel>,
}

/// The result of playing an exercise (`exercise run`, `learn replay`; `docs/cli.md`), plus
/// the patient and session.
#[derive(Debug, Serialize)]
pub struct ExerciseResult {
    /// Exercise name.
    pub exercise: String,
    /// How long the exercise played (without the approach), s: the whole of it when it
    /// completed, up to the stop otherwise.
    pub duration_s: f64,
    /// How long the exercise was to last (all repetitions, without the approach), s.
    pub planned_s: f64,
    /// Control cycles recorded during the exercise.
    pub samples: usize,
    /// RMS distance between commanded and measured F, mm.
    pub rms_error_mm: f64,
    /// Largest distance between commanded and measured F, mm.
    pub max_error_mm: f64,
    /// Motor M1 then M2.
    pub joints: [JointFigures; 2],
    /// `completed`, `estop` or `fault`.
    pub stopped: &'static str,
    /// Why it stopped, for `estop` and `fault`.
    pub reason: Option<String>,
    /// The run's MCAP log.
    pub log: String,
    /// The patient, if any.
    pub patient: Option<String>,
    /// The session's number in the history, if stored.
    pub session: Option<i64>,
    /// The bus while the exercise played (without the approach).
    pub bus: BusFigures,
    /// VARONE's figures, for a 5-DoF session (VARONE riding on F).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub varone: Option<RideFigures>,
    /// Assist as needed's figures, for an assisted exercise (`--assist` below 100).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub assist: Option<AssistFigures>,
}

/// What the exercise cost the bus: the traffic both ways while it played.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct BusFigures {
    /// Bytes per second on the wire, host to boards and back together.
    pub bytes_per_s: f64,
    /// The share of the time the line carries a byte, one way or the other: the host waits
    /// for each reply before it sends again, so the two pairs take turns and the bus is full at
    /// baud / 10 bytes per second in all.
    pub wire_share: f64,
    /// Exchanges (a command and its reply) per second.
    pub exchanges_per_s: f64,
    /// Commands sent again after a failed attempt.
    pub retries: u64,
}

impl BusFigures {
    /// The traffic between two readings of the link's counters `elapsed_s` apart, on a bus at
    /// `bits_per_second`.
    #[must_use]
    pub fn between(
        before: LinkStats,
        after: LinkStats,
        elapsed_s: f64,
        bits_per_second: u32,
    ) -> Self {
        if elapsed_s <= 0.0 {
            return Self::default();
        }
        let bytes =
            (after.bytes_out + after.bytes_in).saturating_sub(before.bytes_out + before.bytes_in);
        let bytes_per_s = bytes as f64 / elapsed_s;
        let capacity = f64::from(bits_per_second) / f64::from(BITS_PER_BYTE);
        Self {
            bytes_per_s,
            wire_share: bytes_per_s / capacity,
            exchanges_per_s: after.exchanges.saturating_sub(before.exchanges) as f64 / elapsed_s,
            retries: after.retries.saturating_sub(before.retries),
        }
    }
}

impl ExerciseResult {
    /// The result as lines for a person: the figures, each motor's, and the log.
    #[must_use]
    pub fn text(&self) -> String {
        let of_planned = if self.stopped == "completed" {
            String::new()
        } else {
            format!(" of {:.1} s", self.planned_s)
        };
        let mut text = format!(
            "{}: {} after {:.1} s{of_planned}, {} samples; tracking error at F: RMS {:.3} mm, max {:.3} mm",
            self.exercise,
            self.stopped,
            self.duration_s,
            self.samples,
            self.rms_error_mm,
            self.max_error_mm
        );
        for (name, j) in ["M1", "M2"].iter().zip(&self.joints) {
            text.push_str(&format!(
                "\n  {name}: {:.2} .. {:.2} deg, |vel| <= {:.2} deg/s, |acc| <= {:.1} deg/s^2, |torque| <= {:.0} N mm",
                j.min_deg, j.max_deg, j.max_abs_vel_deg_s, j.max_abs_acc_deg_s2, j.peak_torque_nmm
            ));
        }
        if let Some(v) = &self.varone {
            text.push_str("\n  ");
            text.push_str(&v.text());
        }
        if let Some(a) = &self.assist {
            let ended = a.stop_reason.as_ref().map_or_else(
                || a.outcome.to_owned(),
                |r| format!("stopped by the law: {r}"),
            );
            text.push_str(&format!(
                "\n  assist at level {}: {ended}; the patient's share of the work {:.0} % ({:.3} J of {:.3} J), the robot's force on them at most {:.2} N (limit {:.2} N)",
                a.level,
                a.patient_work_share * 100.0,
                a.patient_work_j,
                a.patient_work_j + a.robot_work_j,
                a.peak_robot_force_n,
                a.assist_force_n
            ));
            if let Some(sparc) = a.sparc {
                text.push_str(&format!("; the hand's smoothness (SPARC) {sparc:.2}"));
            }
            if let Some(next) = a.next_level {
                text.push_str(&format!("; the next session at level {next}"));
            }
        }
        text.push_str(&format!("\n  log: {}", self.log));
        text
    }

    /// Exit status 1 for a run that did not complete: the [`Fault`] with its reason.
    ///
    /// # Errors
    /// The fault.
    pub fn into_result(&self) -> anyhow::Result<()> {
        match self.stopped {
            "completed" => Ok(()),
            other => Err(Fault(self.reason.clone().unwrap_or_else(|| other.to_owned())).into()),
        }
    }
}

/// The exercise a user asked for, customised and checked, or the refusal that says why not.
///
/// # Errors
/// A [`Refusal`] naming what is wrong.
pub fn prepare(
    args: &ExerciseRequest,
    config: &Config,
    store: &CommandStore<'_>,
) -> anyhow::Result<(CheckedExercise, ExerciseParams, AssistLevel)> {
    prepare_from(args, None, config, store)
}

/// [`prepare`], from `prescribed` rather than the patient's latest prescription if given.
fn prepare_from(
    args: &ExerciseRequest,
    prescribed: Option<Dose>,
    config: &Config,
    store: &CommandStore<'_>,
) -> anyhow::Result<(CheckedExercise, ExerciseParams, AssistLevel)> {
    let refused = |e: DoseError| crate::preflight::dose_refusal(&args.name, &e);
    let kind = ExerciseKind::from_name(&args.name)
        .ok_or_else(|| refused(DoseError::UnknownExercise(args.name.clone())))?;
    let mut dose = prescribed.unwrap_or(Dose::defaults(kind));
    let (mut side, mut arm) = (ArmSide::Right, ArmModel::MEAN_ADULT);
    let mut assist = args.assist.unwrap_or_default();
    if let Some(id) = &args.patient {
        let store = store.get()?;
        let patient = store.patient(id).map_err(refuse_user_errors)?;
        side = match patient.arm {
            Arm::Left => ArmSide::Left,
            Arm::Right => ArmSide::Right,
        };
        arm = ArmModel {
            upper_arm_mm: patient.upper_arm_mm,
            forearm_mm: patient.forearm_mm,
            ..ArmModel::MEAN_ADULT
        };
        if args.assist.is_none()
            && let Some(stored) = store.assist_level(id).map_err(refuse_user_errors)?
        {
            assist = stored;
        }
        if prescribed.is_none()
            && let Some(rx) = store
                .latest_prescription(id, kind.name())
                .map_err(refuse_user_errors)?
        {
            dose = rx.dose;
        }
    }
    let params = dose
        .changed(&args.changes)
        .map_err(refused)?
        .params(side, arm);
    let play = check_params(kind, &params, config)?;
    if !assist.is_passive() {
        refuse_channel(&play, config)?;
    }
    Ok((play, params, assist))
}

/// The checks a prescription passes before it is kept: those of `exercise run --patient` on
/// exactly its values (the dose's bounds, the workspace for the patient's arm, the pace, the
/// current), so that what is prescribed can be played. `patient prescribe`, the interface's
/// prescription and a prescription pulled from the clinic pass it.
///
/// # Errors
/// A [`Refusal`] naming what is wrong.
pub fn check_prescription(
    rx: &nurse_store::Prescription,
    config: &Config,
    store: &CommandStore<'_>,
) -> anyhow::Result<()> {
    check_prescription_at(rx, AssistLevel::PASSIVE, config, store)
}

/// [`check_prescription`] for a prescription played at `assist`: below 100 also the channel
/// around its path (`patient prescribe --assist`).
///
/// # Errors
/// A [`Refusal`] naming what is wrong.
pub fn check_prescription_at(
    rx: &nurse_store::Prescription,
    assist: AssistLevel,
    config: &Config,
    store: &CommandStore<'_>,
) -> anyhow::Result<()> {
    let request = ExerciseRequest {
        name: rx.dose.exercise().name().to_owned(),
        changes: DoseChanges::default(),
        patient: Some(rx.patient_id.clone()),
        assist: Some(assist),
    };
    prepare_from(&request, Some(rx.dose), config, store).map(drop)
}

/// The checks of [`prepare`] on the parameters of an exercise already put together (the
/// patient's arm, the dose): the dose, the workspace with the joint margin, and the pace
/// limits. The clinic's view checks a prescription for a patient at home with it.
///
/// # Errors
/// A [`Refusal`] naming what is wrong.
pub fn check_params(
    kind: ExerciseKind,
    params: &ExerciseParams,
    config: &Config,
) -> anyhow::Result<CheckedExercise> {
    crate::preflight::checked_dose(
        kind.name(),
        params.scale,
        Some([params.centre.x_mm, params.centre.y_mm]),
        Some(params.period_s),
        params.repetitions,
    )?;
    let exercise = Exercise::new(kind, params)
        .map_err(|e| Refusal::new(format!("exercise {}: {e}", kind.name())))?;
    let check =
        nurse_controller::exercise::WorkspaceCheck::with_margin(config.run.limits.joint_margin_rad);
    let play = exercise.check(&config.geometry, &check).map_err(|e| match e {
        CheckError::Refused(r) => Refusal::limit(
            format!(
                "exercise {} leaves the workspace at t = {:.3} s (sample {}), F = ({:.1}, {:.1}) mm: {}; make it smaller or move its centre",
                kind.name(),
                r.t_s,
                r.sample,
                r.point.x_mm,
                r.point.y_mm,
                r.reason
            ),
            r.reason.limit_name(),
        ),
        other => Refusal::new(format!("exercise {}: {other}", kind.name())),
    })?;
    crate::preflight::refuse_pace(&play, &config.run.limits)?;
    crate::preflight::refuse_current(&play, params, kind, config)?;
    Ok(play)
}

/// Plays the exercise of `args` on the device and records the session.
///
/// # Errors
/// A refusal (nothing moved), or a failure to bring up the device or write the log.
pub fn run_exercise(
    args: &ExerciseRequest,
    config: &Config,
    global: &Context,
) -> anyhow::Result<ExerciseResult> {
    run_exercise_riding(args, None, config, global, &CommandStore::new(global))
}

/// [`run_exercise`], with VARONE riding on F if `ride` says so: the 5-DoF session, on the
/// command's `store`.
///
/// # Errors
/// As [`run_exercise`].
pub fn run_exercise_riding(
    args: &ExerciseRequest,
    ride: Option<VaroneRide>,
    config: &Config,
    global: &Context,
    store: &CommandStore<'_>,
) -> anyhow::Result<ExerciseResult> {
    run_exercise_with(args, ride, None, config, global, store)
}

/// [`run_exercise_riding`], with every cycle of the approach and the exercise handed to a
/// live view (the interface's patient view) and the view's own emergency stop: assisted too,
/// the view shown the law's target; with VARONE riding, each sample carries the wrist's latest
/// angles.
///
/// # Errors
/// As [`run_exercise`].
pub fn run_exercise_live(
    args: &ExerciseRequest,
    ride: Option<VaroneRide>,
    sink: &dyn LiveSink,
    stop: &EmergencyStop,
    config: &Config,
    global: &Context,
    store: &CommandStore<'_>,
) -> anyhow::Result<ExerciseResult> {
    run_exercise_with(args, ride, Some((sink, stop)), config, global, store)
}

fn run_exercise_with(
    args: &ExerciseRequest,
    ride: Option<VaroneRide>,
    live: Option<(&dyn LiveSink, &EmergencyStop)>,
    config: &Config,
    global: &Context,
    store: &CommandStore<'_>,
) -> anyhow::Result<ExerciseResult> {
    // With the real handgrip's port, the session is a 5-DoF one whatever the caller asked:
    // the patient's prescribed wrist motion, else the defaults.
    let ride = match (ride, &global.imu_port) {
        (None, Some(_)) => Some(super::ride_request::RideRequest::default().ride(
            args.patient.as_deref(),
            config,
            store,
        )?),
        (ride, _) => ride,
    };
    // The handgrip streams in real time: the simulated NURSE keeps to the wall clock with it.
    let paced;
    let global = if global.imu_port.is_some() && global.port.is_none() {
        paced = Context {
            sim_wall_clock: true,
            ..global.clone()
        };
        &paced
    } else {
        global
    };
    if ride.is_some() && args.assist.is_some_and(|l| !l.is_passive()) {
        return Err(Refusal::new(
            "--assist below 100 with VARONE riding on F is not built: the force estimate's model of the linkage does not carry the wrist; leave out --assist or the --varone options",
        )
        .into());
    }
    let (play, params, assist) = prepare(args, config, store)?;
    // A 5-DoF session is passive guidance, whatever level the patient has stored.
    let assist = if ride.is_some() {
        AssistLevel::PASSIVE
    } else {
        assist
    };
    let name = play.exercise().name().to_owned();
    let single = if assist.is_passive() {
        None
    } else if params.repetitions == 1 {
        Some(play.clone())
    } else {
        let kind = ExerciseKind::from_name(&name).ok_or_else(|| {
            crate::preflight::dose_refusal(&name, &DoseError::UnknownExercise(name.clone()))
        })?;
        let one = ExerciseParams {
            repetitions: 1,
            ..params
        };
        Some(check_params(kind, &one, config)?)
    };
    let live = live.map(|(sink, stop)| LiveRun {
        sink,
        repetitions: params.repetitions,
        stop,
    });
    play_repeated(
        play,
        &name,
        args.patient.as_deref(),
        config,
        global,
        store,
        live,
        params.repetitions,
        Movement {
            ride,
            assist,
            single,
        },
    )
}

/// The `session` metadata record of a run's log: the session's row id and the patient's
/// pseudonymous id (empty for a run without a patient), nothing else from the store.
#[must_use]
pub fn session_metadata(
    session: i64,
    patient: Option<&str>,
) -> std::collections::BTreeMap<String, String> {
    std::collections::BTreeMap::from([
        ("session".to_owned(), session.to_string()),
        ("patient".to_owned(), patient.unwrap_or_default().to_owned()),
    ])
}

/// Moves F to the start of `play`, plays it, stores the session (for `patient`, if any) and
/// returns the figures: `exercise run` and `learn replay` share this.
///
/// # Errors
/// A failure to bring up the device or to write the log or the database.
pub fn play_checked(
    play: CheckedExercise,
    name: &str,
    patient: Option<&str>,
    config: &Config,
    global: &Context,
    store: &CommandStore<'_>,
) -> anyhow::Result<ExerciseResult> {
    play_checked_live(play, name, patient, config, global, store, None)
}

/// [`play_checked`], with every cycle of the approach and the exercise handed to a live view
/// (the interface's patient view) as well.
///
/// # Errors
/// As [`play_checked`].
pub fn play_checked_live(
    play: CheckedExercise,
    name: &str,
    patient: Option<&str>,
    config: &Config,
    global: &Context,
    store: &CommandStore<'_>,
    live: Option<LiveRun<'_>>,
) -> anyhow::Result<ExerciseResult> {
    let repetitions = live.map_or(1, |l| l.repetitions);
    play_repeated(
        play,
        name,
        patient,
        config,
        global,
        store,
        live,
        repetitions,
        Movement::default(),
    )
}

/// How the exercise moves besides its path: VARONE riding on F, and the assistance.
#[derive(Debug, Clone, Default)]
struct Movement {
    ride: Option<VaroneRide>,
    assist: AssistLevel,
    /// One repetition of the exercise, for an assisted one: the law plays one at a time.
    single: Option<CheckedExercise>,
}

/// [`play_checked_live`] of an exercise of `repetitions`, which divide its figures per
/// repetition in the session, with VARONE riding on F if `ride` says so.
#[allow(clippy::too_many_arguments)]
fn play_repeated(
    play: CheckedExercise,
    name: &str,
    patient: Option<&str>,
    config: &Config,
    global: &Context,
    store: &CommandStore<'_>,
    live: Option<LiveRun<'_>>,
    repetitions: u32,
    movement: Movement,
) -> anyhow::Result<ExerciseResult> {
    let Movement {
        ride,
        assist,
        single,
    } = movement;
    let assisted = !assist.is_passive();
    let name = name.to_owned();
    let path_mm = live.map(|_| super::live::path_points(&play));
    let duration_s = play.duration_s();
    let start = play
        .setpoint(0.0)
        .map_err(|e| Refusal::new(format!("exercise {name}: {e}")))?
        .f;
    // The store first: a data folder or database that is wrong is refused before the device
    // is brought up or a log is started.
    let store = store.get()?;
    let riding = match (ride, &global.imu_port) {
        (Some(r), Some(port)) => Some(RideHandle::on_handgrip(
            r,
            config.geometry,
            port,
            config.varone.required,
        )?),
        (Some(r), None) => Some(RideHandle::new(r, config.geometry, duration_s)?),
        (None, _) => None,
    };
    let mut motion = match (&live, ride) {
        (_, Some(ride)) => {
            let plant = ride.carried_by(PlantConfig {
                geometry: config.geometry,
                ..PlantConfig::default()
            });
            let stop = live.map_or_else(EmergencyStop::new, |l| l.stop.clone());
            DeviceRun::open_with_topics(global, config, &name, plant, stop, &Topic::FIVE_DOF)?
        }
        (_, None) if assisted => {
            let plant = PlantConfig {
                geometry: config.geometry,
                ..PlantConfig::default()
            };
            let stop = live.map_or_else(EmergencyStop::new, |l| l.stop.clone());
            let topics: &[Topic] = if global.port.is_none() {
                &Topic::ASSIST_SIMULATED
            } else {
                &Topic::ASSIST
            };
            DeviceRun::open_with_topics(global, config, &name, plant, stop, topics)?
        }
        (Some(live), None) => DeviceRun::open_stopped_by(global, config, &name, live.stop.clone())?,
        (None, None) => DeviceRun::open(global, config, &name)?,
    };
    // The approach is planned before the session starts: a refusal leaves no session behind.
    motion.plan_line(start, config.run.approach_speed_mm_s)?;
    // The run lock is held from here on, so `patient delete` cannot run now; it may have run
    // between the checks and the lock. Its patient gone, the run is refused with its log
    // removed, as if it had been asked for an unknown patient (before, it ended as a fault
    // and left a log of nobody's).
    let session = store
        .begin_session(&SessionStart {
            patient_id: patient.map(str::to_owned),
            exercise: name.clone(),
            log_path: motion.log_path().map(|p| p.display().to_string()),
        })
        .map_err(|e| {
            if matches!(e, nurse_store::StoreError::NotFound { .. }) {
                motion.discard_log_unmoved();
            }
            crate::data::refuse_user_errors(e)
        })?;
    // The log says which session it is and whose, by the pseudonymous id only (no name or
    // notes: a log can be shared for analysis). A failed write fails the log, and the run's
    // next write ends it as a fault with the session row.
    let _ = motion.log_metadata("session", session_metadata(session, patient));
    if assisted {
        let _ = motion.log_metadata(
            "assist",
            std::collections::BTreeMap::from([
                ("level".to_owned(), assist.to_string()),
                (
                    "assist_force_n".to_owned(),
                    config.run.assist_force_n.to_string(),
                ),
                ("gains".to_owned(), "assist".to_owned()),
            ]),
        );
    }
    if let (Some(ride), Some(riding)) = (ride, &riding) {
        let mut metadata = std::collections::BTreeMap::from([
            ("motion".to_owned(), ride.motion.name().to_owned()),
            ("levels".to_owned(), ride.levels_text()),
            (
                "carried_kg".to_owned(),
                nurse_kinematics::varone::DEVICE_MASS_KG.to_string(),
            ),
        ]);
        if riding.is_handgrip() {
            metadata.insert("source".to_owned(), "handgrip".to_owned());
            metadata.insert("required".to_owned(), config.varone.required.to_string());
        } else {
            metadata.insert("source".to_owned(), "simulated".to_owned());
            metadata.insert("imu_rate_hz".to_owned(), "100".to_owned());
        }
        let _ = motion.log_metadata("varone", metadata);
    }
    if let (Some(live), Some(path_mm)) = (live, path_mm) {
        live.sink.started(&RunStarted {
            session,
            exercise: name.clone(),
            patient: patient.map(str::to_owned),
            planned_s: duration_s,
            repetitions,
            path_mm,
            log: motion.log_path().map(|p| p.display().to_string()),
        });
    }
    // The repetition an assisted exercise is playing (the law plays one at a time, at the
    // patient's pace); a passive one's follows from the time.
    let assisted_repetition = std::cell::Cell::new(1u32);
    let repetition_of = |exercise_t_s: f64| {
        if assisted {
            assisted_repetition.get()
        } else {
            repetition_at(exercise_t_s, duration_s, repetitions)
        }
    };
    let show = |rec: &CycleRecord, phase: Phase, exercise_t_s: f64| {
        if let Some(live) = live {
            live.sink.sample(&LiveSample {
                t_s: rec.t_s,
                exercise_t_s,
                phase,
                target_mm: {
                    // Assisted, the target the patient is shown is the law's, not the
                    // set-point (which follows them).
                    let target = rec.target_mm.unwrap_or(rec.setpoint.f);
                    [target.x_mm, target.y_mm]
                },
                measured_mm: [rec.measured_f.x_mm, rec.measured_f.y_mm],
                repetition: match phase {
                    Phase::Approach => 0,
                    Phase::Exercise => repetition_of(exercise_t_s),
                },
                wall_ms: wall_ms(),
                wrist: riding.as_ref().and_then(RideHandle::latest),
            });
        }
    };
    // From here on every way out ends the session row; the device stops on its own if the
    // command leaves early (dropping the motion stops the motors).
    let mut stopped = motion
        .move_to(start, config.run.approach_speed_mm_s, |rec| {
            show(rec, Phase::Approach, 0.0);
        })
        .unwrap_or_else(|e| Stopped::Fault(format!("{e:#}")));
    let mut ends: Vec<RepetitionEnd> = Vec::new();
    let mut stats = RunStats::new(config.run.cycle.as_secs_f64());
    let mut per_repetition = super::RepetitionStats::new(config.run.cycle.as_secs_f64());
    let mut hand = super::hand::HandTrace::new(config.run.cycle.as_secs_f64());
    let mut played = None::<(f64, f64)>;
    let mut bus = BusFigures::default();
    if stopped == Stopped::Completed {
        let before = motion.device().link_stats();
        let from = motion.device().now();
        let cycles = (duration_s / config.run.cycle.as_secs_f64()).ceil() as u64;
        let progress = crate::output::progress(cycles, &name);
        motion.set_companion(riding.as_ref().map(RideHandle::companion));
        let mut on_cycle = |rec: &CycleRecord| {
            progress.inc(1);
            played = Some(played.map_or((rec.t_s, rec.t_s), |(first, _)| (first, rec.t_s)));
            show(
                rec,
                Phase::Exercise,
                played.map_or(0.0, |(first, t)| t - first),
            );
            hand.push(rec.measured_f);
            per_repetition.push(
                repetition_of(played.map_or(0.0, |(first, t)| t - first)),
                rec.t_s,
                rec.setpoint.f,
                rec.measured_f,
            );
            stats.push(
                rec.t_s,
                rec.setpoint.f,
                rec.measured_f,
                [
                    rec.setpoint.angles.theta1_rad,
                    rec.setpoint.angles.theta2_rad,
                ],
                [
                    rec.readout.measured.angles.theta1_rad,
                    rec.readout.measured.angles.theta2_rad,
                ],
                rec.readout.measured.rates_rad_s,
                rec.torque_nmm,
            );
        };
        let played_out = match &single {
            Some(one) => {
                let mut played_repetitions = |k: u32| assisted_repetition.set(k);
                play_assisted_repetitions(
                    &mut motion,
                    one,
                    repetitions,
                    assist,
                    config,
                    &mut on_cycle,
                    &mut played_repetitions,
                    &mut ends,
                )
            }
            None => motion.play(play, on_cycle),
        };
        stopped = played_out.unwrap_or_else(|e| Stopped::Fault(format!("{e:#}")));
        progress.finish_and_clear();
        motion.set_companion(None);
        let device = motion.device();
        bus = BusFigures::between(
            before,
            device.link_stats(),
            device.now().saturating_sub(from).as_secs_f64(),
            device.bits_per_second(),
        );
    }
    // The wrist's figures before the log closes: the real handgrip's reading stops here, and
    // its stream's health goes into the log.
    let ride_figures = riding.as_ref().map(RideHandle::figures);
    if let Some((_, Some(health))) = &ride_figures {
        let _ = motion.log_metadata("stream_health", health.clone());
    }
    let log = motion.close(&mut stopped);
    let (rms_error_mm, max_error_mm) = stats.tracking_error_mm();
    let reason = match &stopped {
        Stopped::Completed => None,
        Stopped::Estop => Some("emergency stop".to_owned()),
        Stopped::Fault(r) => Some(r.clone()),
    };
    let played_s = match (&stopped, played) {
        // The patient sets the pace of an assisted exercise: the time it took.
        (Stopped::Completed, Some((first, last))) if assisted => last - first,
        (Stopped::Completed, _) => duration_s,
        (_, Some((first, last))) => (last - first).clamp(0.0, duration_s),
        (_, None) => 0.0,
    };
    let mut result = ExerciseResult {
        exercise: name,
        duration_s: played_s,
        planned_s: duration_s,
        samples: stats.samples(),
        rms_error_mm,
        max_error_mm,
        joints: [stats.joint(0), stats.joint(1)],
        stopped: stopped.word(),
        reason: reason.clone(),
        log: log.display().to_string(),
        patient: patient.map(str::to_owned),
        session: Some(session),
        bus,
        varone: ride_figures.map(|(figures, _)| figures),
        assist: assisted.then(|| assist_figures(assist, &ends, config)),
    };
    // The patient's level for their next session, by the progression rule on how the law
    // ended this one (a trip or the emergency stop says nothing of their ability).
    let repetition_s = duration_s / f64::from(repetitions.max(1));
    let next_level = match patient {
        Some(id) if assisted => progressed(assist, &ends, repetition_s).map(|next| (id, next)),
        _ => None,
    };
    if let Some((id, next)) = next_level {
        store.set_assist_level(id, next)?;
        if let Some(a) = result.assist.as_mut() {
            a.next_level = Some(next.percent());
        }
    }
    if let Some(v) = &result.varone {
        store.record_varone(
            session,
            &VaroneFigures {
                motion: v.motion.to_owned(),
                levels: v.levels,
                rms_error_deg: v.rms_error_deg.is_finite().then_some(v.rms_error_deg),
                range_of_motion_deg: v
                    .range_of_motion_deg
                    .iter()
                    .all(|d| d.is_finite())
                    .then_some(v.range_of_motion_deg),
                sparc: v.sparc.is_finite().then_some(v.sparc),
            },
        )?;
    }
    if let Some(figures) = hand.figures() {
        store.record_hand(session, &figures)?;
    }
    store.end_session(
        session,
        &SessionEnd {
            stopped: stopped.word(),
            reason,
            rms_error_mm: Some(rms_error_mm),
            max_error_mm: Some(max_error_mm),
            summary_json: serde_json::to_string(&result).ok(),
            repetitions: per_repetition.figures(),
        },
    )?;
    Ok(result)
}
