"""Vectorised kinematics against nurse-ctl and the figures the Rust tests pin down."""

import math
import threading

import numpy as np
import pytest

import nurse

ISO = {"A": (-496.0, 700.0), "B": (496.0, 700.0), "C": (-496.0, 148.0), "D": (496.0, 148.0), "E": (0.0, 424.0)}


def test_inverse_matches_nurse_ctl_kin_ik(geometry, nurse_ctl):
    points = np.array(list(ISO.values()) + [(120.0, 510.0), (-300.0, 250.0)])
    angles, ti = geometry.inverse_with_ti(points)
    for (x, y), q, t in zip(points, angles, ti):
        status, doc = nurse_ctl("kin", "ik", x, y)
        assert status == 0
        assert math.degrees(q[0]) == pytest.approx(doc["theta1_deg"], abs=1e-9)
        assert math.degrees(q[1]) == pytest.approx(doc["theta2_deg"], abs=1e-9)
        assert t == pytest.approx(doc["ti"], abs=1e-12)
    sd = geometry.singularity_distance_mm(angles)
    status, doc = nurse_ctl("kin", "ik", *ISO["A"])
    assert sd[0] == pytest.approx(doc["singularity_distance_mm"], abs=1e-9)


def test_forward_matches_nurse_ctl_kin_fk(geometry, nurse_ctl):
    status, doc = nurse_ctl("kin", "fk", 120, 40)
    assert status == 0
    pose = geometry.forward(np.radians([120.0, 40.0]))
    assert set(pose) == set(doc["points"])
    for name, xy in doc["points"].items():
        np.testing.assert_allclose(pose[name], xy, atol=1e-9)
    assert geometry.transmission_index(np.radians([120.0, 40.0])) == pytest.approx(doc["ti"], abs=1e-12)


def test_unreachable_point_carries_the_limit_like_nurse_ctl(geometry, nurse_ctl):
    status, doc = nurse_ctl("kin", "ik", 2000, 0)
    assert status == 2
    with pytest.raises(nurse.UnreachableError) as e:
        geometry.inverse([[0.0, 424.0], [2000.0, 0.0]])
    assert e.value.limit == doc["limit"] == "pantograph_reach"
    assert e.value.index == (1,)
    assert e.value.value == (2000.0, 0.0)
    assert e.value.details["max_mm"] == pytest.approx(720.0)
    assert e.value.details["distance_mm"] == pytest.approx(math.hypot(2000.0, -180.0))
    assert isinstance(e.value, nurse.NurseError)


def test_joint_limit_and_assembly_mode_errors(geometry):
    with pytest.raises(nurse.UnreachableError) as e:
        geometry.forward(np.radians([[120.0, 40.0], [181.0, 120.0]]))
    assert e.value.limit == "joint_limit" and e.value.index == (1,)
    assert e.value.details["joint"] == "theta1"
    assert e.value.details["max_rad"] == pytest.approx(math.pi)
    with pytest.raises(nurse.UnreachableError) as e:
        geometry.forward_f(np.radians([40.0, 120.0]))
    assert e.value.limit == "assembly_mode" and e.value.index is None


def test_iso_9283_positions_as_in_the_rust_tests(geometry):
    q = np.degrees(geometry.inverse(np.array(list(ISO.values()))))
    a, b, c, d, e = q
    for left, right in [(a, b), (c, d)]:
        assert left[0] + right[1] == pytest.approx(180.0, abs=1e-9)
        assert left[1] + right[0] == pytest.approx(180.0, abs=1e-9)
    assert e[0] + e[1] == pytest.approx(180.0, abs=1e-9)
    assert c[0] == pytest.approx(179.703, abs=1e-3)
    assert d[1] == pytest.approx(0.297, abs=1e-3)
    assert (geometry.transmission_index(np.radians(q)) > 0.69).all()
    # Centre of the figure eight: E = (0, 241), so the links open symmetrically about 90 deg.
    delta = math.acos(241.0 / 360.0)
    np.testing.assert_allclose(np.radians(e), [math.pi / 2 + delta, math.pi / 2 - delta], atol=1e-12)


