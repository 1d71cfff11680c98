//! What the device can run: each key of the file turned into the settings with its own
//! check, then the bounds that are about the device (links, gains, encoder, position-error
//! limit), each a named constant that says where it comes from.

use std::time::Duration;

use nurse_kinematics::{Geometry, GeometryParams, JointAngles, Side};

use nurse_picservo::codec::PathRate;
use nurse_picservo::driver::SERVO_TICK;

use nurse_controller::varone::{LevelScale, PatientResistance};

use super::file::{
    ClinicSection, DeviceSection, GainsSection, GeometrySection, LimitsSection, MotionName,
    SideName, VaroneSection,
};
use super::{ClinicSettings, VaroneSettings};
use crate::run::{Motion, RunSettings};

/// The slowest status watchdog accepted, ms.
const MAX_STATUS_TIMEOUT_MS: f64 = 1000.0;

/// Ceiling of `max_rate_deg_s`: six times the default, which is already eight times the
/// figure eight's peak.
const MAX_RATE_CEILING_DEG_S: f64 = 720.0;

/// Ceiling of `max_accel_deg_s2`: twenty times the default, which is already seven times the
/// figure eight's peak.
const MAX_ACCEL_CEILING_DEG_S2: f64 = 7200.0;

/// Ceiling of `max_following_error_deg`: beyond it the boards' own position-error limit
/// (4000 counts, 5 degrees at the default gains) trips first anyway.
const MAX_FOLLOWING_ERROR_CEILING_DEG: f64 = 30.0;

/// The slowest approach to an exercise's start accepted, mm/s (as `goto --speed`).
const MIN_APPROACH_SPEED_MM_S: f64 = 1.0;

/// PIC-SERVO gains are 15-bit.
const MAX_GAIN: u16 = 32_767;

/// Shortest link accepted, as a fraction of the prototype's same link (device.md): a quarter
/// leaves F a reach of 180 mm about the pivot, a quarter of a patient's arm (on the simulated
/// device a quarter-size linkage runs `joint 120 60` and a quarter-size circle to 0.2 mm).
const MIN_LINK_FRACTION: f64 = 0.25;

/// Longest link accepted, as a multiple of the prototype's: measured on the simulated device
/// with every link scaled alike, 1.75 times still runs `joint 120 60` and the figure eight
/// (1.8 mm at F), twice trips the 3 A current limit within 0.2 s of `joint 120 60` (the
/// links' inertia grows faster than their length); 1.5 keeps one step of margin.
const MAX_LINK_FACTOR: f64 = 1.5;

// The gain bounds below were measured on the simulated device (its 284,000-count encoders,
// the other gains at their defaults unless said): `joint 120 60` and `exercise run
// figure-eight`, keeping the range in which both complete without a trip and the figure eight
// is tracked to within about 1.5 mm at F, with margin to where that stops.

/// Smallest Kp: at 25 the figure eight's error at F grows to 3.9 mm, at 20 to 9 mm; at 50 it
/// is 1.2 mm as at the default 250 (Kd 0 or 800 alike).
const MIN_KP: u16 = 50;

/// Largest Kp: 400 still completes (peak current 2.2 A), 450 trips the 3 A current limit on
/// `joint 120 60`; 350 leaves a fifth of margin (with Kd 0 or 800 alike).
const MAX_KP: u16 = 350;

/// Largest Kd: 800 tracks with a peak current of 1.8 A; from 1200 the current rings past the
/// 3 A trip level (3.4 A), and 32767 trips at once. Kd 0 holds and tracks (1.4 mm).
const MAX_KD: u16 = 800;

/// Largest Ki as a share of Kp: Ki = 0.4 Kp (100 at Kp 250) and 0.5 Kp (25 at 50) track,
/// 0.8 Kp (200 at 250) rings to 5.4 A and Kp = Ki = 50 loses the arm to 4.6 mm; a quarter
/// is half the largest share that worked.
const MAX_KI_PER_KP: u16 = 4;

/// Smallest output limit OL: at 10 the arm falls behind by more than the 3 deg following-error
/// limit, from 25 it tracks as at 255; 50 is twice that.
const MIN_OL: u8 = 50;

/// Largest deadband DB: 10 tracks (peak 2.4 A), 20 rings to 3.7 A, 50 trips.
const MAX_DB: u8 = 10;

