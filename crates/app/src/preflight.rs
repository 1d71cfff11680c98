//! The pre-flight refusals: everything a command checks before anything moves, each refusal
//! one line naming the value, the limit and what to do (exit status 2). The checks themselves
//! are the controller's (`WorkspaceCheck`, `CheckedExercise::check_pace`); this module words
//! them for the person at the command line, the interface and the Python package alike.

use nurse_controller::dynamics::{BarSpec, LinkageDynamics, TableLoads};
use nurse_controller::exercise::dose::{Dose, DoseError, DoseField, MIN_SCALE, lasts_too_long};
use nurse_controller::exercise::{
    CheckedExercise, Exercise, ExerciseKind, ExerciseParams, PaceLimit, PeakTorque, WorkspaceCheck,
};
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

/// The share of the supervisor's current limit (`[limits] max_current_a`) that a dose's
/// modelled peak current may reach. The rest is for what the rigid-body model leaves out:
/// the servo's following error and its corrections, the gearhead's losses beyond the
/// catalogue's, a patient's hand pulling or holding back. On the simulated device the
/// measured peaks lie within about a third of the model's either way (`BENCHMARKS.md`, "The
/// dose's current").
pub const CURRENT_MARGIN: f64 = 0.8;

/// The rigid-body model of the prototype's linkage ([`LinkageDynamics`]): its bars, the
/// motors' rotors through the gearheads, the table's rolling resistance under the patient's
/// arm; those of the simulated device, which is built to the prototype's parts.
#[must_use]
pub fn linkage_dynamics(config: &Config) -> LinkageDynamics {
    let bar = nurse_sim::BarSection::PROTOTYPE;
    let drive = nurse_sim::DriveParams::PROTOTYPE;
    let contact = nurse_sim::ContactParams::PROTOTYPE;
    let rolling_coefficient = match contact.friction {
        nurse_sim::TableFriction::Rolling { coefficient } => coefficient,
        _ => nurse_sim::TableFriction::DEFAULT_ROLLING_COEFFICIENT,
    };
    LinkageDynamics::new(
        config.geometry,
        BarSpec {
            kg_per_m: bar.kg_per_m(),
            width_mm: bar.width_mm,
        },
        drive.reflected_inertia_kg_m2(),
        TableLoads {
            rolling_coefficient,
            load_f_n: contact.normal_load_f_n,
            load_e_n: contact.normal_load_e_n,
        },
    )
}

/// The repetitions the current check looks at: the first two, which hold the start from rest
/// and a join between repetitions; the others repeat them.
const CURRENT_CHECK_REPETITIONS: f64 = 2.0;

/// The peak current a checked exercise asks of a motor by the model, A, with when and which.
#[must_use]
pub fn modelled_peak_current(
    play: &CheckedExercise,
    dynamics: &LinkageDynamics,
    config: &Config,
    period_s: f64,
) -> (f64, PeakTorque) {
    let peak = play.peak_torque(dynamics, CURRENT_CHECK_REPETITIONS * period_s);
    (peak.torque_nmm / config.run.torque_nmm_per_a, peak)
}

