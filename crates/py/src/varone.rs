//! VARONE, the 3-DoF passive wrist: its kinematics, resistance, simulated exercise and the
//! assessment of an IMU stream, over `nurse_kinematics::varone`, `nurse_controller::varone`
//! and `nurse_sim::varone`. Nothing here computes what those crates do not.
//!
//! Angles are anatomical everywhere here (`[pronosupination, deviation, flexion]`, zero at
//! the neutral posture, deviation = DH theta3 - 90 deg: `nurse_kinematics::varone::anatomical`);
//! the DH angles stay inside the kinematics. Units as in the crates: the kinematics take and
//! give radians and millimetres; the
//! simulated runs and the assessment give their angle series in degrees (as the VARONE
//! log channels and `nurse-ctl varone ... --json` do), torques in N mm. Quaternions are
//! `[w, x, y, z]`, the handgrip frame in VARONE's base frame.

use numpy::{
    AllowTypeChange, PyArrayDyn, PyArrayLikeDyn, PyArrayMethods as _, PyUntypedArrayMethods as _,
};
use nurse_controller::varone::{
    AssessmentParams, ElectromagnetCommand, ImuSample, LevelScale, PatientResistance,
    PrescribedMotion, WristJoint, WristResistance, assess, recover_angles,
};
use nurse_kinematics::varone::{
    AnatomicalAngles, Mat3, PoseTolerance, Rotation, Transform, VaroneGeometry, VaroneParams, Vec3,
    quaternion,
};
use nurse_sim::varone::{ImuNoise, WristRunConfig, simulate_wrist};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{Blocks, F64Array, buffer, map_all, maybe_detach, to_numpy};
use crate::errors;

/// The VARONE wrist's Denavit-Hartenberg dimensions (the paper's table 2), validated on
/// construction. Lengths in mm, the mount angle theta1 in degrees; every argument left out
/// takes the prototype's value (this project's estimate for an adult hand: the paper gives
/// none). Raises `InvalidGeometryError` for a length that is not positive.
#[pyclass(name = "Geometry", module = "nurse.varone", frozen)]
pub(crate) struct PyVaroneGeometry {
    inner: VaroneGeometry,
}

impl PyVaroneGeometry {
    /// The validated geometry.
    pub(crate) fn inner(&self) -> VaroneGeometry {
        self.inner
    }
}

#[pymethods]
impl PyVaroneGeometry {
    #[new]
    #[pyo3(signature = (*, a1_mm=None, d1_mm=None, a2_mm=None, a3_mm=None, a4_mm=None, theta1_deg=None))]
    fn new(
        py: Python<'_>,
        a1_mm: Option<f64>,
        d1_mm: Option<f64>,
        a2_mm: Option<f64>,
        a3_mm: Option<f64>,
        a4_mm: Option<f64>,
        theta1_deg: Option<f64>,
    ) -> PyResult<Self> {
        let p = VaroneParams::PROTOTYPE;
        let params = VaroneParams {
            a1_mm: a1_mm.unwrap_or(p.a1_mm),
            d1_mm: d1_mm.unwrap_or(p.d1_mm),
            a2_mm: a2_mm.unwrap_or(p.a2_mm),
            a3_mm: a3_mm.unwrap_or(p.a3_mm),
            a4_mm: a4_mm.unwrap_or(p.a4_mm),
            theta1_rad: theta1_deg.map_or(p.theta1_rad, f64::to_radians),
        };
        VaroneGeometry::new(params)
            .map(|inner| Self { inner })
            .map_err(|e| errors::varone_geometry(py, &e))
    }

    /// The prototype's estimated dimensions (`VaroneParams::PROTOTYPE`).
    #[staticmethod]
    fn prototype() -> Self {
        Self {
            inner: VaroneGeometry::PROTOTYPE,
        }
    }