/// Largest derivative look-back SR: 8 ticks track, 16 trip on current in `joint 120 60`.
const MAX_SR: u8 = 4;

/// Lowest current an odd current limit CL may stand for, A: the motors' nominal current
/// (device.md), which the figure eight comes close to. A judgement: on the simulator even
/// 0.54 A (CL 21) completed, the limiter cutting only briefly.
const MIN_CURRENT_LIMIT_A: f64 = 1.5;

/// Fewest encoder counts per output turn: one count is then 0.03 deg, a hundredth of the
/// prototype's 3 deg following-error limit, and about 0.4 mm at F.
const MIN_COUNTS_PER_REV: u32 = 12_000;

/// Most encoder counts per output turn: at the supervisor's highest rate ceiling, 720 deg/s
/// (two turns a second), the boards' velocity register (at most 1280 counts per 0.512 ms
/// tick, 2.5 M counts/s) is then full.
const MAX_COUNTS_PER_REV: u32 = 1_250_000;

pub(super) fn geometry_of(g: &GeometrySection) -> Result<Geometry, String> {
    let p = GeometryParams::PROTOTYPE;
    let params = GeometryParams {
        h_mm: g.h_mm.unwrap_or(p.h_mm),
        l5_mm: g.l5_mm.unwrap_or(p.l5_mm),
        l6_mm: g.l6_mm.unwrap_or(p.l6_mm),
        ab_mm: g.ab_mm.unwrap_or(p.ab_mm),
        l7_mm: g.l7_mm.unwrap_or(p.l7_mm),
        l8_mm: g.l8_mm.unwrap_or(p.l8_mm),
        l9_mm: g.l9_mm.unwrap_or(p.l9_mm),
        joint_min_rad: g.joint_min_deg.map_or(p.joint_min_rad, f64::to_radians),
        joint_max_rad: g.joint_max_deg.map_or(p.joint_max_rad, f64::to_radians),
        pantograph_side: match g.pantograph_side {
            None => p.pantograph_side,
            Some(SideName::Left) => Side::Left,
            Some(SideName::Right) => Side::Right,
        },
    };
    Geometry::new(params).map_err(|e| format!("[geometry]: {e}"))
}

fn gain(key: &str, value: Option<u16>, default: u16) -> Result<u16, String> {
    match value {
        Some(v) if v > MAX_GAIN => Err(format!(
            "[gains] {key} = {v} is above the boards' {MAX_GAIN}"
        )),
        Some(v) => Ok(v),
        None => Ok(default),
    }
}

pub(super) fn apply_gains(s: &GainsSection, run: &mut RunSettings) -> Result<(), String> {
    let g = &mut run.gains.gains;
    g.kp = gain("kp", s.kp, g.kp)?;
    g.kd = gain("kd", s.kd, g.kd)?;
    g.ki = gain("ki", s.ki, g.ki)?;
    g.integration_limit = gain("il", s.il, g.integration_limit)?;
    g.position_error_limit_counts = gain("el", s.el, g.position_error_limit_counts)?;
    g.output_limit = s.ol.unwrap_or(g.output_limit);
    g.current_limit = s.cl.unwrap_or(g.current_limit);
    g.derivative_lookback_ticks = match s.sr {
        Some(0) => {
            return Err("[gains] sr = 0: the derivative look-back is at least 1 tick".into());
        }
        Some(v) => v,
        None => g.derivative_lookback_ticks,
    };
    g.deadband = s.db.unwrap_or(g.deadband);
    Ok(())
}

/// A value that must be a positive finite number.
fn positive(section: &str, key: &str, value: Option<f64>, default: f64) -> Result<f64, String> {
    match value {
        Some(v) if !(v.is_finite() && v > 0.0) => {
            Err(format!("[{section}] {key} = {v} must be a positive number"))
        }
        Some(v) => Ok(v),
        None => Ok(default),
    }
}

