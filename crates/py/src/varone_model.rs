//! `nurse.varone`'s model functions as numpy: the geometric Jacobian, the Lagrangian terms
//! M, V and G (the paper's equations (9) and (10)-(22)), and the 5-DoF chain of VARONE riding
//! on NURSE's F. Thin wrappers over `nurse_kinematics::varone`; angles anatomical
//! (`[pronosupination, deviation, flexion]`, rad), rates and torques in the same joint order
//! (the anatomical and DH angles differ by a constant, so their rates are the same).

use numpy::{AllowTypeChange, PyArrayLikeDyn};
use nurse_kinematics::varone::{AnatomicalAngles, Mat3, VaroneGeometry, WristDynamics};
use nurse_kinematics::{Geometry, JointAngles};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{Blocks, map_all, map_rows};
use crate::errors;
use crate::geometry::PyGeometry;
use crate::varone::PyVaroneGeometry;

/// A 3x3 matrix's entries row by row.
fn rows3(m: &Mat3) -> [f64; 9] {
    core::array::from_fn(|k| m[(k / 3, k % 3)])
}

fn wrist_of(geometry: Option<PyRef<'_, PyVaroneGeometry>>) -> VaroneGeometry {
    geometry.map_or(VaroneGeometry::PROTOTYPE, |g| g.inner())
}

/// The geometric Jacobian of the handgrip origin for anatomical angles `angles_rad` (..., 3):
/// a dict of `linear` (..., 3, 3), mm/rad, and `angular` (..., 3, 3), the joint axes as
/// columns, both in VARONE's base frame with columns `[pronosupination, deviation, flexion]`
/// (`VaroneGeometry::jacobian`).
#[pyfunction(name = "jacobian")]
#[pyo3(signature = (angles_rad, *, geometry=None))]
pub(crate) fn varone_jacobian<'py>(
    py: Python<'py>,
    angles_rad: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    geometry: Option<PyRef<'py, PyVaroneGeometry>>,
) -> PyResult<Bound<'py, PyDict>> {
    let input = Blocks::from_array_like(&angles_rad, &[3], "angles_rad")?;
    let g = wrist_of(geometry);
    let outputs = [input.output(py, &[3, 3]), input.output(py, &[3, 3])];
    map_all(py, input.rows::<3>(), &outputs, |&a| {
        let j = g.jacobian(AnatomicalAngles::from_array(a).to_dh());
        let mut out = [0.0; 18];
        out[..9].copy_from_slice(&rows3(&j.linear));
        out[9..].copy_from_slice(&rows3(&j.angular));
        out
    })?;
    let d = PyDict::new(py);
    let [linear, angular] = outputs;
    d.set_item("linear", linear)?;
    d.set_item("angular", angular)?;
    Ok(d)
}

