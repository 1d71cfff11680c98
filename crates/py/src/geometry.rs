//! `nurse.Geometry`: the linkage, and its kinematics vectorised over numpy arrays.
//!
//! Every method takes an array-like of shape (..., 2), F in millimetres or (theta1, theta2)
//! in radians, and answers in the same leading shape. With `strict=True` (the default) the
//! first row that breaks a limit raises `UnreachableError` naming the limit and the row's
//! index; with `strict=False` such rows come back as NaN.

use numpy::{AllowTypeChange, PyArrayLikeDyn};
use nurse_kinematics::{Geometry, GeometryParams, JointAngles, Point, Side, Unreachable, Window};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{Blocks, F64Array, map_rows};
use crate::errors;
use crate::workspace::WorkspaceMap;

/// The NURSE linkage: link lengths and joint limits, validated on construction. Millimetres;
/// joint limits in degrees here, every angle in and out of the methods in radians.
#[pyclass(name = "Geometry", module = "nurse", frozen)]
pub(crate) struct PyGeometry {
    pub(crate) inner: Geometry,
}

/// Maps `f` over the rows of `input` into `outputs` ([`map_rows`]); a refusal in strict mode
/// becomes `UnreachableError` with the row's index.
fn run_batch<const W: usize>(
    py: Python<'_>,
    input: &Blocks<'_>,
    outputs: &[F64Array<'_>],
    strict: bool,
    f: impl Fn(&[f64; 2]) -> Result<[f64; W], Unreachable> + Sync,
) -> PyResult<()> {
    let rows = input.rows::<2>();
    map_rows(py, rows, outputs, strict, f)?
        .map_err(|(i, why)| errors::unreachable(py, &why, input.index_of(i), rows[i]))
}

/// The one answer array, shape (..., `tail`), of [`run_batch`] over `array` (..., 2).
fn one_answer<'py, const W: usize>(
    py: Python<'py>,
    array: &PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    what: &str,
    tail: &[usize],
    strict: bool,
    f: impl Fn(&[f64; 2]) -> Result<[f64; W], Unreachable> + Sync,
) -> PyResult<F64Array<'py>> {
    let input = pairs(array, what)?;
    let out = input.output(py, tail);
    run_batch(py, &input, std::slice::from_ref(&out), strict, f)?;
    Ok(out)
}

/// Reads an array-like of shape (..., 2) (`what` names it in the error).
fn pairs<'a>(
    array: &'a PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    what: &str,
) -> PyResult<Blocks<'a>> {
    Blocks::from_array_like(array, &[2], what)
}

fn angles(row: &[f64; 2]) -> JointAngles {
    JointAngles::new(row[0], row[1])
}

/// Joint point names in the order of [`nurse_kinematics::Pose::points`].
const POSE_POINTS: [&str; 9] = ["O", "P1", "P2", "E", "A", "B", "C", "D", "F"];

