//! Playing one exercise on the device as a session of the patient's history: the request
//! (the exercise and its customisation, from the command line, the interface or Python), the
//! checks, the approach to its start, the run and the stored session, and the figures.

use nurse_controller::assist::{AssistLevel, Outcome, Progression, RepetitionResult};
use nurse_controller::exercise::{
    ArmModel, ArmSide, CheckError, CheckedExercise, Exercise, ExerciseKind, ExerciseParams,
};
use nurse_kinematics::Point;
use nurse_picservo::driver::{BITS_PER_BYTE, LinkStats};
use nurse_sim::PlantConfig;
use serde::Serialize;

use super::fivedof::{RideFigures, RideHandle, VaroneRide};
use super::live::{LiveRun, LiveSample, Phase, RunStarted, repetition_at, wall_ms};
use super::{CycleRecord, DeviceRun, JointFigures, RunStats, Stopped};
use crate::Context;
use crate::config::Config;
use crate::data::{open_store, refuse_user_errors};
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
    /// Repetitions.
    pub repeat: Option<u32>,
    /// Size factor.
    pub scale: Option<f64>,
    /// Centre, mm.
    pub center_mm: Option<[f64; 2]>,
    /// Duration of one repetition, s.
    pub duration_s: Option<f64>,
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

/// What an assisted exercise gave (`exercise run --assist LEVEL`, `docs/assist.md`).
#[derive(Debug, Clone, Serialize)]
pub struct AssistFigures {
    /// The level, percent: 1 to 99 active-assisted, 0 active, negative resistive.
    pub level: i8,
    /// `completed`, or the name of the law's smooth stop that ended the exercise early
    /// (`left_channel`, `spasm_like_pull`, `force_beyond_estimate`, `stalled`).
    pub outcome: &'static str,
    /// Why the law stopped it, for a smooth stop.
    pub stop_reason: Option<String>,
    /// The patient's share of the positive work done on F along the path, 0 to 1 (their
    /// estimated force times F's velocity, over that and the robot's help).
    pub patient_work_share: f64,
    /// The patient's positive work on F, J (from the estimate).
    pub patient_work_j: f64,
    /// The positive work of the robot's help, J.
    pub robot_work_j: f64,
    /// The largest force the robot put on the patient at F, N.
    pub peak_robot_force_n: f64,
    /// The limit on it, N (`[limits] assist_force_n`).
    pub assist_force_n: f64,
    /// For a patient: the level the progression rule stores for their next session
    /// (`Progression::DEFAULT`), when the law ended the exercise (completed or stopped) at a
    /// level the rule moves (0 to 99; a resistive level is the therapist's to change).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub next_level: Option<i8>,
    /// Each repetition played, in order: the law plays one repetition at a time.
    pub repetitions: Vec<AssistRepetition>,
}

/// How one repetition of an assisted exercise went.
#[derive(Debug, Clone, Serialize)]
pub struct AssistRepetition {
    /// `completed`, the name of the law's smooth stop, or `interrupted` (a trip, the
    /// emergency stop).
    pub outcome: &'static str,
    /// Why the law stopped it, for a smooth stop.
    pub stop_reason: Option<String>,
    /// How long it took, s.
    pub duration_s: f64,
    /// The patient's share of its work, 0 to 1.
    pub patient_work_share: f64,
    /// The largest force the robot put on the patient in it, N.
    pub peak_robot_force_n: f64,
}

/// How the law ended one repetition (`None`: it did not; a trip or the emergency stop
/// interrupted it), and its work.
#[derive(Debug, Clone, Copy)]
struct RepetitionEnd {
    ended: Option<Outcome>,
    summary: nurse_controller::assist::AssistSummary,
}

