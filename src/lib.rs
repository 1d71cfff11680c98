//! The `nurse-ctl` application: its command line, commands, configuration and the way it
//! fails. `main.rs` only parses and dispatches; everything here is a library so that the
//! end-to-end tests under `tests/` and later front ends reuse the same code.
//!
//! - [`cli`]: the command line of `docs/cli.md`, whose doc comments are `--help`.
//! - [`commands`]: one module per subcommand, each with a `run()`.
//! - [`config`]: the TOML device configuration, validated with the key and the reason.
//! - [`data`]: where the database and the logs live.
//! - [`failure`]: one-line errors and the exit statuses (1 fault, 2 refused).
//! - [`input`]: files the user names, read only when regular and never beyond a bound.
//! - [`link`]: the serial port or the simulated device.
//! - [`lock`]: one device, one run: the run lock and the serial port's lock.
//! - [`output`]: JSON or human-readable results, and new output files.
//! - [`preflight`]: the refusals before anything moves.
//! - [`run`](mod@run): the run loop, generic over the transport and its clock.
//! - [`runlog`]: the MCAP log of each run.
//! - [`sim_faults`]: `--sim-fault`, faults and noise for the simulated device.
//! - [`stop`]: the emergency stop: signals and the data folder's emergency-stop file.
//! - [`ui`]: `nurse-ctl ui`, the interface in the browser and its JSON API.

pub mod cli;
pub mod commands;
pub mod config;
pub mod data;
pub mod failure;
pub mod input;
pub mod link;
pub mod lock;
pub mod output;
pub mod preflight;
pub mod run;
pub mod runlog;
pub mod sim_faults;
pub mod stop;
pub mod ui;

use crate::cli::{Cli, Command};

/// Runs a parsed command line.
///
/// # Errors
/// A [`failure::Refusal`] for input that cannot be carried out (exit status 2), any other error
/// for a fault (exit status 1).
pub fn run(cli: &Cli) -> anyhow::Result<()> {
    // An emergency stop pressed from now on stops this command's run, whatever it does first.
    stop::EstopFile::note_command_start(data::data_dir(&cli.global).join(stop::ESTOP_FILE));
    let config = config::Config::load(cli.global.config.as_deref())?;
    // The configuration file may name the serial port; `--port` wins over it.
    let global = &cli::GlobalOptions {
        port: cli.global.port.clone().or_else(|| config.port.clone()),
        ..cli.global.clone()
    };
    match &cli.command {
        Command::Kin(kin) => commands::kin::run(kin, &config, global),
        Command::Workspace(args) => commands::workspace::run(args, &config, global),
        Command::Estop => commands::estop::run(global),
        Command::Exercise(cmd) => commands::exercise::run(cmd, &config, global),
        Command::Goto(args) => commands::goto::run(args, &config, global),
        Command::Joint(args) => commands::joint::run(args, &config, global),
        Command::Learn(cmd) => commands::learn::run(cmd, &config, global),
        Command::Repeatability(args) => commands::repeatability::run(args, &config, global),
        Command::Status => commands::status::run(&config, global),
        Command::Home(args) => commands::home::run(args, &config, global),
        Command::Sim(cmd) => commands::sim::run(cmd, &config, global),
        Command::Patient(cmd) => commands::patient::run(cmd, &config, global),
        Command::Session(cmd) => commands::session::run(cmd, global),
        Command::Backup(args) => commands::backup::run(args, global),
        Command::Restore(args) => commands::restore::run(args, global),
        Command::Ui(args) => commands::ui::run(args, &config, global),
        Command::Varone(cmd) => commands::varone::run(cmd, &config, global),
        Command::Clinic(cmd) => commands::clinic::run(cmd, global),
        Command::Sync(args) => commands::sync::run(args, &config, global),
    }
}
