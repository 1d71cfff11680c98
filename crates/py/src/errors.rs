//! The one place where Rust errors become Python exceptions.
//!
//! Every exception derives from `nurse.NurseError`. The ones about a limit carry it as data, not
//! only in the message: `limit` is the stable name `nurse-ctl --json` reports
//! (`pantograph_reach`, `joint_limit`, ...) and `details` the numbers involved, in the units
//! their keys name.

use nurse_controller::analysis::AnalysisError;
use nurse_controller::exercise::OutOfReach;
use nurse_controller::varone::VaroneError as WristError;
use nurse_kinematics::varone::{QuaternionError, VaroneGeometryError, WristIkError};
use nurse_kinematics::{GeometryError, GridError, Unreachable};
use pyo3::IntoPyObjectExt as _;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

pyo3::create_exception!(
    nurse,
    NurseError,
    PyException,
    "Base class of every error raised by the nurse bindings."
);
pyo3::create_exception!(
    nurse,
    UnreachableError,
    NurseError,
    "A point or a pose breaks a limit of the linkage. Attributes: `limit` (the limit's stable name), `details` (dict of the numbers involved), `index` (position in the input array, or None), `value` (the offending input row)."
);
pyo3::create_exception!(
    nurse,
    InvalidGeometryError,
    NurseError,
    "Link lengths or joint limits that cannot make a NURSE linkage; `limit` names the check."
);
pyo3::create_exception!(
    nurse,
    ExerciseError,
    NurseError,
    "An exercise that cannot be built or leaves the workspace. When a sample is refused: `limit`, `details`, `t_s`, `sample` and `point_mm`."
);
pyo3::create_exception!(
    nurse,
    SimulationError,
    NurseError,
    "A simulated run that was refused or could not be carried out (the message is nurse-ctl's); `limit` names the limit when the refusal is about one."
);
pyo3::create_exception!(
    nurse,
    VaroneError,
    NurseError,
    "A VARONE input refused by the Rust crates: an orientation the wrist's inverse kinematics cannot solve (gimbal lock, not a rotation, a pose the joints cannot take), a quaternion that is not a unit one, a resistance level above the scale, or an IMU stream that cannot be assessed. Attributes: `limit` (stable name, the one `nurse-ctl varone ... --json` reports for the inverse kinematics), `details` (dict of the numbers involved), `index` (position of the offending sample or row, or None)."
);
pyo3::create_exception!(
    nurse,
    LogError,
    NurseError,
    "An MCAP log that cannot be read."
);

/// Registers the exception classes on the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("NurseError", py.get_type::<NurseError>())?;
    m.add("UnreachableError", py.get_type::<UnreachableError>())?;
    m.add(
        "InvalidGeometryError",
        py.get_type::<InvalidGeometryError>(),
    )?;
    m.add("ExerciseError", py.get_type::<ExerciseError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("VaroneError", py.get_type::<VaroneError>())?;
    m.add("LogError", py.get_type::<LogError>())?;
    Ok(())
}

/// The numbers of an [`Unreachable`], keyed by name and unit.
fn unreachable_details<'py>(py: Python<'py>, why: &Unreachable) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match *why {
        Unreachable::NonFinite | Unreachable::FiveBarFolded => {}
        Unreachable::PantographReach {
            distance_mm,
            max_mm,
        }
        | Unreachable::FiveBarReach {
            distance_mm,
            max_mm,
        } => {
            d.set_item("distance_mm", distance_mm)?;
            d.set_item("max_mm", max_mm)?;
        }
        Unreachable::PantographInnerReach {
            distance_mm,
            min_mm,
        } => {
            d.set_item("distance_mm", distance_mm)?;
            d.set_item("min_mm", min_mm)?;
        }
        Unreachable::JointLimit {
            joint,
            angle_rad,
            min_rad,
            max_rad,
        } => {
            d.set_item("joint", joint.to_string())?;
            d.set_item("angle_rad", angle_rad)?;
            d.set_item("min_rad", min_rad)?;
            d.set_item("max_rad", max_rad)?;
        }
        Unreachable::AssemblyMode {
            theta1_rad,
            theta2_rad,
        } => {
            d.set_item("theta1_rad", theta1_rad)?;
            d.set_item("theta2_rad", theta2_rad)?;
        }
    }
    Ok(d)
}

/// Builds an exception of type `T` with `message` and sets `attributes` on it.
fn with_attributes<'py, T: pyo3::PyTypeInfo>(
    py: Python<'py>,
    message: String,
    attributes: PyResult<Vec<(&str, Bound<'py, PyAny>)>>,
) -> PyErr {
    let err = PyErr::new::<T, _>(message);
    let set = attributes.and_then(|attributes| {
        let value = err.value(py);
        attributes
            .into_iter()
            .try_for_each(|(name, v)| value.setattr(name, v))
    });
    match set {
        Ok(()) => err,
        Err(e) => e,
    }
}

