"""Runs on the simulated device, their logs, and the MCAP reader against the mcap package."""

import json

import numpy as np
import pytest

import nurse


def test_figure_eight_run_has_its_time_series(figure_eight_run):
    run = figure_eight_run
    r = run.result
    assert r["exercise"] == "figure-eight" and r["duration_s"] == 8.0
    # The result comes over as Python objects (pythonize): the two motors' figures a tuple of
    # dicts, counts ints, the session's number an int.
    assert isinstance(r["joints"], tuple) and len(r["joints"]) == 2
    assert all(isinstance(j, dict) and isinstance(j["peak_torque_nmm"], float) for j in r["joints"])
    assert isinstance(r["samples"], int) and r["samples"] > 0
    assert isinstance(r["session"], (int, type(None))) and r["patient"] is None
    assert r["stopped"] in ("completed", "fault", "estop")
    assert run.log.exists() and (run.data_dir / "nurse.sqlite3").exists()
    s = run.series
    n = len(s["t_s"])
    assert n > 10 and np.all(np.diff(s["t_s"]) > 0)
    for key in ("theta_commanded_rad", "theta_measured_rad", "velocity_rad_s", "acceleration_rad_s2",
                "f_commanded_mm", "f_measured_mm", "current_a", "torque_nmm"):
        assert s[key].shape == (n, 2), key
    # The measured F is the forward kinematics of the measured angles.
    g = nurse.Geometry.prototype()
    np.testing.assert_allclose(g.forward_f(s["theta_measured_rad"]), s["f_measured_mm"], atol=1e-6)
    # Torque is the logged current times the configured torque constant, and its peak is the
    # result's peak torque.
    k = float(s["configuration"]["device.torque_nmm_per_a"])
    np.testing.assert_allclose(s["torque_nmm"], s["current_a"] * k)
    assert (s["current_a"][np.isfinite(s["current_a"])] >= 0).all()
    if r["stopped"] == "completed":
        t0, t1 = s["exercise_window_s"]
        assert t1 - t0 == pytest.approx(8.0, abs=0.5)
        inside = (s["t_s"] >= t0) & (s["t_s"] <= t1)
        err = s["error_mm"][inside]
        assert np.sqrt(np.mean(err**2)) == pytest.approx(r["rms_error_mm"], rel=0.05)
    peak = np.nanmax(s["torque_nmm"], axis=0)
    for j in range(2):
        assert peak[j] >= r["joints"][j]["peak_torque_nmm"] - 1e-6


def test_read_log_agrees_with_the_mcap_package(figure_eight_run):
    from mcap.reader import make_reader

    log = nurse.read_log(figure_eight_run.log)
    with open(figure_eight_run.log, "rb") as f:
        reader = make_reader(f)
        theirs = {}
        for _, channel, message in reader.iter_messages():
            theirs.setdefault(channel.topic, []).append((message.log_time, json.loads(message.data)))
        f.seek(0)
        meta = {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}
    assert set(theirs) == set(log["channels"])
    measured = log["channels"]["/joints/measured"]
    rows = theirs["/joints/measured"]
    np.testing.assert_array_equal(measured["log_time_ns"], [t for t, _ in rows])
    np.testing.assert_array_equal(measured["theta1_deg"], [d["theta1_deg"] for _, d in rows])
    np.testing.assert_array_equal(measured["theta2_counts"], [d["theta2_counts"] for _, d in rows])
    status = log["channels"]["/board/status"]
    expected = [np.nan if d["current_a"] is None else d["current_a"] for _, d in theirs["/board/status"]]
    np.testing.assert_array_equal(status["current_a"], expected)
    modes = log["channels"]["/mode"]
    assert modes["mode"] == [d["mode"] for _, d in theirs["/mode"]]
    assert log["metadata"] == meta
    assert log["metadata"]["configuration"]["run"] == "figure-eight"


