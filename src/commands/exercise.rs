//! `exercise list` and `exercise run`: the library, and playing one exercise on the device.

use clap::{Args, Subcommand};
use nurse_controller::assist::AssistLevel;
use nurse_controller::exercise::ExerciseKind;
use nurse_controller::exercise::dose::DoseChanges;
use serde::Serialize;

use crate::cli::{parse_point, positive_number};
use crate::commands::varone::MotionArg;
use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::data::CommandStore;
use nurse_app::output::emit;
use nurse_app::run::exercise::{ExerciseRequest, ExerciseResult, run_exercise_riding};
use nurse_app::run::fivedof::VaroneRide;
use nurse_app::run::ride_request::RideRequest;

/// `exercise` subcommands.
#[derive(Debug, Subcommand)]
pub enum ExerciseCommand {
    /// Lists the exercise library.
    List,
    /// Plays an exercise on the device: moves F to its start, plays it, reports the figures.
    Run(RunArgs),
}

/// Options of `exercise run`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    /// Exercise name (see `exercise list`).
    pub name: String,
    /// Repetitions [default: the patient's prescription, else 1].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(nurse_controller::exercise::dose::MAX_REPETITIONS)))]
    pub repeat: Option<u32>,
    /// Size factor [default: the prescription's, else 1].
    #[arg(long, value_parser = positive_number)]
    pub scale: Option<f64>,
    /// Centre of the exercise, X_MM,Y_MM [default: the prescription's, else (0, 424)].
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
    pub center: Option<[f64; 2]>,
    /// Duration of one repetition, s [default: the prescription's, else the exercise's].
    #[arg(long, value_parser = positive_number)]
    pub duration: Option<f64>,
    /// The patient: their arm side and lengths shape the exercise, their prescription gives
    /// the defaults, and the session is stored in their history.
    #[arg(long)]
    pub patient: Option<String>,
    /// The 5-DoF session: VARONE rides on F at these resistance levels (pronosupination,
    /// deviation, flexion, 0..10 each, e.g. 2,5,8) while the patient's wrist works it. Without
    /// this or --varone-motion, NURSE runs alone, whatever the patient's stored levels.
    #[arg(long, value_name = "P,D,F", value_parser = crate::commands::varone::parse_level_triple)]
    pub varone_levels: Option<[u8; 3]>,
    /// The 5-DoF session's wrist motion (p = 30 cos(2 t) deg on that joint) [default:
    /// flexion]; alone, at the patient's stored levels (`patient prescribe --varone-levels`),
    /// else the configuration's `[varone]` levels.
    #[arg(long, value_enum, value_name = "JOINT")]
    pub varone_motion: Option<MotionArg>,
    /// The 5-DoF session with the real handgrip: its IMU stream is read on this serial port
    /// (its wireless module, e.g. /dev/rfcomm0, or `sim handgrip`'s link) in place of the
    /// simulated wrist, logged beside NURSE's channels, and assessed against the prescribed
    /// motion (--varone-motion, --varone-levels or the patient's stored levels). A handgrip
    /// that falls silent is reported; NURSE goes on unless `[varone] required = true`.
    #[arg(long, value_name = "PATH")]
    pub imu_port: Option<String>,
    /// How much the robot does, -100 to 100 (docs/assist.md): 100 passive guidance, the robot
    /// carries the arm along the path at the prescribed pace; 1 to 99 the patient leads and
    /// the robot helps along the path, with up to LEVEL % of `[limits] assist_force_n`, when
    /// they fall behind; 0 active, no help, only the channel's walls; negative resistive, the
    /// robot opposes the motion with up to -LEVEL % of it [default: the patient's stored level,
    /// where the progression rule left it after their last assisted session, else 100].
    #[arg(long, value_name = "LEVEL", value_parser = parse_assist_level, allow_negative_numbers = true)]
    pub assist: Option<AssistLevel>,
}

/// An assist level, with the engine's own refusal (the range, what each end means).
pub(crate) fn parse_assist_level(s: &str) -> Result<AssistLevel, String> {
    s.parse::<AssistLevel>().map_err(|e| e.to_string())
}

#[derive(Serialize)]
struct LibraryEntry {
    name: &'static str,
    description: &'static str,
    duration_s: f64,
}

/// Runs an `exercise` subcommand.
pub fn run(cmd: &ExerciseCommand, config: &Config, global: &Context) -> anyhow::Result<()> {
    match cmd {
        ExerciseCommand::List => {
            let entries: Vec<LibraryEntry> = ExerciseKind::ALL
                .iter()
                .map(|k| LibraryEntry {
                    name: k.name(),
                    description: k.description(),
                    duration_s: k.default_period_s(),
                })
                .collect();
            emit(global.json, &entries, |list| {
                list.iter()
                    .map(|e| format!("{:<13} {:>4} s  {}", e.name, e.duration_s, e.description))
                    .collect::<Vec<_>>()
                    .join("\n")
            })
        }
        ExerciseCommand::Run(args) => {
            // One store for the whole command: the patient's levels, the prescription, the
            // session and the sync after it.
            let store = CommandStore::new(global);
            let ride = args.ride(config, &store)?;
            let global = &Context {
                imu_port: args.imu_port.clone(),
                ..global.clone()
            };
            let result = run_exercise_riding(&args.request(), ride, config, global, &store)?;
            let reported = report(&result, global);
            // The session is stored whatever its end: it goes to the clinic, and a failed
            // sync changes neither the result nor the exit status.
            if result.session.is_some() {
                nurse_app::sync::after_session(config, &store);
            }
            reported
        }
    }
}

/// Prints an exercise's result and turns a stop into exit status 1.
///
/// # Errors
/// The [`Fault`](nurse_app::failure::Fault) of a run that did not complete.
pub fn report(result: &ExerciseResult, global: &Context) -> anyhow::Result<()> {
    emit(global.json, result, ExerciseResult::text)?;
    result.into_result()
}

impl RunArgs {
    /// VARONE on F, if asked (a --varone option or --imu-port): the levels given, else the
    /// patient's stored ones, else the configuration's (`RideRequest::ride`, as the
    /// interface's runs).
    ///
    /// # Errors
    /// A level above the scale, an unknown patient, or a store that cannot be read.
    pub fn ride(
        &self,
        config: &Config,
        store: &CommandStore<'_>,
    ) -> anyhow::Result<Option<VaroneRide>> {
        if self.varone_levels.is_none() && self.varone_motion.is_none() && self.imu_port.is_none() {
            return Ok(None);
        }
        let asked = RideRequest {
            levels: self.varone_levels,
            motion: self.varone_motion.map(MotionArg::joint),
        };
        asked.ride(self.patient.as_deref(), config, store).map(Some)
    }

    /// The request these options make.
    #[must_use]
    pub fn request(&self) -> ExerciseRequest {
        ExerciseRequest {
            name: self.name.clone(),
            changes: DoseChanges {
                scale: self.scale,
                centre_mm: self.center,
                period_s: self.duration,
                repetitions: self.repeat.map(i64::from),
            },
            patient: self.patient.clone(),
            assist: self.assist,
        }
    }
}
