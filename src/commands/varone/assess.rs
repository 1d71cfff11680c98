//! `varone assess`: the paper's assessment of a recorded IMU stream (CSV or MCAP).

use std::path::PathBuf;

use clap::Args;
use nurse_controller::varone::{
    Assessment, AssessmentParams, PrescribedMotion, WristJoint, assess,
};
use nurse_kinematics::varone::VaroneGeometry;
use serde::Serialize;

use super::{MotionArg, refused};
use crate::cli::{finite_number, positive_number};
use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::failure::Refusal;
use nurse_app::input::read_user_file;
use nurse_app::output::emit;
use nurse_app::varone_stream as stream;
use nurse_store::folder::MIB;

/// The largest stream file read, bytes: twice the run log of the longest run `nurse-ctl`
/// allows (4 h at about 16 kB/s is about 230 MB); the whole file is read into memory.
const MAX_STREAM_BYTES: u64 = 512 * MIB;

/// Arguments of `varone assess`.
#[derive(Debug, Args)]
pub struct AssessArgs {
    /// The recorded stream: a CSV (t_s,qw,qx,qy,qz,wx_rad_s,wy_rad_s,wz_rad_s) or an MCAP log
    /// with a /varone/imu channel (told apart by the .mcap extension).
    pub file: PathBuf,
    /// The joint the prescription exercised [default: the log's own, else flexion].
    #[arg(long, value_enum)]
    pub motion: Option<MotionArg>,
    /// Amplitude of the prescribed cosine, deg.
    #[arg(long, default_value_t = 30.0, value_parser = finite_number)]
    pub amplitude_deg: f64,
    /// Angular rate of the prescribed cosine, rad/s (the paper's p = 30 cos(2 f)).
    #[arg(long, default_value_t = 2.0, value_parser = positive_number)]
    pub rate_rad_s: f64,
    /// Cut-off of the zero-phase second-order Butterworth low-pass, Hz [default: the
    /// configuration's `[varone] cutoff_hz`, 5].
    #[arg(long, value_parser = positive_number)]
    pub cutoff_hz: Option<f64>,
}

/// A joint's range in an assessment, anatomical degrees: `varone assess` and `varone live`.
#[derive(Serialize)]
pub(super) struct JointResult {
    pub(super) joint: &'static str,
    pub(super) min_deg: f64,
    pub(super) max_deg: f64,
    pub(super) rom_deg: f64,
}

impl JointResult {
    /// Every joint's range in `a`, pronosupination first.
    pub(super) fn all_of(a: &Assessment) -> Vec<Self> {
        WristJoint::ALL
            .into_iter()
            .map(|j| {
                let r = a.range[j.index()];
                JointResult {
                    joint: j.name(),
                    min_deg: r.min_rad.to_degrees(),
                    max_deg: r.max_rad.to_degrees(),
                    rom_deg: r.span_rad().to_degrees(),
                }
            })
            .collect()
    }
}

#[derive(Serialize)]
struct FilterResult {
    kind: &'static str,
    cutoff_hz: f64,
}

#[derive(Serialize)]
struct AssessResult {
    file: String,
    format: &'static str,
    motion: &'static str,
    samples: usize,
    duration_s: f64,
    rate_hz: f64,
    filter: FilterResult,
    joints: Vec<JointResult>,
    rms_error_deg: f64,
    max_error_deg: f64,
    rms_error_raw_deg: f64,
    amplitude_deg: f64,
    offset_deg: f64,
    lag_s: f64,
    sparc: f64,
    sparc_cutoff_hz: f64,
    held_samples: usize,
}

/// Runs `varone assess`.
pub fn run(args: &AssessArgs, config: &Config, global: &Context) -> anyhow::Result<()> {
    let name = args.file.display().to_string();
    let bytes = read_user_file(&args.file, "IMU stream", MAX_STREAM_BYTES)?;
    let is_mcap = args
        .file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
    let (samples, logged_motion) = if is_mcap {
        let log = stream::read_mcap(&name, &bytes)?;
        let motion = log
            .configuration
            .get("varone.motion")
            .and_then(|m| WristJoint::from_name(m));
        (log.samples, motion)
    } else {
        let text = std::str::from_utf8(&bytes)
            .map_err(|_| Refusal::new(format!("{name}: not a text (UTF-8) CSV file")))?;
        (stream::parse_csv(&name, text)?, None)
    };
    let joint = args
        .motion
        .map(MotionArg::joint)
        .or(logged_motion)
        .unwrap_or(WristJoint::Flexion);
    let motion = PrescribedMotion {
        amplitude_deg: args.amplitude_deg,
        rate_rad_s: args.rate_rad_s,
        ..PrescribedMotion::paper(joint)
    };
    let params = AssessmentParams {
        cutoff_hz: args.cutoff_hz.unwrap_or(config.varone.cutoff_hz),
        ..AssessmentParams::DEFAULT
    };
    let a = assess(&VaroneGeometry::PROTOTYPE, &samples, &motion, &params)
        .map_err(|e| refused(&name, e))?;

    let joints = JointResult::all_of(&a);
    let t = a.tracking;
    let result = AssessResult {
        file: name,
        format: if is_mcap { "mcap" } else { "csv" },
        motion: joint.name(),
        samples: a.samples,
        duration_s: a.duration_s,
        rate_hz: a.rate_hz,
        filter: FilterResult {
            kind: "butterworth2_zero_phase",
            cutoff_hz: params.cutoff_hz,
        },
        joints,
        rms_error_deg: t.rms_error_deg,
        max_error_deg: t.max_error_deg,
        rms_error_raw_deg: t.rms_error_raw_deg,
        amplitude_deg: t.amplitude_deg,
        offset_deg: t.offset_deg,
        lag_s: t.lag_s,
        sparc: a.smoothness.value,
        sparc_cutoff_hz: a.smoothness.cutoff_hz,
        held_samples: a.held_samples,
    };
    emit(global.json, &result, |r| {
        let mut text = format!(
            "{}: {} samples over {:.2} s at {:.1} Hz, {} against {} deg cos({} t)\n  RMS error {:.2} deg (max {:.2}, unfiltered {:.2}), amplitude {:.2} deg, lag {:.3} s\n  SPARC {:.3} (cut-off {:.2} Hz); {} samples near the gimbal lock",
            r.file,
            r.samples,
            r.duration_s,
            r.rate_hz,
            r.motion,
            args.amplitude_deg,
            args.rate_rad_s,
            r.rms_error_deg,
            r.max_error_deg,
            r.rms_error_raw_deg,
            r.amplitude_deg,
            r.lag_s,
            r.sparc,
            r.sparc_cutoff_hz,
            r.held_samples
        );
        for j in &r.joints {
            text.push_str(&format!(
                "\n  {:<15} {:7.2} .. {:7.2} deg (range {:.2} deg)",
                j.joint, j.min_deg, j.max_deg, j.rom_deg
            ));
        }
        text
    })
}