pub(super) fn apply_limits(s: &LimitsSection, run: &mut RunSettings) -> Result<(), String> {
    let l = &mut run.limits;
    l.joint_margin_rad = match s.joint_margin_deg {
        Some(v) if !(v.is_finite() && (0.0..45.0).contains(&v)) => {
            return Err(format!(
                "[limits] joint_margin_deg = {v} must be between 0 and 45"
            ));
        }
        Some(v) => v.to_radians(),
        None => l.joint_margin_rad,
    };
    // Converted only when given, so that a default survives unchanged to the last bit.
    let degrees = |key: &str, value: Option<f64>, default_rad: f64| -> Result<f64, String> {
        value.map_or(Ok(default_rad), |v| {
            positive("limits", key, Some(v), 0.0).map(f64::to_radians)
        })
    };
    l.max_rate_rad_s = degrees("max_rate_deg_s", s.max_rate_deg_s, l.max_rate_rad_s)?;
    l.max_accel_rad_s2 = degrees("max_accel_deg_s2", s.max_accel_deg_s2, l.max_accel_rad_s2)?;
    l.max_following_error_rad = degrees(
        "max_following_error_deg",
        s.max_following_error_deg,
        l.max_following_error_rad,
    )?;
    l.max_current_a = positive("limits", "max_current_a", s.max_current_a, l.max_current_a)?;
    // A limit far above what the hardware can do switches its check off in effect: refuse it.
    for (key, value, ceiling) in [
        (
            "max_rate_deg_s",
            l.max_rate_rad_s.to_degrees(),
            MAX_RATE_CEILING_DEG_S,
        ),
        (
            "max_accel_deg_s2",
            l.max_accel_rad_s2.to_degrees(),
            MAX_ACCEL_CEILING_DEG_S2,
        ),
        (
            "max_following_error_deg",
            l.max_following_error_rad.to_degrees(),
            MAX_FOLLOWING_ERROR_CEILING_DEG,
        ),
        // The current sense reads 8 bits: no larger current can ever be seen.
        (
            "max_current_a",
            l.max_current_a,
            255.0 * run.amps_per_adc_count,
        ),
    ] {
        if value > ceiling * (1.0 + 1e-9) {
            return Err(format!(
                "[limits] {key} = {value} must be at most {ceiling:.1}: a limit beyond it could never trip"
            ));
        }
    }
    let timeout_ms = positive(
        "limits",
        "status_timeout_ms",
        s.status_timeout_ms,
        l.status_timeout_s * 1e3,
    )?;
    // The watchdog that notices a silent bus: slower than a second, a pulled cable would go
    // unnoticed while the arm moves on the last set-point.
    if timeout_ms > MAX_STATUS_TIMEOUT_MS {
        return Err(format!(
            "[limits] status_timeout_ms = {timeout_ms} must be at most {MAX_STATUS_TIMEOUT_MS}"
        ));
    }
    l.status_timeout_s = timeout_ms / 1e3;
    Ok(())
}

/// `[limits] assist_force_n`, after the device's keys (it depends on the torque constant):
/// given, a positive number; left out, what the drives give at F continuously, or the largest
/// the device allows if a lowered current limit allows less.
pub(super) fn apply_assist_force(
    s: &LimitsSection,
    geometry: &Geometry,
    run: &mut RunSettings,
) -> Result<(), String> {
    let default = run
        .continuous_force_n(geometry)
        .min(run.largest_assist_force_n(geometry));
    run.assist_force_n = positive("limits", "assist_force_n", s.assist_force_n, default)?;
    Ok(())
}

pub(super) fn apply_device(
    s: &DeviceSection,
    geometry: &Geometry,
    run: &mut RunSettings,
) -> Result<(), String> {
    let cycle_ms = positive(
        "device",
        "cycle_ms",
        s.cycle_ms,
        run.cycle.as_secs_f64() * 1e3,
    )?;
    if !(2.0..=200.0).contains(&cycle_ms) {
        return Err(format!(
            "[device] cycle_ms = {cycle_ms} must be between 2 and 200"
        ));
    }
    run.cycle = Duration::from_secs_f64(cycle_ms / 1e3);
    let home = JointAngles::from_degrees(
        s.home_theta1_deg.unwrap_or(run.home.theta1_deg()),
        s.home_theta2_deg.unwrap_or(run.home.theta2_deg()),
    );
    geometry.forward(home).map_err(|e| {
        format!(
            "[device] home pose ({}, {}) deg: {e}",
            home.theta1_deg(),
            home.theta2_deg()
        )
    })?;
    run.home = home;
    run.counts_per_rev = match s.counts_per_rev {
        Some(0) => return Err("[device] counts_per_rev = 0 must be at least 1".into()),
        Some(v) => v,
        None => run.counts_per_rev,
    };
    run.amps_per_adc_count = positive(
        "device",
        "amps_per_adc_count",
        s.amps_per_adc_count,
        run.amps_per_adc_count,
    )?;
    run.torque_nmm_per_a = positive(
        "device",
        "torque_nmm_per_a",
        s.torque_nmm_per_a,
        run.torque_nmm_per_a,
    )?;
    run.approach_speed_mm_s = positive(
        "device",
        "approach_speed_mm_s",
        s.approach_speed_mm_s,
        run.approach_speed_mm_s,
    )?;
    if run.approach_speed_mm_s < MIN_APPROACH_SPEED_MM_S {
        return Err(format!(
            "[device] approach_speed_mm_s = {} is below the slowest move, {MIN_APPROACH_SPEED_MM_S}",
            run.approach_speed_mm_s
        ));
    }
    apply_path(s, run)
}

