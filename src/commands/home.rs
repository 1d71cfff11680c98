//! `home`: the operator has put the arm at the home alignment mark (the five-bar square) with
//! the motors off; after a confirmation, the boards are reset, the counters zeroed at the mark
//! and each zero refined to its encoder's index pulse (`docs/device.md`, "Home"). The only
//! command that resets a counter or sends Hard Reset.

use std::io::{BufRead as _, IsTerminal as _, Write as _};

use clap::Args;

use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::failure::Refusal;
use nurse_app::output::emit;
use nurse_app::run::homing::plan::HomingPlan;
use nurse_app::run::homing::procedure::HomeReport;

/// Options of `home`.
#[derive(Debug, Args)]
pub struct HomeArgs {
    /// Do not ask: the arm stands at the home alignment mark with the motors off (for
    /// scripts; without it `home` asks on the terminal, and is refused without one).
    #[arg(long)]
    pub yes: bool,
    /// Commissioning, once per device: measure where each encoder's index pulse lies from the
    /// mark and record it in the data folder (the arm set at the mark with care, a jig if
    /// there is one). Every later `home` refines its zero to these.
    #[arg(long)]
    pub commission: bool,
}

/// The question asked on the terminal.
const QUESTION: &str = "Put the arm at the home alignment mark (the five-bar square: M1 at the \
    left mark, M2 at the right) with the motors off and nothing in its way. The motors will \
    then turn slowly, less than 6 degrees each. Type yes to home: ";

/// Runs `home`.
pub fn run(args: &HomeArgs, config: &Config, global: &Context) -> anyhow::Result<()> {
    let plan = HomingPlan::check(args.commission, global)?;
    if !args.yes {
        confirm()?;
    }
    let report = plan.home(config, global)?;
    emit(global.json, &report, text)
}

/// Asks on the terminal whether the arm is at the mark.
///
/// # Errors
/// A [`Refusal`] without a terminal, or for any answer but yes.
fn confirm() -> Result<(), Refusal> {
    let stdin = std::io::stdin();
    if !stdin.is_terminal() {
        return Err(Refusal::new(
            "home needs the operator's word that the arm stands at the home alignment mark \
             with the motors off: run it on a terminal, or add --yes in a script",
        ));
    }
    eprint!("{QUESTION}");
    let _ = std::io::stderr().flush();
    let mut answer = String::new();
    let _ = stdin.lock().read_line(&mut answer);
    if matches!(answer.trim().to_ascii_lowercase().as_str(), "yes" | "y") {
        Ok(())
    } else {
        Err(Refusal::new(format!(
            "not homed: the answer was {:?}, not yes; nothing moved",
            answer.trim()
        )))
    }
}

fn text(r: &HomeReport) -> String {
    let what = if r.commissioned {
        "commissioned and homed"
    } else {
        "homed"
    };
    let mut line = format!("{what} the device on {}:", r.port);
    for a in &r.axes {
        line.push_str(&format!(
            " M{} index at {} counts from the mark (commissioned {}), zero corrected by {} \
             counts ({:.3} deg);",
            a.motor,
            a.index_found_counts,
            a.index_commissioned_counts,
            a.correction_counts,
            a.correction_deg
        ));
    }
    line.push_str(&format!(
        " the arm rests at home (counts {}, {})",
        r.counts_at_home[0], r.counts_at_home[1]
    ));
    line
}