/// `UnreachableError` for `why`, found at `index` of an input array whose offending row was
/// `value` (F in mm, or angles in rad).
pub(crate) fn unreachable(
    py: Python<'_>,
    why: &Unreachable,
    index: Option<Vec<usize>>,
    value: [f64; 2],
) -> PyErr {
    let message = match &index {
        Some(i) if !i.is_empty() => format!("at index {i:?} ({}, {}): {why}", value[0], value[1]),
        _ => format!("({}, {}): {why}", value[0], value[1]),
    };
    let attributes = (|| {
        let index = match index {
            Some(i) => PyTuple::new(py, i)?.into_any(),
            None => py.None().into_bound(py),
        };
        Ok(vec![
            ("limit", why.limit_name().into_bound_py_any(py)?),
            ("details", unreachable_details(py, why)?.into_any()),
            ("index", index),
            ("value", PyTuple::new(py, value)?.into_any()),
        ])
    })();
    with_attributes::<UnreachableError>(py, message, attributes)
}

/// `InvalidGeometryError` for a geometry that cannot close.
pub(crate) fn geometry(py: Python<'_>, why: &GeometryError) -> PyErr {
    let limit = match why {
        GeometryError::BadLength { .. } => "bad_length",
        GeometryError::PivotOutsideLink { .. } => "pivot_outside_link",
        GeometryError::NotParallelogram { .. } => "not_parallelogram",
        GeometryError::RatioMismatch { .. } => "ratio_mismatch",
        GeometryError::JointLimits { .. } => "joint_limits",
        GeometryError::CannotClose { .. } => "cannot_close",
    };
    let attributes = limit.into_bound_py_any(py).map(|l| vec![("limit", l)]);
    with_attributes::<InvalidGeometryError>(py, why.to_string(), attributes)
}

/// `ValueError` for a workspace grid that cannot be walked.
pub(crate) fn grid(why: &GridError) -> PyErr {
    PyValueError::new_err(why.to_string())
}

/// `ExerciseError` for an exercise refused at a sample.
pub(crate) fn exercise_refused(py: Python<'_>, name: &str, refusal: &OutOfReach) -> PyErr {
    let why = &refusal.reason;
    let message = format!(
        "exercise {name} leaves the workspace at t = {:.3} s (sample {}), F = ({:.1}, {:.1}) mm: {why}",
        refusal.t_s, refusal.sample, refusal.point.x_mm, refusal.point.y_mm
    );
    let attributes = (|| {
        Ok(vec![
            ("limit", why.limit_name().into_bound_py_any(py)?),
            ("details", unreachable_details(py, why)?.into_any()),
            ("t_s", refusal.t_s.into_bound_py_any(py)?),
            ("sample", refusal.sample.into_bound_py_any(py)?),
            (
                "point_mm",
                PyTuple::new(py, [refusal.point.x_mm, refusal.point.y_mm])?.into_any(),
            ),
        ])
    })();
    with_attributes::<ExerciseError>(py, message, attributes)
}

/// `ExerciseError` with only a message (a customisation the library refuses).
pub(crate) fn exercise(message: String) -> PyErr {
    ExerciseError::new_err(message)
}

/// `SimulationError` for a run that `nurse-ctl` would refuse or fail: its one-line message,
/// whether it was refused before anything moved (`refused`, nurse-ctl's exit status 2), and
/// the limit when the refusal names one.
pub(crate) fn simulation(py: Python<'_>, error: &anyhow::Error) -> PyErr {
    let refusal = error.downcast_ref::<nurse_app::failure::Refusal>();
    let attributes = (|| {
        Ok(vec![
            (
                "limit",
                refusal.and_then(|r| r.limit).into_bound_py_any(py)?,
            ),
            ("refused", refusal.is_some().into_bound_py_any(py)?),
        ])
    })();
    with_attributes::<SimulationError>(py, format!("{error:#}"), attributes)
}

/// `LogError` for a log that cannot be read.
pub(crate) fn log(path: &str, why: impl std::fmt::Display) -> PyErr {
    LogError::new_err(format!("{path}: {why}"))
}

/// `InvalidGeometryError` for VARONE dimensions that cannot make the wrist.
pub(crate) fn varone_geometry(py: Python<'_>, why: &VaroneGeometryError) -> PyErr {
    let limit = match why {
        VaroneGeometryError::BadLength { .. } => "bad_length",
        VaroneGeometryError::BadMountAngle { .. } => "bad_mount_angle",
    };
    let attributes = limit.into_bound_py_any(py).map(|l| vec![("limit", l)]);
    with_attributes::<InvalidGeometryError>(py, why.to_string(), attributes)
}

