"""VARONE from Python against nurse-ctl's answers and the Rust tests' figures: the wrist's
kinematics, the simulated exercise, the assessment of its IMU stream and the refusals. Angles
are anatomical ([pronosupination, deviation, flexion], 0 at neutral; deviation = DH theta3 - 90
deg), as nurse-ctl prints them."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import nurse
import nurse.plot

#: The Rust golden snapshot of the same run (crates/sim/tests/varone_golden.rs).
GOLDEN = Path(__file__).resolve().parents[2] / "sim" / "tests" / "golden" / "varone_flexion.json"
#: Its tolerance, relative to max(|value|, 1).
GOLDEN_TOLERANCE = 1e-6

POSTURES_DEG = [(20.0, -15.0, 36.8), (-40.0, 30.0, -20.0), (80.0, 5.0, 60.0), (0.0, -45.0, 0.0), (10.0, 15.0, -32.3)]


def test_fk_matches_nurse_ctl_varone_fk(nurse_ctl):
    pose = nurse.varone.fk(np.radians(POSTURES_DEG))
    assert pose["position_mm"].shape == (5, 3) and pose["rotation"].shape == (5, 3, 3)
    for k, q in enumerate(POSTURES_DEG):
        status, doc = nurse_ctl("varone", "fk", *q)
        assert status == 0
        np.testing.assert_allclose(pose["position_mm"][k], [doc["x_mm"], doc["y_mm"], doc["z_mm"]], atol=1e-12)
        np.testing.assert_allclose(pose["quaternion"][k], doc["quaternion"], atol=1e-15)
    # The rotation's columns are orthonormal and the quaternion is the same orientation.
    r = pose["rotation"]
    np.testing.assert_allclose(np.einsum("nji,njk->nik", r, r), np.broadcast_to(np.eye(3), r.shape), atol=1e-14)
    np.testing.assert_allclose(nurse.varone.ik(pose["rotation"]), nurse.varone.ik(pose["quaternion"]), atol=1e-12)


def test_neutral_pose_worked_by_hand():
    # The Rust test's hand-worked neutral pose (DH theta3 = 90 deg): x = a1 + a2, y = a3 + a4,
    # z = d1 - a3, the grip sqrt(a2^2 + a3^2) from the pronosupination axis (x = a1, z = d1).
    p = nurse.varone.Geometry.prototype().params
    pose = nurse.varone.fk([0.0, 0.0, 0.0])
    expected = [p["a1_mm"] + p["a2_mm"], p["a3_mm"] + p["a4_mm"], p["d1_mm"] - p["a3_mm"]]
    np.testing.assert_allclose(pose["position_mm"], expected, atol=1e-12)
    assert pose["position_mm"].shape == (3,) and pose["quaternion"].shape == (4,)
    off_axis = math.hypot(pose["position_mm"][0] - p["a1_mm"], pose["position_mm"][2] - p["d1_mm"])
    assert off_axis < 10.0
    # The neutral posture is regular: its orientation gives back zeros.
    np.testing.assert_allclose(nurse.varone.ik(pose["quaternion"]), 0.0, atol=1e-12)


def test_ik_matches_nurse_ctl_varone_ik_and_its_twin(nurse_ctl):
    pose = nurse.varone.fk(np.radians(POSTURES_DEG))
    angles = nurse.varone.ik(pose["quaternion"])
    np.testing.assert_allclose(np.degrees(angles), POSTURES_DEG, atol=1e-9)
    for quaternion, q in zip(pose["quaternion"], angles):
        status, doc = nurse_ctl("varone", "ik", *quaternion.tolist())
        assert status == 0
        np.testing.assert_allclose(np.degrees(q), [doc["pronosupination_deg"], doc["deviation_deg"], doc["flexion_deg"]], atol=1e-12)
    # The twin posture (DH theta2 + pi, -theta3, theta4 + pi), chosen by the hint as nurse-ctl
    # does: DH theta3 75 deg -> -75 deg, a deviation of -165 deg.
    quaternion = pose["quaternion"][0]
    twin = nurse.varone.ik(quaternion, pronosupination_hint_rad=math.radians(170.0))
    status, doc = nurse_ctl("varone", "ik", *quaternion.tolist(), "--pronosupination-hint-deg", 170)
    np.testing.assert_allclose(np.degrees(twin), [doc["pronosupination_deg"], doc["deviation_deg"], doc["flexion_deg"]], atol=1e-12)
    assert math.degrees(twin[1]) == pytest.approx(-165.0, abs=1e-9)
    np.testing.assert_allclose(nurse.varone.fk(twin)["quaternion"], quaternion, atol=1e-12)


def test_gimbal_lock_is_refused_like_nurse_ctl(nurse_ctl):
    # -90 deg of deviation is DH theta3 = 0, the gimbal lock.
    locked = nurse.varone.fk(np.radians([17.0, -90.0, 29.0]))["quaternion"]
    status, doc = nurse_ctl("varone", "ik", *locked.tolist())
    assert status == 2 and doc["limit"] == "singular"
    good = nurse.varone.fk(np.radians([17.0, 20.0, 29.0]))["quaternion"]
    with pytest.raises(nurse.VaroneError) as e:
        nurse.varone.ik(np.stack([good, locked]))
    assert e.value.limit == doc["limit"]
    assert e.value.index == (1,)
    assert e.value.details["theta2_plus_theta4_rad"] == pytest.approx(math.radians(46.0), abs=1e-12)
    assert isinstance(e.value, nurse.NurseError)
    mixed = nurse.varone.ik(np.stack([good, locked]), strict=False)
    assert np.isfinite(mixed[0]).all() and np.isnan(mixed[1]).all()


def test_a_quaternion_that_is_not_a_unit_one_is_refused(nurse_ctl):
    status, doc = nurse_ctl("varone", "ik", 0.9, 0.1, 0.2, 0.3)
    assert status == 2 and "quaternion norm" in doc["error"]
    with pytest.raises(nurse.VaroneError) as e:
        nurse.varone.ik([[1.0, 0.0, 0.0, 0.0], [0.9, 0.1, 0.2, 0.3]])
    assert e.value.limit == "not_unit" and e.value.index == (1,)
    assert e.value.details["norm"] == pytest.approx(math.sqrt(0.95))
    mixed = nurse.varone.ik([[1.0, 0.0, 0.0, 0.0], [0.9, 0.1, 0.2, 0.3]], strict=False)
    assert np.isfinite(mixed[0]).all() and np.isnan(mixed[1]).all()
    with pytest.raises(nurse.VaroneError) as e:
        nurse.varone.ik(np.diag([1.0, 1.0, -1.0]))
    assert e.value.limit == "not_a_rotation" and e.value.index is None
    with pytest.raises(ValueError):
        nurse.varone.ik(np.zeros((2, 5)))


def test_full_pose_inverse_round_trips_and_checks_the_pose():
    rng = np.random.default_rng(3)
    q = np.stack(
        [rng.uniform(-1.2, 1.2, (2, 6)), rng.uniform(-0.6, 0.5, (2, 6)), rng.uniform(-1.2, 1.2, (2, 6))],
        axis=-1,
    )
    pose = nurse.varone.fk(q)
    back = nurse.varone.ik(pose["rotation"], position_mm=pose["position_mm"])
    assert back.shape == (2, 6, 3)
    np.testing.assert_allclose(back, q, atol=1e-9)
    # A handgrip origin 1 mm off the orientation's posture is not a pose the joints can take...
    moved = pose["position_mm"][0, 0] + [0.0, 0.0, 1.0]
    with pytest.raises(nurse.VaroneError) as e:
        nurse.varone.ik(pose["quaternion"][0, 0], position_mm=moved)
    assert e.value.limit == "pose_mismatch"
    assert e.value.details["position_error_mm"] > 0.1
    # ... unless the tolerance says it is a measurement.
    loose = nurse.varone.ik(pose["quaternion"][0, 0], position_mm=moved, tolerance=(2.0, 0.1))
    assert np.isfinite(loose).all()
    with pytest.raises(ValueError):
        nurse.varone.ik(pose["rotation"], position_mm=pose["position_mm"][0])


def test_geometry_dimensions_and_validation():
    turned = nurse.varone.Geometry(theta1_deg=30.0)
    assert turned.params["theta1_deg"] == pytest.approx(30.0)
    assert turned.params["a3_mm"] == nurse.varone.Geometry.prototype().params["a3_mm"]
    q = np.radians([10.0, 20.0, -30.0])
    a = nurse.varone.fk(q)["position_mm"]
    b = nurse.varone.fk(q, geometry=turned)["position_mm"]
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    np.testing.assert_allclose(b, [c * a[0] - s * a[1], s * a[0] + c * a[1], a[2]], atol=1e-12)
    np.testing.assert_allclose(nurse.varone.ik(nurse.varone.fk(q, geometry=turned)["quaternion"], geometry=turned), q, atol=1e-12)
    with pytest.raises(nurse.InvalidGeometryError) as e:
        nurse.varone.Geometry(a3_mm=0.0)
    assert e.value.limit == "bad_length"
    with pytest.raises(nurse.InvalidGeometryError) as e:
        nurse.varone.Geometry(theta1_deg=math.inf)
    assert e.value.limit == "bad_mount_angle"


def test_the_golden_run_and_its_assessment_match_the_rust_snapshot(varone_run, varone_assessment):
    if not GOLDEN.exists():
        pytest.skip("the Rust golden snapshot is not in this checkout")
    golden = json.loads(GOLDEN.read_text())
    r, a = varone_run, varone_assessment
    ours = {
        "samples": r["samples"],
        "true_rms_error_deg": r["rms_error_deg"],
        "assessed_rms_error_deg": a["rms_error_deg"],
        "lag_s": a["lag_s"],
        "amplitude_deg": a["amplitude_deg"],
        "sparc": a["sparc"],
        "flexion_rom_deg": a["rom_deg"][2],
        "peak_resistance_nmm": r["peak_resistance_nmm"].tolist(),
        "peak_hand_nmm": r["peak_hand_nmm"].tolist(),
        "hand_work_j": r["hand_work_j"],
        "dissipated_j": r["dissipated_j"],
    }
    assert set(ours) == set(golden)
    for key, expected in golden.items():
        got = np.asarray(ours[key], dtype=float)
        scale = np.maximum(np.abs(got), 1.0)
        assert (np.abs(got - np.asarray(expected)) <= GOLDEN_TOLERANCE * scale).all(), (key, got, expected)


def test_run_arrays_are_consistent(varone_run):
    r = varone_run
    n = r["samples"]
    assert n == 631 and r["t_s"].shape == (n,)
    for key, width in [("imu_quaternion", 4), ("imu_rate_rad_s", 3), ("angles_deg", 3), ("rates_rad_s", 3), ("resistance_nmm", 3), ("hand_nmm", 3)]:
        assert r[key].shape == (n, width), key
    np.testing.assert_allclose(r["t_s"], np.arange(n) / 100.0, atol=1e-12)
    np.testing.assert_allclose(r["prescribed_deg"], 30.0 * np.cos(2.0 * r["t_s"]), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(r["imu_quaternion"], axis=1), 1.0, atol=1e-12)
    assert r["levels"] == (6, 6, 6)
    np.testing.assert_allclose(r["duty"], math.sqrt(0.6), atol=1e-15)
    np.testing.assert_allclose(r["rest_deg"], [0.0, 0.0, 0.0], atol=1e-12)
    # The summary is made of the rows.
    err = r["angles_deg"][:, 2] - r["prescribed_deg"]
    assert r["rms_error_deg"] == pytest.approx(math.sqrt(np.mean(err**2)), rel=1e-12)
    np.testing.assert_allclose(r["peak_resistance_nmm"], np.abs(r["resistance_nmm"]).max(axis=0), rtol=1e-15)
    # The brakes' torques are the resistance law at the true rates.
    np.testing.assert_allclose(nurse.varone.resistance_nmm(r["rates_rad_s"], 6), r["resistance_nmm"], rtol=1e-12, atol=1e-12)
    assert (r["resistance_nmm"] * r["rates_rad_s"] <= 1e-12).all()  # they only take energy
    assert 0.0 < r["dissipated_j"] < r["hand_work_j"]


def test_simulate_and_assess_match_nurse_ctl(tmp_path, nurse_ctl):
    log = tmp_path / "wrist.mcap"
    status, doc = nurse_ctl(
        "varone", "simulate", "--motion", "pronosupination", "--level", 3, "--duration", 4, "--noise-deg", 0.1, "--log", log
    )
    assert status == 0
    run = nurse.varone.simulate("pronosupination", 3, duration_s=4.0, noise_deg=0.1)
    assert run["samples"] == doc["samples"] == 401
    assert run["rms_error_deg"] == pytest.approx(doc["rms_error_deg"], rel=1e-12)
    assert run["hand_work_j"] == pytest.approx(doc["hand_work_j"], rel=1e-12)
    for j, joint in enumerate(doc["joints"]):
        assert joint["joint"] == nurse.varone.JOINTS[j]
        assert run["peak_resistance_nmm"][j] == pytest.approx(joint["peak_resistance_nmm"], rel=1e-12)
        assert run["peak_hand_nmm"][j] == pytest.approx(joint["peak_hand_torque_nmm"], rel=1e-12)
        assert run["angles_deg"][:, j].min() == pytest.approx(joint["min_deg"], abs=1e-12)
    # The log's channels hold the same rows.
    channels = nurse.read_log(log)["channels"]
    joints, imu = channels["/varone/joints"], channels["/varone/imu"]
    np.testing.assert_allclose(joints["pronosupination_deg"], run["angles_deg"][:, 0], atol=1e-12)
    np.testing.assert_allclose(joints["prescribed_deg"], run["prescribed_deg"], atol=1e-12)
    logged_q = np.stack([imu[f"orientation.{c}"] for c in "wxyz"], axis=-1)
    np.testing.assert_allclose(logged_q, run["imu_quaternion"], atol=1e-15)
    # varone.log_series reads the log back into varone.simulate's arrays, torques included.
    series = nurse.varone.log_series(log)
    for key in ["t_s", "imu_quaternion", "imu_rate_rad_s", "angles_deg", "prescribed_deg", "resistance_nmm", "hand_nmm", "rest_deg"]:
        assert series[key].shape == run[key].shape, key
        np.testing.assert_allclose(series[key], run[key], rtol=1e-12, atol=1e-12, err_msg=key)
    assert series["motion"] == "pronosupination" and series["levels"] == (3, 3, 3)
    assert series["amplitude_deg"] == 30.0 and series["rate_prescribed_rad_s"] == 2.0
    fig = nurse.plot.varone_tracking(series)
    assert len(fig.axes) == 6
    # nurse-ctl's assessment of its log and ours of the in-process stream agree.
    status, assessed = nurse_ctl("varone", "assess", log)
    assert status == 0 and assessed["motion"] == "pronosupination"
    a = nurse.varone.assess(run["t_s"], run["imu_quaternion"], run["imu_rate_rad_s"], motion="pronosupination")
    for key in ["samples", "rms_error_deg", "max_error_deg", "rms_error_raw_deg", "amplitude_deg", "offset_deg", "lag_s", "sparc", "sparc_cutoff_hz", "held_samples"]:
        assert a[key] == pytest.approx(assessed[key], rel=1e-9, abs=1e-12), key
    for j, joint in enumerate(assessed["joints"]):
        assert a["rom_deg"][j] == pytest.approx(joint["rom_deg"], rel=1e-9, abs=1e-12)
        assert a["min_deg"][j] == pytest.approx(joint["min_deg"], rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("motion,level", [("flexion", 8), ("pronosupination", 2)])
def test_assessment_of_a_noisy_imu_within_the_rust_tolerance(motion, level):
    # crates/sim/tests/varone.rs: 0.2 deg orientation and 1 deg/s gyro noise, seed 7, 6.4 s;
    # filtered angles within 0.15 deg RMS and 1 deg at worst of the truth, the tracking RMS
    # within 0.1 deg of the true one, more than 55 deg of range on the exercised joint.
    r = nurse.varone.simulate(motion, level, duration_s=6.4, noise_deg=0.2, gyro_noise_deg_s=1.0, seed=7)
    a = nurse.varone.assess(r["t_s"], r["imu_quaternion"], r["imu_rate_rad_s"], motion=motion)
    j = nurse.varone.JOINTS.index(motion)
    error = np.abs(a["filtered_deg"] - r["angles_deg"])
    assert (np.sqrt(np.mean(error**2, axis=0)) < 0.15).all()
    assert (error.max(axis=0) < 1.0).all()
    assert abs(a["rms_error_deg"] - r["rms_error_deg"]) < 0.1
    assert a["rom_deg"][j] > 55.0
    np.testing.assert_allclose(a["rom_deg"], a["max_deg"] - a["min_deg"], atol=1e-12)
    np.testing.assert_allclose(a["prescribed_deg"], r["prescribed_deg"], atol=1e-12)
    assert a["samples"] == r["samples"] and a["rate_hz"] == pytest.approx(100.0)
    assert a["sparc"] < 0.0 and a["held_samples"] == 0


@pytest.mark.parametrize("motion", ["pronosupination", "flexion"])
def test_a_higher_level_means_more_error_and_more_torque(motion):
    j = nurse.varone.JOINTS.index(motion)
    runs = [nurse.varone.simulate(motion, level, duration_s=3.2) for level in (0, 5, 10)]
    rms = [r["rms_error_deg"] for r in runs]
    brake = [r["peak_resistance_nmm"][j] for r in runs]
    hand = [r["peak_hand_nmm"][j] for r in runs]
    assert rms[0] < rms[1] < rms[2]
    assert brake[0] < brake[1] < brake[2]
    assert rms[0] < 0.3  # the grip on the pronosupination axis: little inertia at level 0
    assert hand[2] > hand[0]
    assessed = [nurse.varone.assess(r["t_s"], r["imu_quaternion"], r["imu_rate_rad_s"], motion=motion)["rms_error_deg"] for r in runs]
    assert assessed[0] < assessed[1] < assessed[2]


def test_seeded_noise_repeats():
    a = nurse.varone.simulate("deviation", 3, duration_s=0.5, noise_deg=0.2, gyro_noise_deg_s=1.0, seed=42)
    b = nurse.varone.simulate("deviation", 3, duration_s=0.5, noise_deg=0.2, gyro_noise_deg_s=1.0, seed=42)
    c = nurse.varone.simulate("deviation", 3, duration_s=0.5, noise_deg=0.2, gyro_noise_deg_s=1.0, seed=43)
    np.testing.assert_array_equal(a["imu_quaternion"], b["imu_quaternion"])
    assert not np.array_equal(a["imu_quaternion"], c["imu_quaternion"])
    # The noise is on the readings only: the truth is the same.
    np.testing.assert_array_equal(a["angles_deg"], c["angles_deg"])


def test_recovered_angles_are_exact_away_from_the_gimbal_lock():
    # crates/sim/tests/varone.rs: exact readings give back the angles within 1e-6 deg; deviation
    # swings +-30 deg about neutral, 60 deg or more from the lock at -90, so nothing is held.
    for motion in nurse.varone.JOINTS:
        r = nurse.varone.simulate(motion, 4, duration_s=3.2)
        angles, held = nurse.varone.recover_angles(r["imu_quaternion"])
        worst = np.abs(np.degrees(angles) - r["angles_deg"]).max()
        assert worst < 1e-6, motion
        assert held.dtype == np.bool_ and not held.any()


def test_resistance_law():
    w = np.array([[0.0, 0.0, 0.0], [1.0, -1.0, 1.0], [-0.5, 0.5, -0.5]])
    off = nurse.varone.resistance_nmm(w, 0)
    full = nurse.varone.resistance_nmm(w, nurse.varone.MAX_LEVEL)
    np.testing.assert_array_equal(full[0], 0.0)  # no torque at rest
    assert (full * w <= 0.0).all() and (np.abs(full) >= np.abs(off)).all()
    # Friction at full current: bearing 3 + brake 160 N mm on flexion, 3 + 120 on deviation.
    assert full[1, 2] == pytest.approx(-163.0, rel=1e-9)
    assert full[1, 1] == pytest.approx(123.0, rel=1e-9)
    # Eddy drag on pronosupination, 100 N mm s/rad at full current, plus 3 N mm of bearing.
    assert full[1, 0] == pytest.approx(-103.0, rel=1e-9)
    assert full[2, 0] == pytest.approx(53.0, rel=1e-9)
    per_joint = nurse.varone.resistance_nmm(w, levels=(0, 0, 10))
    np.testing.assert_array_equal(per_joint[:, 2], full[:, 2])
    np.testing.assert_array_equal(per_joint[:, :2], off[:, :2])


def test_refusals():
    with pytest.raises(nurse.VaroneError) as e:
        nurse.varone.simulate("flexion", 11)
    assert e.value.limit == "bad_level" and e.value.details == {"level": 11, "max": 10}
    with pytest.raises(ValueError, match="pronosupination, deviation, flexion"):
        nurse.varone.simulate("supination")
    with pytest.raises(nurse.SimulationError) as e:
        nurse.varone.simulate("flexion", duration_s=1.0, rate_hz=300.0)
    assert e.value.refused and "imu_rate_hz" in str(e.value)
    r = nurse.varone.simulate("flexion", 2, duration_s=0.5)
    t, q, w = r["t_s"], r["imu_quaternion"], r["imu_rate_rad_s"]
    with pytest.raises(nurse.VaroneError) as e:
        nurse.varone.assess(t[:5], q[:5], w[:5])
    assert e.value.limit == "too_few_samples" and e.value.details["min"] == 16
    t_bad = t.copy()
    t_bad[20] = t_bad[19]
    with pytest.raises(nurse.VaroneError) as e:
        nurse.varone.assess(t_bad, q, w)
    assert e.value.limit == "time_not_increasing" and e.value.index == (20,)
    with pytest.raises(nurse.VaroneError) as e:
        nurse.varone.assess(t, q * 1.1, w)
    assert e.value.limit == "not_unit" and e.value.index == (0,)
    with pytest.raises(ValueError):
        nurse.varone.assess(t, q[:-1], w)


def test_prescribed_motion():
    p = nurse.varone.prescribed("deviation", t_s=[[0.0, math.pi / 4.0], [math.pi / 2.0, math.pi]])
    assert p["joint"] == "deviation" and p["amplitude_deg"] == 30.0 and p["rate_rad_s"] == 2.0
    assert p["period_s"] == pytest.approx(math.pi)
    np.testing.assert_allclose(p["rest_deg"], [0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(p["angle_deg"], [[30.0, 0.0], [-30.0, 30.0]], atol=1e-12)
    assert "angle_deg" not in nurse.varone.prescribed()


def test_varone_is_a_submodule_and_the_flat_names_still_resolve():
    from nurse import varone

    assert nurse.varone is varone and varone.fk.__module__ == "nurse.varone"
    assert varone.Geometry.__module__ == "nurse.varone"
    assert varone.JOINTS == ["pronosupination", "deviation", "flexion"] and varone.MAX_LEVEL == 10
    assert not any(name.startswith("varone_") or name.startswith("VARONE_") for name in nurse.__all__)
    for old, new in [("varone_fk", "fk"), ("VaroneGeometry", "Geometry"), ("VARONE_JOINTS", "JOINTS"),
                     ("varone_log_series", "log_series")]:
        with pytest.warns(DeprecationWarning, match=f"nurse.varone.{new}"):
            assert getattr(nurse, old) is getattr(varone, new)
    with pytest.raises(AttributeError):
        nurse.varone_no_such_function


def test_varone_fk_outputs_are_fresh_c_arrays():
    q = np.radians(np.array(POSTURES_DEG))
    q.flags.writeable = False
    pose = nurse.varone.fk(q)
    for key, tail in [("position_mm", (3,)), ("rotation", (3, 3)), ("quaternion", (4,)), ("wrist_point_mm", (3,))]:
        a = pose[key]
        assert a.shape == (len(POSTURES_DEG), *tail) and a.flags.c_contiguous and a.flags.writeable, key
        assert not np.shares_memory(a, q), key
    # Row by row, the batch gives what one posture at a time gives.
    for i, row in enumerate(q):
        np.testing.assert_array_equal(nurse.varone.fk(row)["quaternion"], pose["quaternion"][i])
