//! The device configuration file (TOML). Every key is optional; what is left out keeps the
//! prototype's value. Unknown keys are refused, so a typo cannot silently fall back to a
//! default, and every value is checked, the refusal naming the key and the reason.
//!
//! Beyond its type, each value must lie in what the device can run (the comments give the
//! accepted ranges; the defaults pass the same check, which runs also when no file is given).
//! The gain ranges were measured on the simulated device with the other gains at their
//! defaults, and hold for the prototype's 284,000-count encoders: gains act on counts, so an
//! encoder of another resolution needs its gains tuned again. The file is read only if it is a
//! regular file (a link to one is fine) of at most 1 MiB.
//!
//! ```toml
//! [geometry]             # each link 1/4 to 1.5 times the prototype's
//! h_mm = 180.0           # L1 = L2 = L3 = L4
//! l5_mm = 180.0          # O to the pantograph pivot A
//! l6_mm = 360.0          # AC
//! ab_mm = 90.0
//! l7_mm = 270.0          # ED
//! l8_mm = 90.0           # BE
//! l9_mm = 360.0          # CF
//! joint_min_deg = 0.0
//! joint_max_deg = 180.0
//! pantograph_side = "right"
//!
//! [gains]                # PIC-SERVO SC Set Gain, both boards
//! kp = 250               # 50 to 350
//! kd = 400               # 0 to 800
//! ki = 20                # 0 to kp / 4
//! il = 200               # 0 to 32767
//! ol = 255               # 50 to 255
//! cl = 0                 # 0 or 255 (off), or odd, at least 1.5 A of current sense (59)
//! el = 4000              # counts: the following-error limit to 30 deg (2367 to 23667)
//! sr = 1                 # 1 to 4
//! db = 0                 # 0 to 10
//!
//! [limits]               # the safety supervisor
//! joint_margin_deg = 2.0           # 0 to 45
//! max_rate_deg_s = 120.0           # up to 720
//! max_accel_deg_s2 = 360.0         # up to 7200
//! max_following_error_deg = 3.0    # up to 30, and at most el's 32767 counts
//! max_current_a = 3.0              # up to the current sense's 255 counts (6.5 A)
//! status_timeout_ms = 50.0         # up to 1000
//!
//! [device]
//! port = "/dev/ttyUSB0"  # the RS-485 adapter; leave out for the simulated device
//! cycle_ms = 20.0        # one coordinated set-point per cycle; 2 to 200
//! home_theta1_deg = 135.0  # the pose in which the boards are powered up
//! home_theta2_deg = 45.0
//! counts_per_rev = 284000  # 12000 to 1250000
//! amps_per_adc_count = 0.02564
//! torque_nmm_per_a = 1104.7
//! approach_speed_mm_s = 60.0  # at least 1
//! ```

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

use nurse_kinematics::{Geometry, GeometryParams, JointAngles, Side};
use serde::Deserialize;

use crate::failure::Refusal;
use crate::input::{MIB, read_user_file};
use crate::run::RunSettings;

