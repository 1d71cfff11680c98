//! `exercise list` and `exercise run`: the library, and playing one exercise on the device.

use clap::{Args, Subcommand};
use nurse_controller::exercise::{
    ArmModel, ArmSide, CheckError, CheckedExercise, Exercise, ExerciseKind, ExerciseParams,
};
use nurse_kinematics::Point;
use serde::Serialize;

use crate::cli::{GlobalOptions, positive_number};
use crate::commands::motion::Motion;
use crate::commands::patient::{parse_point, refuse_user_errors};
use crate::config::Config;
use crate::data::open_store;
use crate::failure::{Fault, Refusal};
use crate::output::emit;
use crate::run::{JointFigures, RunStats, Stopped};
use crate::store::{Arm, SessionEnd, SessionStart};

/// `exercise` subcommands.
#[derive(Debug, Subcommand)]
pub enum ExerciseCommand {
    /// Lists the exercise library.
    List,
    /// Plays an exercise on the device: moves F to its start, plays it, reports the figures.
    Run(RunArgs),
}

/// Options of `exercise run`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    /// Exercise name (see `exercise list`).
    pub name: String,
    /// Repetitions [default: the patient's prescription, else 1].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeat: Option<u32>,
    /// Size factor [default: the prescription's, else 1].
    #[arg(long, value_parser = positive_number)]
    pub scale: Option<f64>,
    /// Centre of the exercise, X_MM,Y_MM [default: the prescription's, else (0, 424)].
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
    pub center: Option<[f64; 2]>,
    /// Duration of one repetition, s [default: the prescription's, else the exercise's].
    #[arg(long, value_parser = positive_number)]
    pub duration: Option<f64>,
    /// The patient: their arm side and lengths shape the exercise, their prescription gives
    /// the defaults, and the session is stored in their history.
    #[arg(long)]
    pub patient: Option<String>,
}

#[derive(Serialize)]
struct LibraryEntry {
    name: &'static str,
    description: &'static str,
    duration_s: f64,
}

/// The result of `exercise run` (`docs/cli.md`), plus the patient and session.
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
}

/// Runs an `exercise` subcommand.
pub fn run(cmd: &ExerciseCommand, config: &Config, global: &GlobalOptions) -> anyhow::Result<()> {
    match cmd {
        ExerciseCommand::List => {
            let entries: Vec<LibraryEntry> = ExerciseKind::ALL
                .iter()
                .map(|k| LibraryEntry {
                    name: k.name(),
                    description: k.description(),
                    duration_s: k.default_period_s(),
                })
                .collect();
            emit(global.json, &entries, |list| {
                list.iter()
                    .map(|e| format!("{:<13} {:>4} s  {}", e.name, e.duration_s, e.description))
                    .collect::<Vec<_>>()
                    .join("\n")
            })
        }
        ExerciseCommand::Run(args) => report(&run_exercise(args, config, global)?, global),
    }
}

/// Prints an exercise's result and turns a stop into exit status 1.
///
/// # Errors
/// The [`Fault`] of a run that did not complete.
pub fn report(result: &ExerciseResult, global: &GlobalOptions) -> anyhow::Result<()> {
    emit(global.json, result, |r| {
        let of_planned = if r.stopped == "completed" {
            String::new()
        } else {
            format!(" of {:.1} s", r.planned_s)
        };
        let mut text = format!(
            "{}: {} after {:.1} s{of_planned}, {} samples; tracking error at F: RMS {:.3} mm, max {:.3} mm",
            r.exercise, r.stopped, r.duration_s, r.samples, r.rms_error_mm, r.max_error_mm
        );
        for (name, j) in ["M1", "M2"].iter().zip(&r.joints) {
            text.push_str(&format!(
                "\n  {name}: {:.2} .. {:.2} deg, |vel| <= {:.2} deg/s, |acc| <= {:.1} deg/s^2, |torque| <= {:.0} N mm",
                j.min_deg, j.max_deg, j.max_abs_vel_deg_s, j.max_abs_acc_deg_s2, j.peak_torque_nmm
            ));
        }
        text.push_str(&format!("\n  log: {}", r.log));
        text
    })?;
    match result.stopped {
        "completed" => Ok(()),
        other => Err(Fault(result.reason.clone().unwrap_or_else(|| other.to_owned())).into()),
    }
}