/// The Lagrangian terms of `M(q) q'' + V(q, q') + G(q) = tau` for the prototype's masses
/// (`WristDynamics::prototype`) at anatomical angles `angles_rad` (..., 3) and joint rates
/// `rates_rad_s` (..., 3, default zero): a dict of `mass_kg_mm2` (..., 3, 3), the symmetric
/// positive definite mass matrix; `velocity_nmm` (..., 3), the Coriolis and centrifugal
/// torques; `gravity_nmm` (..., 3), the torques gravity (NURSE's -Z) puts on the joints.
#[pyfunction(name = "dynamics")]
#[pyo3(signature = (angles_rad, rates_rad_s=None, *, geometry=None))]
pub(crate) fn varone_dynamics<'py>(
    py: Python<'py>,
    angles_rad: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    rates_rad_s: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
    geometry: Option<PyRef<'py, PyVaroneGeometry>>,
) -> PyResult<Bound<'py, PyDict>> {
    let q = Blocks::from_array_like(&angles_rad, &[3], "angles_rad")?;
    let rates: Vec<[f64; 3]> = match &rates_rad_s {
        Some(r) => {
            let r = Blocks::from_array_like(r, &[3], "rates_rad_s")?;
            if r.lead != q.lead {
                return Err(PyValueError::new_err(format!(
                    "rates_rad_s has leading shape {:?}, angles_rad {:?}: they must match",
                    r.lead, q.lead
                )));
            }
            r.rows::<3>().to_vec()
        }
        None => vec![[0.0; 3]; q.len()],
    };
    // Each row with its rates, as one row of six for the batch.
    let rows: Vec<[f64; 6]> = q
        .rows::<3>()
        .iter()
        .zip(&rates)
        .map(|(a, w)| [a[0], a[1], a[2], w[0], w[1], w[2]])
        .collect();
    let d = WristDynamics::prototype(wrist_of(geometry));
    let outputs = [
        q.output(py, &[3, 3]),
        q.output(py, &[3]),
        q.output(py, &[3]),
    ];
    map_all(py, &rows, &outputs, |r| {
        let dh = AnatomicalAngles::new(r[0], r[1], r[2]).to_dh();
        let m = d.mass_matrix_kg_mm2(dh);
        let v = d.velocity_coupling_nmm(dh, [r[3], r[4], r[5]]);
        let g = d.gravity_nmm(dh);
        let mut out = [0.0; 15];
        out[..9].copy_from_slice(&rows3(&m));
        out[9..12].copy_from_slice(&v);
        out[12..].copy_from_slice(&g);
        out
    })?;
    let dict = PyDict::new(py);
    let [mass, velocity, gravity] = outputs;
    dict.set_item("mass_kg_mm2", mass)?;
    dict.set_item("velocity_nmm", velocity)?;
    dict.set_item("gravity_nmm", gravity)?;
    Ok(dict)
}

/// The 5-DoF chain, VARONE on NURSE's F (`VaroneGeometry::forward_on_nurse`,
/// `jacobian_on_nurse`), for `q_rad` (..., 5): NURSE's two motor angles then the wrist's three
/// anatomical angles, rad. A dict, in NURSE's frame: `position_mm` (..., 3) of the handgrip
/// origin, `rotation` (..., 3, 3) its axes as columns, and the Jacobian `linear` (..., 3, 5),
/// mm/rad, and `angular` (..., 3, 5), columns motor 1, motor 2, pronosupination, deviation,
/// flexion. Motor angles NURSE cannot take raise `UnreachableError` (NaN rows with
/// `strict=False`).
#[pyfunction(name = "on_nurse")]
#[pyo3(signature = (q_rad, *, geometry=None, nurse_geometry=None, strict=true))]
pub(crate) fn varone_on_nurse<'py>(
    py: Python<'py>,
    q_rad: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    geometry: Option<PyRef<'py, PyVaroneGeometry>>,
    nurse_geometry: Option<PyRef<'py, PyGeometry>>,
    strict: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let input = Blocks::from_array_like(&q_rad, &[5], "q_rad")?;
    let wrist = wrist_of(geometry);
    let nurse: Geometry = nurse_geometry.map_or_else(Geometry::prototype, |g| g.inner);
    let outputs = [
        input.output(py, &[3]),
        input.output(py, &[3, 3]),
        input.output(py, &[3, 5]),
        input.output(py, &[3, 5]),
    ];
    let rows = input.rows::<5>();
    map_rows(py, rows, &outputs, strict, |r| {
        let motors = JointAngles::new(r[0], r[1]);
        let q = AnatomicalAngles::new(r[2], r[3], r[4]).to_dh();
        let pose = wrist.forward_on_nurse(&nurse, motors, q)?;
        let jac = wrist.jacobian_on_nurse(&nurse, motors, q)?;
        let mut out = [0.0; 42];
        out[..3].copy_from_slice(pose.translation.vector.as_slice());
        out[3..12].copy_from_slice(&rows3(pose.rotation.matrix()));
        for k in 0..15 {
            out[12 + k] = jac.linear[(k / 5, k % 5)];
            out[27 + k] = jac.angular[(k / 5, k % 5)];
        }
        Ok(out)
    })?
    .map_err(|(i, why)| {
        errors::unreachable(py, &why, input.index_of(i), [rows[i][0], rows[i][1]])
    })?;
    let d = PyDict::new(py);
    let [position, rotation, linear, angular] = outputs;
    d.set_item("position_mm", position)?;
    d.set_item("rotation", rotation)?;
    d.set_item("linear", linear)?;
    d.set_item("angular", angular)?;
    Ok(d)
}
