//! The exercise library: list it, customise an exercise for a patient (checked against the
//! workspace exactly as `nurse-ctl exercise run` checks it), and sample it to numpy.

use nurse_controller::exercise::dose::{Dose, DoseError, DoseField};
use nurse_controller::exercise::{
    ArmModel, ArmSide, CheckError, CheckedExercise, Exercise, ExerciseKind, ExerciseParams,
    WorkspaceCheck,
};
use nurse_controller::path::Trajectory as _;
use nurse_kinematics::Point;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::to_numpy;
use crate::errors;
use crate::geometry::PyGeometry;

/// The exercise library, in the papers' order: a list of dicts with `name`, `description`,
/// `period_s` (default time per repetition) and `base_size` (the sweep in rad for shoulder and
/// elbow, the half-width or radius in mm for figure-eight and circle, at scale 1).
#[pyfunction]
pub(crate) fn exercises(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    ExerciseKind::ALL
        .iter()
        .map(|k| {
            let d = PyDict::new(py);
            d.set_item("name", k.name())?;
            d.set_item("description", k.description())?;
            d.set_item("period_s", k.default_period_s())?;
            d.set_item("base_size", k.base_size())?;
            Ok(d)
        })
        .collect()
}

/// A library exercise customised for a patient and accepted by the workspace check (sampled
/// at 200 Hz through the inverse kinematics, joint limits narrowed by `joint_margin_deg`,
/// by default the safety supervisor's margin as `nurse-ctl` uses it), its dose first through
/// the dose's one check (`Dose::new`). Raises `ExerciseError` naming the dose's value and limit,
/// or the first refused sample and the limit it breaks.
#[pyclass(name = "Exercise", module = "nurse", frozen)]
pub(crate) struct PyExercise {
    play: CheckedExercise,
    params: ExerciseParams,
}

/// Each field of a dose as this module's keyword arguments name it.
const fn keyword(field: DoseField) -> &'static str {
    match field {
        DoseField::Scale => "scale",
        DoseField::Centre => "centre_mm",
        DoseField::Period => "period_s",
        DoseField::Repetitions => "repetitions",
    }
}

