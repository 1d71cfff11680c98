//! `nurse-ctl`: the program at the NURSE device. See `nurse-ctl --help` and the README.

use std::process::ExitCode;

use clap::{CommandFactory as _, FromArgMatches as _};
use nurse::cli::Cli;
use nurse_app::context::env_is_blank;
use nurse_app::data::{DATA_DIR_ENV, empty_data_dir_env};
use nurse_app::failure;

fn main() -> ExitCode {
    // First of all: from here on Ctrl-C, SIGTERM and SIGHUP press the emergency stop.
    if let Err(e) = nurse_app::stop::install() {
        eprintln!("error: cannot catch the stop signals: {e}");
        return ExitCode::from(1);
    }
    let cli = match parse() {
        Ok(cli) => cli,
        Err(err) => return nurse::usage::report_usage_error(&err),
    };
    // An empty (or blank) NURSE_DATA_DIR is not read as a `--data-dir` value (clap would call
    // it a missing one); it is refused here unless `--data-dir` was given.
    if let Some(refusal) = empty_data_dir_env(&cli.global.context(None)) {
        return failure::report(&refusal.into(), cli.global.json);
    }
    match nurse::run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => failure::report(&err, cli.global.json),
    }
}

/// The command line, with `NURSE_DATA_DIR` left unread when it is set but empty or blank.
fn parse() -> Result<Cli, clap::Error> {
    let mut command = Cli::command();
    if env_is_blank(DATA_DIR_ENV) {
        command = command.mut_arg("data_dir", |arg| arg.env(None));
    }
    let mut matches = command.try_get_matches()?;
    Cli::from_arg_matches_mut(&mut matches).map_err(|e| e.format(&mut Cli::command()))
}
