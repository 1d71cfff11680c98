//! `learn record` and `learn replay`: learning mode. The therapist moves the patient's arm
//! with the motors free while the motor positions are recorded; the recording is stored and
//! replayed later as a smoothed exercise.
//!
//! On the simulated device a model hand (a spring pulling F towards a target that wanders
//! over the table) plays the therapist.

use clap::{Args, Subcommand};
use nurse_controller::exercise::{CheckError, WorkspaceCheck};
use nurse_controller::mode::{Recorder, Smoothing};
use nurse_kinematics::{JointAngles, Point};
use nurse_sim::{Patient, PlantConfig, SpringDamperHand};
use serde::Serialize;

use crate::cli::positive_number;
use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::data::refuse_user_errors;
use nurse_app::data::{CommandStore, open_store};
use nurse_app::failure::Refusal;
use nurse_app::output::emit;
use nurse_app::preflight::refuse_pace;
use nurse_app::run::DeviceRun;
use nurse_app::run::exercise::{ExerciseResult, play_checked};
use nurse_store::{Recording, RecordingSample, StoreError};

/// `learn` subcommands.
#[derive(Debug, Subcommand)]
pub enum LearnCommand {
    /// Records a path moved by hand with the motors free, and stores it under NAME.
    Record(RecordArgs),
    /// Replays the recording NAME as an exercise (smoothed, checked against the workspace).
    Replay(ReplayArgs),
}

/// Options of `learn record`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct RecordArgs {
    /// Name to store the recording under (letters, digits, '-', '_').
    pub name: String,
    /// How long to record, s.
    #[arg(long, default_value_t = 10.0, value_parser = positive_number)]
    pub duration: f64,
    /// The patient it is recorded with.
    #[arg(long)]
    pub patient: Option<String>,
}

/// Options of `learn replay`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ReplayArgs {
    /// The recording's name.
    pub name: String,
    /// How many times to play it (alternately forwards and backwards).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=i64::from(nurse_controller::exercise::dose::MAX_REPETITIONS)))]
    pub repeat: u32,
    /// The patient, for the session history.
    #[arg(long)]
    pub patient: Option<String>,
}

#[derive(Serialize)]
struct RecordResult {
    name: String,
    samples: usize,
    duration_s: f64,
    /// Distance F travelled during the recording, mm.
    path_length_mm: f64,
    stopped: &'static str,
    log: String,
}

/// The longest recording accepted, s (10 minutes at 50 Hz is 30,000 samples).
const MAX_RECORDING_S: f64 = 600.0;

/// The shortest recording accepted, s: anything shorter holds too few samples to replay, and
/// would only be found out after the motors had been released and the hand had moved.
const MIN_RECORDING_S: f64 = 1.0;

/// The simulated therapist: pulls F, stiffly enough to overcome the free motors' friction,
/// towards a target that starts on F (so nothing jerks at the start) and wanders slowly over a
/// 160 x 80 mm patch about it.
fn simulated_therapist(centre: Point) -> Patient {
    Patient::SpringDamper(SpringDamperHand {
        centre_mm: centre,
        amplitude_mm: Point::new(80.0, 40.0),
        frequency_hz: [0.11, 0.17],
        stiffness_n_per_mm: 0.2,
        damping_n_s_per_mm: 0.004,
        max_force_n: 20.0,
    })
}

/// Runs a `learn` subcommand.
pub fn run(cmd: &LearnCommand, config: &Config, global: &Context) -> anyhow::Result<()> {
    match cmd {
        LearnCommand::Record(args) => record(args, config, global),
        LearnCommand::Replay(args) => replay(args, config, global),
    }
}