/// The longest exercise one run plays, s (four hours). The workspace and pace checks sample
/// the whole exercise before it starts, so a duration typed as 1e308 would hang them rather
/// than run.
pub const MAX_EXERCISE_S: f64 = 4.0 * 3600.0;

/// The shortest repetition, s. The pace check samples an exercise every 5 ms, so one of a few
/// microseconds would slip between its samples and "play" in a single cycle.
pub const MIN_PERIOD_S: f64 = 0.1;

/// The smallest size factor: below it F would move a few millimetres, which is no exercise.
pub const MIN_SCALE: f64 = 0.05;

/// Refuses an exercise of `repetitions` of `period_s` that lasts longer than
/// [`MAX_EXERCISE_S`].
///
/// # Errors
/// The [`Refusal`].
pub fn refuse_too_long(name: &str, period_s: f64, repetitions: u32) -> Result<(), Refusal> {
    let total_s = period_s * f64::from(repetitions);
    if total_s <= MAX_EXERCISE_S {
        return Ok(());
    }
    Err(Refusal::new(format!(
        "exercise {name}: {repetitions} x {period_s} s is longer than the {MAX_EXERCISE_S} s one run may last: fewer repetitions (--repeat) or a shorter --duration"
    )))
}

/// Refuses a size factor or a repetition time too small to make an exercise, and an exercise
/// too long for one run: `exercise run` and `patient prescribe` check the same.
///
/// # Errors
/// The [`Refusal`], naming the option.
pub fn refuse_odd_dose(
    name: &str,
    scale: f64,
    period_s: Option<f64>,
    repetitions: u32,
) -> Result<(), Refusal> {
    if scale < MIN_SCALE {
        return Err(Refusal::new(format!(
            "exercise {name}: --scale {scale} is below the smallest, {MIN_SCALE}"
        )));
    }
    if let Some(period_s) = period_s {
        if period_s < MIN_PERIOD_S {
            return Err(Refusal::new(format!(
                "exercise {name}: --duration {period_s} s is shorter than the shortest repetition, {MIN_PERIOD_S} s"
            )));
        }
        refuse_too_long(name, period_s, repetitions)?;
    }
    Ok(())
}

/// The exercise a user asked for, customised and checked, or the refusal that says why not.
fn prepare(
    args: &RunArgs,
    config: &Config,
    global: &GlobalOptions,
) -> anyhow::Result<(CheckedExercise, ExerciseParams)> {
    let kind = ExerciseKind::from_name(&args.name).ok_or_else(|| {
        let names: Vec<_> = ExerciseKind::ALL.iter().map(|k| k.name()).collect();
        Refusal::new(format!(
            "unknown exercise '{}': the library has {}",
            args.name,
            names.join(", ")
        ))
    })?;
    let mut params = ExerciseParams::defaults(kind);
    if let Some(id) = &args.patient {
        let store = open_store(global)?;
        let patient = store.patient(id).map_err(refuse_user_errors)?;
        params.side = match patient.arm {
            Arm::Left => ArmSide::Left,
            Arm::Right => ArmSide::Right,
        };
        params.arm = ArmModel {
            upper_arm_mm: patient.upper_arm_mm,
            forearm_mm: patient.forearm_mm,
            ..ArmModel::MEAN_ADULT
        };
        if let Some(rx) = store
            .latest_prescription(id, kind.name())
            .map_err(refuse_user_errors)?
        {
            params.scale = rx.scale;
            params.repetitions = rx.repetitions;
            if let Some([x, y]) = rx.center_mm {
                params.centre = Point::new(x, y);
            }
            if let Some(d) = rx.duration_s {
                params.period_s = d;
            }
        }
    }
    if let Some(s) = args.scale {
        params.scale = s;
    }
    if let Some(n) = args.repeat {
        params.repetitions = n;
    }
    if let Some([x, y]) = args.center {
        params.centre = Point::new(x, y);
    }
    if let Some(d) = args.duration {
        params.period_s = d;
    }
    refuse_odd_dose(
        kind.name(),
        params.scale,
        Some(params.period_s),
        params.repetitions,
    )?;
    let exercise = Exercise::new(kind, &params)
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
    crate::commands::motion::check_pace(&play, &config.run.limits)?;
    Ok((play, params))
}

