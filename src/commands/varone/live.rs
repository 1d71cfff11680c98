//! `varone live`: the handgrip's IMU stream read from its serial port in real time
//! (`nurse_handgrip::frame`), assessed as it comes (the RMS against the prescribed motion,
//! so far and over the last seconds, and the range of motion so far, from the paper's
//! assessment in `nurse_controller::varone`), logged to `/varone/imu`, and the stream's health
//! counted: bad frames, gaps, reordered and duplicated frames, a silent sensor or a closed
//! port, each ending the command cleanly with the log closed.

use std::collections::BTreeMap;
use std::io::Read as _;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use clap::Args;
use nurse_controller::varone::{
    Assessment, AssessmentParams, ImuSample, MIN_SAMPLES, PrescribedMotion, assess,
};
use nurse_kinematics::varone::VaroneGeometry;
use serde::Serialize;
use std::sync::mpsc;

use super::MotionArg;
use super::assess::JointResult;
use super::live_figures::LiveFigures;
use crate::cli::positive_number;
use nurse_app::Context;
use nurse_app::failure::{Fault, Refusal};
use nurse_app::output::emit;
use nurse_app::runlog::{LogPlace, RunLog, Topic};
use nurse_app::varone_stream as stream;
use nurse_handgrip::frame::{FrameReader, Piece, START};
use nurse_handgrip::sequence::{Arrival, SequenceCounts, SequenceTracker};

/// How often progress is printed.
const PROGRESS_EVERY: Duration = Duration::from_secs(1);
/// The window of the rolling RMS, s.
const ROLLING_WINDOW_S: f64 = 5.0;
/// How long one read of the port waits, at most: the loop looks at the stop signal, the
/// silence and the progress this often.
const READ_TIMEOUT: Duration = Duration::from_millis(20);

/// Arguments of `varone live`.
#[derive(Debug, Args)]
pub struct LiveArgs {
    /// The handgrip's serial port (its wireless module), e.g. /dev/rfcomm0 or /dev/ttyUSB0.
    #[arg(long, value_name = "PATH")]
    pub imu_port: String,
    /// The port's speed, baud (a pseudo-terminal ignores it).
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// The joint the prescription exercises, p = 30 cos(2 t) deg from the first frame.
    #[arg(long, value_enum, default_value_t = MotionArg::Flexion)]
    pub motion: MotionArg,
    /// Stop after this much of the stream, s of the sensor's time [default: until Ctrl-C or
    /// the end of the stream].
    #[arg(long, value_parser = positive_number)]
    pub duration: Option<f64>,
    /// A sensor that sends no frame for this long, s, is silent: the command ends.
    #[arg(long, default_value_t = 1.0, value_parser = positive_number)]
    pub silence: f64,
}

/// Why the stream ended.
#[derive(Debug, Clone, PartialEq)]
enum End {
    Duration,
    Stopped,
    Silent { since_s: f64, last_seq: Option<u16> },
    Closed(String),
    Restart { from: u16, to: u16 },
}

impl End {
    const fn word(&self) -> &'static str {
        match self {
            End::Duration => "duration",
            End::Stopped => "stopped",
            End::Silent { .. } => "silent",
            End::Closed(_) => "closed",
            End::Restart { .. } => "restart",
        }
    }

    /// The fault of an end that cut the session short; `None` for a planned end.
    fn fault(&self, silence_s: f64) -> Option<String> {
        match self {
            End::Duration | End::Stopped => None,
            End::Silent {
                since_s,
                last_seq: None,
            } => Some(format!(
                "the sensor is silent: no frame in {since_s:.2} s since the port was opened (the limit is --silence {silence_s} s); check that the handgrip is on and paired"
            )),
            End::Silent {
                since_s,
                last_seq: Some(seq),
            } => Some(format!(
                "the sensor fell silent: no frame for {since_s:.2} s after sequence {seq} (the limit is --silence {silence_s} s); check the handgrip's battery and radio link"
            )),
            End::Closed(why) => Some(format!(
                "the handgrip's port closed ({why}); check the wireless module"
            )),
            End::Restart { from, to } => Some(format!(
                "the handgrip restarted: sequence {to} after {from}; start a new session"
            )),
        }
    }
}

