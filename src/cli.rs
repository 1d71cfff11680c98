//! The command line, as `docs/cli.md` fixes it. Doc comments here are the `--help`
//! text.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use nurse_app::Context;

/// Controller and simulator front end for NURSE, the two-motor arm-rehabilitation robot.
///
/// Lengths are in millimetres and angles in degrees; the origin is the motor axis, X to the
/// right, Y towards the patient. Exit status: 0 done, 1 stopped on a fault, 2 input refused
/// (nothing moved).
#[derive(Debug, Parser)]
#[command(name = "nurse-ctl", version, propagate_version = true)]
pub struct Cli {
    /// Options every command accepts.
    #[command(flatten)]
    pub global: GlobalOptions,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Options every command accepts.
#[derive(Debug, Clone, Args)]
pub struct GlobalOptions {
    /// Serial port of the RS-485 adapter; without it, the simulated device.
    #[arg(long, global = true, value_name = "PATH")]
    pub port: Option<String>,
    /// Bus speed after initialisation (the boards start at 19200).
    #[arg(long, global = true, default_value_t = 115_200, value_parser = parse_baud, allow_negative_numbers = true)]
    pub baud: u32,
    /// Where the run's log goes [default: a new file under the data folder's logs/].
    #[arg(long, global = true, value_name = "FILE.mcap")]
    pub log: Option<PathBuf>,
    /// Print the result as one JSON document on stdout (progress and errors go to stderr).
    #[arg(long, global = true)]
    pub json: bool,
    /// Device configuration file (TOML: [geometry], [gains], [limits], [device], [varone],
    /// [clinic]); what it leaves out keeps the prototype's value.
    // The section names are `--help` text, not links.
    #[allow(rustdoc::broken_intra_doc_links)]
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Folder for the patient database and the run logs [default: $XDG_DATA_HOME/nurse, or
    /// ~/.local/share/nurse].
    #[arg(long, global = true, value_name = "DIR", env = "NURSE_DATA_DIR")]
    pub data_dir: Option<PathBuf>,
    /// Something to go wrong with the simulated device (repeatable), to rehearse faults:
    /// NAME@SECONDS on the device's clock for cable, supply[:m1|m2], block, mute:m1|m2, reset:m1|m2,
    /// jump:m1|m2:COUNTS, lostreply (the next Add Path Points reply lost) (e.g. cable@3,
    /// jump@2.5:m1:3000); NAME=VALUE for noise per byte,
    /// drop=P, corrupt=P, duplicate=P, delay=MS, jitter=MS, seed=N; hand=N for a patient pulling F with
    /// up to N newtons; monitor=F for a bus monitor whose speed limit is F (0 to 1) times the
    /// configuration's.
    #[arg(long, global = true, value_name = "FAULT")]
    pub sim_fault: Vec<String>,
    /// A simulated patient who tries, on the simulated device: their hand on F follows the
    /// target the run shows them (the set-point in passive guidance, the assist law's target
    /// with --assist) late by their reaction delay, within their strength, with smooth
    /// corrections and a seeded tremor:
    /// `strength=N[,delay=S][,seed=K][,weak=DEG][,weak_share=F][,tremor=N]` (strength 0 to 50 N;
    /// delay 0 to 1 s, default 0.15; weak_share 0 to 1; tremor default 0.05 N). Unlike
    /// --sim-fault hand=N, which only disturbs.
    #[arg(long, global = true, value_name = "SPEC", value_parser = parse_sim_patient)]
    pub sim_patient: Option<nurse_sim::PatientSpec>,
}

/// A `--sim-patient` spec, refused with the setting's name, value and range.
fn parse_sim_patient(s: &str) -> Result<nurse_sim::PatientSpec, String> {
    s.parse()
        .map_err(|e: nurse_sim::PatientSpecError| e.to_string())
}

/// The name of where a clinic URL came from, `option` or its environment variable `env`, for
/// the lines that speak of it; a blank one is refused naming that source. Before, an empty
/// `NURSE_UI_CLINIC` was reported as a malformed `--clinic`, which the user had not typed.
///
/// # Errors
/// The refusal of a URL that is empty or only white space.
pub fn url_source(
    url: &str,
    option: &'static str,
    env: &'static str,
) -> Result<&'static str, nurse_app::failure::Refusal> {
    let from_env = std::env::var(env).is_ok_and(|v| v == url);
    if !url.trim().is_empty() {
        return Ok(if from_env { env } else { option });
    }
    Err(nurse_app::failure::Refusal::new(if from_env {
        format!("{env} is set but empty; put the URL in it (or give {option} URL), or unset it")
    } else {
        format!("{option} is empty; give the URL")
    }))
}

impl GlobalOptions {
    /// The context the commands below the command line are given: these options, the port
    /// the configuration names if `--port` names none.
    #[must_use]
    pub fn context(&self, config_port: Option<&str>) -> Context {
        Context {
            port: self.port.clone().or_else(|| config_port.map(str::to_owned)),
            // A command's own option (`exercise run --imu-port`) sets it.
            imu_port: None,
            baud: self.baud,
            log: self.log.clone(),
            json: self.json,
            config: self.config.clone(),
            data_dir: self.data_dir.clone(),
            sim_fault: self.sim_fault.clone(),
            sim_patient: self.sim_patient,
            sim_wall_clock: false,
        }
    }
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Kinematics of the linkage: motor angles <-> end-effector position.
    #[command(subcommand)]
    Kin(KinCommand),
    /// Reachable set and transmission index on a grid over the workspace.
    Workspace(WorkspaceArgs),
    /// The digital emergency stop: every run on this data folder stops smoothly, motors off.
    Estop,
    /// The exercise library, and playing an exercise on the device.
    #[command(subcommand)]
    Exercise(crate::commands::exercise::ExerciseCommand),
    /// Cartesian displacement mode: moves F in a straight line to (X, Y) mm.
    Goto(crate::commands::goto::GotoArgs),
    /// Joint displacement mode: moves both motors to THETA1, THETA2 degrees.
    Joint(crate::commands::joint::JointArgs),
    /// Learning mode: record a path moved by hand with the motors free, and replay it.
    #[command(subcommand)]
    Learn(crate::commands::learn::LearnCommand),
    /// ISO 9283 accuracy and repeatability at the five critical positions.
    Repeatability(crate::commands::repeatability::RepeatabilityArgs),
    /// The boards found on the bus, their status bits and positions, and whether the device
    /// is homed (moves nothing, resets nothing).
    Status,
    /// Homes the device: with the arm at the home alignment mark and the motors off, resets
    /// the boards, zeroes the counters and refines each zero to its encoder's index pulse. The
    /// only command that resets the counters; every command that moves refuses (exit 2) until
    /// the device is homed.
    Home(crate::commands::home::HomeArgs),
    /// The simulated device, for clients that want a serial port.
    #[command(subcommand)]
    Sim(crate::commands::sim::SimCommand),
    /// Patient profiles and their prescribed exercises.
    #[command(subcommand)]
    Patient(crate::commands::patient::PatientCommand),
    /// A consistent copy of the patient database in a new file, taken while a run may be
    /// writing; the run logs are named, or copied too with --with-logs.
    Backup(crate::commands::backup::BackupArgs),
    /// Replaces the patient database with a backup, whole or not at all; the replaced one is
    /// kept beside it.
    Restore(crate::commands::restore::RestoreArgs),
    /// The history of runs on the device, and a patient's progress over them.
    #[command(subcommand)]
    Session(crate::commands::session::SessionCommand),
    /// The therapist's and the patient's interface in the browser: serves it on
    /// http://127.0.0.1:8080 until Ctrl-C (`docs/ui.md`).
    Ui(crate::commands::ui::UiArgs),
    /// VARONE, the passive wrist: simulate an exercise, assess a recorded IMU stream, its
    /// kinematics (moves nothing on NURSE).
    #[command(subcommand)]
    Varone(crate::commands::varone::VaroneCommand),
    /// The clinic's PostgreSQL database: create or upgrade its schema, register and revoke
    /// devices (run by the clinic's administrator; moves nothing).
    #[command(subcommand)]
    Clinic(crate::commands::clinic::ClinicCommand),
    /// Pushes this device's new and changed patients and sessions (figures, repetitions, logs
    /// within the size limit) to the clinic's database and pulls the prescriptions the clinic
    /// set; idempotent, and resumes after a cut (docs/clinic.md). Exit 2: refused, nothing
    /// written (no or a malformed URL, a wrong password or revoked credential, a clinic
    /// schema of another version) or a record the clinic holds as another device's (the others
    /// synced); exit 1: the clinic failed mid-sync (the rest stays queued: sync again).
    Sync(crate::commands::sync::SyncArgs),
}

/// `kin ik` and `kin fk`.
#[derive(Debug, Subcommand)]
pub enum KinCommand {
    /// Inverse kinematics: the motor angles that put the end-effector F at (X, Y).
    ///
    /// Refuses (exit 2) a point the linkage cannot reach and names the limit it breaks.
    #[command(allow_negative_numbers = true)]
    Ik {
        /// X of F, mm.
        #[arg(value_parser = finite_number)]
        x_mm: f64,
        /// Y of F, mm.
        #[arg(value_parser = finite_number)]
        y_mm: f64,
    },
    /// Forward kinematics: where every joint is for motor angles THETA1, THETA2.
    #[command(allow_negative_numbers = true)]
    Fk {
        /// Angle of motor M1, degrees counter-clockwise from +X.
        #[arg(value_parser = finite_number)]
        theta1_deg: f64,
        /// Angle of motor M2, degrees counter-clockwise from +X.
        #[arg(value_parser = finite_number)]
        theta2_deg: f64,
    },
}

/// Options of `workspace`.
#[derive(Debug, Args)]
pub struct WorkspaceArgs {
    /// Grid spacing, mm.
    #[arg(long, default_value_t = 5.0, value_parser = positive_number, allow_negative_numbers = true)]
    pub step: f64,
    /// Also write every grid point (reachable or not, with the reason) to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

/// A bus speed the PIC-SERVO SC supports.
fn parse_baud(s: &str) -> Result<u32, String> {
    let rate: u32 = s
        .parse()
        .map_err(|_| format!("'{s}' is not a whole number"))?;
    if nurse_picservo::codec::BaudRate::from_bits_per_second(rate).is_some() {
        Ok(rate)
    } else {
        Err(format!(
            "{rate} baud is not a PIC-SERVO SC speed: use 9600, 19200, 57600, 115200 or 230400"
        ))
    }
}

/// A finite decimal number (NaN and infinities are refused with the value named).
pub fn finite_number(s: &str) -> Result<f64, String> {
    let value: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if value.is_finite() {
        Ok(value)
    } else {
        Err(format!("'{s}' is not a finite number"))
    }
}

/// `X,Y` in millimetres.
pub fn parse_point(s: &str) -> Result<[f64; 2], String> {
    let (x, y) = s
        .split_once(',')
        .ok_or_else(|| format!("'{s}' is not X_MM,Y_MM"))?;
    Ok([finite_number(x)?, finite_number(y)?])
}

/// A finite number above zero.
pub fn positive_number(s: &str) -> Result<f64, String> {
    let value = finite_number(s)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(format!("{value} must be greater than zero"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_well_formed() {
        Cli::command().debug_assert();
    }

    #[test]
    fn numbers_are_checked() {
        assert_eq!(finite_number("-496"), Ok(-496.0));
        assert!(finite_number("NaN").is_err());
        assert!(finite_number("inf").is_err());
        assert!(finite_number("12mm").is_err());
        assert!(positive_number("0").is_err());
    }
}