/// The longest path horizon, ms: a host that falls silent leaves the arm this much path to
/// play before it stops (then at rest within about 0.1 s more, BENCHMARKS.md).
const MAX_PATH_HORIZON_MS: f64 = 250.0;

/// `motion`, `path_rate_hz` and `path_horizon_ms`. The horizon must cover a cycle and two
/// path segments (a point is due before its segment begins, and the loop loads once a
/// cycle), so that the buffer cannot run dry on a cycle that is on time.
fn apply_path(s: &DeviceSection, run: &mut RunSettings) -> Result<(), String> {
    if let Some(motion) = s.motion {
        run.motion = match motion {
            MotionName::Stream => Motion::Stream,
            MotionName::Path => Motion::Path,
        };
    }
    run.path_rate = match s.path_rate_hz {
        None => run.path_rate,
        Some(60) => PathRate::Hz60,
        Some(120) => PathRate::Hz120,
        Some(other) => {
            return Err(format!(
                "[device] path_rate_hz = {other} must be 60 or 120 (120 with the boards' fast-path option)"
            ));
        }
    };
    let horizon_ms = positive(
        "device",
        "path_horizon_ms",
        s.path_horizon_ms,
        run.path_horizon.as_secs_f64() * 1e3,
    )?;
    let segment_ms = (SERVO_TICK * run.path_rate.segment_ticks()).as_secs_f64() * 1e3;
    let min_ms = run.cycle.as_secs_f64() * 1e3 + 2.0 * segment_ms;
    if !(min_ms..=MAX_PATH_HORIZON_MS).contains(&horizon_ms) {
        return Err(format!(
            "[device] path_horizon_ms = {horizon_ms} must be between {min_ms:.1} (one cycle and two path segments: less and the buffer runs dry) and {MAX_PATH_HORIZON_MS} (what a silent host leaves the arm to play)"
        ));
    }
    run.path_horizon = Duration::from_secs_f64(horizon_ms / 1e3);
    Ok(())
}

/// `[section] key = value` unless it lies in `min..=max`; the refusal names the range and `why`.
fn within<T>(key: &str, value: T, min: T, max: T, why: &str) -> Result<(), String>
where
    T: PartialOrd + std::fmt::Display,
{
    if value < min || value > max {
        return Err(format!("{key} = {value} is outside {min} to {max}: {why}"));
    }
    Ok(())
}

/// Each link within [`MIN_LINK_FRACTION`] to [`MAX_LINK_FACTOR`] times the prototype's.
pub(super) fn check_links(p: &GeometryParams) -> Result<(), String> {
    let proto = GeometryParams::PROTOTYPE;
    for (key, value, prototype) in [
        ("h_mm", p.h_mm, proto.h_mm),
        ("l5_mm", p.l5_mm, proto.l5_mm),
        ("l6_mm", p.l6_mm, proto.l6_mm),
        ("ab_mm", p.ab_mm, proto.ab_mm),
        ("l7_mm", p.l7_mm, proto.l7_mm),
        ("l8_mm", p.l8_mm, proto.l8_mm),
        ("l9_mm", p.l9_mm, proto.l9_mm),
    ] {
        within(
            &format!("[geometry] {key}"),
            value,
            prototype * MIN_LINK_FRACTION,
            prototype * MAX_LINK_FACTOR,
            "the motors drive links from a quarter to one and a half times the prototype's \
             (longer ones trip the current limit)",
        )?;
    }
    Ok(())
}