impl RepetitionEnd {
    fn outcome(&self) -> (&'static str, Option<String>) {
        match self.ended {
            Some(Outcome::Completed) => ("completed", None),
            Some(Outcome::Stopped(why)) => (why.name(), Some(why.to_string())),
            None => ("interrupted", None),
        }
    }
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
            let [p, d, f] = v.levels;
            text.push_str(&format!(
                "\n  VARONE on F ({:.3} kg): {} at levels {p},{d},{f}, {} samples, RMS {:.3} deg from the prescription",
                v.carried_kg, v.motion, v.samples, v.rms_error_deg
            ));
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
    global: &Context,
) -> anyhow::Result<(CheckedExercise, ExerciseParams, AssistLevel)> {
    let kind = ExerciseKind::from_name(&args.name).ok_or_else(|| {
        let names: Vec<_> = ExerciseKind::ALL.iter().map(|k| k.name()).collect();
        Refusal::new(format!(
            "unknown exercise '{}': the library has {}",
            args.name,
            names.join(", ")
        ))
    })?;
    let mut params = ExerciseParams::defaults(kind);
    let mut assist = args.assist.unwrap_or_default();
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
        if args.assist.is_none()
            && let Some(stored) = store.assist_level(id).map_err(refuse_user_errors)?
        {
            assist = stored;
        }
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
    if let Some([x, y]) = args.center_mm {
        params.centre = Point::new(x, y);
    }
    if let Some(d) = args.duration_s {
        params.period_s = d;
    }
    let play = check_params(kind, &params, config)?;
    if !assist.is_passive() {
        refuse_channel(&play, config)?;
    }
    Ok((play, params, assist))
}

/// Refuses an assisted exercise whose channel (the law's `channel_edge_mm` around the path,
/// inside which its set-point stays) leaves the workspace: every set-point the law can give
/// must be one the linkage reaches.
///
/// # Errors
/// A [`Refusal`] naming the first point out of reach.
fn refuse_channel(play: &CheckedExercise, config: &Config) -> anyhow::Result<()> {
    let params = super::assisted::params(config);
    let edge_mm = params.channel_edge_mm;
    play.check_channel(edge_mm).map_err(|e| {
        let name = play.exercise().name();
        match e {
            CheckError::Refused(r) => Refusal::limit(
                format!(
                    "exercise {name} with assistance: the channel of {edge_mm} mm around its path leaves the workspace near t = {:.3} s, at F = ({:.1}, {:.1}) mm: {}; make it smaller or move its centre",
                    r.t_s, r.point.x_mm, r.point.y_mm, r.reason
                ),
                r.reason.limit_name(),
            )
            .into(),
            other => anyhow::Error::from(Refusal::new(format!("exercise {name}: {other}"))),
        }
    })?;
    refuse_channel_pace(play, &params, config)
}

/// Refuses an assisted exercise where the law's set-point could ask a joint for more than the
/// supervisor's acceleration limit: the law bounds F's acceleration (`max_accel_mm_s2`, and by
/// the smooth stop's deceleration more at the channel's edge), and near the workspace's edge,
/// where the linkage stretches towards a singularity, a joint needs far more for the same
/// acceleration at F (a circle centred at (0, 760) mm tripped on it). At every point of the
/// channel, the joint accelerations J^-1 a for the largest `a` in any direction stay within the
/// limit.
///
/// # Errors
/// A [`Refusal`] naming the first point where they do not.
fn refuse_channel_pace(
    play: &CheckedExercise,
    params: &nurse_controller::assist::AssistParams,
    config: &Config,
) -> anyhow::Result<()> {
    let accel_mm_s2 = params.max_accel_mm_s2 + params.stop_decel_mm_s2;
    let limit_rad_s2 = config.run.limits.max_accel_rad_s2;
    let geometry = &config.geometry;
    for (_, t_s, point) in play.channel_points(params.channel_edge_mm) {
        // Reachable: the channel passed its check.
        let Ok(angles) = geometry.inverse(point) else {
            continue;
        };
        let needed_rad_s2 = geometry
            .jacobian(angles)
            .inverse()
            .map_or(f64::INFINITY, |inv| {
                (0..2)
                    .map(|k| inv.row(k).norm() * accel_mm_s2)
                    .fold(0.0, f64::max)
            });
        if needed_rad_s2 > limit_rad_s2 {
            return Err(Refusal::limit(
                format!(
                    "exercise {} with assistance: near t = {t_s:.3} s, at F = ({:.1}, {:.1}) mm in the channel around its path, the law's {accel_mm_s2:.0} mm/s^2 at F would ask a joint for {:.0} deg/s^2, above the {:.0} deg/s^2 limit (the linkage stretches towards a singularity there): move it towards the middle of the workspace or make it smaller",
                    play.exercise().name(),
                    point.x_mm,
                    point.y_mm,
                    needed_rad_s2.to_degrees(),
                    limit_rad_s2.to_degrees()
                ),
                "acceleration",
            )
            .into());
        }
    }
    Ok(())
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
    global: &Context,
) -> anyhow::Result<()> {
    check_prescription_at(rx, AssistLevel::PASSIVE, config, global)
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
    global: &Context,
) -> anyhow::Result<()> {
    crate::preflight::refuse_odd_dose(&rx.exercise, rx.scale, rx.duration_s, rx.repetitions)?;
    let kind = ExerciseKind::from_name(&rx.exercise);
    // Every value given, so that the check sees this prescription and not the patient's last.
    let defaults = kind.map(ExerciseParams::defaults);
    let request = ExerciseRequest {
        name: rx.exercise.clone(),
        repeat: Some(rx.repetitions),
        scale: Some(rx.scale),
        center_mm: rx
            .center_mm
            .or(defaults.map(|d| [d.centre.x_mm, d.centre.y_mm])),
        duration_s: rx.duration_s.or(defaults.map(|d| d.period_s)),
        patient: Some(rx.patient_id.clone()),
        assist: Some(assist),
    };
    prepare(&request, config, global).map(drop)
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
    crate::preflight::refuse_odd_dose(
        kind.name(),
        params.scale,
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
    run_exercise_riding(args, None, config, global)
}

/// [`run_exercise`], with VARONE riding on F if `ride` says so: the 5-DoF session.
///
/// # Errors
/// As [`run_exercise`].
pub fn run_exercise_riding(
    args: &ExerciseRequest,
    ride: Option<VaroneRide>,
    config: &Config,
    global: &Context,
) -> anyhow::Result<ExerciseResult> {
    if ride.is_some() && args.assist.is_some_and(|l| !l.is_passive()) {
        return Err(Refusal::new(
            "--assist below 100 with VARONE riding on F is not built: the force estimate's model of the linkage does not carry the wrist; leave out --assist or the --varone options",
        )
        .into());
    }
    let (play, params, assist) = prepare(args, config, global)?;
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
        let kind = ExerciseKind::from_name(&name)
            .ok_or_else(|| Refusal::new(format!("unknown exercise '{name}'")))?;
        let one = ExerciseParams {
            repetitions: 1,
            ..params
        };
        Some(check_params(kind, &one, config)?)
    };
    play_repeated(
        play,
        &name,
        args.patient.as_deref(),
        config,
        global,
        None,
        params.repetitions,
        Movement {
            ride,
            assist,
            single,
        },
    )
}

