//! `nurse.WorkspaceMap`: the reachable set and the transmission index on a grid, as numpy
//! arrays indexed [row, column] = [y, x] (so `imshow(..., origin="lower")` draws it as seen
//! from above), with the figures `nurse-ctl workspace` reports.

use numpy::{PyArray1, PyArray2};
use nurse_kinematics::{Geometry, Unreachable, Window, WorkspaceGrid, WorkspaceStats};
use pyo3::prelude::*;

use crate::arrays::to_numpy;
use crate::errors;

/// Names of the limits in `WorkspaceMap.limit`'s codes, in code order.
pub(crate) const LIMIT_NAMES: [&str; 7] = [
    "non_finite",
    "pantograph_reach",
    "pantograph_inner_reach",
    "five_bar_reach",
    "five_bar_folded",
    "joint_limit",
    "assembly_mode",
];

fn limit_code(why: &Unreachable) -> i8 {
    LIMIT_NAMES
        .iter()
        .position(|n| *n == why.limit_name())
        .map_or(-2, |i| i as i8)
}

/// A workspace map: grid axes, reachability, transmission index and motor angles per grid
/// point (NaN where out of reach), the limit each refused point breaks, and the summary
/// figures of `nurse-ctl workspace`.
#[pyclass(module = "nurse", frozen, get_all)]
pub(crate) struct WorkspaceMap {
    /// Grid x coordinates (columns), mm.
    x_mm: Py<PyArray1<f64>>,
    /// Grid y coordinates (rows), mm.
    y_mm: Py<PyArray1<f64>>,
    /// Whether each grid point is reachable, shape (rows, columns).
    reachable: Py<PyArray2<bool>>,
    /// Transmission index, NaN out of reach.
    ti: Py<PyArray2<f64>>,
    /// theta1, rad, NaN out of reach.
    theta1_rad: Py<PyArray2<f64>>,
    /// theta2, rad, NaN out of reach.
    theta2_rad: Py<PyArray2<f64>>,
    /// -1 where reachable, else the index in `limit_names` of the limit broken.
    limit: Py<PyArray2<i8>>,
    /// The limit names of `limit`'s codes.
    limit_names: Vec<&'static str>,
    /// Grid step, mm.
    step_mm: f64,
    /// Reachable grid points.
    points: usize,
    /// Grid points looked at.
    grid_points: usize,
    /// Lowest TI over the reachable points.
    ti_min: f64,
    /// Mean TI over the reachable points.
    ti_mean: f64,
    /// Fraction of the reachable points with TI >= 0.8.
    ti_ge_0_8_fraction: f64,
    /// Reachable area, mm^2 (one step x step cell per reachable point).
    area_mm2: f64,
    /// Bounding box of the reachable points (x_min, x_max, y_min, y_max), mm.
    bounds_mm: (f64, f64, f64, f64),
}

/// The per-point arrays of a map, built without the GIL.
struct Layers {
    columns: usize,
    rows: usize,
    reachable: Vec<bool>,
    ti: Vec<f64>,
    theta1: Vec<f64>,
    theta2: Vec<f64>,
    limit: Vec<i8>,
    stats: WorkspaceStats,
}

fn layers(
    geometry: &Geometry,
    window: Window,
    step_mm: f64,
) -> Result<Layers, nurse_kinematics::GridError> {
    let grid = WorkspaceGrid::new(geometry, window, step_mm)?;
    let columns = grid.columns();
    let n = grid.len();
    let stats = WorkspaceStats::from_grid(grid.clone());
    let mut l = Layers {
        columns,
        rows: n / columns.max(1),
        reachable: Vec::with_capacity(n),
        ti: Vec::with_capacity(n),
        theta1: Vec::with_capacity(n),
        theta2: Vec::with_capacity(n),
        limit: Vec::with_capacity(n),
        stats,
    };
    for sample in grid {
        match sample.reach {
            Ok(r) => {
                l.reachable.push(true);
                l.ti.push(r.ti);
                l.theta1.push(r.angles.theta1_rad);
                l.theta2.push(r.angles.theta2_rad);
                l.limit.push(-1);
            }
            Err(why) => {
                l.reachable.push(false);
                l.ti.push(f64::NAN);
                l.theta1.push(f64::NAN);
                l.theta2.push(f64::NAN);
                l.limit.push(limit_code(&why));
            }
        }
    }
    Ok(l)
}

impl WorkspaceMap {
    /// Walks the grid of `window` at `step_mm` with the GIL released.
    pub(crate) fn compute(
        py: Python<'_>,
        geometry: &Geometry,
        window: Window,
        step_mm: f64,
    ) -> PyResult<Self> {
        let l = py
            .detach(|| layers(geometry, window, step_mm))
            .map_err(|e| errors::grid(&e))?;
        let shape = [l.rows, l.columns];
        let axis =
            |lo: f64, n: usize| -> Vec<f64> { (0..n).map(|i| lo + i as f64 * step_mm).collect() };
        let two_d_f = |v: Vec<f64>| -> PyResult<Py<PyArray2<f64>>> {
            Ok(to_numpy(py, &shape, v)?
                .cast_into::<PyArray2<f64>>()?
                .unbind())
        };
        let s = l.stats;
        Ok(Self {
            x_mm: PyArray1::from_vec(py, axis(window.x_min_mm, l.columns)).unbind(),
            y_mm: PyArray1::from_vec(py, axis(window.y_min_mm, l.rows)).unbind(),
            reachable: to_numpy(py, &shape, l.reachable)?
                .cast_into::<PyArray2<bool>>()?
                .unbind(),
            ti: two_d_f(l.ti)?,
            theta1_rad: two_d_f(l.theta1)?,
            theta2_rad: two_d_f(l.theta2)?,
            limit: to_numpy(py, &shape, l.limit)?
                .cast_into::<PyArray2<i8>>()?
                .unbind(),
            limit_names: LIMIT_NAMES.to_vec(),
            step_mm,
            points: s.points,
            grid_points: s.grid_points,
            ti_min: s.ti_min,
            ti_mean: s.ti_mean,
            ti_ge_0_8_fraction: s.ti_ge_0_8_fraction,
            area_mm2: s.area_mm2(),
            bounds_mm: (
                s.bounds.x_min_mm,
                s.bounds.x_max_mm,
                s.bounds.y_min_mm,
                s.bounds.y_max_mm,
            ),
        })
    }
}

#[pymethods]
impl WorkspaceMap {
    fn __repr__(&self) -> String {
        format!(
            "WorkspaceMap(step_mm={}, points={}, grid_points={}, ti_ge_0_8_fraction={:.4})",
            self.step_mm, self.points, self.grid_points, self.ti_ge_0_8_fraction
        )
    }
}