    /// The dimensions as keyword arguments of the constructor.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.inner.params();
        let d = PyDict::new(py);
        for (k, v) in [
            ("a1_mm", p.a1_mm),
            ("d1_mm", p.d1_mm),
            ("a2_mm", p.a2_mm),
            ("a3_mm", p.a3_mm),
            ("a4_mm", p.a4_mm),
            ("theta1_deg", p.theta1_rad.to_degrees()),
        ] {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let p = self.inner.params();
        format!(
            "varone.Geometry(a1_mm={}, d1_mm={}, a2_mm={}, a3_mm={}, a4_mm={}, theta1_deg={})",
            p.a1_mm,
            p.d1_mm,
            p.a2_mm,
            p.a3_mm,
            p.a4_mm,
            p.theta1_rad.to_degrees()
        )
    }
}

fn geometry_or_prototype(geometry: Option<PyRef<'_, PyVaroneGeometry>>) -> VaroneGeometry {
    geometry.map_or(VaroneGeometry::PROTOTYPE, |g| g.inner)
}

/// The joint of a stable name, or a `ValueError` listing the names.
fn joint_of(name: &str) -> PyResult<WristJoint> {
    WristJoint::from_name(name).ok_or_else(|| {
        let names: Vec<_> = WristJoint::ALL.iter().map(|j| j.name()).collect();
        PyValueError::new_err(format!(
            "unknown VARONE joint '{name}': the joints are {}",
            names.join(", ")
        ))
    })
}

/// The coil commands of `level` on every joint, or of the per-joint `levels`, on the default
/// scale (0 off .. 10 full current).
fn commands_of(
    py: Python<'_>,
    level: u8,
    levels: Option<[u8; 3]>,
) -> PyResult<(PatientResistance, [ElectromagnetCommand; 3])> {
    let patient = PatientResistance {
        scale: LevelScale::DEFAULT,
        levels: levels.unwrap_or([level; 3]),
    };
    let commands = patient.commands().map_err(|e| errors::varone(py, &e))?;
    Ok((patient, commands))
}

/// The entries row by row.
fn rotation_entries(r: &Rotation) -> [f64; 9] {
    let m = r.matrix();
    core::array::from_fn(|k| m[(k / 3, k % 3)])
}

/// The handgrip frame for anatomical wrist angles `[pronosupination, deviation, flexion]` in
/// rad, shape (..., 3):
/// a dict of `position_mm` (..., 3), the handgrip origin in VARONE's base frame (origin at
/// NURSE's F, NURSE's axes); `rotation` (..., 3, 3), the handgrip's axes as columns;
/// `quaternion` (..., 4), the same orientation as `[w, x, y, z]` with w >= 0 (what the IMU
/// reports and `nurse-ctl varone fk` prints); and `wrist_point_mm` (..., 3), the origin of
/// frame 3 on the flexion axis. `geometry` defaults to the prototype.
#[pyfunction(name = "fk")]
#[pyo3(signature = (angles_rad, *, geometry=None))]
pub(crate) fn varone_fk<'py>(
    py: Python<'py>,
    angles_rad: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    geometry: Option<PyRef<'py, PyVaroneGeometry>>,
) -> PyResult<Bound<'py, PyDict>> {
    let input = Blocks::from_array_like(&angles_rad, &[3], "angles_rad")?;
    let g = geometry_or_prototype(geometry);
    let keys = [
        ("position_mm", &[3][..]),
        ("rotation", &[3, 3]),
        ("quaternion", &[4]),
        ("wrist_point_mm", &[3]),
    ];
    let outputs = keys.map(|(_, tail)| input.output(py, tail));
    map_all(py, input.rows::<3>(), &outputs, |&a| {
        let q = AnatomicalAngles::from_array(a).to_dh();
        let pose = g.forward(q);
        let mut out = [0.0; 19];
        out[..3].copy_from_slice(pose.translation.vector.as_slice());
        out[3..12].copy_from_slice(&rotation_entries(&pose.rotation));
        out[12..16].copy_from_slice(&quaternion::wxyz(&quaternion::from_rotation(
            &pose.rotation,
        )));
        out[16..].copy_from_slice(g.wrist_point_mm(q).as_slice());
        out
    })?;
    let d = PyDict::new(py);
    for ((key, _), array) in keys.iter().zip(outputs) {
        d.set_item(*key, array)?;
    }
    Ok(d)
}

