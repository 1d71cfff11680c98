//! Runs on the simulated device, through the same typed library functions `nurse-ctl` calls
//! (no command line is built or parsed here; the library checks every value itself): the
//! boards are emulated PIC-SERVO SC chips driving the rapier2d model, reached over the wire
//! protocol, and each run writes its MCAP log and session row under `data_dir`. The GIL is
//! released while the device runs.

use std::path::PathBuf;

use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::repeatability::{CRITICAL_POSITIONS, RepeatabilityRequest};
use nurse_app::run::exercise::ExerciseRequest;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::to_numpy;
use crate::errors;

/// A result as Python objects: structs and maps become dicts, sequences lists, fixed-size
/// arrays (`joints`, the two motors) tuples, `None` None.
fn to_python<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    Ok(pythonize::pythonize(py, value)?)
}

/// Plays library exercise `name` on the simulated device like `nurse-ctl --data-dir DATA_DIR
/// [--sim-patient SPEC] exercise run NAME [--repeat N] [--scale S] [--center X,Y]
/// [--duration D] [--patient ID] [--assist LEVEL]` and returns its result as a dict, the
/// document of `--json` (with `log`, the MCAP file written). A run that stops on a fault still
/// returns, with `stopped` and `reason` saying why; input it refuses (an assist level or a
/// patient spec included) raises `SimulationError`.
#[pyfunction]
#[pyo3(signature = (name, *, data_dir, repetitions=None, scale=None, centre_mm=None, period_s=None, patient=None, assist=None, sim_patient=None, config=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_exercise<'py>(
    py: Python<'py>,
    name: String,
    data_dir: PathBuf,
    repetitions: Option<i64>,
    scale: Option<f64>,
    centre_mm: Option<(f64, f64)>,
    period_s: Option<f64>,
    patient: Option<String>,
    assist: Option<i32>,
    sim_patient: Option<String>,
    config: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let refused = |message: String| {
        errors::simulation(
            py,
            &anyhow::Error::from(nurse_app::failure::Refusal::new(message)),
        )
    };
    let assist = assist
        .map(nurse_controller::assist::AssistLevel::new)
        .transpose()
        .map_err(|e| refused(e.to_string()))?;
    let sim_patient = sim_patient
        .map(|spec| spec.parse::<nurse_sim::PatientSpec>())
        .transpose()
        .map_err(|e| refused(e.to_string()))?;
    let request = ExerciseRequest {
        name,
        changes: nurse_controller::exercise::dose::DoseChanges {
            scale,
            centre_mm: centre_mm.map(|(x, y)| [x, y]),
            period_s,
            repetitions,
        },
        patient,
        assist,
    };
    let global = Context {
        sim_patient,
        ..Context::simulated(data_dir, config)
    };
    let result = py.detach(|| {
        let config = Config::load(global.config.as_deref())?;
        nurse_app::run::exercise::run_exercise(&request, &config, &global)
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
    let args = RepeatabilityRequest {
        cycles,
        speed: speed_deg_s,
        load_kg,
        backlash_deg,
    };
    let global = Context::simulated(data_dir, config);
    let run = py.detach(|| {
        let config = Config::load(global.config.as_deref())?;
        nurse_app::repeatability::measure(&args, &config, &global)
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