/// The numbers of a [`WristIkError`], keyed by name and unit.
fn wrist_ik_details<'py>(py: Python<'py>, why: &WristIkError) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match *why {
        WristIkError::NonFinite => {}
        WristIkError::NotARotation { defect } => d.set_item("defect", defect)?,
        WristIkError::DeviationOutOfReach { offset_mm, a3_mm } => {
            d.set_item("offset_mm", offset_mm)?;
            d.set_item("a3_mm", a3_mm)?;
        }
        WristIkError::Singular {
            theta3_rad,
            theta2_plus_theta4_rad,
        } => {
            d.set_item("theta3_rad", theta3_rad)?;
            d.set_item("theta2_plus_theta4_rad", theta2_plus_theta4_rad)?;
        }
        WristIkError::PoseMismatch {
            position_error_mm,
            rotation_error,
        } => {
            d.set_item("position_error_mm", position_error_mm)?;
            d.set_item("rotation_error", rotation_error)?;
        }
    }
    Ok(d)
}

/// `message` prefixed by the input index it is about, if any.
fn at_index(message: String, index: Option<&Vec<usize>>) -> String {
    match index {
        Some(i) if !i.is_empty() => format!("at index {i:?}: {message}"),
        _ => message,
    }
}

/// `VaroneError` with `limit`, `details` and `index`.
fn varone_error(
    py: Python<'_>,
    message: String,
    limit: Option<&'static str>,
    details: PyResult<Bound<'_, PyDict>>,
    index: Option<Vec<usize>>,
) -> PyErr {
    let attributes = (|| {
        let index = match index {
            Some(i) => PyTuple::new(py, i)?.into_any(),
            None => py.None().into_bound(py),
        };
        Ok(vec![
            ("limit", limit.into_bound_py_any(py)?),
            ("details", details?.into_any()),
            ("index", index),
        ])
    })();
    with_attributes::<VaroneError>(py, message, attributes)
}

/// `VaroneError` for an orientation or pose the wrist's inverse kinematics refuses; `limit` is
/// [`WristIkError::reason_name`], as `nurse-ctl varone ik --json` reports it.
pub(crate) fn wrist_ik(py: Python<'_>, why: &WristIkError, index: Option<Vec<usize>>) -> PyErr {
    varone_error(
        py,
        at_index(why.to_string(), index.as_ref()),
        Some(why.reason_name()),
        wrist_ik_details(py, why),
        index,
    )
}

/// `VaroneError` for four numbers that are not an orientation (`non_finite`, `not_unit`).
pub(crate) fn quaternion(
    py: Python<'_>,
    why: &QuaternionError,
    index: Option<Vec<usize>>,
) -> PyErr {
    let details = (|| {
        let d = PyDict::new(py);
        if let QuaternionError::NotUnit { norm } = *why {
            d.set_item("norm", norm)?;
        }
        Ok(d)
    })();
    let limit = match why {
        QuaternionError::NonFinite => "non_finite",
        QuaternionError::NotUnit { .. } => "not_unit",
    };
    varone_error(
        py,
        at_index(why.to_string(), index.as_ref()),
        Some(limit),
        details,
        index,
    )
}

/// `VaroneError` for a refused level, parameter or IMU stream (the controller's
/// `VaroneError`); a sample the inverse kinematics refused carries its reason as `limit`.
pub(crate) fn varone(py: Python<'_>, why: &WristError) -> PyErr {
    let d = PyDict::new(py);
    let (limit, index, filled) = match *why {
        WristError::BadCommand { value } => ("bad_command", None, d.set_item("value", value)),
        WristError::BadLevel { level, max } => (
            "bad_level",
            None,
            d.set_item("level", level).and(d.set_item("max", max)),
        ),
        WristError::BadParameter { what, value } => (
            "bad_parameter",
            None,
            d.set_item("what", what).and(d.set_item("value", value)),
        ),
        WristError::TimeNotIncreasing { index } => ("time_not_increasing", Some(index), Ok(())),
        WristError::NonFinite { index } => ("non_finite", Some(index), Ok(())),
        WristError::UnevenSampling { worst_ratio } => (
            "uneven_sampling",
            None,
            d.set_item("worst_ratio", worst_ratio),
        ),
        WristError::Inverse { index, error } => {
            return varone_error(
                py,
                why.to_string(),
                Some(error.reason_name()),
                wrist_ik_details(py, &error),
                Some(vec![index]),
            );
        }
        WristError::Analysis(e) => match e {
            AnalysisError::TooFewSamples { count, min } => (
                "too_few_samples",
                None,
                d.set_item("count", count).and(d.set_item("min", min)),
            ),
            AnalysisError::LengthMismatch { .. } => ("length_mismatch", None, Ok(())),
            AnalysisError::NotPositive { what, value } => (
                "not_positive",
                None,
                d.set_item("what", what).and(d.set_item("value", value)),
            ),
        },
    };
    // The controller's message already names the sample.
    varone_error(
        py,
        why.to_string(),
        Some(limit),
        filled.map(|()| d),
        index.map(|i| vec![i]),
    )
}
