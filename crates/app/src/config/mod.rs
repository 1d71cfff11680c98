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
//! assist_force_n = 2.3             # N at F, assist as needed (docs/assist.md): at most what
//!                                  # the drives give in every direction at 80 % of
//!                                  # max_current_a (3.68 N); default their continuous 2.30 N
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
//! motion = "path"        # "path": exercises, lines and replays from the boards' path
//!                        # buffers; "stream": a trapezoidal goal per cycle
//! path_rate_hz = 60      # path points at 60 Hz, or 120 (the boards' fast-path option)
//! path_horizon_ms = 200.0  # path kept loaded ahead; from cycle_ms + two points to 250
//!
//! [varone]               # the passive wrist (`docs/device.md`)
//! pronosupination_level = 0  # 0 (coils off) to 10: the levels of a patient who has none
//! deviation_level = 0        # stored (`patient prescribe --varone-levels`), and of runs
//! flexion_level = 0          # without a patient
//! cutoff_hz = 5.0        # the assessment's low-pass cut-off; 1 to 20
//! required = false       # true: a session on the real handgrip (`--imu-port`) stops NURSE
//!                        # smoothly when the handgrip's stream ends; false: NURSE goes on
//!
//! [clinic]               # the clinic's database this device syncs with (docs/clinic.md)
//! url = "postgresql://nurse_device_5f0c2a9e7b13d846:PASSWORD@clinic.example:5432/clinic?sslmode=require"
//! log_limit_mib = 16     # a session's MCAP log larger than this is not sent; 0 to 64
//! auto_sync = true       # sync after each session (when url is set)
//! ca_file = "/etc/nurse/clinic-ca.pem"  # the clinic's own certificate authority (PEM),
//!                        # trusted besides the system's store; leave out for a public one
//! ```
//!
//! The `[clinic]` url holds the device's credential: it is never written back (not in a run
//! log's metadata, not in a message), and the file is the owner's only.

use std::collections::BTreeMap;
use std::path::Path;

use nurse_controller::varone::{AssessmentParams, LevelScale, PatientResistance};
use nurse_kinematics::Geometry;

use crate::failure::Refusal;
use crate::input::read_user_file;
use crate::run::RunSettings;
use nurse_store::folder::MIB;

mod bounds;
mod file;
mod redact;
#[cfg(test)]
mod tests;

use bounds::{
    apply_assist_force, apply_device, apply_gains, apply_limits, clinic_of, geometry_of, varone_of,
};
use file::ConfigFile;

/// The validated configuration every command works with.
#[derive(Debug, Clone)]
pub struct Config {
    /// The linkage.
    pub geometry: Geometry,
    /// How the run loop drives the boards.
    pub run: RunSettings,
    /// The serial port of the RS-485 adapter, when the file names one (`--port` overrides it).
    pub port: Option<String>,
    /// VARONE's settings.
    pub varone: VaroneSettings,
    /// The clinic this device syncs with (`[clinic]`).
    pub clinic: ClinicSettings,
}

/// VARONE's settings (`[varone]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VaroneSettings {
    /// The resistance levels of a patient who has none stored, and of runs without a patient.
    pub levels: PatientResistance,
    /// The assessment's low-pass cut-off, Hz.
    pub cutoff_hz: f64,
    /// Whether a 5-DoF session on the real handgrip needs its stream: `true`, NURSE stops
    /// smoothly when the stream ends before the exercise; `false`, NURSE goes on and the
    /// result says so.
    pub required: bool,
}

impl VaroneSettings {
    /// Coils off on every joint, and the assessment's default 5 Hz cut-off.
    pub const DEFAULT: VaroneSettings = VaroneSettings {
        levels: PatientResistance {
            scale: LevelScale::DEFAULT,
            levels: [0; 3],
        },
        cutoff_hz: AssessmentParams::DEFAULT.cutoff_hz,
        required: false,
    };
}

/// The `[clinic]` section: where and how the device syncs (`nurse-ctl sync`).
#[derive(Clone, PartialEq, Eq)]
pub struct ClinicSettings {
    /// The clinic database's URL with the device's credential, if the file names one.
    pub url: Option<String>,
    /// A session's MCAP log larger than this is not sent, MiB.
    pub log_limit_mib: u32,
    /// Sync after each session when `url` is set.
    pub auto_sync: bool,
    /// The clinic's own certificate authority (PEM), trusted besides the system's store.
    pub ca_file: Option<std::path::PathBuf>,
}

