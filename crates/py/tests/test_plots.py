"""Each plot builds a figure with the expected artists and writes a PNG."""

import sqlite3

import numpy as np
import pytest
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D

import nurse
from nurse import plot

PNG = b"\x89PNG\r\n\x1a\n"


def _is_png(path):
    return path.exists() and path.read_bytes()[:8] == PNG and path.stat().st_size > 1000


def test_workspace_ti_map(tmp_path, geometry):
    out = tmp_path / "workspace.png"
    fig = plot.workspace(geometry, step_mm=10.0, path=out)
    assert _is_png(out)
    ax = fig.axes[0]
    images = [a for a in ax.get_children() if isinstance(a, AxesImage)]
    assert len(images) == 1
    ti = images[0].get_array()
    assert ti.shape == geometry.workspace(10.0).ti.shape
    assert float(np.nanmax(ti)) <= 1.0
    labels = [line.get_label() for line in ax.get_lines()]
    assert "patient's arm reach" in labels and "F (end-effector)" in labels
    assert len(fig.axes) == 2  # the map and its colour bar
    assert "TI >= 0.8" in ax.get_title()


def test_exercise_tracking_figure(tmp_path, figure_eight_run):
    out = tmp_path / "fig5.png"
    fig = plot.exercise_tracking(figure_eight_run, path=out)
    assert _is_png(out)
    assert len(fig.axes) == 5
    path_ax = fig.axes[0]
    labels = [line.get_label() for line in path_ax.get_lines()]
    assert labels == ["commanded", "measured"]
    ylabels = [ax.get_ylabel() for ax in fig.axes[1:]]
    assert ylabels == ["angle (deg)", "velocity (deg/s)", "acceleration (deg/s^2)", "|torque| (N mm)"]
    for ax in fig.axes[1:]:
        assert len(ax.get_lines()) >= 2
        assert len(ax.get_lines()[0].get_xdata()) > 10


def test_repeatability_scatter(tmp_path, repeatability_run):
    out = tmp_path / "fig13.png"
    fig = plot.repeatability(repeatability_run, path=out)
    assert _is_png(out)
    assert len(fig.axes) == 6
    assert [a.get_title()[0] for a in fig.axes[1:]] == list("ABCDE")
    attained = fig.axes[1].get_lines()[0]
    assert attained.get_label() == "attained"
    assert len(attained.get_xdata()) == np.isfinite(repeatability_run["attained_mm"][0]).all(axis=1).sum()


def test_progress_over_sessions(tmp_path):
    data = tmp_path / "data"
    # The first run creates the database; a patient is then added the way `nurse-ctl patient
    # add` stores one, and two sessions are run for them.
    nurse.simulate_exercise("circle", data_dir=data, scale=0.5, period_s=4.0)
    with sqlite3.connect(data / "nurse.sqlite3") as conn:
        conn.execute(
            "INSERT INTO patients (id, arm, upper_arm_mm, forearm_mm) VALUES ('P-001', 'right', 320, 347.5)"
        )
    runs = [nurse.simulate_exercise("circle", data_dir=data, scale=s, period_s=4.0, patient="P-001") for s in (0.5, 0.6)]
    sessions = plot.patient_sessions(data, "P-001")
    assert [s["id"] for s in sessions] == [r.result["session"] for r in runs]
    assert sessions[0]["rms_error_mm"] == pytest.approx(runs[0].result["rms_error_mm"])
    out = tmp_path / "progress.png"
    fig = plot.progress(data, "P-001", path=out)
    assert _is_png(out)
    ax = fig.axes[0]
    rms = [line for line in ax.get_lines() if line.get_label() == "circle: RMS error"]
    assert len(rms) == 1
    np.testing.assert_allclose(rms[0].get_ydata(), [r.result["rms_error_mm"] for r in runs])
    assert "2 sessions" in ax.get_title()
    assert isinstance(rms[0], Line2D)


def test_varone_tracking_figures_17_and_18(tmp_path, varone_run, varone_assessment):
    out = tmp_path / "fig17_18.png"
    fig = plot.varone_tracking(varone_run, varone_assessment, path=out)
    assert _is_png(out)
    assert len(fig.axes) == 6
    top, bottom = fig.axes[:3], fig.axes[3:]
    assert [ax.get_ylabel() for ax in top] == ["angle (deg)"] * 3
    assert [ax.get_ylabel() for ax in bottom] == ["torque (N mm)"] * 3
    flexion = nurse.varone.JOINTS.index("flexion")
    for j, ax in enumerate(top):
        lines = {line.get_label(): line for line in ax.get_lines()}
        assert list(lines) == ["prescribed", "simulated", "IMU, filtered"]
        np.testing.assert_array_equal(lines["simulated"].get_ydata(), varone_run["angles_deg"][:, j])
        np.testing.assert_array_equal(lines["IMU, filtered"].get_ydata(), varone_assessment["filtered_deg"][:, j])
        prescribed = lines["prescribed"].get_ydata()
        if j == flexion:
            np.testing.assert_array_equal(prescribed, varone_run["prescribed_deg"])
        else:
            np.testing.assert_array_equal(prescribed, varone_run["rest_deg"][j])
    assert f"RMS {varone_run['rms_error_deg']:.2f} deg" in top[flexion].get_title()
    assert f"IMU RMS {varone_assessment['rms_error_deg']:.2f} deg" in top[flexion].get_title()
    assert "lag" in top[flexion].get_title() and "RMS" not in top[0].get_title()
    for j, ax in enumerate(bottom):
        lines = {line.get_label(): line for line in ax.get_lines() if not line.get_label().startswith("_")}
        assert list(lines) == ["brake", "hand"]
        np.testing.assert_array_equal(lines["brake"].get_ydata(), varone_run["resistance_nmm"][:, j])
        np.testing.assert_array_equal(lines["hand"].get_ydata(), varone_run["hand_nmm"][:, j])
    # The flexion brake at level 6: 3 + 160 x 0.6 = 99 N mm once the joint moves.
    assert np.abs(bottom[flexion].get_lines()[0].get_ydata()).max() == pytest.approx(99.0, abs=1e-6)
    assert "levels (6, 6, 6)" in fig.get_suptitle()


