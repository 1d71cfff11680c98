//! `nurse.WorkspaceMap`: the reachable set and the transmission index on a grid, as numpy
//! arrays indexed [row, column] = [y, x] (so `imshow(..., origin="lower")` draws it as seen
//! from above), with the figures `nurse-ctl workspace` reports.

use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods as _};
use nurse_kinematics::{Geometry, Reachable, Unreachable, Window, WorkspaceGrid, WorkspaceStats};
use pyo3::prelude::*;

use crate::arrays::{buffer, zeros};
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

/// The per-point layers of a map, as slices of its numpy grids.
struct Layers<'a> {
    reachable: &'a mut [bool],
    ti: &'a mut [f64],
    theta1: &'a mut [f64],
    theta2: &'a mut [f64],
    limit: &'a mut [i8],
    /// The last refusal's limit name and code: refused points come in runs of one limit, so
    /// a pointer comparison spares most name look-ups.
    last_limit: (&'static str, i8),
}

impl Layers<'_> {
    /// The code of `why` in `LIMIT_NAMES`.
    fn limit_code(&mut self, why: &Unreachable) -> i8 {
        let name = why.limit_name();
        if !std::ptr::eq(name, self.last_limit.0) {
            self.last_limit = (name, limit_code(why));
        }
        self.last_limit.1
    }

    /// Writes grid point `i`.
    fn set(&mut self, i: usize, reach: &Result<Reachable, Unreachable>) {
        match reach {
            Ok(r) => {
                self.reachable[i] = true;
                self.ti[i] = r.ti;
                self.theta1[i] = r.angles.theta1_rad;
                self.theta2[i] = r.angles.theta2_rad;
                self.limit[i] = -1;
            }
            Err(why) => {
                self.reachable[i] = false;
                self.ti[i] = f64::NAN;
                self.theta1[i] = f64::NAN;
                self.theta2[i] = f64::NAN;
                self.limit[i] = self.limit_code(why);
            }
        }
    }
}

impl WorkspaceMap {
    /// Walks the grid of `window` at `step_mm` once, with the GIL released, writing each
    /// point into the map's numpy grids as it summarises them.
    pub(crate) fn compute(
        py: Python<'_>,
        geometry: &Geometry,
        window: Window,
        step_mm: f64,
    ) -> PyResult<Self> {
        let grid = WorkspaceGrid::new(geometry, window, step_mm).map_err(|e| errors::grid(&e))?;
        let columns = grid.columns();
        let rows = grid.len() / columns.max(1);
        let shape = [rows, columns];
        let reachable = zeros::<bool>(py, &shape);
        let [ti, theta1, theta2] = [(); 3].map(|()| zeros::<f64>(py, &shape));
        let limit = zeros::<i8>(py, &shape);
        let s = {
            let (mut r, mut t, mut q1, mut q2, mut l) = (
                reachable.readwrite(),
                ti.readwrite(),
                theta1.readwrite(),
                theta2.readwrite(),
                limit.readwrite(),
            );
            let mut layers = Layers {
                reachable: buffer(&mut r)?,
                ti: buffer(&mut t)?,
                theta1: buffer(&mut q1)?,
                theta2: buffer(&mut q2)?,
                limit: buffer(&mut l)?,
                last_limit: ("", -2),
            };
            py.detach(|| {
                let samples = grid.enumerate().map(|(i, sample)| {
                    layers.set(i, &sample.reach);
                    sample
                });
                WorkspaceStats::from_samples(step_mm, samples)
            })
        };
        let axis =
            |lo: f64, n: usize| -> Vec<f64> { (0..n).map(|i| lo + i as f64 * step_mm).collect() };
        let grid_2d = |a: Bound<'_, PyArrayDyn<f64>>| -> PyResult<Py<PyArray2<f64>>> {
            Ok(a.cast_into::<PyArray2<f64>>()?.unbind())
        };
        Ok(Self {
            x_mm: PyArray1::from_vec(py, axis(window.x_min_mm, columns)).unbind(),
            y_mm: PyArray1::from_vec(py, axis(window.y_min_mm, rows)).unbind(),
            reachable: reachable.cast_into::<PyArray2<bool>>()?.unbind(),
            ti: grid_2d(ti)?,
            theta1_rad: grid_2d(theta1)?,
            theta2_rad: grid_2d(theta2)?,
            limit: limit.cast_into::<PyArray2<i8>>()?.unbind(),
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