def test_a_broken_log_raises_log_error(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file")
    with pytest.raises(nurse.LogError):
        nurse.read_log(bad)
    with pytest.raises(nurse.LogError):
        nurse.read_log(tmp_path / "missing.mcap")


def test_refused_input_raises_simulation_error(tmp_path):
    with pytest.raises(nurse.SimulationError) as e:
        nurse.simulate_exercise("circle", data_dir=tmp_path, centre_mm=(0.0, 850.0))
    assert e.value.refused
    assert e.value.limit in nurse.LIMIT_NAMES
    with pytest.raises(nurse.SimulationError) as e:
        nurse.simulate_exercise("no-such-exercise", data_dir=tmp_path)
    assert e.value.refused and e.value.limit is None
    # The library checks every value itself: what the command line's parser would refuse is
    # refused here too, naming the value, and nothing runs.
    for bad, named in [
        (dict(scale=float("nan")), "--scale NaN is not a finite number"),
        (dict(period_s=float("inf")), "--duration inf is not a finite number"),
        (dict(repetitions=0), "--repeat 0"),
    ]:
        with pytest.raises(nurse.SimulationError, match=named) as e:
            nurse.simulate_exercise("circle", data_dir=tmp_path, **bad)
        assert e.value.refused
    for bad, named in [
        (dict(cycles=1), "--cycles 1"),
        (dict(speed_deg_s=float("nan")), "--speed NaN"),
        (dict(load_kg=-1.0), "--load-kg -1"),
    ]:
        with pytest.raises(nurse.SimulationError, match=named) as e:
            nurse.simulate_repeatability(data_dir=tmp_path, **bad)
        assert e.value.refused
    logs = tmp_path / "logs"
    assert not logs.exists() or not any(logs.iterdir()), "a refused run left a log"


def test_repeatability_points(repeatability_run):
    rep = repeatability_run
    assert rep["names"] == ["A", "B", "C", "D", "E"]
    np.testing.assert_array_equal(rep["targets_mm"][0], [-496.0, 700.0])
    assert rep["attained_mm"].shape == (5, 3, 2)
    result = rep["result"]
    assert result["cycles"] == 3
    for k, p in enumerate(result["positions"]):
        i = rep["names"].index(p["name"])
        pts = rep["attained_mm"][i]
        pts = pts[np.isfinite(pts).all(axis=1)]
        mean = pts.mean(axis=0)
        assert mean == pytest.approx([p["mean_x_mm"], p["mean_y_mm"]], abs=1e-9)
        assert np.linalg.norm(mean - rep["targets_mm"][i]) == pytest.approx(p["accuracy_mm"], abs=1e-9)
    if result["stopped"] == "completed":
        assert np.isfinite(rep["attained_mm"]).all()
        assert len(result["positions"]) == 5
        # Settled within a millimetre of each target.
        assert np.abs(rep["attained_mm"] - rep["targets_mm"][:, None, :]).max() < 1.0


def test_ctrl_c_is_pythons_again_after_a_run(figure_eight_run):
    # During a run Ctrl-C is the run's emergency stop; afterwards it raises KeyboardInterrupt.
    import os
    import signal
    import time

    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(2.0)


def test_path_mode_shakes_the_joints_less_than_the_issue_allows(tmp_path):
    """The figure eight in path mode (the default) against the streamed mode, by the measure
    the streamed mode's figures were first stated in (numpy.gradient twice over the exercise's
    50 Hz samples: 6 / 16 deg/s^2 and peaks of 44 / 60 where the path needs 27): the measured
    minus the commanded acceleration stays within 5 deg/s^2 on both motors in path mode."""
    stream_config = tmp_path / "stream.toml"
    stream_config.write_text('[device]\nmotion = "stream"\n')
    path = nurse.simulate_exercise("figure-eight", data_dir=tmp_path / "path")
    stream = nurse.simulate_exercise(
        "figure-eight", data_dir=tmp_path / "stream", config=stream_config
    )
    assert path.result["stopped"] == "completed"
    assert stream.result["stopped"] == "completed"
    path_error = nurse.acceleration_error_deg_s2(path.series)
    stream_error = nurse.acceleration_error_deg_s2(stream.series)
    assert (path_error <= 5.0).all(), path_error
    # The streamed figures as first stated, within 1 deg/s^2: the measure is the same.
    assert np.allclose(stream_error, [6.0, 16.0], atol=1.0), stream_error


def test_an_assisted_run_has_its_forces_and_refuses_bad_levels(tmp_path):
    run = nurse.simulate_exercise(
        "figure-eight", data_dir=tmp_path / "assisted", assist=50, sim_patient="strength=3,seed=7"
    )
    r = run.result
    assert r["stopped"] == "completed"
    a = r["assist"]
    assert a["level"] == 50 and a["outcome"] == "completed"
    assert 0.9 < a["patient_work_share"] <= 1.0
    assert a["peak_robot_force_n"] <= a["assist_force_n"] + 1e-9
    s = run.series
    n = len(s["t_s"])
    window = s["exercise_window_s"]
    assert window is not None
    inside = (s["t_s"] > window[0] + 0.1) & (s["t_s"] < window[1] - 0.1)
    assert inside.sum() > 300
    for key in ("force_hand_n", "force_assist_n", "force_help_n", "force_true_n"):
        assert s[key].shape == (n, 2), key
        assert np.all(np.isfinite(s[key][inside])), key
    robot = np.hypot(*s["force_assist_n"][inside].T)
    assert robot.max() <= a["assist_force_n"] + 1e-6
    # The help is the level's share of the limit at most.
    assert np.hypot(*s["force_help_n"][inside].T).max() <= 0.5 * a["assist_force_n"] + 1e-6
    error = s["force_hand_n"][inside] - s["force_true_n"][inside]
    assert np.sqrt(np.mean(np.sum(error**2, axis=1))) < 1.0
    # Passive guidance has no forces at F in its log.
    passive = nurse.simulate_exercise("circle", data_dir=tmp_path / "passive")
    assert "assist" not in passive.result
    assert np.all(np.isnan(passive.series["force_hand_n"]))
    assert np.all(np.isnan(passive.series["force_help_n"]))
    for bad, named in [
        (dict(assist=150), "-100 ..= 100"),
        (dict(sim_patient="strength=99"), "strength = '99' is outside 0 ..= 50 N"),
    ]:
        with pytest.raises(nurse.SimulationError, match=named) as e:
            nurse.simulate_exercise("circle", data_dir=tmp_path / "refused", **bad)
        assert e.value.refused