/// Plays the exercise of `args` on the device and records the session.
///
/// # Errors
/// A refusal (nothing moved), or a failure to bring up the device or write the log.
pub fn run_exercise(
    args: &RunArgs,
    config: &Config,
    global: &GlobalOptions,
) -> anyhow::Result<ExerciseResult> {
    let (play, _params) = prepare(args, config, global)?;
    let name = play.exercise().name().to_owned();
    play_checked(play, &name, args.patient.as_deref(), config, global)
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
    global: &GlobalOptions,
) -> anyhow::Result<ExerciseResult> {
    let name = name.to_owned();
    let duration_s = play.duration_s();
    let start = play
        .setpoint(0.0)
        .map_err(|e| Refusal::new(format!("exercise {name}: {e}")))?
        .f;
    // The store first: a data folder or database that is wrong is refused before the device
    // is brought up or a log is started.
    let store = open_store(global)?;
    let mut motion = Motion::open(global, config, &name)?;
    // The approach is planned before the session starts: a refusal leaves no session behind.
    motion.plan_line(start, config.run.approach_speed_mm_s)?;
    let session = store.begin_session(&SessionStart {
        patient_id: patient.map(str::to_owned),
        exercise: name.clone(),
        log_path: motion.log_path().map(|p| p.display().to_string()),
    })?;
    // From here on every way out ends the session row; the device stops on its own if the
    // command leaves early (dropping the motion stops the motors).
    let mut stopped = motion
        .move_to(start, config.run.approach_speed_mm_s, |_| {})
        .unwrap_or_else(|e| Stopped::Fault(format!("{e:#}")));
    let mut stats = RunStats::new(config.run.cycle.as_secs_f64());
    let mut played = None::<(f64, f64)>;
    if stopped == Stopped::Completed {
        let cycles = (duration_s / config.run.cycle.as_secs_f64()).ceil() as u64;
        let progress = crate::output::progress(cycles, &name);
        stopped = motion
            .play(play, |rec| {
                progress.inc(1);
                played = Some(played.map_or((rec.t_s, rec.t_s), |(first, _)| (first, rec.t_s)));
                stats.push(
                    rec.setpoint.f,
                    rec.measured_f,
                    [
                        rec.readout.measured.angles.theta1_rad,
                        rec.readout.measured.angles.theta2_rad,
                    ],
                    rec.readout.measured.rates_rad_s,
                    rec.torque_nmm,
                );
            })
            .unwrap_or_else(|e| Stopped::Fault(format!("{e:#}")));
        progress.finish_and_clear();
    }
    let log = motion.close(&mut stopped);
    let (rms_error_mm, max_error_mm) = stats.tracking_error_mm();
    let reason = match &stopped {
        Stopped::Completed => None,
        Stopped::Estop => Some("emergency stop".to_owned()),
        Stopped::Fault(r) => Some(r.clone()),
    };
    let played_s = match (&stopped, played) {
        (Stopped::Completed, _) => duration_s,
        (_, Some((first, last))) => (last - first).clamp(0.0, duration_s),
        (_, None) => 0.0,
    };
    let result = ExerciseResult {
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
    };
    store.end_session(
        session,
        &SessionEnd {
            stopped: stopped.word(),
            reason,
            rms_error_mm: Some(rms_error_mm),
            max_error_mm: Some(max_error_mm),
            summary_json: serde_json::to_string(&result).ok(),
        },
    )?;
    Ok(result)
}
