//! `nurse._nurse`: the compiled half of the Python package `nurse` (the Python half, in
//! `python/nurse/`, adds the simulation helpers and `nurse.plot`). Thin bindings over the
//! workspace's crates; nothing here computes what they do not.
//!
//! - [`geometry`]: `Geometry`, its inverse and forward kinematics (every joint point),
//!   Jacobian, transmission index and singularity distance, vectorised over numpy arrays of
//!   shape (..., 2): read and written in place, without the GIL for large arrays ([`arrays`]).
//! - [`workspace`]: `WorkspaceMap`, the reachable set and TI on a grid, as numpy grids.
//! - [`exercises`]: the exercise library, customised per patient, sampled to numpy.
//! - [`sim`]: an exercise or the ISO 9283 repeatability test on the simulated device,
//!   through the same functions as `nurse-ctl`, results turned into Python objects by
//!   `pythonize`.
//! - [`log`]: a run's MCAP log as numpy arrays by channel.
//! - [`varone`]: the submodule `varone` (`nurse.varone`), the VARONE wrist: forward and
//!   inverse kinematics vectorised over numpy arrays, the brakes' torques, a simulated
//!   exercise and the paper's assessment of an IMU stream.
//! - [`errors`]: the one place Rust errors become Python exceptions, each carrying the limit
//!   broken.
//!
//! Built by maturin (`crates/py/pyproject.toml`); `scripts/test` builds it into a virtual
//! environment and runs the pytest suite in `crates/py/tests/`.

mod arrays;
mod errors;
mod exercises;
mod geometry;
mod log;
mod sim;
mod varone;
mod varone_model;
mod workspace;

use pyo3::prelude::*;

/// The compiled module; `import nurse` re-exports everything in it.
#[pymodule]
fn _nurse(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<geometry::PyGeometry>()?;
    m.add_class::<workspace::WorkspaceMap>()?;
    m.add_class::<exercises::PyExercise>()?;
    m.add_function(wrap_pyfunction!(exercises::exercises, m)?)?;
    m.add_function(wrap_pyfunction!(sim::run_exercise, m)?)?;
    m.add_function(wrap_pyfunction!(sim::run_repeatability, m)?)?;
    m.add_function(wrap_pyfunction!(log::read_log, m)?)?;
    varone::register(m)?;
    m.add("LIMIT_NAMES", workspace::LIMIT_NAMES.to_vec())?;
    m.add("DETACH_MIN_ROWS", arrays::DETACH_MIN_ROWS)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