/// Refuses a dose whose modelled peak current along the exercise is above
/// [`CURRENT_MARGIN`] of the supervisor's current limit: the drives could not play it, and
/// the run would trip on its current every time. The refusal names the peak, the limit and
/// the largest scale (and, when a slower pace helps, the shortest repetition) that passes.
///
/// # Errors
/// The [`Refusal`].
pub fn refuse_current(
    play: &CheckedExercise,
    params: &ExerciseParams,
    kind: ExerciseKind,
    config: &Config,
) -> Result<(), Refusal> {
    let dynamics = linkage_dynamics(config);
    let allowed_a = CURRENT_MARGIN * config.run.limits.max_current_a;
    let (current_a, peak) = modelled_peak_current(play, &dynamics, config, params.period_s);
    if current_a <= allowed_a {
        return Ok(());
    }
    let passes = |p: &ExerciseParams| {
        let Ok(exercise) = Exercise::new(kind, p) else {
            return false;
        };
        let check = WorkspaceCheck::with_margin(config.run.limits.joint_margin_rad);
        exercise.check(&config.geometry, &check).is_ok_and(|play| {
            modelled_peak_current(&play, &dynamics, config, p.period_s).0 <= allowed_a
        })
    };
    let largest_scale = largest_passing(MIN_SCALE, params.scale, |scale| {
        passes(&ExerciseParams { scale, ..*params })
    });
    let longest = params.period_s * 20.0;
    let shortest_period = passes(&ExerciseParams {
        period_s: longest,
        ..*params
    })
    .then(|| {
        // The shortest repetition that passes: the largest 1/period.
        1.0 / largest_passing(1.0 / longest, 1.0 / params.period_s, |rate| {
            passes(&ExerciseParams {
                period_s: 1.0 / rate,
                ..*params
            })
        })
        .unwrap_or(1.0 / longest)
    });
    let name = kind.name();
    // Said rounded towards what passes: the scale down, the repetition up.
    let largest_scale = largest_scale.map(|s| (s * 100.0).floor() / 100.0);
    let shortest_period = shortest_period.map(|p| (p * 10.0).ceil() / 10.0);
    let advice = match (largest_scale, shortest_period) {
        (Some(scale), Some(period)) => format!(
            "make it scale {scale:.2} or smaller, or slower: {period:.1} s or more per repetition"
        ),
        (Some(scale), None) => format!("make it scale {scale:.2} or smaller, or move its centre"),
        (None, Some(period)) => format!("make it slower: {period:.1} s or more per repetition"),
        (None, None) => "make it smaller or move its centre".to_owned(),
    };
    Err(Refusal::limit(
        format!(
            "exercise {name} needs {current_a:.2} A of motor {} at t = {:.3} s ({:.0} N mm), above the {allowed_a:.2} A a dose may take ({:.0} % of the {:.1} A current limit); {advice}",
            peak.joint + 1,
            peak.t_s,
            peak.torque_nmm,
            CURRENT_MARGIN * 100.0,
            config.run.limits.max_current_a,
        ),
        "current",
    ))
}

/// The largest value in `[low, high]` for which `passes` holds, to about 0.5 % (a bisection:
/// `passes` is taken to hold below some value and fail above it), or `None` if it fails at
/// `low`.
fn largest_passing(low: f64, high: f64, passes: impl Fn(f64) -> bool) -> Option<f64> {
    if !passes(low) {
        return None;
    }
    let (mut lo, mut hi) = (low, high);
    while hi - lo > 0.005 * hi {
        let mid = 0.5 * (lo + hi);
        if passes(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}

/// Refuses an exercise of `repetitions` of `period_s` that lasts longer than
/// [`MAX_EXERCISE_S`](nurse_controller::exercise::dose::MAX_EXERCISE_S).
///
/// # Errors
/// The [`Refusal`].
pub fn refuse_too_long(name: &str, period_s: f64, repetitions: u32) -> Result<(), Refusal> {
    if !lasts_too_long(period_s, repetitions) {
        return Ok(());
    }
    Err(dose_refusal(
        name,
        &DoseError::TooLong {
            period_s,
            repetitions,
        },
    ))
}

/// The command line's option for each field of a dose: the words a refusal names it with
/// (the interface's refusals are the command line's).
#[must_use]
pub const fn dose_option(field: DoseField) -> &'static str {
    match field {
        DoseField::Scale => "--scale",
        DoseField::Centre => "--center",
        DoseField::Period => "--duration",
        DoseField::Repetitions => "--repeat",
    }
}

/// The refusal of a dose of exercise `name` the dose's check refused, in the command line's
/// words.
#[must_use]
pub fn dose_refusal(name: &str, e: &DoseError) -> Refusal {
    match e {
        DoseError::UnknownExercise(_) => Refusal::new(e.to_string()),
        _ => Refusal::new(format!("exercise {name}: {}", e.named(dose_option))),
    }
}

/// The dose of exercise `name` with these numbers ([`Dose::new`], the one check that
/// `exercise run`, `patient prescribe`, the store and the clinic's pull all make: a size
/// factor or a repetition time too small to make an exercise, an exercise too long for one
/// run), or its refusal in the command line's words.
///
/// # Errors
/// The [`Refusal`], naming the option, its value and the limit.
pub fn checked_dose(
    name: &str,
    scale: f64,
    centre_mm: Option<[f64; 2]>,
    period_s: Option<f64>,
    repetitions: impl Into<i64>,
) -> Result<Dose, Refusal> {
    Dose::new(name, scale, centre_mm, period_s, repetitions).map_err(|e| dose_refusal(name, &e))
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