impl Default for ClinicSettings {
    fn default() -> Self {
        Self {
            url: None,
            log_limit_mib: nurse_store::folder::DEFAULT_LOG_LIMIT_MIB,
            auto_sync: true,
            ca_file: None,
        }
    }
}

/// The URL holds a password: never shown.
impl std::fmt::Debug for ClinicSettings {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClinicSettings")
            .field("url", &self.url.as_ref().map(|_| "(set, not shown)"))
            .field("log_limit_mib", &self.log_limit_mib)
            .field("auto_sync", &self.auto_sync)
            .field("ca_file", &self.ca_file)
            .finish()
    }
}

/// One mebibyte holds a thousand times the longest configuration anyone writes by hand.
const MAX_CONFIG_BYTES: u64 = MIB;

impl Default for Config {
    fn default() -> Self {
        Self {
            geometry: Geometry::prototype(),
            run: RunSettings::prototype(),
            port: None,
            varone: VaroneSettings::DEFAULT,
            clinic: ClinicSettings::default(),
        }
    }
}

impl Config {
    /// This configuration in the streamed mode (`[device] motion = "stream"`), for a command
    /// that plays no path-mode motion (joint moves and holds only): its boards are then brought
    /// up exactly as for the streamed mode.
    #[must_use]
    pub fn streamed(&self) -> Self {
        let mut config = self.clone();
        config.run.motion = crate::run::Motion::Stream;
        config
    }

    /// The configuration for a command of joint moves and holds, on a link whose timing is
    /// exact or not ([`crate::link::timing_exact`]): streamed where it is, since the streamed
    /// trapezoid settles on a pose better (BENCHMARKS.md, ISO 9283); as configured where it is
    /// not, so that in path mode the joint moves go as paths (`Player::play`: streamed velocity
    /// steps that arrive at a varying phase of the cycle ring the servos up to the current
    /// limit).
    #[must_use]
    pub fn for_joint_moves(&self, timing_exact: bool) -> Self {
        if timing_exact {
            self.streamed()
        } else {
            self.clone()
        }
    }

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
        apply_assist_force(&file.limits, &geometry, &mut run)?;
        let port = match file.device.port {
            Some(p) if p.trim().is_empty() => {
                return Err(
                    "[device] port is empty: name the adapter's serial port or leave the key out"
                        .into(),
                );
            }
            other => other,
        };
        let varone = varone_of(&file.varone)?;
        let clinic = clinic_of(file.clinic)?;
        let config = Self {
            geometry,
            run,
            port,
            varone,
            clinic,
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
        bounds::check_links(self.geometry.params())?;
        bounds::check_gains(&self.run)?;
        bounds::check_encoder(&self.run)?;
        bounds::check_position_error_limit(&self.run)?;
        bounds::check_assist_force(&self.geometry, &self.run)
    }

    /// Every setting as `section.key = value`, for a run log's metadata: the file that
    /// gives this configuration, key by key (`ConfigFile::of`, serialised by serde).
    #[must_use]
    pub fn metadata(&self) -> BTreeMap<String, String> {
        file::ConfigFile::of(self).keys_and_values()
    }
}

/// A TOML error on one line: where it is (line and column, and the line itself, which names
/// the key; `toml`'s own rendering puts these on further lines under a snippet of the file) and
/// what is wrong. Credentials in the line (the `[clinic] url`'s password) are hidden.
fn toml_error(text: &str, e: &toml::de::Error) -> String {
    /// Enough of a line to recognise it.
    const QUOTED_CHARS: usize = 60;
    let message = redact::redact_credentials(e.message().trim());
    let Some(span) = e.span() else {
        return message;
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
    // Hidden before it is cut, so that a cut never leaves a piece of a password.
    let quoted: String =
        redact::redact_credentials(String::from_utf8_lossy(&bytes[line_start..line_end]).trim())
            .chars()
            .take(QUOTED_CHARS)
            .collect();
    if quoted.is_empty() {
        format!("line {line}, column {column}: {message}")
    } else {
        format!("line {line}, column {column} ({quoted}): {message}")
    }
}
