//! `patient ...`: profiles and prescriptions.

use clap::{Args, Subcommand, ValueEnum};
use serde::Serialize;

use crate::cli::{parse_point, positive_number};
use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::failure::Refusal;
use nurse_app::output::{emit, field};
use nurse_app::patients::{self, PrescribeRequest, Profile};
use nurse_store::{Arm, Prescription};

use nurse_app::patients::{DEFAULT_ARM, DEFAULT_FOREARM_MM, DEFAULT_UPPER_ARM_MM};

/// `patient` subcommands.
#[derive(Debug, Subcommand)]
pub enum PatientCommand {
    /// Adds a patient profile.
    Add(AddArgs),
    /// Lists every patient.
    List,
    /// Shows a patient's profile, prescriptions and number of sessions.
    Show {
        /// The patient's id.
        id: String,
    },
    /// Prescribes an exercise to a patient, customised for them.
    Prescribe(PrescribeArgs),
    /// Writes everything stored about a patient into a new folder, in open formats:
    /// patient.json (profile, prescriptions, recordings, sessions with their results),
    /// sessions.csv, prescriptions.csv and the MCAP logs of their sessions.
    Export {
        /// The patient's id.
        id: String,
        /// The new folder [default: ./patient-ID].
        #[arg(long, value_name = "DIR")]
        out: Option<std::path::PathBuf>,
    },
    /// Erases a patient: profile, prescriptions, recordings, sessions and their run logs; the
    /// database is vacuumed and its write-ahead log emptied, so that no byte of them is left in
    /// either file. Other patients' history is kept. Backups taken before (and stores a
    /// restore replaced) still hold them, and are named. Refused while a run is under way.
    Delete {
        /// The patient's id.
        id: String,
        /// The same id again, to confirm: nothing can bring the patient back but a backup.
        #[arg(long, value_name = "ID")]
        confirm: String,
    },
}

/// The arm being trained.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ArmArg {
    /// Left arm (exercises are mirrored).
    Left,
    /// Right arm.
    Right,
}

/// Options of `patient add`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct AddArgs {
    /// A short id: letters, digits, '-' and '_' (at most 32).
    pub id: String,
    /// Display name (may be left out for pseudonymised studies).
    #[arg(long, default_value = "")]
    pub name: String,
    /// The arm being trained.
    #[arg(long, value_enum, default_value = DEFAULT_ARM.as_str())]
    pub arm: ArmArg,
    /// Shoulder to elbow, mm.
    #[arg(long, default_value_t = DEFAULT_UPPER_ARM_MM, value_parser = positive_number)]
    pub upper_arm_mm: f64,
    /// Elbow to the middle of the hand, mm.
    #[arg(long, default_value_t = DEFAULT_FOREARM_MM, value_parser = positive_number)]
    pub forearm_mm: f64,
    /// Free text.
    #[arg(long, default_value = "")]
    pub notes: String,
}

/// Options of `patient prescribe`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct PrescribeArgs {
    /// The patient's id.
    pub id: String,
    /// Exercise name (see `exercise list`).
    pub exercise: String,
    /// Size factor.
    #[arg(long, default_value_t = 1.0, value_parser = positive_number)]
    pub scale: f64,
    /// Centre of the exercise, X_MM,Y_MM.
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
    pub center: Option<[f64; 2]>,
    /// Duration of one repetition, s.
    #[arg(long, value_parser = positive_number)]
    pub duration: Option<f64>,
    /// Repetitions per session.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=i64::from(nurse_controller::exercise::dose::MAX_REPETITIONS)))]
    pub repeat: u32,
    /// Also sets the patient's VARONE resistance levels, pronosupination,deviation,flexion
    /// (0 coils off .. 10 full current each, e.g. 2,4,6), which their wrist sessions use.
    #[arg(long, value_name = "P,D,F", value_parser = crate::commands::varone::parse_levels)]
    pub varone_levels: Option<[u8; 3]>,
    /// Also sets the patient's assist level (-100 to 100, docs/assist.md), which their next
    /// `exercise run --patient ID` without --assist plays and the progression rule moves after
    /// each assisted session; the exercise is checked at that level (its channel included).
    #[arg(long, value_name = "LEVEL", value_parser = crate::commands::exercise::parse_assist_level, allow_negative_numbers = true)]
    pub assist: Option<nurse_controller::assist::AssistLevel>,
}