/// The orientations of `orientation`: quaternions `[w, x, y, z]` (..., 4), checked and
/// normalised, or rotation matrices (..., 3, 3). A quaternion that is not a unit one raises
/// when `strict`, else it is None.
fn orientations<'a>(
    py: Python<'_>,
    orientation: &'a PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    strict: bool,
) -> PyResult<(Blocks<'a>, Vec<Option<Rotation>>)> {
    if Blocks::ends_with(orientation.shape(), &[3, 3]) {
        let input = Blocks::from_array_like(orientation, &[3, 3], "orientation")?;
        let rotations = (0..input.len())
            .map(|i| {
                Some(Rotation::from_matrix_unchecked(Mat3::from_row_slice(
                    input.block(i),
                )))
            })
            .collect();
        return Ok((input, rotations));
    }
    let input = Blocks::from_array_like(orientation, &[4], "orientation")?;
    let mut rotations = Vec::with_capacity(input.len());
    for i in 0..input.len() {
        let b = input.block(i);
        match quaternion::from_wxyz(b[0], b[1], b[2], b[3]) {
            Ok(q) => rotations.push(Some(q.to_rotation_matrix())),
            Err(_) if !strict => rotations.push(None),
            Err(why) => {
                return Err(errors::quaternion(py, &why, input.index_of(i)));
            }
        }
    }
    Ok((input, rotations))
}

/// Anatomical wrist angles `[pronosupination, deviation, flexion]` in rad, shape (..., 3), for
/// handgrip orientations:
/// quaternions `[w, x, y, z]` (..., 4) or rotation matrices (..., 3, 3).
///
/// Without `position_mm` this is the orientation-only inverse (what an IMU allows,
/// `nurse-ctl varone ik`): of the two twin postures, the one whose pronosupination is nearer
/// to `pronosupination_hint_rad`. With `position_mm` (..., 3), the handgrip origin, it is the paper's
/// closed-form inverse of the whole pose, checked by the forward kinematics within
/// `tolerance` = (position mm, rotation entry), by default round-off only.
///
/// Refusals raise `VaroneError` with `limit` (`singular` at the gimbal lock, -90 deg deviation,
/// `not_a_rotation`, `deviation_out_of_reach`, `pose_mismatch`, `non_finite`, `not_unit`),
/// `details` and `index`; with `strict=False` refused rows are NaN instead.
#[pyfunction(name = "ik")]
#[pyo3(signature = (orientation, *, position_mm=None, pronosupination_hint_rad=0.0, tolerance=None, geometry=None, strict=true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn varone_ik<'py>(
    py: Python<'py>,
    orientation: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    position_mm: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
    pronosupination_hint_rad: f64,
    tolerance: Option<(f64, f64)>,
    geometry: Option<PyRef<'py, PyVaroneGeometry>>,
    strict: bool,
) -> PyResult<F64Array<'py>> {
    let g = geometry_or_prototype(geometry);
    let (input, rotations) = orientations(py, &orientation, strict)?;
    let positions = match &position_mm {
        Some(p) => {
            let p = Blocks::from_array_like(p, &[3], "position_mm")?;
            if p.lead != input.lead {
                return Err(PyValueError::new_err(format!(
                    "position_mm has leading shape {:?}, orientation {:?}: they must match",
                    p.lead, input.lead
                )));
            }
            Some(p)
        }
        None => None,
    };
    let tolerance = tolerance.map_or(PoseTolerance::EXACT, |(position_mm, rotation)| {
        PoseTolerance {
            position_mm,
            rotation,
        }
    });
    let out = input.output(py, &[3]);
    let mut guard = out.readwrite();
    let solved = buffer(&mut guard)?.as_chunks_mut::<3>().0;
    let n = rotations.len();
    maybe_detach(py, n, || {
        for (i, (rotation, slot)) in rotations.iter().zip(solved).enumerate() {
            let Some(rotation) = rotation else {
                *slot = [f64::NAN; 3];
                continue;
            };
            let result = match &positions {
                Some(p) => {
                    let t = p.block(i);
                    let target =
                        Transform::from_parts(Vec3::new(t[0], t[1], t[2]).into(), *rotation);
                    g.inverse_within(&target, tolerance)
                }
                None => g.inverse_orientation(rotation, pronosupination_hint_rad),
            };
            *slot = match result {
                Ok(q) => q.anatomical().to_array(),
                Err(why) if strict => return Err((i, why)),
                Err(_) => [f64::NAN; 3],
            };
        }
        Ok(())
    })
    .map_err(|(i, why)| errors::wrist_ik(py, &why, input.index_of(i)))?;
    drop(guard);
    Ok(out)
}

