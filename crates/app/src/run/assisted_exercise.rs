//! An assisted exercise in a session (`exercise run --assist LEVEL`, `docs/assist.md`): the
//! checks it passes before anything moves (its channel in the workspace and within the joints'
//! acceleration limit), its repetitions played one law at a time, the assist block of its
//! result, and the level the progression rule gives the patient's next session.

use nurse_controller::analysis::{SparcParams, sparc, speed_profile};
use nurse_controller::assist::{
    AssistLevel, AssistParams, AssistSummary, Outcome, Progression, RepetitionResult,
};
use nurse_controller::exercise::{CheckError, CheckedExercise};
use serde::Serialize;

use super::{CycleRecord, DeviceRun, Stopped};
use crate::config::Config;
use crate::failure::Refusal;

/// What an assisted exercise gave (`exercise run --assist LEVEL`, `docs/assist.md`).
#[derive(Debug, Clone, Serialize)]
pub struct AssistFigures {
    /// The level, percent: 1 to 99 active-assisted, 0 active, negative resistive.
    pub level: i8,
    /// `completed`, or the name of the law's smooth stop that ended the exercise early
    /// (`left_channel`, `spasm_like_pull`, `force_beyond_estimate`, `no_progress`, `stalled`).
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
    /// The smoothness of the hand's movement over the exercise: SPARC (the spectral arc
    /// length, `nurse_controller::analysis::sparc`) of F's measured speed every cycle of a
    /// repetition, the mean over the repetitions (SPARC is a measure of one movement: the
    /// repetitions' speeds end to end would count each pause between them as one more
    /// submovement). Closer to 0 is smoother, about -1.4 for one smooth stroke; `None` when
    /// the hand did not move at all.
    pub sparc: Option<f64>,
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
    /// SPARC of the hand's speed in it (as the exercise's `sparc`).
    pub sparc: Option<f64>,
}

/// How the law ended one repetition (`None`: it did not; a trip or the emergency stop
/// interrupted it), its work, and the hand's speed every cycle of it (F as measured), mm/s.
#[derive(Debug, Clone)]
pub(super) struct RepetitionEnd {
    pub(super) ended: Option<Outcome>,
    pub(super) summary: AssistSummary,
    pub(super) hand_speed_mm_s: Vec<f64>,
}

/// SPARC of the hand's speed sampled every cycle of `config`, or `None` when it did not move
/// (or too few cycles were played).
fn hand_sparc(speed_mm_s: &[f64], config: &Config) -> Option<f64> {
    let rate_hz = 1.0 / config.run.cycle.as_secs_f64();
    sparc(speed_mm_s, rate_hz, &SparcParams::STANDARD)
        .ok()
        .map(|s| s.value)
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

/// Refuses an assisted exercise whose channel (the law's `channel_edge_mm` around the path,
/// inside which its set-point stays) leaves the workspace: every set-point the law can give
/// must be one the linkage reaches.
///
/// # Errors
/// A [`Refusal`] naming the first point out of reach.
pub(super) fn refuse_channel(play: &CheckedExercise, config: &Config) -> anyhow::Result<()> {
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
    params: &AssistParams,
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
pub(super) fn play_assisted_repetitions(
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
        let mut hand_mm = Vec::new();
        stopped = motion.play_assisted(
            one.clone(),
            level,
            params,
            estimator.clone(),
            |rec: &CycleRecord| {
                hand_mm.push(rec.measured_f);
                on_cycle(rec);
            },
        )?;
        let ended = motion
            .assisted()
            .map(|(outcome, _)| outcome)
            .filter(|_| stopped == Stopped::Completed);
        let summary = motion.assist_summary().unwrap_or_default();
        let rate_hz = 1.0 / config.run.cycle.as_secs_f64();
        ends.push(RepetitionEnd {
            ended,
            summary,
            hand_speed_mm_s: speed_profile(&hand_mm, rate_hz).unwrap_or_default(),
        });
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
pub(super) fn progressed(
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
/// peak force over all of them, the hand's SPARC their mean.
pub(super) fn assist_figures(
    level: AssistLevel,
    ends: &[RepetitionEnd],
    config: &Config,
) -> AssistFigures {
    let first_short = ends.iter().find(|e| e.ended != Some(Outcome::Completed));
    let (outcome, stop_reason) = match (first_short, ends.is_empty()) {
        (Some(end), _) => end.outcome(),
        (None, true) => ("interrupted", None),
        (None, false) => ("completed", None),
    };
    let total = ends.iter().fold(AssistSummary::default(), |mut all, e| {
        all.patient_work_j += e.summary.patient_work_j;
        all.robot_work_j += e.summary.robot_work_j;
        all.peak_robot_force_n = all.peak_robot_force_n.max(e.summary.peak_robot_force_n);
        all.elapsed_s += e.summary.elapsed_s;
        all
    });
    let sparcs: Vec<f64> = ends
        .iter()
        .filter_map(|e| hand_sparc(&e.hand_speed_mm_s, config))
        .collect();
    AssistFigures {
        level: level.percent(),
        outcome,
        stop_reason,
        patient_work_share: total.patient_work_share(),
        patient_work_j: total.patient_work_j,
        robot_work_j: total.robot_work_j,
        peak_robot_force_n: total.peak_robot_force_n,
        assist_force_n: config.run.assist_force_n,
        sparc: (!sparcs.is_empty()).then(|| sparcs.iter().sum::<f64>() / sparcs.len() as f64),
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
                    sparc: hand_sparc(&e.hand_speed_mm_s, config),
                }
            })
            .collect(),
    }
}