fn record(args: &RecordArgs, config: &Config, global: &Context) -> anyhow::Result<()> {
    nurse_app::preflight::check_key("recording name", &args.name, 64)?;
    if !(MIN_RECORDING_S..=MAX_RECORDING_S).contains(&args.duration) {
        return Err(Refusal::new(format!(
            "--duration {} s: a recording lasts {MIN_RECORDING_S} to {MAX_RECORDING_S} s",
            args.duration
        ))
        .into());
    }
    let store = open_store(global)?;
    // Any answer but "not found" means the name is taken, a damaged row included: saving over
    // it would fail only after the whole recording was made.
    if !matches!(
        store.recording(&args.name),
        Err(StoreError::NotFound { .. })
    ) {
        return Err(Refusal::new(format!(
            "recording '{}' exists already: choose another name",
            args.name
        ))
        .into());
    }
    if let Some(id) = &args.patient {
        store.patient(id).map_err(refuse_user_errors)?;
    }
    let home_f = config
        .geometry
        .forward_f(config.run.home)
        .map_err(|e| anyhow::anyhow!("home pose: {e}"))?;
    let plant = PlantConfig {
        geometry: config.geometry,
        patient: simulated_therapist(home_f),
        ..PlantConfig::default()
    };
    let mut motion = DeviceRun::open_with(global, config, &format!("learn-{}", args.name), plant)?;
    // Whose recording it is, by the pseudonymous id only; a failed write fails the log, which
    // the recording's next write reports.
    let _ = motion.log_metadata(
        "patient",
        std::collections::BTreeMap::from([(
            "patient".to_owned(),
            args.patient.clone().unwrap_or_default(),
        )]),
    );
    let (mut stopped, recorder) = motion.learn(args.duration)?;
    let log = motion.close(&mut stopped);
    let samples = to_samples(&recorder);
    let path_length_mm = samples
        .windows(2)
        .filter_map(|w| {
            let f = |s: &RecordingSample| {
                config
                    .geometry
                    .forward_f(JointAngles::new(s.theta1_rad, s.theta2_rad))
                    .ok()
            };
            Some(f(&w[0])?.distance(f(&w[1])?))
        })
        .sum();
    let recording = Recording {
        name: args.name.clone(),
        patient_id: args.patient.clone(),
        samples,
        created_at: String::new(),
    };
    if stopped == nurse_app::run::Stopped::Completed {
        store.save_recording(&recording)?;
    }
    let result = RecordResult {
        name: recording.name.clone(),
        samples: recording.samples.len(),
        duration_s: recording.duration_s(),
        path_length_mm,
        stopped: stopped.word(),
        log: log.display().to_string(),
    };
    emit(global.json, &result, |r| {
        format!(
            "recorded '{}': {} samples over {:.1} s, F moved {:.0} mm ({})",
            r.name, r.samples, r.duration_s, r.path_length_mm, r.stopped
        )
    })?;
    stopped.into_result()
}

/// The recording's samples, with time counted from its first.
fn to_samples(recorder: &Recorder) -> Vec<RecordingSample> {
    let t0 = recorder.samples().first().map_or(0.0, |(t, _)| *t);
    recorder
        .samples()
        .iter()
        .map(|&(t_s, q)| RecordingSample {
            t_s: t_s - t0,
            theta1_rad: q.theta1_rad,
            theta2_rad: q.theta2_rad,
        })
        .collect()
}

fn replay(args: &ReplayArgs, config: &Config, global: &Context) -> anyhow::Result<()> {
    // One store for the whole command: the recording, the session and the sync after it.
    let command_store = CommandStore::new(global);
    let store = command_store.get()?;
    let recording = store.recording(&args.name).map_err(refuse_user_errors)?;
    if let Some(id) = &args.patient {
        store.patient(id).map_err(refuse_user_errors)?;
    }
    // A stored row may have been edited: a recording longer than any `learn record` makes
    // would have the resampling and the checks below run for ever.
    if recording.duration_s() > MAX_RECORDING_S {
        return Err(Refusal::new(format!(
            "recording '{}' lasts {} s, longer than the {MAX_RECORDING_S} s a recording may last: the stored row is damaged",
            args.name,
            recording.duration_s()
        ))
        .into());
    }
    nurse_app::preflight::refuse_too_long(
        &format!("replay-{}", args.name),
        recording.duration_s(),
        args.repeat,
    )?;
    let mut recorder = Recorder::default();
    for s in &recording.samples {
        recorder.record(s.t_s, JointAngles::new(s.theta1_rad, s.theta2_rad));
    }
    let name = format!("replay-{}", args.name);
    let exercise = recorder
        .to_exercise(&config.geometry, &Smoothing::DEFAULT, args.repeat)
        .map_err(|e| Refusal::new(format!("recording '{}' cannot be replayed: {e}", args.name)))?;
    let check = WorkspaceCheck::with_margin(config.run.limits.joint_margin_rad);
    let play = exercise
        .check(&config.geometry, &check)
        .map_err(|e| match e {
            CheckError::Refused(r) => Refusal::limit(
                format!(
                    "recording '{}' leaves the workspace at t = {:.3} s: {}",
                    args.name, r.t_s, r.reason
                ),
                r.reason.limit_name(),
            ),
            other => Refusal::new(format!("recording '{}': {other}", args.name)),
        })?;
    refuse_pace(&play, &config.run.limits)?;
    let result = play_checked(
        play,
        &name,
        args.patient.as_deref(),
        config,
        global,
        &command_store,
    )?;
    emit(global.json, &result, ExerciseResult::text)?;
    // As after `exercise run`: the session goes to the clinic, a failed sync fails nothing.
    nurse_app::sync::after_session(config, &command_store);
    result.into_result()
}