/// A prescription, with the VARONE levels it set.
#[derive(Serialize)]
struct Prescribed {
    #[serde(flatten)]
    prescription: Prescription,
    #[serde(skip_serializing_if = "Option::is_none")]
    varone_levels: Option<[u8; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    assist_level: Option<i8>,
}

/// Runs a `patient` subcommand.
pub fn run(cmd: &PatientCommand, config: &Config, global: &Context) -> anyhow::Result<()> {
    match cmd {
        PatientCommand::Add(args) => {
            let patient = patients::add(&args.into(), global)?;
            emit(global.json, &patient, |p| {
                format!("added patient {} ({} arm)", field(&p.id), p.arm.as_str())
            })
        }
        PatientCommand::List => {
            let patients = patients::list(global)?;
            emit(global.json, &patients, |list| {
                if list.is_empty() {
                    return "no patients yet: add one with `nurse-ctl patient add ID`".into();
                }
                list.iter()
                    .map(|p| {
                        format!(
                            "{:<12} {:<5} {:>6.1} + {:>6.1} mm  {}",
                            field(&p.id),
                            p.arm.as_str(),
                            p.upper_arm_mm,
                            p.forearm_mm,
                            field(&p.name)
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("\n")
            })
        }
        PatientCommand::Show { id } => {
            let details = patients::details(id, global)?;
            emit(global.json, &details, |d| {
                let mut text = format!(
                    "{} {}\n  arm: {}, upper arm {} mm, forearm {} mm\n  sessions: {}",
                    field(&d.patient.id),
                    field(&d.patient.name),
                    d.patient.arm.as_str(),
                    d.patient.upper_arm_mm,
                    d.patient.forearm_mm,
                    d.sessions
                );
                for rx in &d.prescriptions {
                    text.push_str(&format!(
                        "\n  prescribed: {} x{}, scale {}{}{}",
                        field(rx.dose.exercise().name()),
                        rx.dose.repetitions(),
                        rx.dose.scale(),
                        rx.dose.centre_mm().map_or(String::new(), |c| format!(
                            ", centre ({}, {}) mm",
                            c[0], c[1]
                        )),
                        rx.dose
                            .period_s()
                            .map_or(String::new(), |d| format!(", {d} s"))
                    ));
                }
                if let Some([p, dv, f]) = d.varone_levels {
                    text.push_str(&format!(
                        "\n  varone levels: pronosupination {p}, deviation {dv}, flexion {f}"
                    ));
                }
                if let Some(level) = d.assist_level {
                    text.push_str(&format!("\n  assist level: {level}"));
                }
                text
            })
        }
        PatientCommand::Prescribe(args) => {
            let prescription = patients::prescribe(&args.into(), config, global)?;
            let rx = Prescribed {
                prescription,
                varone_levels: args.varone_levels,
                assist_level: args
                    .assist
                    .map(nurse_controller::assist::AssistLevel::percent),
            };
            emit(global.json, &rx, |rx| {
                let mut text = format!(
                    "prescribed {} to {}",
                    field(rx.prescription.dose.exercise().name()),
                    field(&rx.prescription.patient_id)
                );
                if let Some([p, d, f]) = rx.varone_levels {
                    text.push_str(&format!(", VARONE levels {p},{d},{f}"));
                }
                if let Some(level) = rx.assist_level {
                    text.push_str(&format!(", assist level {level}"));
                }
                text
            })
        }
        PatientCommand::Export { id, out } => {
            nurse_app::preflight::check_key("patient id", id, 32)?;
            let out = out
                .clone()
                .unwrap_or_else(|| std::path::PathBuf::from(format!("patient-{id}")));
            let exported = nurse_app::data::export_patient(global, id, &out)?;
            emit(global.json, &exported, |e| {
                let mut text = format!(
                    "exported patient {id}: {} sessions, {} logs, into {}",
                    e.sessions,
                    e.logs,
                    field(e.folder.display())
                );
                if !e.logs_missing.is_empty() {
                    text.push_str(&format!(
                        "\n{} logs named by sessions are no longer there",
                        e.logs_missing.len()
                    ));
                }
                for refused in &e.logs_refused {
                    text.push_str(&format!("\nnot copied: {}", field(refused)));
                }
                text
            })
        }
        PatientCommand::Delete { id, confirm } => {
            if confirm != id {
                return Err(Refusal::new(format!(
                    "--confirm '{confirm}' is not the patient's id '{id}': repeat the id to erase \
                     the patient (nothing is removed otherwise)"
                ))
                .into());
            }
            let erased = nurse_app::data::erase_patient(global, id)?;
            emit(global.json, &erased, erased_text)
        }
    }
}

fn erased_text(e: &nurse_store::Erased) -> String {
    let mut text = format!(
        "erased patient {}: {} sessions, {} prescriptions, {} recordings, {} logs",
        field(&e.patient),
        e.sessions,
        e.prescriptions,
        e.recordings,
        e.logs_removed.len()
    );
    for log in &e.logs_elsewhere {
        text.push_str(&format!(
            "
a log of theirs outside the data folder is left for you to remove: {}",
            field(log.display())
        ));
    }
    if !e.wal_emptied {
        text.push_str(
            "
another nurse-ctl is reading the database: its write-ahead log is emptied when \
             that one ends",
        );
    }
    if !e.backups_holding_them.is_empty() {
        text.push_str(&format!(
            "
{} earlier backups still hold them, the newest {}",
            e.backups_holding_them.len(),
            e.backups_holding_them
                .last()
                .map_or(String::new(), |b| field(b.file.display()))
        ));
    }
    if !e.replaced_stores.is_empty() {
        text.push_str(&format!(
            "\n{} stores replaced by a restore are kept in the data folder and may still hold \
             them: {}",
            e.replaced_stores.len(),
            e.replaced_stores
                .iter()
                .map(|p| field(p.display()))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    text
}

impl From<ArmArg> for Arm {
    fn from(arm: ArmArg) -> Self {
        match arm {
            ArmArg::Left => Arm::Left,
            ArmArg::Right => Arm::Right,
        }
    }
}

impl From<&AddArgs> for Profile {
    fn from(args: &AddArgs) -> Self {
        Profile {
            id: args.id.clone(),
            name: args.name.clone(),
            arm: args.arm.into(),
            upper_arm_mm: args.upper_arm_mm,
            forearm_mm: args.forearm_mm,
            notes: args.notes.clone(),
        }
    }
}

impl From<&PrescribeArgs> for PrescribeRequest {
    fn from(args: &PrescribeArgs) -> Self {
        PrescribeRequest {
            id: args.id.clone(),
            exercise: args.exercise.clone(),
            scale: args.scale,
            center: args.center,
            duration: args.duration,
            repeat: i64::from(args.repeat),
            varone_levels: args.varone_levels,
            assist: args.assist,
        }
    }
}