/// Plays `repetitions` of the assisted exercise `one` (one repetition), the law anew for each
/// from where F is, after a line back to the start when the last one left F away from it (the
/// law's end lies within `end_tolerance_mm` of the path's end, a smooth stop anywhere in the
/// channel); notes each repetition's number as it starts and how it ended in `ends`. Stops
/// after the first that does not complete: a trip, the emergency stop or a bus failure, and
/// also the law's smooth stop, which leaves a patient who may still be pulling (away from the
/// channel, in a spasm): the servo that takes over at rest is the stiff one, and a line back
/// to the start against such a pull is passive guidance against a strong patient, which trips
/// the current limit (a 10 N patient under resistance did, `tests/cli_assist.rs`).
#[allow(clippy::too_many_arguments)]
fn play_assisted_repetitions(
    motion: &mut DeviceRun,
    one: &CheckedExercise,
    repetitions: u32,
    level: AssistLevel,
    config: &Config,
    on_cycle: &mut impl FnMut(&CycleRecord),
    starting: &mut impl FnMut(u32),
    ends: &mut Vec<RepetitionEnd>,
) -> anyhow::Result<Stopped> {
    /// Closer than this to the start, a repetition starts where F is.
    const AT_START_MM: f64 = 1.0;
    let start = one
        .setpoint(0.0)
        .map_err(|e| anyhow::anyhow!("exercise {}: {e}", one.exercise().name()))?
        .f;
    let params = super::assisted::params(config);
    let estimator = super::assisted::estimator(config);
    let mut stopped = Stopped::Completed;
    for k in 1..=repetitions.max(1) {
        if k > 1 {
            let here = motion.measured()?;
            let from = config
                .geometry
                .forward_f(here)
                .map_err(|e| anyhow::anyhow!("the encoders give no pose: {e}"))?;
            if from.distance(start) > AT_START_MM {
                stopped = motion.move_to(start, config.run.approach_speed_mm_s, |_| {})?;
                if stopped != Stopped::Completed {
                    break;
                }
            }
        }
        starting(k);
        stopped = motion.play_assisted(
            one.clone(),
            level,
            params,
            estimator.clone(),
            &mut *on_cycle,
        )?;
        let ended = motion
            .assisted()
            .map(|(outcome, _)| outcome)
            .filter(|_| stopped == Stopped::Completed);
        let summary = motion.assist_summary().unwrap_or_default();
        ends.push(RepetitionEnd { ended, summary });
        if ended != Some(Outcome::Completed) {
            break;
        }
    }
    Ok(stopped)
}

