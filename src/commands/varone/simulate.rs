//! `varone simulate`: a simulated patient follows the prescribed motion on VARONE at a
//! resistance level; the IMU stream goes to an MCAP log (and a CSV if asked).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

use clap::Args;
use nurse_controller::varone::{LevelScale, PatientResistance, PrescribedMotion, WristJoint};
use nurse_sim::varone::{ImuNoise, WristRunConfig, simulate_wrist};
use serde::Serialize;

use super::{MotionArg, parse_levels, refused};
use crate::cli::{finite_number, positive_number};
use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::data::{open_store, refuse_user_errors};
use nurse_app::failure::Refusal;
use nurse_app::output::emit;
use nurse_app::runlog::messages::VaroneJoints;
use nurse_app::runlog::{RunLog, Topic};
use nurse_app::varone_stream as stream;
use nurse_store::{SessionEnd, SessionStart, VaroneFigures};

/// Arguments of `varone simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The joint that follows p = 30 cos(2 t) deg about its neutral; the others rest at neutral.
    #[arg(long, value_enum, default_value_t = MotionArg::Flexion)]
    pub motion: MotionArg,
    /// Resistance level on every joint, 0 (coils off) to 10 (full current) [default: the
    /// patient's stored levels with --patient, else the configuration's `[varone]` levels, 0].
    #[arg(long, value_parser = clap::value_parser!(u8).range(0..=10))]
    pub level: Option<u8>,
    /// Levels per joint instead: pronosupination, deviation, flexion (e.g. 2,5,8).
    #[arg(long, value_name = "P,D,F", value_parser = parse_levels, conflicts_with = "level")]
    pub levels: Option<[u8; 3]>,
    /// The patient (their id) whose session this is: at their stored levels (`patient
    /// prescribe ID EXERCISE --varone-levels P,D,F`) unless --level or --levels says otherwise,
    /// and recorded in their session history with VARONE's figures.
    #[arg(long, value_name = "ID")]
    pub patient: Option<String>,
    /// How long, s.
    #[arg(long, default_value_t = 10.0, value_parser = positive_number)]
    pub duration: f64,
    /// IMU sample rate, Hz (a divisor of the 1 kHz physics step: 1000, 500, 250, 200, 100, ...).
    #[arg(long, default_value_t = 100.0, value_parser = positive_number)]
    pub rate_hz: f64,
    /// Orientation noise of the IMU, deg (standard deviation per axis).
    #[arg(long, default_value_t = 0.0, value_parser = finite_number)]
    pub noise_deg: f64,
    /// Gyro noise of the IMU, deg/s (standard deviation per axis).
    #[arg(long, default_value_t = 0.0, value_parser = finite_number)]
    pub gyro_noise_deg_s: f64,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also write the IMU stream to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

#[derive(Serialize)]
struct JointSummary {
    joint: &'static str,
    level: u8,
    min_deg: f64,
    max_deg: f64,
    peak_resistance_nmm: f64,
    peak_hand_torque_nmm: f64,
}

#[derive(Serialize)]
struct SimulateResult {
    /// The session recorded in the patient's history, with --patient.
    #[serde(skip_serializing_if = "Option::is_none")]
    session: Option<i64>,
    motion: &'static str,
    /// The exercised joint's level.
    level: u8,
    duration_s: f64,
    rate_hz: f64,
    samples: usize,
    /// The exercised joint's true angle against the prescription.
    rms_error_deg: f64,
    joints: Vec<JointSummary>,
    hand_work_j: f64,
    dissipated_j: f64,
    log: String,
    csv: Option<String>,
}

