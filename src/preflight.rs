//! The pre-flight refusals: everything a command checks before anything moves, each refusal
//! one line naming the value, the limit and what to do (exit status 2). The checks themselves
//! are the controller's (`WorkspaceCheck`, `CheckedExercise::check_pace`); this module words
//! them for the person at the command line, the interface and the Python package alike.

use nurse_controller::exercise::{CheckedExercise, PaceLimit, WorkspaceCheck};
use nurse_controller::safety::SafetyLimits;
use nurse_kinematics::{Point, Unreachable};

use crate::config::Config;
use crate::failure::Refusal;
use crate::run::RunSettings;

/// The slowest peak joint rate a move is given, deg/s: a move across the whole joint range
/// then takes a few minutes. Slower (1e-300 typed for 1e3) would plan a move that never ends.
pub const MIN_JOINT_SPEED_DEG_S: f64 = 1.0;

/// The refusal for a target point the linkage cannot reach, naming the limit.
pub fn unreachable_point(f: Point, why: Unreachable) -> Refusal {
    Refusal::limit(
        format!("F = ({}, {}) mm is out of reach: {why}", f.x_mm, f.y_mm),
        why.limit_name(),
    )
}

/// Refuses a name a user types as a key (a patient id, a recording name) unless it is 1 to
/// `max_len` letters, digits, `-` or `_`: safe in file names, logs and the shell.
pub fn check_key(what: &str, value: &str, max_len: usize) -> Result<(), Refusal> {
    let ok = !value.is_empty()
        && value.len() <= max_len
        && value
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(Refusal::new(format!(
            "{what} '{value}' must be 1 to {max_len} letters, digits, '-' or '_'"
        )))
    }
}

/// Refuses a target F the linkage cannot reach with the safety margin kept from the joint
/// limits, naming the limit, before anything moves.
///
/// # Errors
/// The [`Refusal`].
pub fn refuse_unreachable(config: &Config, target: Point) -> Result<(), Refusal> {
    let check = WorkspaceCheck::with_margin(config.run.limits.joint_margin_rad);
    let narrowed = check
        .narrowed(&config.geometry)
        .map_err(|e| Refusal::new(format!("[limits] joint_margin_deg: {e}")))?;
    narrowed
        .inverse(target)
        .map(drop)
        .map_err(|why| unreachable_point(target, why))
}

/// Refuses a motion whose joint rates or accelerations would break the supervisor's limits,
/// before anything moves, naming the first sample that does.
///
/// # Errors
/// The [`Refusal`].
pub fn refuse_pace(play: &CheckedExercise, limits: &SafetyLimits) -> Result<(), Refusal> {
    let Err(fast) = play.check_pace(limits.max_rate_rad_s, limits.max_accel_rad_s2) else {
        return Ok(());
    };
    let name = play.exercise().name();
    let theta = fast.joint + 1;
    let t_s = fast.t_s;
    Err(match fast.limit {
        PaceLimit::Rate {
            needed_rad_s,
            limit_rad_s,
        } => Refusal::limit(
            format!(
                "exercise {name} needs theta{theta} at {:.1} deg/s at t = {t_s:.3} s, above the {:.1} deg/s limit: make it longer or smaller",
                needed_rad_s.to_degrees(),
                limit_rad_s.to_degrees()
            ),
            "rate",
        ),
        PaceLimit::Acceleration {
            needed_rad_s2,
            limit_rad_s2,
        } => Refusal::limit(
            format!(
                "exercise {name} needs theta{theta} to accelerate at {:.0} deg/s^2 at t = {t_s:.3} s, above the {:.0} deg/s^2 limit: make it longer or smaller",
                needed_rad_s2.to_degrees(),
                limit_rad_s2.to_degrees()
            ),
            "acceleration",
        ),
    })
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

/// The most repetitions one run or prescription may ask for.
pub const MAX_REPETITIONS: u32 = 1000;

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
    if !(1..=MAX_REPETITIONS).contains(&repetitions) {
        return Err(Refusal::new(format!(
            "exercise {name}: --repeat {repetitions} is outside 1..={MAX_REPETITIONS}"
        )));
    }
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
