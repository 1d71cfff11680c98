//! `nurse-ctl`: the program at the NURSE device. See `nurse-ctl --help` and the README.

use std::process::ExitCode;

use clap::Parser as _;
use nurse::cli::Cli;
use nurse::failure;

fn main() -> ExitCode {
    // First of all: from here on Ctrl-C, SIGTERM and SIGHUP press the emergency stop.
    if let Err(e) = nurse::stop::install() {
        eprintln!("error: cannot catch the stop signals: {e}");
        return ExitCode::from(1);
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => return failure::report_usage_error(&err),
    };
    match nurse::run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => failure::report(&err, cli.global.json),
    }
}