/// Runs `varone simulate`.
pub fn run(args: &SimulateArgs, config: &Config, global: &Context) -> anyhow::Result<()> {
    let joint = args.motion.joint();
    // The patient's store is opened (and the patient looked up) before anything is written.
    let store = match &args.patient {
        Some(id) => {
            let store = open_store(global)?;
            store.patient(id).map_err(refuse_user_errors)?;
            Some(store)
        }
        None => None,
    };
    let stored = match (&store, &args.patient) {
        (Some(store), Some(id)) => store.varone_levels(id).map_err(refuse_user_errors)?,
        _ => None,
    };
    let levels = args
        .levels
        .or(args.level.map(|l| [l; 3]))
        .or(stored.map(|r| r.levels))
        .unwrap_or(config.varone.levels.levels);
    let patient = PatientResistance {
        scale: LevelScale::DEFAULT,
        levels,
    };
    let commands = patient.commands().map_err(|e| refused("--level", e))?;
    let mut config =
        WristRunConfig::prototype(PrescribedMotion::paper(joint), commands, args.duration);
    config.imu_rate_hz = args.rate_hz;
    config.noise = ImuNoise {
        orientation_deg: args.noise_deg,
        rate_deg_s: args.gyro_noise_deg_s,
        seed: args.seed,
    };
    config
        .steps_per_sample()
        .map_err(|e| Refusal::new(e.to_string()))?;
    let run = simulate_wrist(&config).map_err(|e| Refusal::new(e.to_string()))?;

    // The outputs are made before the work: a refused one leaves nothing behind.
    let csv = args
        .csv
        .as_ref()
        .map(|path| nurse_app::output::create_new_file(path, "--csv").map(|f| (f, path)))
        .transpose()?;
    let place = match &global.log {
        Some(path) => nurse_app::runlog::LogPlace::Given(path.clone()),
        None => nurse_app::runlog::LogPlace::InFolder {
            folder: nurse_app::data::data_dir(global).join("logs"),
            run_name: format!("varone-{}", joint.name()),
        },
    };
    let motion = &config.wrist.motion;
    let metadata = BTreeMap::from([
        ("varone.motion".to_owned(), joint.name().to_owned()),
        ("varone.level".to_owned(), patient.level(joint).to_string()),
        (
            "varone.levels".to_owned(),
            patient.levels.map(|l| l.to_string()).join(","),
        ),
        (
            "varone.amplitude_deg".to_owned(),
            motion.amplitude_deg.to_string(),
        ),
        (
            "varone.rate_rad_s".to_owned(),
            motion.rate_rad_s.to_string(),
        ),
        ("varone.duration_s".to_owned(), args.duration.to_string()),
        ("varone.imu_rate_hz".to_owned(), args.rate_hz.to_string()),
        ("varone.noise_deg".to_owned(), args.noise_deg.to_string()),
        (
            "varone.gyro_noise_deg_s".to_owned(),
            args.gyro_noise_deg_s.to_string(),
        ),
        ("varone.seed".to_owned(), args.seed.to_string()),
        (
            "source".to_owned(),
            "nurse-sim varone (simulated)".to_owned(),
        ),
    ]);
    let mut log = RunLog::create_with_topics(&place, &metadata, &Topic::VARONE)?;
    for r in &run.records {
        let t = Duration::from_secs_f64(r.imu.t_s);
        log.write(Topic::VaroneImu, t, &stream::to_message(&r.imu))?;
        log.write(Topic::VaroneJoints, t, &VaroneJoints::of(r, r.imu.t_s))?;
    }
    let log = log.finish()?;
    if let Some((file, path)) = csv {
        stream::write_csv(file, path, &run.imu())?;
    }

    let peak_brake = run.peak_resistance_nmm();
    let peak_hand = run.peak_hand_nmm();
    let joints = WristJoint::ALL
        .into_iter()
        .map(|j| {
            let i = j.index();
            let angles = run.records.iter().map(|r| r.anatomical().to_degrees()[i]);
            let (min_deg, max_deg) = angles
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
                    (lo.min(a), hi.max(a))
                });
            JointSummary {
                joint: j.name(),
                level: patient.level(j),
                min_deg,
                max_deg,
                peak_resistance_nmm: peak_brake[i],
                peak_hand_torque_nmm: peak_hand[i],
            }
        })
        .collect();
    let mut result = SimulateResult {
        session: None,
        motion: joint.name(),
        level: patient.level(joint),
        duration_s: args.duration,
        rate_hz: args.rate_hz,
        samples: run.records.len(),
        rms_error_deg: run.rms_error_deg(),
        joints,
        hand_work_j: run.hand_work_j,
        dissipated_j: run.dissipated_j,
        log: log.display().to_string(),
        csv: args.csv.as_ref().map(|p| p.display().to_string()),
    };
    if let (Some(store), Some(id)) = (&store, &args.patient) {
        // A patient erased while the simulation ran: refused, and its log removed (it would
        // be a log of nobody's, which no `patient delete` finds again).
        let session = store
            .begin_session(&SessionStart {
                patient_id: Some(id.clone()),
                exercise: format!("varone-{}", joint.name()),
                log_path: Some(result.log.clone()),
            })
            .map_err(|e| {
                if matches!(e, nurse_store::StoreError::NotFound { .. }) {
                    let _ = std::fs::remove_file(&log);
                }
                nurse_app::data::refuse_user_errors(e)
            })?;
        result.session = Some(session);
        store.record_varone(
            session,
            &VaroneFigures {
                motion: joint.name().to_owned(),
                levels: patient.levels,
                rms_error_deg: Some(result.rms_error_deg),
                // The simulated wrist's range per joint, in WristJoint::ALL's order (the
                // stored order); its SPARC is the run's assessment's, which this command
                // does not take.
                range_of_motion_deg: Some(core::array::from_fn(|i| {
                    result.joints[i].max_deg - result.joints[i].min_deg
                })),
                sparc: None,
            },
        )?;
        store.end_session(
            session,
            &SessionEnd {
                stopped: "completed",
                reason: None,
                rms_error_mm: None,
                max_error_mm: None,
                summary_json: serde_json::to_string(&result).ok(),
                repetitions: Vec::new(),
            },
        )?;
    }
    emit(global.json, &result, |r| {
        let mut text = format!(
            "{} at level {}: {} samples over {} s, RMS {:.2} deg from the prescription\n  log: {}",
            r.motion, r.level, r.samples, r.duration_s, r.rms_error_deg, r.log
        );
        for j in &r.joints {
            text.push_str(&format!(
                "\n  {:<15} {:7.2} .. {:7.2} deg, brake peak {:6.1} N mm, hand peak {:6.1} N mm",
                j.joint, j.min_deg, j.max_deg, j.peak_resistance_nmm, j.peak_hand_torque_nmm
            ));
        }
        if let Some(csv) = &r.csv {
            text.push_str(&format!("\n  csv: {csv}"));
        }
        if let Some(session) = r.session {
            text.push_str(&format!("\n  session {session}"));
        }
        text
    })
}