/// The gains within the ranges measured on the simulated device.
pub(super) fn check_gains(run: &RunSettings) -> Result<(), String> {
    let g = &run.gains.gains;
    within(
        "[gains] kp",
        g.kp,
        MIN_KP,
        MAX_KP,
        "below it the servo does not hold the arm, above it the loop rings and trips",
    )?;
    within(
        "[gains] kd",
        g.kd,
        0,
        MAX_KD,
        "a larger damping gain makes the motor current ring up to the current trip",
    )?;
    within(
        "[gains] ki",
        g.ki,
        0,
        g.kp / MAX_KI_PER_KP,
        "a quarter of kp; a larger integral gain winds the arm into oscillation",
    )?;
    within(
        "[gains] ol",
        g.output_limit,
        MIN_OL,
        u8::MAX,
        "below it the motors cannot drive the arm along an exercise",
    )?;
    within(
        "[gains] db",
        g.deadband,
        0,
        MAX_DB,
        "a larger deadband kicks the motor at every count of error",
    )?;
    within(
        "[gains] sr",
        g.derivative_lookback_ticks,
        1,
        MAX_SR,
        "a longer derivative look-back lags the damping until the loop rings",
    )?;
    // CL: 0 and 255 switch current limiting off; an even CL limits while the reading is
    // *below* it, which with the prototype's current sense (reading proportional to current)
    // chokes the motor at rest; an odd CL limits above CL counts.
    let cl = g.current_limit;
    if cl != 0 && cl != u8::MAX {
        let min_cl = (MIN_CURRENT_LIMIT_A / run.amps_per_adc_count).ceil();
        if cl.is_multiple_of(2) {
            return Err(format!(
                "[gains] cl = {cl} is even: an even current limit cuts the output while the \
                 current sense reads below it, so the motors could not hold; use 0 (off) or an \
                 odd value from {min_cl} to 253"
            ));
        }
        if f64::from(cl) < min_cl {
            return Err(format!(
                "[gains] cl = {cl} ({:.2} A) is outside {min_cl} to 253: below \
                 {MIN_CURRENT_LIMIT_A} A the boards cut the current an exercise needs",
                f64::from(cl) * run.amps_per_adc_count
            ));
        }
    }
    Ok(())
}

/// `counts_per_rev` within [`MIN_COUNTS_PER_REV`] to [`MAX_COUNTS_PER_REV`].
pub(super) fn check_encoder(run: &RunSettings) -> Result<(), String> {
    within(
        "[device] counts_per_rev",
        run.counts_per_rev,
        MIN_COUNTS_PER_REV,
        MAX_COUNTS_PER_REV,
        "fewer make one count a large part of the 3 deg following-error limit, more make the \
         fastest rate overflow the boards' velocity register",
    )
}

/// EL at least the supervisor's following-error limit and at most its ceiling, in counts.
/// The robot's force on the patient in assist as needed stays within what the drives give at F
/// in every direction at the preflight's share of the current limit: beyond it the force the
/// law asks for could trip the supervisor's current limit, and the estimate would no longer
/// resolve the patient's.
pub(super) fn check_assist_force(geometry: &Geometry, run: &RunSettings) -> Result<(), String> {
    let largest = run.largest_assist_force_n(geometry);
    if run.assist_force_n > largest * (1.0 + 1e-9) {
        return Err(format!(
            "[limits] assist_force_n = {} N is more than this device allows: at most {largest:.2} N, what the drives give at F in every direction at {:.0} % of max_current_a ({} A)",
            run.assist_force_n,
            crate::preflight::CURRENT_MARGIN * 100.0,
            run.limits.max_current_a
        ));
    }
    Ok(())
}