/// IMU samples from arrays `t_s` (N,), `quaternions` (N, 4) and `rates_rad_s` (N, 3).
fn imu_samples(
    py: Python<'_>,
    t_s: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    quaternions: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    rates_rad_s: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
) -> PyResult<Vec<ImuSample>> {
    let t = Blocks::from_array_like(t_s, &[], "t_s")?;
    let q = quaternion_rows(quaternions)?;
    let w = Blocks::from_array_like(rates_rad_s, &[3], "rates_rad_s")?;
    let n = q.len();
    if t.lead != [n] || w.lead != [n] {
        return Err(PyValueError::new_err(format!(
            "t_s {:?}, quaternions {:?} and rates_rad_s {:?}: they must be (N,), (N, 4) and (N, 3)",
            t.lead,
            q.shape_with(&[4]),
            w.shape_with(&[3])
        )));
    }
    let rates = (0..n).map(|i| {
        let r = w.block(i);
        Vec3::new(r[0], r[1], r[2])
    });
    samples_of(py, &t.data, &q, rates)
}

/// Quaternions of shape (N, 4).
fn quaternion_rows<'a>(
    quaternions: &'a PyArrayLikeDyn<'_, f64, AllowTypeChange>,
) -> PyResult<Blocks<'a>> {
    let q = Blocks::from_array_like(quaternions, &[4], "quaternions")?;
    if q.lead.len() != 1 {
        return Err(PyValueError::new_err(format!(
            "quaternions must have shape (N, 4), not {:?}",
            q.shape_with(&[4])
        )));
    }
    Ok(q)
}

/// Samples at times `t_s` with orientations `q` (checked unit quaternions) and gyro `rates`.
fn samples_of(
    py: Python<'_>,
    t_s: &[f64],
    q: &Blocks<'_>,
    rates: impl Iterator<Item = Vec3>,
) -> PyResult<Vec<ImuSample>> {
    t_s.iter()
        .zip(rates)
        .enumerate()
        .map(|(i, (&t_s, rate_rad_s))| {
            let b = q.block(i);
            let orientation = quaternion::from_wxyz(b[0], b[1], b[2], b[3])
                .map_err(|why| errors::quaternion(py, &why, Some(vec![i])))?;
            Ok(ImuSample {
                t_s,
                orientation,
                rate_rad_s,
            })
        })
        .collect()
}

fn angles_deg(angles: &[AnatomicalAngles]) -> Vec<f64> {
    angles
        .iter()
        .flat_map(|q| q.to_array().map(f64::to_degrees))
        .collect()
}