def test_shapes_round_trip_and_non_strict_nan(geometry):
    rng = np.random.default_rng(7)
    q = np.stack([rng.uniform(100, 170, (3, 50)), rng.uniform(10, 80, (3, 50))], axis=-1)
    q = np.radians(q)
    f = geometry.forward_f(q, strict=False)
    assert f.shape == (3, 50, 2)
    ok = np.isfinite(f).all(axis=-1)
    assert ok.sum() > 100
    back = geometry.inverse(f[ok])
    np.testing.assert_allclose(back, q[ok], atol=1e-7)
    assert geometry.jacobian(q).shape == (3, 50, 2, 2)
    assert geometry.transmission_index(q).shape == (3, 50)
    # A list works as well as an array; a single pair keeps no leading axis.
    assert geometry.inverse([0.0, 424.0]).shape == (2,)
    mixed = geometry.inverse([[0.0, 424.0], [5000.0, 0.0]], strict=False)
    assert np.isfinite(mixed[0]).all() and np.isnan(mixed[1]).all()
    with pytest.raises(ValueError):
        geometry.inverse(np.zeros((4, 3)))
    # Any memory layout: Fortran order, a strided view, integers.
    pts = np.array([[0, 424], [-496, 700], [496, 148]])
    expected = geometry.inverse(pts.astype(float))
    np.testing.assert_array_equal(geometry.inverse(np.asfortranarray(pts.astype(float))), expected)
    np.testing.assert_array_equal(geometry.inverse(np.repeat(pts, 2, axis=0)[::2]), expected)
    np.testing.assert_array_equal(geometry.inverse(pts), expected)


def test_outputs_are_fresh_arrays_and_inputs_are_only_read(geometry):
    points = np.array(list(ISO.values()))
    points.flags.writeable = False
    before = points.copy()
    angles, ti = geometry.inverse_with_ti(points)
    pose = geometry.forward(angles)
    outputs = [angles, ti, geometry.inverse(points), geometry.jacobian(angles), *pose.values()]
    for a in outputs:
        assert a.dtype == np.float64 and a.flags.c_contiguous and a.flags.writeable and a.flags.owndata
        assert not np.shares_memory(a, points)
    for i, a in enumerate(outputs):
        for b in outputs[i + 1:]:
            assert not np.shares_memory(a, b)
    np.testing.assert_array_equal(points, before)
    np.testing.assert_allclose(pose["F"], points, atol=1e-9)
    # A strict refusal leaves no half-written answer behind: it raises, naming the row.
    with pytest.raises(nurse.UnreachableError) as e:
        geometry.inverse_with_ti(np.concatenate([points, [[5000.0, 0.0]]]))
    assert e.value.index == (5,)
    # Empty batches keep their shape.
    assert geometry.inverse(np.zeros((0, 2))).shape == (0, 2)
    assert geometry.forward(np.zeros((3, 0, 2)))["F"].shape == (3, 0, 2)


def test_jacobian_and_ti_agree(geometry):
    q = np.radians([[128.0, 61.0], [135.0, 45.0], [90.0, 90.0]])
    j = geometry.jacobian(q)
    kh = geometry.amplification * 180.0
    ti_from_det = np.abs(np.linalg.det(j)) / kh**2
    np.testing.assert_allclose(ti_from_det, geometry.transmission_index(q), atol=1e-12)
    assert geometry.transmission_index(q)[1] == pytest.approx(1.0)
    assert geometry.transmission_index(q)[2] == pytest.approx(0.0, abs=1e-15)


def test_large_batches_release_the_gil(geometry):
    n = 200_000
    points = np.column_stack([np.linspace(-400, 400, n), np.full(n, 500.0)])
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)

    t = threading.Thread(target=count)
    t.start()
    try:
        angles = geometry.inverse(points)
    finally:
        stop.set()
        t.join()
    assert angles.shape == (n, 2)
    assert n >= nurse.DETACH_MIN_ROWS
    # The counting thread ran while the batch was computed.
    assert len(ticks) > 0


def test_geometry_validation():
    with pytest.raises(nurse.InvalidGeometryError) as e:
        nurse.Geometry(l7_mm=271.0)
    assert e.value.limit == "not_parallelogram"
    g = nurse.Geometry(pantograph_side="left")
    assert g.params["pantograph_side"] == "left"
    assert g.amplification == 4.0 and g.pivot_a_mm == (0.0, 180.0)
