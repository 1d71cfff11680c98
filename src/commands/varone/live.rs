//! `varone live`: the handgrip's IMU stream read from its serial port in real time
//! (`nurse_app::handgrip`: the port, the frames, the stream's health), assessed as it comes (the RMS against the prescribed motion,
//! so far and over the last seconds, and the range of motion so far, from the paper's
//! assessment in `nurse_controller::varone`), logged to `/varone/imu`, and the stream's health
//! counted: bad frames, gaps, reordered and duplicated frames, a silent sensor or a closed
//! port, each ending the command cleanly with the log closed.

use std::collections::BTreeMap;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use clap::Args;
use nurse_controller::varone::{Assessment, ImuSample, MIN_SAMPLES, PrescribedMotion, assess};
use nurse_kinematics::varone::VaroneGeometry;
use serde::Serialize;

use super::MotionArg;
use super::assess::JointResult;
use crate::cli::positive_number;
use nurse_app::Context;
use nurse_app::failure::Fault;
use nurse_app::handgrip::LIVE_PARAMS;
use nurse_app::handgrip::figures::LiveFigures;
use nurse_app::handgrip::port::DEFAULT_BAUD;
use nurse_app::handgrip::stream::{DEFAULT_SILENCE_S, End, HandgripStream, Health};
use nurse_app::output::emit;
use nurse_app::runlog::{LogPlace, RunLog, Topic};

/// How often progress is printed.
const PROGRESS_EVERY: Duration = Duration::from_secs(1);
/// The window of the rolling RMS, s.
const ROLLING_WINDOW_S: f64 = 5.0;

/// Arguments of `varone live`.
#[derive(Debug, Args)]
pub struct LiveArgs {
    /// The handgrip's serial port (its wireless module), e.g. /dev/rfcomm0 or /dev/ttyUSB0.
    #[arg(long, value_name = "PATH")]
    pub imu_port: String,
    /// The port's speed, baud (a pseudo-terminal ignores it).
    #[arg(long, default_value_t = DEFAULT_BAUD)]
    pub baud: u32,
    /// The joint the prescription exercises, p = 30 cos(2 t) deg from the first frame.
    #[arg(long, value_enum, default_value_t = MotionArg::Flexion)]
    pub motion: MotionArg,
    /// Stop after this much of the stream, s of the sensor's time [default: until Ctrl-C or
    /// the end of the stream].
    #[arg(long, value_parser = positive_number)]
    pub duration: Option<f64>,
    /// A sensor that sends no frame for this long, s, is silent: the command ends.
    #[arg(long, default_value_t = DEFAULT_SILENCE_S, value_parser = positive_number)]
    pub silence: f64,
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

/// Runs `varone live`.
pub fn run(args: &LiveArgs, global: &Context) -> anyhow::Result<()> {
    let joint = args.motion.joint();
    let motion = PrescribedMotion::paper(joint);
    let mut stream = HandgripStream::open(&args.imu_port, args.baud, args.silence)?;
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
    stream.start()?;

    let mut samples: Vec<ImuSample> = Vec::new();
    let mut came: Vec<ImuSample> = Vec::new();
    let mut next_progress = Instant::now() + PROGRESS_EVERY;
    // The progress figures are kept on a thread of their own: the read loop only hands them
    // each sample, so that no figure can make it fall behind the stream.
    let (to_progress, progress_feed) = mpsc::channel();
    let progress_thread = std::thread::spawn(move || progress(&progress_feed, motion));
    let end = loop {
        if nurse_app::stop::signalled() {
            break End::Stopped;
        }
        came.clear();
        let read = stream.read(&mut came);
        for sample in &came {
            log.write(
                Topic::VaroneImu,
                Duration::from_secs_f64(sample.t_s),
                &nurse_app::varone_stream::to_message(sample),
            )?;
            let _ = to_progress.send(Progress::Sample(*sample));
            let at = samples.partition_point(|s| s.t_s < sample.t_s);
            samples.insert(at, *sample);
        }
        if let Err(end) = read {
            break end;
        }
        if let Some(limit) = args.duration
            && samples.last().is_some_and(|s| s.t_s >= limit)
        {
            break End::Duration;
        }
        if Instant::now() >= next_progress {
            next_progress += PROGRESS_EVERY;
            let c = stream.health();
            let _ = to_progress.send(Progress::Line(format!(
                "{} frames, {} bad, {} gaps ({} missing), {} out of order",
                c.counts.frames,
                c.bad_frames,
                c.counts.gaps,
                c.counts.missing_frames,
                c.counts.out_of_order
            )));
        }
    };
    drop(to_progress);
    let _ = progress_thread.join();
    let health = stream.health();
    let reason = end.fault(args.silence);
    log.write_metadata(
        "stream_health",
        health.log_metadata(&end, reason.as_deref()),
    )?;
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
        "\n  stream: {}\n  log: {}",
        r.stream.line(),
        r.log
    ));
    text
}