/// Anatomical wrist angles of a stream of handgrip orientations, sample after sample, as the
/// assessment recovers them (step 1 of `assess`): each sample's twin posture nearest
/// the previous one, pronosupination held within `near_singular_deg` of the gimbal lock,
/// unwrapped.
/// `quaternions` (N, 4) `[w, x, y, z]`. Returns `(angles_rad (N, 3), held (N,) bool)`.
#[pyfunction(name = "recover_angles")]
#[pyo3(signature = (quaternions, *, near_singular_deg=None, geometry=None))]
pub(crate) fn varone_recover_angles<'py>(
    py: Python<'py>,
    quaternions: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    near_singular_deg: Option<f64>,
    geometry: Option<PyRef<'py, PyVaroneGeometry>>,
) -> PyResult<(F64Array<'py>, Bound<'py, PyArrayDyn<bool>>)> {
    let g = geometry_or_prototype(geometry);
    let q = quaternion_rows(&quaternions)?;
    // Times and rates do not enter the recovery: the sample index stands in for the time.
    let t: Vec<f64> = (0..q.len()).map(|i| i as f64).collect();
    let samples = samples_of(py, &t, &q, std::iter::repeat(Vec3::zeros()))?;
    let near = near_singular_deg.unwrap_or(AssessmentParams::DEFAULT.near_singular_deg);
    let (angles, held) = maybe_detach(py, samples.len(), || recover_angles(&g, &samples, near))
        .map_err(|e| errors::varone(py, &e))?;
    let n = angles.len();
    let data: Vec<f64> = angles.iter().flat_map(|a| a.to_array()).collect();
    Ok((to_numpy(py, &[n, 3], data)?, to_numpy(py, &[n], held)?))
}

/// The paper's assessment of an IMU stream (`nurse-ctl varone assess`): angles through the
/// orientation inverse, a zero-phase second-order Butterworth low-pass at `cutoff_hz`, the
/// RMS against the prescribed `amplitude_deg cos(rate_rad_s t)` on the `motion` joint (t from
/// the first sample), range of motion per joint, and SPARC of the gyro's angular speed.
///
/// `t_s` (N,) s, evenly spaced; `quaternions` (N, 4) `[w, x, y, z]`; `rates_rad_s` (N, 3),
/// the gyro in the handgrip frame. Returns a dict: `motion`, `samples`, `duration_s`,
/// `rate_hz`, `cutoff_hz`, `held_samples`; `joints` (the three names) with `min_deg`,
/// `max_deg`, `rom_deg` (3,) of the filtered angles; `rms_error_deg`, `max_error_deg`,
/// `rms_error_raw_deg`, `amplitude_deg`, `offset_deg`, `lag_s` of the exercised joint;
/// `sparc`, `sparc_cutoff_hz`; and the series `t_s` (N,) from 0, `raw_deg`, `filtered_deg`
/// (N, 3) and `prescribed_deg` (N,). Raises `VaroneError` for a stream it cannot assess.
#[pyfunction(name = "assess")]
#[pyo3(signature = (t_s, quaternions, rates_rad_s, *, motion="flexion", amplitude_deg=None, rate_rad_s=None, cutoff_hz=None, near_singular_deg=None, geometry=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn varone_assess<'py>(
    py: Python<'py>,
    t_s: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    quaternions: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    rates_rad_s: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    motion: &str,
    amplitude_deg: Option<f64>,
    rate_rad_s: Option<f64>,
    cutoff_hz: Option<f64>,
    near_singular_deg: Option<f64>,
    geometry: Option<PyRef<'py, PyVaroneGeometry>>,
) -> PyResult<Bound<'py, PyDict>> {
    let joint = joint_of(motion)?;
    let g = geometry_or_prototype(geometry);
    let samples = imu_samples(py, &t_s, &quaternions, &rates_rad_s)?;
    let paper = PrescribedMotion::paper(joint);
    let motion = PrescribedMotion {
        amplitude_deg: amplitude_deg.unwrap_or(paper.amplitude_deg),
        rate_rad_s: rate_rad_s.unwrap_or(paper.rate_rad_s),
        ..paper
    };
    let defaults = AssessmentParams::DEFAULT;
    let params = AssessmentParams {
        cutoff_hz: cutoff_hz.unwrap_or(defaults.cutoff_hz),
        near_singular_deg: near_singular_deg.unwrap_or(defaults.near_singular_deg),
        ..defaults
    };
    let a = maybe_detach(py, samples.len(), || assess(&g, &samples, &motion, &params))
        .map_err(|e| errors::varone(py, &e))?;
    let n = a.t_s.len();
    let d = PyDict::new(py);
    d.set_item("motion", joint.name())?;
    d.set_item("samples", a.samples)?;
    d.set_item("duration_s", a.duration_s)?;
    d.set_item("rate_hz", a.rate_hz)?;
    d.set_item("cutoff_hz", params.cutoff_hz)?;
    d.set_item("amplitude_prescribed_deg", motion.amplitude_deg)?;
    d.set_item("rate_prescribed_rad_s", motion.rate_rad_s)?;
    d.set_item("held_samples", a.held_samples)?;
    d.set_item(
        "joints",
        WristJoint::ALL.iter().map(|j| j.name()).collect::<Vec<_>>(),
    )?;
    let range = a.range;
    d.set_item(
        "min_deg",
        to_numpy(py, &[3], range.map(|r| r.min_rad.to_degrees()).to_vec())?,
    )?;
    d.set_item(
        "max_deg",
        to_numpy(py, &[3], range.map(|r| r.max_rad.to_degrees()).to_vec())?,
    )?;
    d.set_item(
        "rom_deg",
        to_numpy(py, &[3], range.map(|r| r.span_rad().to_degrees()).to_vec())?,
    )?;
    let t = a.tracking;
    for (k, v) in [
        ("rms_error_deg", t.rms_error_deg),
        ("max_error_deg", t.max_error_deg),
        ("rms_error_raw_deg", t.rms_error_raw_deg),
        ("amplitude_deg", t.amplitude_deg),
        ("offset_deg", t.offset_deg),
        ("lag_s", t.lag_s),
        ("sparc", a.smoothness.value),
        ("sparc_cutoff_hz", a.smoothness.cutoff_hz),
    ] {
        d.set_item(k, v)?;
    }
    let prescribed: Vec<f64> = a.t_s.iter().map(|&t| a.motion.angle_deg(t)).collect();
    d.set_item("t_s", to_numpy(py, &[n], a.t_s)?)?;
    d.set_item("raw_deg", to_numpy(py, &[n, 3], angles_deg(&a.raw))?)?;
    d.set_item(
        "filtered_deg",
        to_numpy(py, &[n, 3], angles_deg(&a.filtered))?,
    )?;
    d.set_item("prescribed_deg", to_numpy(py, &[n], prescribed)?)?;
    Ok(d)
}

