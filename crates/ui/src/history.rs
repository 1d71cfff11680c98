//! A patient's history as the therapist's charts show it: one session's tracking (commanded
//! and measured F over time, from its MCAP log) and the figures of each completed session
//! (tracking error, range of motion, speed, smoothness): the figures the run stored with the
//! session where it has them (the hand's speed and SPARC, VARONE's), else computed from the
//! log with the controller's analysis functions (a session stored before the store kept them).

use std::path::Path;

use nurse_controller::analysis::{SparcParams, SpeedStats, range_of_motion, sparc, speed_profile};
use nurse_kinematics::{JointAngles, Point};
use serde::Serialize;

use nurse_app::failure::Refusal;
use nurse_app::runlog::Topic;
use nurse_app::runlog::messages::{EndEffector, Joints};
use nurse_store::{Session, VaroneFigures};

/// At most this many points of a session's tracking are sent to a chart.
pub const TRACKING_POINTS: usize = 3000;

/// The largest log the interface reads into memory for a chart, bytes (a four-hour run is
/// about 100 MB).
const MAX_LOG_BYTES: u64 = 256 * 1024 * 1024;

/// One session's tracking: parallel series, decimated to at most [`TRACKING_POINTS`].
#[derive(Debug, Default, Serialize)]
pub struct Tracking {
    /// Run time, s.
    pub t_s: Vec<f64>,
    /// Commanded F, mm.
    pub commanded_mm: Vec<[f64; 2]>,
    /// Measured F, mm.
    pub measured_mm: Vec<[f64; 2]>,
    /// Distance between the two, mm.
    pub error_mm: Vec<f64>,
    /// Messages in the log (before decimation).
    pub samples: usize,
}

fn read_log(path: &Path) -> Result<Vec<u8>, Refusal> {
    let refuse = |what: String| Refusal::new(format!("the log {}: {what}", path.display()));
    let meta = std::fs::metadata(path).map_err(|e| refuse(e.to_string()))?;
    if !meta.is_file() {
        return Err(refuse("is not a file".into()));
    }
    if meta.len() > MAX_LOG_BYTES {
        return Err(refuse(format!(
            "holds {} MB, more than the {} MB a chart reads",
            meta.len() >> 20,
            MAX_LOG_BYTES >> 20
        )));
    }
    std::fs::read(path).map_err(|e| refuse(e.to_string()))
}

/// The messages of `topic` in `bytes`, up to the first record that does not read (a log whose
/// run was killed has no summary).
fn messages<T: serde::de::DeserializeOwned>(bytes: &[u8], topic: Topic) -> Vec<T> {
    let Ok(stream) = mcap::MessageStream::new(bytes) else {
        return Vec::new();
    };
    stream
        .take_while(Result::is_ok)
        .filter_map(Result::ok)
        .filter(|m| m.channel.topic == topic.name())
        .filter_map(|m| serde_json::from_slice(&m.data).ok())
        .collect()
}

/// The tracking of the session logged at `path`.
///
/// # Errors
/// A [`Refusal`] for a log that cannot be read.
pub fn tracking(path: &Path) -> Result<Tracking, Refusal> {
    let bytes = read_log(path)?;
    let all: Vec<EndEffector> = messages(&bytes, Topic::EndEffector);
    let every = all.len().div_ceil(TRACKING_POINTS).max(1);
    let mut out = Tracking {
        samples: all.len(),
        ..Tracking::default()
    };
    for m in all.iter().step_by(every) {
        out.t_s.push(m.t_s);
        out.commanded_mm.push([m.commanded_x_mm, m.commanded_y_mm]);
        out.measured_mm.push([m.measured_x_mm, m.measured_y_mm]);
        out.error_mm.push(m.error_mm);
    }
    Ok(out)
}

/// The figures of one session for the progress charts.
#[derive(Debug, Serialize)]
pub struct SessionFigures {
    /// Session number.
    pub session: i64,
    /// Start (UTC, RFC 3339).
    pub started_at: String,
    /// Exercise name.
    pub exercise: String,
    /// RMS tracking error at F, mm.
    pub rms_error_mm: Option<f64>,
    /// Range of motion of M1 and M2, deg.
    pub range_of_motion_deg: Option<[f64; 2]>,
    /// Mean speed of the hand (F measured), mm/s.
    pub mean_speed_mm_s: Option<f64>,
    /// Peak speed of the hand, mm/s.
    pub peak_speed_mm_s: Option<f64>,
    /// Smoothness of the hand's speed: SPARC (closer to 0 is smoother).
    pub sparc: Option<f64>,
    /// A 5-DoF session's VARONE figures, as the run stored them.
    pub varone: Option<VaroneFigures>,
}

/// The figures of `session`, from its log if it can be read (the tracking error is the
/// session row's either way).
#[must_use]
pub fn figures(session: &Session, rate_hz: f64) -> SessionFigures {
    let mut figures = SessionFigures {
        session: session.id,
        started_at: session.started_at.clone(),
        exercise: session.exercise.clone(),
        rms_error_mm: session.rms_error_mm,
        range_of_motion_deg: None,
        mean_speed_mm_s: None,
        peak_speed_mm_s: None,
        sparc: None,
        varone: session.varone.clone(),
    };
    let Some(bytes) = session
        .log_path
        .as_deref()
        .and_then(|p| read_log(Path::new(p)).ok())
    else {
        return figures;
    };
    let hand: Vec<Point> = messages::<EndEffector>(&bytes, Topic::EndEffector)
        .iter()
        .map(|m| Point::new(m.measured_x_mm, m.measured_y_mm))
        .filter(|p| p.x_mm.is_finite() && p.y_mm.is_finite())
        .collect();
    if let Some(stored) = session.hand {
        figures.mean_speed_mm_s = Some(stored.mean_speed_mm_s);
        figures.peak_speed_mm_s = Some(stored.peak_speed_mm_s);
        figures.sparc = stored.sparc;
    } else {
        if let Ok(speed) = SpeedStats::new(&hand, rate_hz) {
            figures.mean_speed_mm_s = Some(speed.mean_mm_s);
            figures.peak_speed_mm_s = Some(speed.peak_mm_s);
        }
        figures.sparc = speed_profile(&hand, rate_hz)
            .and_then(|v| sparc(&v, rate_hz, &SparcParams::STANDARD))
            .ok()
            .map(|s| s.value);
    }
    let angles: Vec<JointAngles> = messages::<Joints>(&bytes, Topic::JointMeasured)
        .iter()
        .map(|j| JointAngles::new(j.theta1_deg.to_radians(), j.theta2_deg.to_radians()))
        .collect();
    figures.range_of_motion_deg = range_of_motion(&angles)
        .ok()
        .map(|r| r.map(|j| j.span_rad().to_degrees()));
    figures
}

/// The VARONE figures of `session`, as the run stored them.
///
/// # Errors
/// A [`Refusal`] for a session without VARONE.
pub fn wrist(session: &Session) -> Result<VaroneFigures, Refusal> {
    session
        .varone
        .clone()
        .ok_or_else(|| Refusal::new(format!("session {} had no VARONE on F", session.id)))
}