pub(super) fn check_position_error_limit(run: &RunSettings) -> Result<(), String> {
    let counts_per_deg = f64::from(run.counts_per_rev) / 360.0;
    let following_deg = run.limits.max_following_error_rad.to_degrees();
    let el = run.gains.gains.position_error_limit_counts;
    // As typed: degrees come back from radians with a last-bit error.
    let shown_deg = (following_deg * 1e9).round() / 1e9;
    // Rounded up: EL is an integer, and the supervisor's limit may fall between two counts.
    let min_el = (following_deg * counts_per_deg).ceil().max(1.0);
    let max_el = (MAX_FOLLOWING_ERROR_CEILING_DEG * counts_per_deg)
        .ceil()
        .min(f64::from(MAX_GAIN));
    if min_el > max_el {
        return Err(format!(
            "[limits] max_following_error_deg = {shown_deg} is {min_el} counts, more than \
             the boards' position-error limit can hold ({max_el}): lower it"
        ));
    }
    let el_deg = f64::from(el) / counts_per_deg;
    if f64::from(el) < min_el {
        return Err(format!(
            "[gains] el = {el} ({el_deg:.2} deg) is outside {min_el} to {max_el}: below the \
             supervisor's max_following_error_deg = {shown_deg} the boards cut the servo \
             before the supervisor can stop smoothly"
        ));
    }
    if f64::from(el) > max_el {
        return Err(format!(
            "[gains] el = {el} ({el_deg:.2} deg) is outside {min_el} to {max_el}: beyond \
             {MAX_FOLLOWING_ERROR_CEILING_DEG} deg the boards' own stop comes too late to matter"
        ));
    }
    Ok(())
}

/// The accepted range of `[varone] cutoff_hz`: below 1 Hz the filter would take out the
/// prescribed motion's own harmonics (the cosine is at 0.32 Hz), above 20 Hz it keeps tremor
/// and sensor noise and comes near the Nyquist rate of a slow IMU.
const VARONE_CUTOFF_HZ: std::ops::RangeInclusive<f64> = 1.0..=20.0;

/// `[varone]` checked, key by key.
pub(super) fn varone_of(s: &VaroneSection) -> Result<VaroneSettings, String> {
    let d = VaroneSettings::DEFAULT;
    let top = LevelScale::DEFAULT.max_level();
    let level = |key: &str, value: Option<i64>, default: u8| -> Result<u8, String> {
        match value {
            None => Ok(default),
            Some(v) => u8::try_from(v)
                .ok()
                .filter(|l| *l <= top)
                .ok_or_else(|| format!("[varone] {key} = {v} must be a level from 0 to {top}")),
        }
    };
    let levels = [
        level(
            "pronosupination_level",
            s.pronosupination_level,
            d.levels.levels[0],
        )?,
        level("deviation_level", s.deviation_level, d.levels.levels[1])?,
        level("flexion_level", s.flexion_level, d.levels.levels[2])?,
    ];
    let cutoff_hz = match s.cutoff_hz {
        None => d.cutoff_hz,
        Some(v) if VARONE_CUTOFF_HZ.contains(&v) => v,
        Some(v) => {
            return Err(format!(
                "[varone] cutoff_hz = {v} must be between {} and {} Hz",
                VARONE_CUTOFF_HZ.start(),
                VARONE_CUTOFF_HZ.end()
            ));
        }
    };
    Ok(VaroneSettings {
        levels: PatientResistance {
            scale: LevelScale::DEFAULT,
            levels,
        },
        cutoff_hz,
        required: s.required.unwrap_or(d.required),
    })
}

/// The `[clinic]` section checked: a URL that parses (the message never repeats it), a log
/// limit the clinic's schema can hold.
pub(super) fn clinic_of(section: ClinicSection) -> Result<ClinicSettings, String> {
    use nurse_store::folder::MAX_LOG_LIMIT_MIB;
    let defaults = ClinicSettings::default();
    let log_limit_mib = section.log_limit_mib.unwrap_or(defaults.log_limit_mib);
    if log_limit_mib > MAX_LOG_LIMIT_MIB {
        return Err(format!(
            "[clinic] log_limit_mib = {log_limit_mib} is over the clinic's {MAX_LOG_LIMIT_MIB} \
             MiB a log may be: set 0 to {MAX_LOG_LIMIT_MIB}"
        ));
    }
    // The URL is PostgreSQL's to read: checked where the clinic's client is built in (the
    // command line and the interface), not in a build without it (the Python bindings).
    #[cfg(feature = "clinic")]
    if let Some(url) = &section.url {
        nurse_clinic::parse_url("[clinic] url", url).map_err(|e| e.to_string())?;
    }
    Ok(ClinicSettings {
        url: section.url,
        log_limit_mib,
        auto_sync: section.auto_sync.unwrap_or(defaults.auto_sync),
        ca_file: section.ca_file,
    })
}