/// A simulated VARONE exercise (`nurse-ctl varone simulate`, without the log): the prototype
/// wrist, a healthy hand following the paper's p = 30 cos(2 t) deg on the `motion` joint (the
/// others at neutral), resistance `level` on every joint or per-joint
/// `levels` (pronosupination, deviation, flexion; 0 coils off .. 10 full current), 1 ms
/// physics steps, an IMU at `rate_hz` with optional seeded noise. Runs without the GIL.
///
/// Returns a dict of the settings (`motion`, `levels`, `duty` (3,), `duration_s`, `rate_hz`,
/// `amplitude_deg`, `rate_prescribed_rad_s`, `rest_deg` (3,)), the summary (`samples`,
/// `rms_error_deg` of the true angle, `peak_resistance_nmm`, `peak_hand_nmm` (3,),
/// `hand_work_j`, `dissipated_j`, `energy_j` (2,): start, end), and one row per IMU sample:
/// `t_s` (N,), `imu_quaternion` (N, 4) and `imu_rate_rad_s` (N, 3) as the IMU read them,
/// the truth `angles_deg`, `rates_rad_s` (N, 3), `prescribed_deg` (N,), and the torques
/// `resistance_nmm` (brakes), `hand_nmm` (N, 3).
#[pyfunction(name = "simulate")]
#[pyo3(signature = (motion="flexion", level=0, *, levels=None, duration_s=10.0, rate_hz=100.0, noise_deg=0.0, gyro_noise_deg_s=0.0, seed=1))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn varone_simulate<'py>(
    py: Python<'py>,
    motion: &str,
    level: u8,
    levels: Option<[u8; 3]>,
    duration_s: f64,
    rate_hz: f64,
    noise_deg: f64,
    gyro_noise_deg_s: f64,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let joint = joint_of(motion)?;
    let (patient, commands) = commands_of(py, level, levels)?;
    let mut config =
        WristRunConfig::prototype(PrescribedMotion::paper(joint), commands, duration_s);
    config.imu_rate_hz = rate_hz;
    config.noise = ImuNoise {
        orientation_deg: noise_deg,
        rate_deg_s: gyro_noise_deg_s,
        seed,
    };
    let run = py.detach(|| simulate_wrist(&config)).map_err(|e| {
        errors::simulation(
            py,
            &anyhow::Error::new(nurse_app::failure::Refusal::new(e.to_string())),
        )
    })?;
    let n = run.records.len();
    let (mut t, mut quat, mut gyro, mut angles, mut rates, mut prescribed, mut brake, mut hand) = (
        Vec::with_capacity(n),
        Vec::with_capacity(4 * n),
        Vec::with_capacity(3 * n),
        Vec::with_capacity(3 * n),
        Vec::with_capacity(3 * n),
        Vec::with_capacity(n),
        Vec::with_capacity(3 * n),
        Vec::with_capacity(3 * n),
    );
    for r in &run.records {
        t.push(r.imu.t_s);
        quat.extend(quaternion::wxyz(&r.imu.orientation));
        gyro.extend(r.imu.rate_rad_s.iter().copied());
        angles.extend(r.anatomical().to_degrees());
        rates.extend(r.rates_rad_s);
        prescribed.push(r.prescribed_deg);
        brake.extend(r.resistance_nmm);
        hand.extend(r.hand_nmm);
    }
    let m = &config.wrist.motion;
    let d = PyDict::new(py);
    d.set_item("motion", joint.name())?;
    let [p, dv, f] = patient.levels;
    d.set_item("levels", (p, dv, f))?;
    d.set_item(
        "duty",
        to_numpy(py, &[3], commands.map(ElectromagnetCommand::duty).to_vec())?,
    )?;
    d.set_item("duration_s", duration_s)?;
    d.set_item("rate_hz", rate_hz)?;
    d.set_item("amplitude_deg", m.amplitude_deg)?;
    d.set_item("rate_prescribed_rad_s", m.rate_rad_s)?;
    d.set_item(
        "rest_deg",
        to_numpy(py, &[3], m.rest.to_array().map(f64::to_degrees).to_vec())?,
    )?;
    d.set_item("samples", n)?;
    d.set_item("rms_error_deg", run.rms_error_deg())?;
    d.set_item(
        "peak_resistance_nmm",
        to_numpy(py, &[3], run.peak_resistance_nmm().to_vec())?,
    )?;
    d.set_item(
        "peak_hand_nmm",
        to_numpy(py, &[3], run.peak_hand_nmm().to_vec())?,
    )?;
    d.set_item("hand_work_j", run.hand_work_j)?;
    d.set_item("dissipated_j", run.dissipated_j)?;
    d.set_item("energy_j", to_numpy(py, &[2], run.energy_j.to_vec())?)?;
    d.set_item("t_s", to_numpy(py, &[n], t)?)?;
    d.set_item("imu_quaternion", to_numpy(py, &[n, 4], quat)?)?;
    d.set_item("imu_rate_rad_s", to_numpy(py, &[n, 3], gyro)?)?;
    d.set_item("angles_deg", to_numpy(py, &[n, 3], angles)?)?;
    d.set_item("rates_rad_s", to_numpy(py, &[n, 3], rates)?)?;
    d.set_item("prescribed_deg", to_numpy(py, &[n], prescribed)?)?;
    d.set_item("resistance_nmm", to_numpy(py, &[n, 3], brake)?)?;
    d.set_item("hand_nmm", to_numpy(py, &[n, 3], hand)?)?;
    Ok(d)
}

