//! `exercise list` and `exercise run`: the library, and playing one exercise on the device.

use clap::{Args, Subcommand};
use nurse_controller::exercise::ExerciseKind;
use serde::Serialize;

use crate::cli::{GlobalOptions, parse_point, positive_number};
use crate::config::Config;
use crate::output::emit;
use crate::run::exercise::{ExerciseRequest, ExerciseResult, run_exercise};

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
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(crate::preflight::MAX_REPETITIONS)))]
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
}

#[derive(Serialize)]
struct LibraryEntry {
    name: &'static str,
    description: &'static str,
    duration_s: f64,
}

/// Runs an `exercise` subcommand.
pub fn run(cmd: &ExerciseCommand, config: &Config, global: &GlobalOptions) -> anyhow::Result<()> {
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
            let result = run_exercise(&args.request(), config, global)?;
            let reported = report(&result, global);
            // The session is stored whatever its end: it goes to the clinic, and a failed
            // sync changes neither the result nor the exit status.
            if result.session.is_some() {
                super::sync::after_session(config, global);
            }
            reported
        }
    }
}

/// Prints an exercise's result and turns a stop into exit status 1.
///
/// # Errors
/// The [`Fault`](crate::failure::Fault) of a run that did not complete.
pub fn report(result: &ExerciseResult, global: &GlobalOptions) -> anyhow::Result<()> {
    emit(global.json, result, ExerciseResult::text)?;
    result.into_result()
}

impl RunArgs {
    /// The request these options make.
    #[must_use]
    pub fn request(&self) -> ExerciseRequest {
        ExerciseRequest {
            name: self.name.clone(),
            repeat: self.repeat,
            scale: self.scale,
            center_mm: self.center,
            duration_s: self.duration,
            patient: self.patient.clone(),
        }
    }
}