def test_varone_tracking_one_joint_without_assessment(varone_run):
    fig = plot.varone_tracking(varone_run, joints=["flexion"])
    assert len(fig.axes) == 2
    assert [line.get_label() for line in fig.axes[0].get_lines()] == ["prescribed", "simulated"]


def test_five_dof_session_from_its_log(tmp_path, nurse_ctl):
    status, ride = nurse_ctl("--data-dir", tmp_path, "exercise", "run", "circle", "--varone-levels", "0,0,6")
    assert status == 0, ride
    log = nurse.read_log(ride["log"])
    out = tmp_path / "fivedof.png"
    fig = plot.five_dof_session(log, path=out)
    assert _is_png(out)
    assert len(fig.axes) == 4
    plane, error, wrist, current = fig.axes
    lines = {line.get_label(): line for line in plane.get_lines()}
    assert list(lines) == ["F commanded", "F measured", "handgrip"]
    grip = log["channels"]["/varone/grip"]
    np.testing.assert_array_equal(lines["handgrip"].get_xdata(), grip["x_mm"])
    assert len(grip["x_mm"]) == ride["varone"]["samples"]
    # One clock: the wrist's samples lie inside NURSE's cycles on the same time axis.
    t_nurse = np.asarray(log["channels"]["/end_effector"]["t_s"])
    t_wrist = np.asarray(wrist.get_lines()[1].get_xdata())
    assert t_nurse[0] <= t_wrist[0] and t_wrist[-1] <= t_nurse[-1] + 1e-9
    assert error.get_shared_x_axes().joined(error, current)
    simulated = np.asarray(wrist.get_lines()[1].get_ydata())
    prescribed = np.asarray(wrist.get_lines()[0].get_ydata())
    rms = float(np.sqrt(np.mean((simulated - prescribed) ** 2)))
    assert rms == pytest.approx(ride["varone"]["rms_error_deg"], rel=1e-9)
    assert [line.get_label() for line in current.get_lines()] == ["M1", "M2"]
    assert all(np.all(np.asarray(line.get_ydata()) >= 0.0) for line in current.get_lines())
    assert "flexion at levels 0,0,6" in fig.get_suptitle()


@pytest.fixture(scope="module")
def assisted_run(tmp_path_factory):
    """A weak patient who tries (1 N) at level 50: help and effort both show."""
    return nurse.simulate_exercise(
        "figure-eight",
        data_dir=tmp_path_factory.mktemp("assisted"),
        assist=50,
        sim_patient="strength=1,seed=7",
    )


def test_assisted_run_plots_assistance_and_effort(tmp_path, assisted_run):
    out = tmp_path / "assist.png"
    fig = plot.assisted_run(assisted_run, path=out)
    assert _is_png(out)
    assert len(fig.axes) == 2
    forces, work = fig.axes
    assert [ax.get_ylabel() for ax in fig.axes] == ["force at F (N)", "positive work on F (J)"]
    labels = [line.get_label() for line in forces.get_lines()]
    assert labels == ["patient (estimated)", "patient (true)", "robot", "robot's help", "assist_force_n"]
    a = assisted_run.result["assist"]
    limit = forces.get_lines()[4]
    assert np.allclose(limit.get_ydata(), a["assist_force_n"])
    robot = np.asarray(forces.get_lines()[2].get_ydata())
    assert len(robot) > 300 and np.nanmax(robot) <= a["assist_force_n"] + 1e-6
    # The help is the level's share at most (50 % of assist_force_n), and this patient needs it.
    help_n = np.asarray(forces.get_lines()[3].get_ydata())
    assert 0.1 < np.nanmax(help_n) <= 0.5 * a["assist_force_n"] + 1e-6
    # Over the exercise only: it starts at 0 and lasts the time the patient took.
    x = np.asarray(work.get_lines()[0].get_xdata())
    assert x[0] == pytest.approx(0.0, abs=0.05)
    assert x[-1] == pytest.approx(assisted_run.result["duration_s"], abs=0.1)
    assert [line.get_label() for line in work.get_lines()] == ["patient", "robot's help"]
    patient_j, help_j = (float(line.get_ydata()[-1]) for line in work.get_lines())
    # The work each did, near the run's own figures (the law's velocity is a cycle's
    # difference of the counts, the plot's a gradient of the logged positions).
    assert patient_j == pytest.approx(a["patient_work_j"], rel=0.2)
    assert help_j == pytest.approx(a["robot_work_j"], rel=0.2)
    assert "level 50" in fig._suptitle.get_text()


def test_assisted_run_refuses_a_passive_run(figure_eight_run):
    with pytest.raises(ValueError, match="not an assisted run"):
        plot.assisted_run(figure_eight_run)