/// The prototype brakes' torques (`WristResistance::PROTOTYPE`), N mm, shape (..., 3), for
/// joint rates `[pronosupination, deviation, flexion]` in rad/s (..., 3) at resistance `level` on every
/// joint or per-joint `levels`: eddy drag on pronosupination, friction on deviation and
/// flexion, always opposing the rate.
#[pyfunction(name = "resistance_nmm")]
#[pyo3(signature = (rates_rad_s, level=0, *, levels=None))]
pub(crate) fn varone_resistance_nmm<'py>(
    py: Python<'py>,
    rates_rad_s: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    level: u8,
    levels: Option<[u8; 3]>,
) -> PyResult<F64Array<'py>> {
    let (_, commands) = commands_of(py, level, levels)?;
    let input = Blocks::from_array_like(&rates_rad_s, &[3], "rates_rad_s")?;
    let out = input.output(py, &[3]);
    let law = WristResistance::PROTOTYPE;
    map_all(py, input.rows::<3>(), std::slice::from_ref(&out), |&w| {
        law.torques_nmm(commands, w)
    })?;
    Ok(out)
}

/// The paper's prescribed motion on joint `motion` (`PrescribedMotion::paper`): a dict of
/// `joint`, `amplitude_deg`, `rate_rad_s`, `period_s` and `rest_deg` (3,), the posture the
/// other two joints hold. With `t_s` (...), also `angle_deg` (...), the exercised joint's
/// prescribed angle `amplitude_deg cos(rate_rad_s t)`.
#[pyfunction(name = "prescribed")]
#[pyo3(signature = (motion="flexion", t_s=None))]
pub(crate) fn varone_prescribed<'py>(
    py: Python<'py>,
    motion: &str,
    t_s: Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = PrescribedMotion::paper(joint_of(motion)?);
    let d = PyDict::new(py);
    d.set_item("joint", m.joint.name())?;
    d.set_item("amplitude_deg", m.amplitude_deg)?;
    d.set_item("rate_rad_s", m.rate_rad_s)?;
    d.set_item("period_s", m.period_s())?;
    d.set_item(
        "rest_deg",
        to_numpy(py, &[3], m.rest.to_array().map(f64::to_degrees).to_vec())?,
    )?;
    if let Some(t) = t_s {
        let t = Blocks::from_array_like(&t, &[], "t_s")?;
        let angle = t.output(py, &[]);
        map_all(py, t.rows::<1>(), std::slice::from_ref(&angle), |&[t]| {
            [m.angle_deg(t)]
        })?;
        d.set_item("angle_deg", angle)?;
    }
    Ok(d)
}