#[pymethods]
impl PyGeometry {
    /// A linkage from its dimensions (defaults: the prototype's). Raises
    /// `InvalidGeometryError` when it cannot close.
    #[new]
    #[pyo3(signature = (*, h_mm=180.0, l5_mm=180.0, l6_mm=360.0, ab_mm=90.0, l7_mm=270.0, l8_mm=90.0, l9_mm=360.0, joint_min_deg=0.0, joint_max_deg=180.0, pantograph_side="right"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        h_mm: f64,
        l5_mm: f64,
        l6_mm: f64,
        ab_mm: f64,
        l7_mm: f64,
        l8_mm: f64,
        l9_mm: f64,
        joint_min_deg: f64,
        joint_max_deg: f64,
        pantograph_side: &str,
    ) -> PyResult<Self> {
        let pantograph_side = match pantograph_side {
            "right" => Side::Right,
            "left" => Side::Left,
            other => {
                return Err(PyValueError::new_err(format!(
                    "pantograph_side must be 'right' or 'left', not '{other}'"
                )));
            }
        };
        let params = GeometryParams {
            h_mm,
            l5_mm,
            l6_mm,
            ab_mm,
            l7_mm,
            l8_mm,
            l9_mm,
            joint_min_rad: joint_min_deg.to_radians(),
            joint_max_rad: joint_max_deg.to_radians(),
            pantograph_side,
        };
        Geometry::new(params)
            .map(|inner| Self { inner })
            .map_err(|e| errors::geometry(py, &e))
    }

    /// The prototype of the design paper.
    #[staticmethod]
    fn prototype() -> Self {
        Self {
            inner: Geometry::prototype(),
        }
    }

    /// The dimensions as keyword arguments of the constructor.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.inner.params();
        let d = PyDict::new(py);
        for (k, v) in [
            ("h_mm", p.h_mm),
            ("l5_mm", p.l5_mm),
            ("l6_mm", p.l6_mm),
            ("ab_mm", p.ab_mm),
            ("l7_mm", p.l7_mm),
            ("l8_mm", p.l8_mm),
            ("l9_mm", p.l9_mm),
            ("joint_min_deg", p.joint_min_rad.to_degrees()),
            ("joint_max_deg", p.joint_max_rad.to_degrees()),
        ] {
            d.set_item(k, v)?;
        }
        let side = match p.pantograph_side {
            Side::Right => "right",
            Side::Left => "left",
        };
        d.set_item("pantograph_side", side)?;
        Ok(d)
    }

    /// Pantograph amplification k: F = A + k (E - A).
    #[getter]
    fn amplification(&self) -> f64 {
        self.inner.amplification()
    }

    /// The pantograph's fixed pivot A, mm.
    #[getter]
    fn pivot_a_mm(&self) -> (f64, f64) {
        let a = self.inner.pivot_a();
        (a.x_mm, a.y_mm)
    }

    /// (x_min, x_max, y_min, y_max) mm: the box around the pantograph's reach about A, the
    /// default window of `workspace`.
    fn reach_window(&self) -> (f64, f64, f64, f64) {
        let w = self.inner.reach_window();
        (w.x_min_mm, w.x_max_mm, w.y_min_mm, w.y_max_mm)
    }

    /// Motor angles (theta1, theta2) in rad for end-effector points F in mm, shape (..., 2).
    #[pyo3(signature = (points_mm, *, strict=true))]
    fn inverse<'py>(
        &self,
        py: Python<'py>,
        points_mm: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        strict: bool,
    ) -> PyResult<F64Array<'py>> {
        let g = &self.inner;
        one_answer(py, &points_mm, "points_mm", &[2], strict, |&[x, y]| {
            g.inverse(Point::new(x, y)).map(JointAngles::to_array)
        })
    }

    /// `inverse` and the transmission index of each solution: (angles (..., 2), ti (...)).
    #[pyo3(signature = (points_mm, *, strict=true))]
    fn inverse_with_ti<'py>(
        &self,
        py: Python<'py>,
        points_mm: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        strict: bool,
    ) -> PyResult<(F64Array<'py>, F64Array<'py>)> {
        let input = pairs(&points_mm, "points_mm")?;
        let outputs = [input.output(py, &[2]), input.output(py, &[])];
        let g = &self.inner;
        run_batch(py, &input, &outputs, strict, |&[x, y]| {
            g.inverse_with_ti(Point::new(x, y))
                .map(|(q, ti)| [q.theta1_rad, q.theta2_rad, ti])
        })?;
        let [angles, ti] = outputs;
        Ok((angles, ti))
    }

    /// Every joint point for motor angles in rad, shape (..., 2): a dict from the point's name
    /// (O, P1, P2, E, A, B, C, D, F) to its coordinates in mm, shape (..., 2).
    #[pyo3(signature = (angles_rad, *, strict=true))]
    fn forward<'py>(
        &self,
        py: Python<'py>,
        angles_rad: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        strict: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let input = pairs(&angles_rad, "angles_rad")?;
        let outputs = POSE_POINTS.map(|_| input.output(py, &[2]));
        let g = &self.inner;
        run_batch(py, &input, &outputs, strict, |row| {
            let pose = g.forward(angles(row))?;
            let mut out = [0.0; 18];
            for (k, (_, p)) in pose.points().into_iter().enumerate() {
                out[2 * k] = p.x_mm;
                out[2 * k + 1] = p.y_mm;
            }
            Ok(out)
        })?;
        let d = PyDict::new(py);
        for (name, points) in POSE_POINTS.iter().zip(outputs) {
            d.set_item(*name, points)?;
        }
        Ok(d)
    }

    /// The end-effector F in mm for motor angles in rad, shape (..., 2).
    #[pyo3(signature = (angles_rad, *, strict=true))]
    fn forward_f<'py>(
        &self,
        py: Python<'py>,
        angles_rad: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        strict: bool,
    ) -> PyResult<F64Array<'py>> {
        let g = &self.inner;
        one_answer(py, &angles_rad, "angles_rad", &[2], strict, |row| {
            g.forward_f(angles(row)).map(|f| [f.x_mm, f.y_mm])
        })
    }

    /// The Jacobian dF/dtheta in mm/rad, shape (..., 2, 2): rows (x, y), columns (theta1,
    /// theta2). Defined for any angles.
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        angles_rad: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<F64Array<'py>> {
        let g = &self.inner;
        one_answer(py, &angles_rad, "angles_rad", &[2, 2], true, |row| {
            let m = g.jacobian(angles(row)).m;
            Ok([m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]])
        })
    }

    /// Transmission index |sin(theta2 - theta1)| for motor angles in rad, shape (...): 1 at the
    /// square five-bar, 0 at a singularity.
    fn transmission_index<'py>(
        &self,
        py: Python<'py>,
        angles_rad: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<F64Array<'py>> {
        let g = &self.inner;
        one_answer(py, &angles_rad, "angles_rad", &[], true, |row| {
            Ok([g.transmission_index(angles(row))])
        })
    }

    /// Distance at F (mm) from each pose to the nearest singular pose of the five-bar, shape
    /// (...).
    fn singularity_distance_mm<'py>(
        &self,
        py: Python<'py>,
        angles_rad: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    ) -> PyResult<F64Array<'py>> {
        let g = &self.inner;
        one_answer(py, &angles_rad, "angles_rad", &[], true, |row| {
            Ok([g.singularity_distance_mm(angles(row))])
        })
    }

    /// The workspace and transmission-index map on a grid of `step_mm` over `window`
    /// (x_min, x_max, y_min, y_max) mm, by default `reach_window()`. Runs without the GIL.
    #[pyo3(signature = (step_mm=2.0, window=None))]
    fn workspace(
        &self,
        py: Python<'_>,
        step_mm: f64,
        window: Option<(f64, f64, f64, f64)>,
    ) -> PyResult<WorkspaceMap> {
        let window = window.map_or_else(
            || self.inner.reach_window(),
            |(x_min_mm, x_max_mm, y_min_mm, y_max_mm)| Window {
                x_min_mm,
                x_max_mm,
                y_min_mm,
                y_max_mm,
            },
        );
        WorkspaceMap::compute(py, &self.inner, window, step_mm)
    }

    fn __repr__(&self) -> String {
        let p = self.inner.params();
        format!(
            "Geometry(h_mm={}, l5_mm={}, l6_mm={}, ab_mm={}, l7_mm={}, l8_mm={}, l9_mm={}, joint_min_deg={}, joint_max_deg={})",
            p.h_mm,
            p.l5_mm,
            p.l6_mm,
            p.ab_mm,
            p.l7_mm,
            p.l8_mm,
            p.l9_mm,
            p.joint_min_rad.to_degrees(),
            p.joint_max_rad.to_degrees()
        )
    }
}
