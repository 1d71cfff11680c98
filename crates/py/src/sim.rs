//! Runs on the simulated device, through the same library functions `nurse-ctl` calls: the
//! boards are emulated PIC-SERVO SC chips driving the rapier2d model, reached over the wire
//! protocol, and each run writes its MCAP log and session row under `data_dir`. The GIL is
//! released while the device runs.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use clap::Parser as _;
use nurse::cli::{Cli, Command};
use nurse::commands::exercise::ExerciseCommand;
use nurse::commands::repeatability::CRITICAL_POSITIONS;
use nurse::config::Config;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::to_numpy;
use crate::errors;

/// Parses `nurse-ctl --json --data-dir DATA_DIR [--config FILE] ARGS...` exactly as the
/// binary does (the same defaults and the same checks of each value), on the simulated device.
fn command_line(
    py: Python<'_>,
    data_dir: &Path,
    config: Option<&Path>,
    args: &[String],
) -> PyResult<Cli> {
    let mut line: Vec<OsString> = vec!["nurse-ctl".into(), "--json".into()];
    line.push(format!("--data-dir={}", data_dir.display()).into());
    if let Some(c) = config {
        line.push(format!("--config={}", c.display()).into());
    }
    line.extend(args.iter().map(OsString::from));
    Cli::try_parse_from(line).map_err(|e| {
        let text = e.render().to_string();
        let first = text
            .lines()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("invalid arguments");
        let refusal = anyhow::Error::new(nurse::failure::Refusal::new(
            first.trim_start_matches("error: ").trim().to_owned(),
        ));
        errors::simulation(py, &refusal)
    })
}

/// `--name=value`, with numbers written so that they read back exactly.
fn opt(name: &str, value: impl std::fmt::Display) -> String {
    format!("--{name}={value}")
}

/// A result as Python objects: structs and maps become dicts, sequences lists, fixed-size
/// arrays (`joints`, the two motors) tuples, `None` None.
fn to_python<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    Ok(pythonize::pythonize(py, value)?)
}

/// Plays library exercise `name` on the simulated device like `nurse-ctl --data-dir DATA_DIR
/// exercise run NAME [--repeat N] [--scale S] [--center X,Y] [--duration D] [--patient ID]`
/// and returns its result as a dict, the document of `--json` (with `log`, the MCAP file
/// written). A run that stops on a fault still returns, with `stopped` and `reason` saying
/// why; input it refuses raises `SimulationError`.
#[pyfunction]
#[pyo3(signature = (name, *, data_dir, repetitions=None, scale=None, centre_mm=None, period_s=None, patient=None, config=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_exercise<'py>(
    py: Python<'py>,
    name: String,
    data_dir: PathBuf,
    repetitions: Option<u32>,
    scale: Option<f64>,
    centre_mm: Option<(f64, f64)>,
    period_s: Option<f64>,
    patient: Option<String>,
    config: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut args = vec!["exercise".to_owned(), "run".to_owned(), name];
    args.extend(repetitions.map(|n| opt("repeat", n)));
    args.extend(scale.map(|s| opt("scale", s)));
    args.extend(centre_mm.map(|(x, y)| opt("center", format!("{x},{y}"))));
    args.extend(period_s.map(|d| opt("duration", d)));
    args.extend(patient.map(|p| opt("patient", p)));
    let cli = command_line(py, &data_dir, config.as_deref(), &args)?;
    let Command::Exercise(ExerciseCommand::Run(run)) = &cli.command else {
        unreachable!("parsed an exercise run");
    };
    let result = py.detach(|| {
        let config = Config::load(cli.global.config.as_deref())?;
        nurse::run::exercise::run_exercise(&run.request(), &config, &cli.global)
    });
    let result = result.map_err(|e| errors::simulation(py, &e))?;
    to_python(py, &result)
}

/// The ISO 9283 pose test at the five critical positions on the simulated device, like
/// `nurse-ctl --data-dir DATA_DIR repeatability --cycles N --speed S --load-kg M
/// --backlash-deg B`. Returns a dict: `result` (the `--json` document, with `log`), `names` (A..E),
/// `targets_mm` (5, 2) and `attained_mm` (5, cycles, 2), NaN for visits a stopped run missed.
#[pyfunction]
#[pyo3(signature = (*, data_dir, cycles=30, speed_deg_s=30.0, load_kg=0.529, backlash_deg=0.0, config=None))]
pub(crate) fn run_repeatability<'py>(
    py: Python<'py>,
    data_dir: PathBuf,
    cycles: u32,
    speed_deg_s: f64,
    load_kg: f64,
    backlash_deg: f64,
    config: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let args = [
        "repeatability".to_owned(),
        opt("cycles", cycles),
        opt("speed", speed_deg_s),
        opt("load-kg", load_kg),
        opt("backlash-deg", backlash_deg),
    ];
    let cli = command_line(py, &data_dir, config.as_deref(), &args)?;
    let Command::Repeatability(args) = &cli.command else {
        unreachable!("parsed a repeatability test");
    };
    let run = py.detach(|| {
        let config = Config::load(cli.global.config.as_deref())?;
        nurse::commands::repeatability::measure(args, &config, &cli.global)
    });
    let run = run.map_err(|e| errors::simulation(py, &e))?;
    let n = cycles as usize;
    let mut attained = vec![f64::NAN; CRITICAL_POSITIONS.len() * n * 2];
    for (i, visits) in run.attained.iter().enumerate() {
        for (k, p) in visits.iter().take(n).enumerate() {
            attained[(i * n + k) * 2] = p.x_mm;
            attained[(i * n + k) * 2 + 1] = p.y_mm;
        }
    }
    let targets: Vec<f64> = CRITICAL_POSITIONS
        .iter()
        .flat_map(|(_, p)| [p.x_mm, p.y_mm])
        .collect();
    let names: Vec<&str> = CRITICAL_POSITIONS.iter().map(|(name, _)| *name).collect();
    let d = PyDict::new(py);
    d.set_item("result", to_python(py, &run.result)?)?;
    d.set_item("names", names)?;
    d.set_item(
        "targets_mm",
        to_numpy(py, &[CRITICAL_POSITIONS.len(), 2], targets)?,
    )?;
    d.set_item(
        "attained_mm",
        to_numpy(py, &[CRITICAL_POSITIONS.len(), n, 2], attained)?,
    )?;
    Ok(d)
}