/// The stream's health, as reported.
#[derive(Debug, Clone, Copy, Serialize)]
struct Health {
    #[serde(flatten)]
    counts: SequenceCounts,
    /// Pieces between delimiters that were not a frame.
    bad_frames: u64,
    /// A piece before the first delimiter that was not a frame (the port opened mid-frame).
    joined_mid_frame: u64,
    /// Longest time between two frames, s (wall clock).
    longest_silence_s: f64,
    /// The silence that ends the stream, s.
    silence_limit_s: f64,
}

#[derive(Serialize)]
struct AssessmentResult {
    rms_error_deg: f64,
    max_error_deg: f64,
    amplitude_deg: f64,
    lag_s: f64,
    sparc: f64,
    held_samples: usize,
    joints: Vec<JointResult>,
}

#[derive(Serialize)]
struct LiveResult {
    port: String,
    motion: &'static str,
    ended: &'static str,
    reason: Option<String>,
    samples: usize,
    duration_s: f64,
    rate_hz: Option<f64>,
    stream: Health,
    assessment: Option<AssessmentResult>,
    /// Why there is no assessment (too few samples, a motionless handgrip).
    assessment_error: Option<String>,
    log: String,
}

/// The assessment's tuning for a live stream: a gap is one long sample interval to the
/// filter. Every gap is shorter than the silence that ends the stream, and each is counted.
const LIVE_PARAMS: AssessmentParams = AssessmentParams {
    max_interval_ratio: f64::INFINITY,
    ..AssessmentParams::DEFAULT
};

fn assessment_result(a: &Assessment) -> AssessmentResult {
    AssessmentResult {
        rms_error_deg: a.tracking.rms_error_deg,
        max_error_deg: a.tracking.max_error_deg,
        amplitude_deg: a.tracking.amplitude_deg,
        lag_s: a.tracking.lag_s,
        sparc: a.smoothness.value,
        held_samples: a.held_samples,
        joints: JointResult::all_of(a),
    }
}

fn open_port(path: &str, baud: u32) -> Result<Box<dyn serialport::SerialPort>, Refusal> {
    if !Path::new(path).exists() {
        return Err(Refusal::new(format!(
            "--imu-port {path}: no such port; pair the handgrip (or start `nurse-ctl sim handgrip`) and give its port"
        )));
    }
    serialport::new(path, baud)
        .timeout(READ_TIMEOUT)
        .open()
        .map_err(|e| {
            Refusal::new(format!(
                "--imu-port {path}: cannot open it at {baud} baud: {e}; check the path and that no other program holds it"
            ))
        })
}