/// The validated configuration every command works with.
#[derive(Debug, Clone)]
pub struct Config {
    /// The linkage.
    pub geometry: Geometry,
    /// How the run loop drives the boards.
    pub run: RunSettings,
    /// The serial port of the RS-485 adapter, when the file names one (`--port` overrides it).
    pub port: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConfigFile {
    #[serde(default)]
    geometry: GeometrySection,
    #[serde(default)]
    gains: GainsSection,
    #[serde(default)]
    limits: LimitsSection,
    #[serde(default)]
    device: DeviceSection,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct GeometrySection {
    h_mm: Option<f64>,
    l5_mm: Option<f64>,
    l6_mm: Option<f64>,
    ab_mm: Option<f64>,
    l7_mm: Option<f64>,
    l8_mm: Option<f64>,
    l9_mm: Option<f64>,
    joint_min_deg: Option<f64>,
    joint_max_deg: Option<f64>,
    pantograph_side: Option<SideName>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct GainsSection {
    kp: Option<u16>,
    kd: Option<u16>,
    ki: Option<u16>,
    il: Option<u16>,
    ol: Option<u8>,
    cl: Option<u8>,
    el: Option<u16>,
    sr: Option<u8>,
    db: Option<u8>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsSection {
    joint_margin_deg: Option<f64>,
    max_rate_deg_s: Option<f64>,
    max_accel_deg_s2: Option<f64>,
    max_following_error_deg: Option<f64>,
    max_current_a: Option<f64>,
    status_timeout_ms: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct DeviceSection {
    port: Option<String>,
    cycle_ms: Option<f64>,
    home_theta1_deg: Option<f64>,
    home_theta2_deg: Option<f64>,
    counts_per_rev: Option<u32>,
    amps_per_adc_count: Option<f64>,
    torque_nmm_per_a: Option<f64>,
    approach_speed_mm_s: Option<f64>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
enum SideName {
    Left,
    Right,
}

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

/// One mebibyte holds a thousand times the longest configuration anyone writes by hand.
const MAX_CONFIG_BYTES: u64 = MIB;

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

impl Default for Config {
    fn default() -> Self {
        Self {
            geometry: Geometry::prototype(),
            run: RunSettings::prototype(),
            port: None,
        }
    }
}

impl Config {
    /// The prototype's configuration, or the one in `path`.
    ///
    /// # Errors
    /// A file that cannot be read, is not valid TOML, has an unknown key, or holds a value out
    /// of range: a [`Refusal`] naming the file, the key and the reason.
    pub fn load(path: Option<&Path>) -> anyhow::Result<Self> {
        let Some(path) = path else {
            let config = Self::default();
            config
                .check_the_device_can_run()
                .map_err(|reason| Refusal::new(format!("built-in configuration: {reason}")))?;
            return Ok(config);
        };
        let bytes = read_user_file(path, "configuration", MAX_CONFIG_BYTES)?;
        let text = String::from_utf8(bytes).map_err(|e| {
            Refusal::new(format!(
                "cannot read configuration {}: not UTF-8 text ({e})",
                path.display()
            ))
        })?;
        Self::parse(&text).map_err(|reason| {
            Refusal::new(format!("configuration {}: {reason}", path.display())).into()
        })
    }

    /// Parses and validates the text of a configuration file.
    fn parse(text: &str) -> Result<Self, String> {
        let file: ConfigFile = toml::from_str(text).map_err(|e| toml_error(text, &e))?;
        let geometry = geometry_of(&file.geometry)?;
        let mut run = RunSettings::prototype();
        apply_gains(&file.gains, &mut run)?;
        apply_limits(&file.limits, &mut run)?;
        apply_device(&file.device, &geometry, &mut run)?;
        let port = match file.device.port {
            Some(p) if p.trim().is_empty() => {
                return Err(
                    "[device] port is empty: name the adapter's serial port or leave the key out"
                        .into(),
                );
            }
            other => other,
        };
        let config = Self {
            geometry,
            run,
            port,
        };
        config.check_the_device_can_run()?;
        Ok(config)
    }

    /// Checks the settings against what the device can do, whatever their source (a file or
    /// the built-in defaults): link lengths of a table-top device, gains with which the servo
    /// holds and tracks, an encoder resolution the boards' registers and the supervisor can
    /// work with, and a board position-error limit that backs the supervisor up. Each key was
    /// checked on its own before; these bounds are about the device, and some join two keys.
    ///
    /// # Errors
    /// One line naming the key, its value, the accepted range and why.
    pub fn check_the_device_can_run(&self) -> Result<(), String> {
        check_links(self.geometry.params())?;
        check_gains(&self.run)?;
        check_encoder(&self.run)?;
        check_position_error_limit(&self.run)
    }

    /// Every setting as `section.key = value`, for a run log's metadata.
    #[must_use]
    pub fn metadata(&self) -> BTreeMap<String, String> {
        let p = self.geometry.params();
        let g = self.run.gains.gains;
        let l = &self.run.limits;
        let r = &self.run;
        [
            ("geometry.h_mm", p.h_mm.to_string()),
            ("geometry.l5_mm", p.l5_mm.to_string()),
            ("geometry.l6_mm", p.l6_mm.to_string()),
            ("geometry.ab_mm", p.ab_mm.to_string()),
            ("geometry.l7_mm", p.l7_mm.to_string()),
            ("geometry.l8_mm", p.l8_mm.to_string()),
            ("geometry.l9_mm", p.l9_mm.to_string()),
            (
                "geometry.joint_min_deg",
                p.joint_min_rad.to_degrees().to_string(),
            ),
            (
                "geometry.joint_max_deg",
                p.joint_max_rad.to_degrees().to_string(),
            ),
            ("gains.kp", g.kp.to_string()),
            ("gains.kd", g.kd.to_string()),
            ("gains.ki", g.ki.to_string()),
            ("gains.il", g.integration_limit.to_string()),
            ("gains.ol", g.output_limit.to_string()),
            ("gains.cl", g.current_limit.to_string()),
            ("gains.el", g.position_error_limit_counts.to_string()),
            ("gains.sr", g.derivative_lookback_ticks.to_string()),
            ("gains.db", g.deadband.to_string()),
            (
                "limits.joint_margin_deg",
                l.joint_margin_rad.to_degrees().to_string(),
            ),
            (
                "limits.max_rate_deg_s",
                l.max_rate_rad_s.to_degrees().to_string(),
            ),
            (
                "limits.max_accel_deg_s2",
                l.max_accel_rad_s2.to_degrees().to_string(),
            ),
            (
                "limits.max_following_error_deg",
                l.max_following_error_rad.to_degrees().to_string(),
            ),
            ("limits.max_current_a", l.max_current_a.to_string()),
            (
                "limits.status_timeout_ms",
                (l.status_timeout_s * 1e3).to_string(),
            ),
            ("device.cycle_ms", (r.cycle.as_secs_f64() * 1e3).to_string()),
            ("device.home_theta1_deg", r.home.theta1_deg().to_string()),
            ("device.home_theta2_deg", r.home.theta2_deg().to_string()),
            ("device.counts_per_rev", r.counts_per_rev.to_string()),
            (
                "device.amps_per_adc_count",
                r.amps_per_adc_count.to_string(),
            ),
            ("device.torque_nmm_per_a", r.torque_nmm_per_a.to_string()),
            (
                "device.approach_speed_mm_s",
                r.approach_speed_mm_s.to_string(),
            ),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v))
        .collect()
    }
}

/// A TOML error on one line: where it is (line and column, and the line itself, which names
/// the key; `toml`'s own rendering puts these on further lines under a snippet of the file) and
/// what is wrong.
fn toml_error(text: &str, e: &toml::de::Error) -> String {
    /// Enough of a line to recognise it.
    const QUOTED_CHARS: usize = 60;
    let message = e.message().trim();
    let Some(span) = e.span() else {
        return message.to_owned();
    };
    // Bytes, not chars: a span need not fall on a character boundary.
    let bytes = text.as_bytes();
    let at = span.start.min(bytes.len());
    let line_start = bytes[..at]
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let line_end = bytes[at..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |i| at + i);
    let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
    let column = at - line_start + 1;
    let quoted: String = String::from_utf8_lossy(&bytes[line_start..line_end])
        .trim()
        .chars()
        .take(QUOTED_CHARS)
        .collect();
    if quoted.is_empty() {
        format!("line {line}, column {column}: {message}")
    } else {
        format!("line {line}, column {column} ({quoted}): {message}")
    }
}

fn geometry_of(g: &GeometrySection) -> Result<Geometry, String> {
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

fn apply_gains(s: &GainsSection, run: &mut RunSettings) -> Result<(), String> {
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

fn apply_limits(s: &LimitsSection, run: &mut RunSettings) -> Result<(), String> {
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

fn apply_device(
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
fn check_links(p: &GeometryParams) -> Result<(), String> {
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
fn check_gains(run: &RunSettings) -> Result<(), String> {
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
fn check_encoder(run: &RunSettings) -> Result<(), String> {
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
fn check_position_error_limit(run: &RunSettings) -> Result<(), String> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_prototype() {
        let c = Config::parse("").unwrap();
        assert_eq!(c.geometry, Geometry::prototype());
        assert_eq!(c.run, RunSettings::prototype());
    }

    #[test]
    fn keys_override_the_prototype() {
        let c = Config::parse(
            "[geometry]\njoint_max_deg = 170.0\npantograph_side = \"left\"\n[gains]\nkp = 300\n[device]\ncycle_ms = 10\n",
        )
        .unwrap();
        let p = c.geometry.params();
        assert!((p.joint_max_rad - 170f64.to_radians()).abs() < 1e-15);
        assert_eq!(p.pantograph_side, Side::Left);
        assert_eq!(p.h_mm, 180.0);
        assert_eq!(c.run.gains.gains.kp, 300);
        assert_eq!(c.run.cycle, Duration::from_millis(10));
        assert_eq!(c.port, None);
        let with_port = Config::parse("[device]\nport = \"/dev/ttyUSB1\"\n").unwrap();
        assert_eq!(with_port.port.as_deref(), Some("/dev/ttyUSB1"));
    }

    #[test]
    fn refusals_name_the_key_and_the_reason() {
        let cases = [
            ("[geometry]\nh_mn = 180.0\n", "h_mn"),
            ("[geometry]\nh_mm = \"long\"\n", "invalid type"),
            ("[geometry]\nl7_mm = 200.0\n", "L7"),
            ("[gains]\nkp = 40000\n", "kp = 40000"),
            ("[gains]\nsr = 0\n", "sr = 0"),
            ("[limits]\nmax_rate_deg_s = -1\n", "max_rate_deg_s = -1"),
            (
                "[limits]\nmax_rate_deg_s = 1e308\n",
                "must be at most 720.0",
            ),
            ("[limits]\nmax_current_a = 7\n", "must be at most 6.5"),
            ("[limits]\nmax_current_a = nan\n", "max_current_a = NaN"),
            ("[device]\ncycle_ms = 1000\n", "cycle_ms = 1000"),
            (
                "[device]\nhome_theta1_deg = 10.0\nhome_theta2_deg = 90.0\n",
                "assembly mode",
            ),
            ("[wheels]\nx = 1\n", "wheels"),
            ("[device]\nport = \" \"\n", "port is empty"),
        ];
        for (text, needle) in cases {
            let err = Config::parse(text).unwrap_err();
            assert!(err.contains(needle), "{text:?}: {err}");
        }
    }

    /// The defaults pass the device check that every file passes, also when no file is given.
    #[test]
    fn the_defaults_pass_the_device_check() {
        let c = Config::default();
        assert_eq!(c.check_the_device_can_run(), Ok(()));
        assert_eq!(Config::load(None).unwrap().run, RunSettings::prototype());
    }

    /// The example in this module's documentation is a configuration the device can run.
    #[test]
    fn the_documented_example_is_accepted() {
        let source = include_str!("config.rs");
        let example: String = source
            .lines()
            .skip_while(|l| *l != "//! ```toml")
            .skip(1)
            .take_while(|l| *l != "//! ```")
            .map(|l| format!("{}\n", l.trim_start_matches("//!").trim_start()))
            .collect();
        assert!(example.contains("[device]"), "{example}");
        let c = Config::parse(&example).unwrap();
        assert_eq!(c.run.gains, RunSettings::prototype().gains);
        assert_eq!(c.geometry, Geometry::prototype());
    }

    /// Before the device check these were all accepted, and the motors energised before the
    /// supervisor tripped (or never held the arm). Each bound accepts its edge and refuses
    /// one step past it, naming the key, the value and the range.
    #[test]
    fn each_device_bound_takes_its_edge_and_refuses_past_it() {
        let edges = [
            (
                "[gains]\nkp = 50\nki = 12\n",
                "[gains]\nkp = 49\n",
                "kp = 49 is outside 50 to 350",
            ),
            (
                "[gains]\nkp = 350\n",
                "[gains]\nkp = 351\n",
                "kp = 351 is outside 50 to 350",
            ),
            (
                "[gains]\nkd = 0\n",
                "[gains]\nkd = 801\n",
                "kd = 801 is outside 0 to 800",
            ),
            ("[gains]\nkd = 800\n", "[gains]\nkd = 32767\n", "kd = 32767"),
            (
                "[gains]\nki = 62\n",
                "[gains]\nki = 63\n",
                "ki = 63 is outside 0 to 62",
            ),
            (
                "[gains]\nol = 50\n",
                "[gains]\nol = 49\n",
                "ol = 49 is outside 50 to 255",
            ),
            (
                "[gains]\ndb = 10\n",
                "[gains]\ndb = 11\n",
                "db = 11 is outside 0 to 10",
            ),
            (
                "[gains]\nsr = 4\n",
                "[gains]\nsr = 5\n",
                "sr = 5 is outside 1 to 4",
            ),
            (
                "[gains]\ncl = 59\n",
                "[gains]\ncl = 57\n",
                "cl = 57 (1.46 A) is outside 59",
            ),
            (
                "[gains]\ncl = 255\n",
                "[gains]\ncl = 254\n",
                "cl = 254 is even",
            ),
            (
                "[gains]\nel = 2367\n",
                "[gains]\nel = 2366\n",
                "el = 2366 (3.00 deg) is outside 2367 to 23667",
            ),
            (
                "[gains]\nel = 23667\n",
                "[gains]\nel = 23668\n",
                "el = 23668",
            ),
            (
                "[device]\ncounts_per_rev = 12000\n[gains]\nel = 100\n",
                "[device]\ncounts_per_rev = 11999\n",
                "counts_per_rev = 11999 is outside 12000 to 1250000",
            ),
            (
                "[device]\ncounts_per_rev = 1250000\n[gains]\nel = 10417\n",
                "[device]\ncounts_per_rev = 1250001\n",
                "counts_per_rev = 1250001",
            ),
            (
                "[limits]\nmax_following_error_deg = 30\n[gains]\nel = 23667\n",
                "[limits]\nmax_following_error_deg = 30\n",
                "el = 4000 (5.07 deg) is outside 23667 to 23667",
            ),
            (
                "[geometry]\nh_mm = 45\n",
                "[geometry]\nh_mm = 44.9\n",
                "h_mm = 44.9 is outside 45 to 270",
            ),
            (
                "[geometry]\nl5_mm = 270\nh_mm = 270\nl6_mm = 540\nab_mm = 135\nl7_mm = 405\nl8_mm = 135\nl9_mm = 540\n",
                "[geometry]\nl5_mm = 271\nh_mm = 270\nl6_mm = 540\nab_mm = 135\nl7_mm = 405\nl8_mm = 135\nl9_mm = 540\n",
                "l5_mm = 271 is outside 45 to 270",
            ),
        ];
        for (edge, past, needle) in edges {
            if let Err(e) = Config::parse(edge) {
                panic!("{edge:?} refused: {e}");
            }
            let err = Config::parse(past).unwrap_err();
            assert!(err.contains(needle), "{past:?}: {err}");
        }
    }

    #[test]
    fn a_toml_error_names_its_line() {
        let err = Config::parse("[geometry]\n\nh_mm = \n").unwrap_err();
        assert!(err.starts_with("line 3, column "), "{err}");
        assert!(!err.contains('\n'), "{err}");
    }

    /// Every key the file may hold, with values of every kind a hand edit could give it.
    fn config_text() -> impl proptest::strategy::Strategy<Value = String> {
        use proptest::prelude::*;
        let keys = prop::sample::select(vec![
            ("geometry", "h_mm"),
            ("geometry", "l5_mm"),
            ("geometry", "l7_mm"),
            ("geometry", "ab_mm"),
            ("geometry", "joint_min_deg"),
            ("geometry", "joint_max_deg"),
            ("geometry", "pantograph_side"),
            ("gains", "kp"),
            ("gains", "sr"),
            ("gains", "ol"),
            ("limits", "joint_margin_deg"),
            ("limits", "max_rate_deg_s"),
            ("limits", "status_timeout_ms"),
            ("device", "port"),
            ("device", "cycle_ms"),
            ("device", "home_theta1_deg"),
            ("device", "counts_per_rev"),
            ("device", "approach_speed_mm_s"),
            ("wheels", "x"),
        ]);
        let values = prop_oneof![
            any::<f64>().prop_map(|v| format!("{v:?}")),
            any::<i64>().prop_map(|v| v.to_string()),
            prop::sample::select(vec![
                "nan",
                "inf",
                "-inf",
                "0",
                "-0.0",
                "1e308",
                "\"left\"",
                "\"\"",
                "true",
                "[1]",
                "{}",
                "\"/dev/null\"",
                "180.0",
                "45",
                "135.0",
            ])
            .prop_map(str::to_owned),
            "[ -~]{0,12}",
        ];
        prop::collection::vec((keys, values), 0..8).prop_map(|entries| {
            entries
                .into_iter()
                .map(|((section, key), value)| format!("[{section}]\n{key} = {value}\n"))
                .collect()
        })
    }

    proptest::proptest! {
        /// The parser refuses or accepts, never panics, whatever the text; a refusal is one
        /// line, and an accepted file gives a geometry and settings the run loop can use.
        #[test]
        fn parsing_never_panics(text in proptest::prelude::any::<String>()) {
            if let Err(e) = Config::parse(&text) {
                proptest::prop_assert!(!e.contains('\n'), "{}", e);
            }
        }

        #[test]
        fn every_key_with_any_value_is_checked(text in config_text()) {
            match Config::parse(&text) {
                Ok(c) => {
                    let r = &c.run;
                    proptest::prop_assert!(r.cycle >= Duration::from_millis(2));
                    proptest::prop_assert!(r.limits.max_rate_rad_s.is_finite());
                    proptest::prop_assert!(r.limits.status_timeout_s.is_finite());
                    proptest::prop_assert!(r.approach_speed_mm_s > 0.0);
                    proptest::prop_assert!(c.geometry.forward(r.home).is_ok());
                }
                Err(e) => proptest::prop_assert!(!e.contains('\n'), "{}", e),
            }
        }
    }
}
