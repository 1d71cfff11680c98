//! The `nurse-ctl` command line: clap's parsing and one thin module per command (parse, call
//! `nurse_app`, print). `main.rs` only parses and dispatches; the commands are a library so that
//! the end-to-end tests under `tests/` reuse the same code.
//!
//! - [`cli`]: the command line of `docs/cli.md`, whose doc comments are `--help`.
//! - [`commands`]: one module per subcommand, each with a `run()`.
//! - [`usage`]: a bad command line as one line, exit status 2.
//!
//! The application below it (run loop, configuration, store, clinic) is `nurse_app` and the
//! crates under it, and `nurse-ctl ui` serves `nurse_ui`; none of them knows clap.

pub mod cli;
pub mod commands;
pub mod usage;

use nurse_app::{config, data, stop};

use crate::cli::{Cli, Command};

/// Runs a parsed command line.
///
/// # Errors
/// A [`nurse_app::failure::Refusal`] for input that cannot be carried out (exit status 2), any
/// other error for a fault (exit status 1).
pub fn run(cli: &Cli) -> anyhow::Result<()> {
    // An emergency stop pressed from now on stops this command's run, whatever it does first.
    stop::EstopFile::note_command_start(
        data::data_dir(&cli.global.context(None)).join(stop::ESTOP_FILE),
    );
    let config = config::Config::load(cli.global.config.as_deref())?;
    // The configuration file may name the serial port; `--port` wins over it.
    let global = &cli.global.context(config.port.as_deref());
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
        Command::Clinic(cmd) => commands::clinic::run(cmd, &config, global),
        Command::Sync(args) => commands::sync::run(args, &config, global),
    }
}
