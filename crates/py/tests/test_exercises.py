"""The exercise library: list, customise, sample."""

import numpy as np
import pytest

import nurse


def test_library_matches_nurse_ctl(nurse_ctl):
    status, doc = nurse_ctl("exercise", "list")
    assert status == 0
    ours = nurse.exercises()
    assert [e["name"] for e in ours] == [e["name"] for e in doc] == ["shoulder", "elbow", "figure-eight", "circle"]
    for a, b in zip(ours, doc):
        assert a["description"] == b["description"]
        assert a["period_s"] == b["duration_s"]


def test_figure_eight_as_in_the_controller_doc():
    play = nurse.Exercise("figure-eight", repetitions=3)
    assert play.duration_s == 24.0
    s = play.sample(100.0)
    n = len(s["t_s"])
    assert n == 2401 and s["t_s"][-1] == 24.0
    assert s["f_mm"].shape == s["angles_rad"].shape == (n, 2)
    # At rest at the start, at the left tip (half-width 150 mm about the centre (0, 424)).
    np.testing.assert_allclose(s["rates_rad_s"][0], [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(s["f_mm"][0], [-150.0, 424.0], atol=1e-9)
    assert s["f_mm"][:, 0].max() == pytest.approx(150.0, abs=0.5)
    # The joint set-points are the inverse kinematics of the samples.
    g = nurse.Geometry.prototype()
    np.testing.assert_allclose(g.inverse(s["f_mm"]), s["angles_rad"], atol=1e-12)
    # And the velocity is the derivative of the position.
    v = np.gradient(s["f_mm"], s["t_s"], axis=0)
    np.testing.assert_allclose(v[1:-1], s["velocity_mm_s"][1:-1], atol=2.0)


def test_customisation_mirrors_the_left_arm():
    right = nurse.Exercise("shoulder", centre_mm=(50.0, 450.0)).sample(50.0)
    left = nurse.Exercise("shoulder", centre_mm=(50.0, 450.0), side="left").sample(50.0)
    np.testing.assert_allclose(left["f_mm"][:, 0], 100.0 - right["f_mm"][:, 0], atol=1e-9)
    np.testing.assert_allclose(left["f_mm"][:, 1], right["f_mm"][:, 1], atol=1e-9)
    e = nurse.Exercise("circle", scale=0.5, period_s=4.0, repetitions=2, upper_arm_mm=300.0)
    assert e.duration_s == 8.0
    assert e.params["scale"] == 0.5 and e.params["upper_arm_mm"] == 300.0


def test_an_exercise_out_of_the_workspace_names_the_limit():
    with pytest.raises(nurse.ExerciseError) as e:
        nurse.Exercise("circle", centre_mm=(0.0, 850.0))
    assert e.value.limit in nurse.LIMIT_NAMES
    assert e.value.t_s >= 0.0 and e.value.sample >= 0
    assert len(e.value.point_mm) == 2
    with pytest.raises(nurse.ExerciseError, match="unknown exercise"):
        nurse.Exercise("figure_eight")
    with pytest.raises(nurse.ExerciseError, match="scale"):
        nurse.Exercise("circle", scale=-1.0)


def test_the_dose_is_checked_once_as_nurse_ctl_checks_it():
    # The dose's one check (Dose::new): the value and the limit named with this module's
    # keywords; a count no 32-bit integer holds refused, not wrapped.
    with pytest.raises(nurse.ExerciseError, match=r"exercise circle: scale 0\.000000001 is below the smallest, 0\.05"):
        nurse.Exercise("circle", scale=1e-9)
    with pytest.raises(nurse.ExerciseError, match=r"repetitions 1099511627776 is outside 1\.\.=1000"):
        nurse.Exercise("circle", repetitions=2**40)
    with pytest.raises(nurse.ExerciseError, match=r"period_s 0\.01 s is shorter than the shortest repetition, 0\.1 s"):
        nurse.Exercise("circle", period_s=0.01)