/// `nurse.varone`: the wrist's classes, functions and constants in a submodule of the
/// compiled module (`nurse._nurse.varone`, which `python/nurse/varone.py` re-exports).
pub(crate) fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "nurse.varone")?;
    m.add_class::<PyVaroneGeometry>()?;
    m.add_function(wrap_pyfunction!(varone_fk, &m)?)?;
    m.add_function(wrap_pyfunction!(varone_ik, &m)?)?;
    m.add_function(wrap_pyfunction!(varone_recover_angles, &m)?)?;
    m.add_function(wrap_pyfunction!(varone_assess, &m)?)?;
    m.add_function(wrap_pyfunction!(varone_simulate, &m)?)?;
    m.add_function(wrap_pyfunction!(varone_resistance_nmm, &m)?)?;
    m.add_function(wrap_pyfunction!(varone_prescribed, &m)?)?;
    m.add_function(wrap_pyfunction!(crate::varone_model::varone_jacobian, &m)?)?;
    m.add_function(wrap_pyfunction!(crate::varone_model::varone_dynamics, &m)?)?;
    m.add_function(wrap_pyfunction!(crate::varone_model::varone_on_nurse, &m)?)?;
    // The joints' stable names, in the chain's order (DH theta2, theta3, theta4).
    let joints: Vec<&str> = WristJoint::ALL.iter().map(|j| j.name()).collect();
    m.add("JOINTS", joints)?;
    m.add("MAX_LEVEL", LevelScale::DEFAULT.max_level())?;
    parent.add("varone", m)
}
