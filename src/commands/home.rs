//! `home`: the operator has put the arm at the home alignment mark (the five-bar square) with
//! the motors off; after a confirmation, the boards are reset, the counters zeroed at the mark
//! and each zero refined to its encoder's index pulse (`docs/device.md`, "Home"). The only
//! command that resets a counter or sends Hard Reset.

use std::io::{BufRead as _, IsTerminal as _, Write as _};

use clap::Args;

use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::data::{data_dir, prepare_folder};
use nurse_app::failure::{Fault, Refusal};
use nurse_app::lock::RunLock;
use nurse_app::output::emit;
use nurse_app::run::homing::procedure::{self, HomeError, HomeReport};
use nurse_app::run::homing::{Commissioning, RecordPlace};
use nurse_app::stop::{ESTOP_FILE, EmergencyStop, EstopFile};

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
    let plan = plan(args.commission, global)?;
    if !args.yes {
        confirm()?;
    }
    let report = home(plan, config, global)?;
    emit(global.json, &report, text)
}

/// What a homing will do, checked before the operator is asked.
#[derive(Debug)]
pub struct HomingPlan {
    place: RecordPlace,
    /// The commissioned index angles; `None` when commissioning.
    commissioning: Option<Commissioning>,
}

/// Checks that the device on `global`'s port can be homed (commissioned, with `commission`).
///
/// # Errors
/// A [`Refusal`]: no port (the in-process simulated device is born homed), a data folder that
/// cannot be used, no commissioning.
pub fn plan(commission: bool, global: &Context) -> anyhow::Result<HomingPlan> {
    let Some(port) = global.port.as_deref() else {
        return Err(Refusal::new(
            "the in-process simulated device is born homed at every run: there is nothing to \
             home; give --port for a robot (or a `nurse-ctl sim serve` link)",
        )
        .into());
    };
    let folder = data_dir(global);
    prepare_folder(&folder)?;
    let place = RecordPlace::new(&folder, port);
    let commissioning = place
        .load_commissioning()
        .map_err(|e| Refusal::new(format!("{e}; move it aside and commission again")))?;
    if !commission && commissioning.is_none() {
        return Err(Refusal::new(format!(
            "no index angles are commissioned for the device on {port}: run `nurse-ctl home \
             --commission` once, with the arm set exactly at the mark (docs/device.md)"
        ))
        .into());
    }
    Ok(HomingPlan {
        place,
        commissioning: if commission { None } else { commissioning },
    })
}

/// Homes the device as `plan` says, the operator's word that the arm stands at the mark
/// given: `home` after its confirmation, and the interface's homing.
///
/// # Errors
/// A [`Refusal`] before anything moved (a run under way, the emergency stop or the port
/// unusable); a [`Fault`] when homing stopped (the motors are then off and the device not
/// homed).
pub fn home(plan: HomingPlan, config: &Config, global: &Context) -> anyhow::Result<HomeReport> {
    let HomingPlan {
        place,
        commissioning,
    } = plan;
    let folder = data_dir(global);
    let lock = RunLock::acquire(&folder)?;
    let stop = EmergencyStop::new();
    let mut estop_file = EstopFile::since_command_start(folder.join(ESTOP_FILE));
    estop_file.prepare(&stop)?;
    let _watch = estop_file.watch(stop.clone());
    let plant = nurse_sim::PlantConfig {
        geometry: config.geometry,
        ..nurse_sim::PlantConfig::default()
    };
    let link = nurse_app::link::open_link(global, config, plant)?;
    let homed = procedure::home(
        link,
        global.baud,
        &config.run,
        &place,
        commissioning,
        &|| stop.pressed(),
    );
    drop(lock);
    homed.map_err(|e| match e {
        HomeError::Record(e) => anyhow::Error::from(Fault(format!(
            "{e}; the device is not homed: free the data folder's disk and home again"
        ))),
        other => Fault(format!(
            "homing: {other}; the motors are off and the device is not homed"
        ))
        .into(),
    })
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