/// The level after a session at `level` whose repetitions ended as `ends` (each
/// `repetition_s` prescribed), by the progression rule (`Progression::DEFAULT`), or `None`
/// when nothing tells the patient's ability (every repetition interrupted by a trip or the
/// emergency stop) or the rule does not move the level (a resistive one, the therapist's
/// choice; the rule's floor is 0).
fn progressed(
    level: AssistLevel,
    ends: &[RepetitionEnd],
    repetition_s: f64,
) -> Option<AssistLevel> {
    let rule = Progression::DEFAULT;
    if level < rule.floor || level.is_passive() {
        return None;
    }
    let results: Vec<RepetitionResult> = ends
        .iter()
        .filter_map(|end| {
            end.ended.map(|outcome| RepetitionResult {
                outcome,
                time_ratio: if repetition_s > 0.0 {
                    end.summary.elapsed_s / repetition_s
                } else {
                    f64::INFINITY
                },
                patient_work_share: end.summary.patient_work_share(),
            })
        })
        .collect();
    (!results.is_empty()).then(|| rule.next_level(level, &results))
}

/// The assist block of an assisted exercise's result from how its repetitions ended: the
/// outcome `completed` when all of them were, else the first that was not; the work and the
/// peak force over all of them.
fn assist_figures(level: AssistLevel, ends: &[RepetitionEnd], config: &Config) -> AssistFigures {
    let first_short = ends.iter().find(|e| e.ended != Some(Outcome::Completed));
    let (outcome, stop_reason) = match (first_short, ends.is_empty()) {
        (Some(end), _) => end.outcome(),
        (None, true) => ("interrupted", None),
        (None, false) => ("completed", None),
    };
    let total = ends.iter().fold(
        nurse_controller::assist::AssistSummary::default(),
        |mut all, e| {
            all.patient_work_j += e.summary.patient_work_j;
            all.robot_work_j += e.summary.robot_work_j;
            all.peak_robot_force_n = all.peak_robot_force_n.max(e.summary.peak_robot_force_n);
            all.elapsed_s += e.summary.elapsed_s;
            all
        },
    );
    AssistFigures {
        level: level.percent(),
        outcome,
        stop_reason,
        patient_work_share: total.patient_work_share(),
        patient_work_j: total.patient_work_j,
        robot_work_j: total.robot_work_j,
        peak_robot_force_n: total.peak_robot_force_n,
        assist_force_n: config.run.assist_force_n,
        next_level: None,
        repetitions: ends
            .iter()
            .map(|e| {
                let (outcome, stop_reason) = e.outcome();
                AssistRepetition {
                    outcome,
                    stop_reason,
                    duration_s: e.summary.elapsed_s,
                    patient_work_share: e.summary.patient_work_share(),
                    peak_robot_force_n: e.summary.peak_robot_force_n,
                }
            })
            .collect(),
    }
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
) -> anyhow::Result<ExerciseResult> {
    play_checked_live(play, name, patient, config, global, None)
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
    live: Option<LiveRun<'_>>,
) -> anyhow::Result<ExerciseResult> {
    let repetitions = live.map_or(1, |l| l.repetitions);
    play_repeated(
        play,
        name,
        patient,
        config,
        global,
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
    let store = open_store(global)?;
    let riding = ride
        .map(|r| RideHandle::new(r, config.geometry, duration_s))
        .transpose()?;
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
    if let Some(ride) = ride {
        let _ = motion.log_metadata(
            "varone",
            std::collections::BTreeMap::from([
                ("motion".to_owned(), ride.motion.name().to_owned()),
                ("levels".to_owned(), ride.levels_text()),
                (
                    "carried_kg".to_owned(),
                    nurse_kinematics::varone::DEVICE_MASS_KG.to_string(),
                ),
                ("imu_rate_hz".to_owned(), "100".to_owned()),
            ]),
        );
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
                target_mm: [rec.setpoint.f.x_mm, rec.setpoint.f.y_mm],
                measured_mm: [rec.measured_f.x_mm, rec.measured_f.y_mm],
                repetition: match phase {
                    Phase::Approach => 0,
                    Phase::Exercise => repetition_of(exercise_t_s),
                },
                wall_ms: wall_ms(),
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
        varone: riding.as_ref().map(RideHandle::figures),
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
            },
        )?;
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