/// Runs `varone live`.
pub fn run(args: &LiveArgs, global: &Context) -> anyhow::Result<()> {
    let joint = args.motion.joint();
    let motion = PrescribedMotion::paper(joint);
    let mut port = open_port(&args.imu_port, args.baud)?;
    let place = match &global.log {
        Some(path) => LogPlace::Given(path.clone()),
        None => LogPlace::InFolder {
            folder: nurse_app::data::data_dir(global).join("logs"),
            run_name: format!("varone-live-{}", joint.name()),
        },
    };
    let metadata = BTreeMap::from([
        ("varone.motion".to_owned(), joint.name().to_owned()),
        (
            "varone.amplitude_deg".to_owned(),
            motion.amplitude_deg.to_string(),
        ),
        (
            "varone.rate_rad_s".to_owned(),
            motion.rate_rad_s.to_string(),
        ),
        ("source".to_owned(), "handgrip (live)".to_owned()),
    ]);
    let mut log = RunLog::create_with_topics(&place, &metadata, &[Topic::VaroneImu])?;
    port.write_all(&[START])
        .with_context(|| format!("cannot ask {} for the stream", args.imu_port))?;

    let mut reader = FrameReader::new();
    let mut tracker = SequenceTracker::new();
    let mut samples: Vec<ImuSample> = Vec::new();
    let (mut bad_frames, mut joined) = (0u64, 0u64);
    let opened = Instant::now();
    let mut last_frame = opened;
    let mut longest_silence = Duration::ZERO;
    let mut next_progress = opened + PROGRESS_EVERY;
    // The progress figures are kept on a thread of their own: the read loop only hands them
    // each sample, so that no figure can make it fall behind the stream.
    let (to_progress, progress_feed) = mpsc::channel();
    let progress_thread = std::thread::spawn(move || progress(&progress_feed, motion));
    let mut buf = [0u8; 512];
    let end = 'read: loop {
        if nurse_app::stop::signalled() {
            break End::Stopped;
        }
        let n = match port.read(&mut buf) {
            Ok(0) => break End::Closed("end of file".into()),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => 0,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => 0,
            Err(e) => break End::Closed(e.to_string()),
        };
        let now = Instant::now();
        for &byte in &buf[..n] {
            match reader.push(byte) {
                None => {}
                Some(Piece::Bad(_)) => bad_frames += 1,
                Some(Piece::Joined) => joined += 1,
                Some(Piece::Frame(frame)) => {
                    let (arrival, t_s) = tracker.accept(&frame);
                    if let Arrival::Restart { from, to } = arrival {
                        break 'read End::Restart { from, to };
                    }
                    let Some(t_s) = t_s else { continue };
                    longest_silence = longest_silence.max(now - last_frame);
                    last_frame = now;
                    let Some(sample) = frame.sample(t_s) else {
                        bad_frames += 1;
                        continue;
                    };
                    log.write(
                        Topic::VaroneImu,
                        Duration::from_secs_f64(t_s),
                        &stream::to_message(&sample),
                    )?;
                    let _ = to_progress.send(Progress::Sample(sample));
                    let at = samples.partition_point(|s| s.t_s < t_s);
                    samples.insert(at, sample);
                }
            }
        }
        if let Some(limit) = args.duration
            && samples.last().is_some_and(|s| s.t_s >= limit)
        {
            break End::Duration;
        }
        let quiet = now - last_frame;
        if quiet.as_secs_f64() >= args.silence {
            break End::Silent {
                since_s: quiet.as_secs_f64(),
                last_seq: tracker.newest(),
            };
        }
        if now >= next_progress {
            next_progress += PROGRESS_EVERY;
            let c = tracker.counts();
            let _ = to_progress.send(Progress::Line(format!(
                "{} frames, {bad_frames} bad, {} gaps ({} missing), {} out of order",
                c.frames, c.gaps, c.missing_frames, c.out_of_order
            )));
        }
    };
    drop(to_progress);
    let _ = progress_thread.join();
    let health = Health {
        counts: tracker.counts(),
        bad_frames,
        joined_mid_frame: joined,
        longest_silence_s: longest_silence.as_secs_f64(),
        silence_limit_s: args.silence,
    };
    let reason = end.fault(args.silence);
    let mut stream_metadata = BTreeMap::from([
        ("ended".to_owned(), end.word().to_owned()),
        ("bad_frames".to_owned(), bad_frames.to_string()),
        ("gaps".to_owned(), health.counts.gaps.to_string()),
        (
            "missing_frames".to_owned(),
            health.counts.missing_frames.to_string(),
        ),
        (
            "out_of_order".to_owned(),
            health.counts.out_of_order.to_string(),
        ),
        (
            "duplicates".to_owned(),
            health.counts.duplicates.to_string(),
        ),
    ]);
    if let Some(reason) = &reason {
        stream_metadata.insert("reason".to_owned(), reason.clone());
    }
    log.write_metadata("stream_health", stream_metadata)?;
    let log = log.finish()?;

    let assessed = assess(&VaroneGeometry::PROTOTYPE, &samples, &motion, &LIVE_PARAMS);
    let result = LiveResult {
        port: args.imu_port.clone(),
        motion: joint.name(),
        ended: end.word(),
        reason: reason.clone(),
        samples: samples.len(),
        duration_s: samples.last().map_or(0.0, |s| s.t_s),
        rate_hz: assessed.as_ref().ok().map(|a| a.rate_hz),
        stream: health,
        assessment: assessed.as_ref().ok().map(assessment_result),
        assessment_error: assessed.as_ref().err().map(|e| {
            if samples.len() < MIN_SAMPLES {
                format!(
                    "{} samples, the assessment needs {MIN_SAMPLES}",
                    samples.len()
                )
            } else {
                e.to_string()
            }
        }),
        log: log.display().to_string(),
    };
    emit(global.json, &result, human)?;
    match reason {
        Some(reason) => Err(Fault(reason).into()),
        None => Ok(()),
    }
}