#[pymethods]
impl PyExercise {
    #[new]
    #[pyo3(signature = (name, *, centre_mm=(0.0, 424.0), scale=1.0, period_s=None, repetitions=1, side="right", upper_arm_mm=320.0, forearm_mm=347.5, shoulder_from_centre_mm=(0.0, 450.0), geometry=None, joint_margin_deg=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        name: &str,
        centre_mm: (f64, f64),
        scale: f64,
        period_s: Option<f64>,
        repetitions: i64,
        side: &str,
        upper_arm_mm: f64,
        forearm_mm: f64,
        shoulder_from_centre_mm: (f64, f64),
        geometry: Option<PyRef<'_, PyGeometry>>,
        joint_margin_deg: Option<f64>,
    ) -> PyResult<Self> {
        // The dose's one check, as `nurse-ctl` makes it: an unknown exercise, a dose out of range.
        let dose = Dose::new(
            name,
            scale,
            Some([centre_mm.0, centre_mm.1]),
            period_s,
            repetitions,
        )
        .map_err(|e| match e {
            DoseError::UnknownExercise(_) => errors::exercise(e.to_string()),
            _ => errors::exercise(format!("exercise {name}: {}", e.named(keyword))),
        })?;
        let kind = dose.exercise();
        let side = match side {
            "right" => ArmSide::Right,
            "left" => ArmSide::Left,
            other => {
                return Err(PyValueError::new_err(format!(
                    "side must be 'right' or 'left', not '{other}'"
                )));
            }
        };
        let params = dose.params(
            side,
            ArmModel {
                upper_arm_mm,
                forearm_mm,
                shoulder_from_centre: Point::new(
                    shoulder_from_centre_mm.0,
                    shoulder_from_centre_mm.1,
                ),
            },
        );
        let geometry = geometry.map_or_else(nurse_kinematics::Geometry::prototype, |g| g.inner);
        let margin_rad = joint_margin_deg.map_or_else(
            || {
                nurse_app::config::Config::default()
                    .run
                    .limits
                    .joint_margin_rad
            },
            f64::to_radians,
        );
        let exercise = Exercise::new(kind, &params)
            .map_err(|e| errors::exercise(format!("exercise {}: {e}", kind.name())))?;
        let play = exercise
            .check(&geometry, &WorkspaceCheck::with_margin(margin_rad))
            .map_err(|e| match e {
                CheckError::Refused(r) => errors::exercise_refused(py, kind.name(), &r),
                other => errors::exercise(format!("exercise {}: {other}", kind.name())),
            })?;
        Ok(Self { play, params })
    }

    /// The exercise's library name.
    #[getter]
    fn name(&self) -> &'static str {
        self.play.exercise().name()
    }

    /// Duration of all repetitions, s.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.play.duration_s()
    }

    /// The customisation: centre_mm, scale, period_s, repetitions, side, upper_arm_mm,
    /// forearm_mm, shoulder_from_centre_mm.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = &self.params;
        let d = PyDict::new(py);
        d.set_item("centre_mm", (p.centre.x_mm, p.centre.y_mm))?;
        d.set_item("scale", p.scale)?;
        d.set_item("period_s", p.period_s)?;
        d.set_item("repetitions", p.repetitions)?;
        d.set_item(
            "side",
            match p.side {
                ArmSide::Right => "right",
                ArmSide::Left => "left",
            },
        )?;
        d.set_item("upper_arm_mm", p.arm.upper_arm_mm)?;
        d.set_item("forearm_mm", p.arm.forearm_mm)?;
        let s = p.arm.shoulder_from_centre;
        d.set_item("shoulder_from_centre_mm", (s.x_mm, s.y_mm))?;
        Ok(d)
    }

    /// The exercise sampled at `rate_hz` from t = 0 to its end (inclusive): a dict of arrays
    /// `t_s` (N,), `f_mm`, `velocity_mm_s`, `acceleration_mm_s2` (N, 2) of F, and the joint
    /// set-points `angles_rad`, `rates_rad_s` (N, 2) the exercise mode would send.
    #[pyo3(signature = (rate_hz=100.0))]
    fn sample<'py>(&self, py: Python<'py>, rate_hz: f64) -> PyResult<Bound<'py, PyDict>> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(PyValueError::new_err(format!(
                "rate_hz {rate_hz} must be a positive number"
            )));
        }
        let duration = self.play.duration_s();
        let last = (duration * rate_hz).ceil() as usize;
        let n = last + 1;
        let (mut t, mut f, mut v, mut a, mut q, mut w) = (
            Vec::with_capacity(n),
            Vec::with_capacity(2 * n),
            Vec::with_capacity(2 * n),
            Vec::with_capacity(2 * n),
            Vec::with_capacity(2 * n),
            Vec::with_capacity(2 * n),
        );
        for i in 0..n {
            let t_s = (i as f64 / rate_hz).min(duration);
            let m = self.play.exercise().motion(t_s);
            let sp = self.play.setpoint(t_s).map_err(|why| {
                errors::unreachable(py, &why, None, [m.position.x_mm, m.position.y_mm])
            })?;
            t.push(t_s);
            f.extend([m.position.x_mm, m.position.y_mm]);
            v.extend([m.velocity_mm_s.x_mm, m.velocity_mm_s.y_mm]);
            a.extend([m.acceleration_mm_s2.x_mm, m.acceleration_mm_s2.y_mm]);
            q.extend(sp.angles.to_array());
            w.extend(sp.rates_rad_s);
        }
        let d = PyDict::new(py);
        d.set_item("t_s", to_numpy(py, &[n], t)?)?;
        for (key, data) in [
            ("f_mm", f),
            ("velocity_mm_s", v),
            ("acceleration_mm_s2", a),
            ("angles_rad", q),
            ("rates_rad_s", w),
        ] {
            d.set_item(key, to_numpy(py, &[n, 2], data)?)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Exercise('{}', duration_s={}, scale={}, repetitions={})",
            self.name(),
            self.duration_s(),
            self.params.scale,
            self.params.repetitions
        )
    }
}