/// What the read loop hands the progress thread.
enum Progress {
    /// A sample, as it came.
    Sample(ImuSample),
    /// Time for a line, with the stream's counts.
    Line(String),
}

/// The progress thread: one line on stderr each time the read loop asks, with the RMS so far
/// and over the last seconds and the range of motion so far of the exercised joint
/// ([`LiveFigures`], kept up sample by sample), and the stream's counts. Ends when the read
/// loop drops its end of `feed`.
fn progress(feed: &mpsc::Receiver<Progress>, motion: PrescribedMotion) {
    let mut figures = LiveFigures::new(motion, LIVE_PARAMS.cutoff_hz, ROLLING_WINDOW_S);
    let mut newest_s = 0.0_f64;
    for message in feed {
        match message {
            Progress::Sample(sample) => {
                newest_s = newest_s.max(sample.t_s);
                figures.push(&sample);
            }
            Progress::Line(health) => match figures.update() {
                Some(f) => eprintln!(
                    "t {newest_s:6.1} s  RMS {:5.2} deg (last {ROLLING_WINDOW_S:.0} s {:5.2})  {} {:6.1} .. {:6.1} deg  {health}",
                    f.rms_deg,
                    f.rolling_rms_deg,
                    motion.joint.name(),
                    f.min_deg,
                    f.max_deg,
                ),
                None => {
                    eprintln!("t {newest_s:6.1} s  (not enough motion to assess yet)  {health}")
                }
            },
        }
    }
}

fn human(r: &LiveResult) -> String {
    let s = &r.stream;
    let mut text = format!(
        "{} on {}: {} samples over {:.2} s, ended: {}{}",
        r.motion,
        r.port,
        r.samples,
        r.duration_s,
        r.ended,
        r.reason
            .as_ref()
            .map_or(String::new(), |why| format!(" ({why})"))
    );
    match (&r.assessment, &r.assessment_error) {
        (Some(a), _) => {
            text.push_str(&format!(
                "\n  RMS error {:.2} deg (max {:.2}), amplitude {:.2} deg, lag {:.3} s, SPARC {:.3}",
                a.rms_error_deg, a.max_error_deg, a.amplitude_deg, a.lag_s, a.sparc
            ));
            for j in &a.joints {
                text.push_str(&format!(
                    "\n  {:<15} {:7.2} .. {:7.2} deg (range {:.2} deg)",
                    j.joint, j.min_deg, j.max_deg, j.rom_deg
                ));
            }
        }
        (None, Some(why)) => text.push_str(&format!("\n  no assessment: {why}")),
        (None, None) => {}
    }
    text.push_str(&format!(
        "\n  stream: {} frames, {} bad, {} gaps ({} frames missing), {} out of order, {} duplicates; longest silence {:.3} s\n  log: {}",
        s.counts.frames,
        s.bad_frames,
        s.counts.gaps,
        s.counts.missing_frames,
        s.counts.out_of_order,
        s.counts.duplicates,
        s.longest_silence_s,
        r.log
    ));
    text
}
