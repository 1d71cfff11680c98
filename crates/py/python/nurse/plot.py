"""The NURSE papers' figures, drawn with matplotlib from the bindings' arrays.

Each function builds a new ``matplotlib.figure.Figure`` (no pyplot state, so any backend,
Agg included, works), returns it, and also saves it as a PNG when ``path`` is given.

- ``workspace``: the reachable workspace coloured by transmission index over the patient's
  arm reach (design paper figure 4, operation-safety paper figure 11).
- ``exercise_tracking``: commanded vs measured path of F, and the joint angle, velocity,
  acceleration and torque series (figure 5).
- ``repeatability``: the attained points about each of the five ISO 9283 critical positions
  (figure 13).
- ``progress``: a patient's tracking error over their sessions, from ``nurse-ctl``'s database.
- ``varone_tracking``: a VARONE exercise, prescribed vs measured wrist angle and the joint
  torques, per joint (VARONE paper figures 17 and 18).
- ``five_dof_session``: a 5-DoF session's log (VARONE riding on NURSE): F and the handgrip in
  the table plane, and on the run's one clock the error at F, the wrist's exercised joint and
  the motor currents.
- ``assisted_run``: an assisted exercise (``simulate_exercise(..., assist=LEVEL)``): the
  robot's assistance and the patient's effort at F over the exercise, as forces and as the
  positive work each has done.
"""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path
from typing import Optional, Sequence, Tuple, Union

import numpy as np
from matplotlib.figure import Figure

from nurse import _nurse
from nurse.simulation import Run

PathLike = Union[str, "os.PathLike[str]"]

#: The design paper's mean adult (``ArmModel::MEAN_ADULT``) at the default exercise centre
#: (0, 424) mm: shoulder 450 mm beyond it, 667.5 mm from shoulder to mid-hand.
MEAN_ADULT_SHOULDER_MM = (0.0, 874.0)
MEAN_ADULT_REACH_MM = 667.5

#: The database file inside a data folder (``nurse_app::data::DATABASE_FILE``).
DATABASE_FILE = "nurse.sqlite3"


def _save(fig: Figure, path: Optional[PathLike], dpi: int = 120) -> Figure:
    if path is not None:
        fig.savefig(os.fspath(path), dpi=dpi, format="png")
    return fig


def workspace(
    geometry: Optional[_nurse.Geometry] = None,
    *,
    step_mm: float = 5.0,
    workspace_map: Optional[_nurse.WorkspaceMap] = None,
    shoulder_mm: Optional[Tuple[float, float]] = MEAN_ADULT_SHOULDER_MM,
    arm_reach_mm: float = MEAN_ADULT_REACH_MM,
    pose_rad: Optional[Tuple[float, float]] = (np.radians(135.0), np.radians(45.0)),
    path: Optional[PathLike] = None,
) -> Figure:
    """The reachable set of F coloured by the transmission index, with the patient's arm
    reach (a circle of ``arm_reach_mm`` about ``shoulder_mm``; None leaves it out) and the
    linkage drawn at ``pose_rad`` (None leaves it out).

    ``workspace_map`` reuses a map from ``Geometry.workspace``; otherwise one is computed at
    ``step_mm``.
    """
    geometry = geometry or _nurse.Geometry.prototype()
    m = workspace_map or geometry.workspace(step_mm)
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    ax = fig.add_subplot()
    x, y = np.asarray(m.x_mm), np.asarray(m.y_mm)
    half = m.step_mm / 2.0
    image = ax.imshow(
        np.asarray(m.ti),
        origin="lower",
        extent=(x[0] - half, x[-1] + half, y[0] - half, y[-1] + half),
        cmap="jet",
        vmin=0.0,
        vmax=1.0,
        interpolation="nearest",
    )
    fig.colorbar(image, ax=ax, label="transmission index TI")
    ax.contour(x, y, np.asarray(m.reachable).astype(float), levels=[0.5], colors="k", linewidths=1.0)
    if shoulder_mm is not None:
        theta = np.linspace(0.0, 2.0 * np.pi, 361)
        ax.plot(
            shoulder_mm[0] + arm_reach_mm * np.cos(theta),
            shoulder_mm[1] + arm_reach_mm * np.sin(theta),
            "--",
            color="0.3",
            label="patient's arm reach",
        )
        ax.plot(*shoulder_mm, "o", color="0.3", label="shoulder")
    if pose_rad is not None:
        pose = geometry.forward(np.asarray(pose_rad, dtype=float))
        for a, b in [("O", "P1"), ("P1", "E"), ("O", "P2"), ("P2", "E"), ("A", "C"), ("B", "E"), ("E", "D"), ("C", "F")]:
            ax.plot(*np.stack([pose[a], pose[b]]).T, "-", color="w", linewidth=2.5)
            ax.plot(*np.stack([pose[a], pose[b]]).T, "-", color="k", linewidth=1.0)
        ax.plot(*pose["F"], "s", color="k", label="F (end-effector)")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm), towards the patient")
    ax.set_title(
        "Workspace and transmission index\n"
        f"TI >= 0.8 over {100.0 * m.ti_ge_0_8_fraction:.1f} % of {m.area_mm2 / 1e6:.3f} m^2"
    )
    ax.set_aspect("equal")
    ax.legend(loc="lower right", fontsize="small")
    return _save(fig, path)


def _series(run: Union[Run, dict]) -> dict:
    return run.series if isinstance(run, Run) else run


def exercise_tracking(
    run: Union[Run, dict],
    *,
    exercise_only: bool = True,
    path: Optional[PathLike] = None,
) -> Figure:
    """An exercise run: commanded vs measured path of F (left), and the angle, velocity,
    acceleration and torque of both motors against time (right).

    ``run`` is a ``Run`` or a ``log_series`` dict. With ``exercise_only`` the series are cut
    to the exercise mode (leaving out the approach to the start) when the log has it.
    Velocity and acceleration are finite differences of the measured angles; torque is the
    estimate from the boards' current readings (a magnitude), see ``log_series``.
    """
    s = _series(run)
    t = np.asarray(s["t_s"])
    keep = np.ones(t.shape, dtype=bool)
    if exercise_only and s.get("exercise_window_s"):
        t0, t1 = s["exercise_window_s"]
        keep = (t >= t0) & (t <= t1)
    fig = Figure(figsize=(12.0, 7.0), layout="constrained")
    grid = fig.add_gridspec(4, 2, width_ratios=(1.1, 1.0))
    path_ax = fig.add_subplot(grid[:, 0])
    fc, fm = np.asarray(s["f_commanded_mm"])[keep], np.asarray(s["f_measured_mm"])[keep]
    path_ax.plot(fc[:, 0], fc[:, 1], "-", color="tab:blue", label="commanded")
    path_ax.plot(fm[:, 0], fm[:, 1], "--", color="tab:red", label="measured")
    path_ax.set_xlabel("x (mm)")
    path_ax.set_ylabel("y (mm)")
    path_ax.set_aspect("equal", adjustable="datalim")
    path_ax.set_title("End-effector path")
    path_ax.legend()
    rows = [
        ("theta_measured_rad", "angle (deg)", np.degrees),
        ("velocity_rad_s", "velocity (deg/s)", np.degrees),
        ("acceleration_rad_s2", "acceleration (deg/s^2)", np.degrees),
        ("torque_nmm", "|torque| (N mm)", lambda v: v),
    ]
    tt = t[keep]
    axes = []
    for i, (key, label, convert) in enumerate(rows):
        ax = fig.add_subplot(grid[i, 1], sharex=axes[0] if axes else None)
        values = convert(np.asarray(s[key])[keep])
        ax.plot(tt, values[:, 0], color="tab:blue", label="M1 (theta1)")
        ax.plot(tt, values[:, 1], color="tab:orange", label="M2 (theta2)")
        if key == "theta_measured_rad":
            cmd = np.degrees(np.asarray(s["theta_commanded_rad"])[keep])
            ax.plot(tt, cmd[:, 0], ":", color="k", linewidth=0.8, label="commanded")
            ax.plot(tt, cmd[:, 1], ":", color="k", linewidth=0.8)
            ax.legend(fontsize="small", ncol=3)
        ax.set_ylabel(label)
        axes.append(ax)
    axes[-1].set_xlabel("run time (s)")
    return _save(fig, path)


def repeatability(rep: dict, *, path: Optional[PathLike] = None) -> Figure:
    """The ISO 9283 test of ``simulate_repeatability``: one panel with the five critical
    positions on the workspace, and one per position with the attained points as deviations
    from the commanded point (micrometres), their mean (the accuracy AP) and the circle of
    radius RP = L + 3 S about the mean (the repeatability).
    """
    names: Sequence[str] = rep["names"]
    targets = np.asarray(rep["targets_mm"])
    attained = np.asarray(rep["attained_mm"])
    figures = {p["name"]: p for p in rep["result"]["positions"]}
    fig = Figure(figsize=(12.0, 7.5), layout="constrained")
    overview = fig.add_subplot(2, 3, 1)
    overview.plot(targets[:, 0], targets[:, 1], "o", color="tab:blue")
    for name, (x, y) in zip(names, targets):
        overview.annotate(name, (x, y), textcoords="offset points", xytext=(6, 6))
    overview.set_aspect("equal", adjustable="datalim")
    overview.set_title("Critical positions")
    overview.set_xlabel("x (mm)")
    overview.set_ylabel("y (mm)")
    for k, name in enumerate(names):
        ax = fig.add_subplot(2, 3, k + 2)
        d_um = (attained[k] - targets[k]) * 1000.0
        d_um = d_um[np.isfinite(d_um).all(axis=1)]
        ax.plot(d_um[:, 0], d_um[:, 1], ".", color="tab:blue", label="attained")
        ax.plot(0.0, 0.0, "+", color="k", markersize=12, label="commanded")
        p = figures.get(name)
        if p is not None:
            mean = ((p["mean_x_mm"] - p["x_mm"]) * 1000.0, (p["mean_y_mm"] - p["y_mm"]) * 1000.0)
            ax.plot(*mean, "x", color="tab:red", label="mean")
            theta = np.linspace(0.0, 2.0 * np.pi, 181)
            r = p["repeatability_mm"] * 1000.0
            ax.plot(mean[0] + r * np.cos(theta), mean[1] + r * np.sin(theta), "-", color="tab:red", linewidth=0.8)
            ax.set_title(f"{name}: AP {p['accuracy_mm'] * 1000:.1f} um, RP {p['repeatability_mm'] * 1000:.1f} um")
        else:
            ax.set_title(name)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("dx (um)")
        ax.set_ylabel("dy (um)")
        if k == 0:
            ax.legend(fontsize="small")
    return _save(fig, path)


def patient_sessions(data_dir: PathLike, patient_id: str) -> list:
    """A patient's sessions from the ``nurse-ctl`` database in ``data_dir`` (or the database
    file itself), oldest first: dicts with id, exercise, started_at, stopped, rms_error_mm,
    max_error_mm, log_path. Read-only.
    """
    db = Path(data_dir)
    if db.is_dir():
        db = db / DATABASE_FILE
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as conn:
        conn.row_factory = sqlite3.Row
        rows = conn.execute(
            "SELECT id, exercise, started_at, stopped, rms_error_mm, max_error_mm, log_path "
            "FROM sessions WHERE patient_id = ? ORDER BY started_at, id",
            (patient_id,),
        ).fetchall()
    return [dict(r) for r in rows]


def progress(data_dir: PathLike, patient_id: str, *, path: Optional[PathLike] = None) -> Figure:
    """A patient's progress: the RMS and largest tracking error at F of each session, in
    order, one colour per exercise (sessions that stopped early hollow), as ``nurse-ctl
    session progress`` lists them.
    """
    sessions = [s for s in patient_sessions(data_dir, patient_id) if s["rms_error_mm"] is not None]
    fig = Figure(figsize=(8.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    exercises = sorted({s["exercise"] for s in sessions})
    colours = {name: f"C{i}" for i, name in enumerate(exercises)}
    for name in exercises:
        idx = [i + 1 for i, s in enumerate(sessions) if s["exercise"] == name]
        rms = [s["rms_error_mm"] for s in sessions if s["exercise"] == name]
        peak = [s["max_error_mm"] for s in sessions if s["exercise"] == name]
        done = [s["stopped"] == "completed" for s in sessions if s["exercise"] == name]
        ax.plot(idx, rms, "-", color=colours[name], label=f"{name}: RMS error")
        ax.plot(idx, peak, ":", color=colours[name], label=f"{name}: max error")
        for i, r, ok in zip(idx, rms, done):
            ax.plot(i, r, "o", color=colours[name], markerfacecolor=colours[name] if ok else "none")
    ax.set_xlabel("session")
    ax.set_ylabel("tracking error at F (mm)")
    ax.set_title(f"Progress of patient {patient_id} ({len(sessions)} sessions)")
    if sessions:
        ax.legend(fontsize="small")
        ax.set_xticks(range(1, len(sessions) + 1))
    return _save(fig, path)


#: Axis labels of the VARONE joints, in the chain's order (``nurse.varone.JOINTS``).
VARONE_JOINT_LABELS = {
    "pronosupination": "pronosupination",
    "deviation": "ulnar/radial deviation",
    "flexion": "flexion/extension",
}


def varone_tracking(
    run: dict,
    assessment: Optional[dict] = None,
    *,
    joints: Optional[Sequence[str]] = None,
    path: Optional[PathLike] = None,
) -> Figure:
    """A VARONE exercise from ``nurse.varone.simulate`` (or ``nurse.varone.log_series`` of a
    ``nurse-ctl varone simulate`` log): for each joint (columns, by default
    all three), the prescribed against the simulated angle (top row, the paper's figure 17)
    and the brake's and the hand's torque on it (bottom row, figure 18).

    The exercised joint's prescription is ``run["prescribed_deg"]``; the other joints' is
    their rest posture ``run["rest_deg"]``. The true angle and torques need the
    simulator's series (``angles_deg``, ``resistance_nmm``, ``hand_nmm``). With ``assessment`` (``nurse.varone.assess`` of
    the run's IMU stream) the angle the assessment recovered and filtered is drawn too, and
    the exercised joint's title gives its RMS error and lag.
    """
    names = list(_nurse.varone.JOINTS)
    joints = list(joints) if joints is not None else names
    t = np.asarray(run["t_s"])
    angles = np.asarray(run["angles_deg"])
    brake = np.asarray(run["resistance_nmm"])
    hand = np.asarray(run["hand_nmm"])
    motion = run["motion"]
    fig = Figure(figsize=(4.2 * len(joints) + 1.0, 6.5), layout="constrained")
    grid = fig.add_gridspec(2, len(joints))
    top: list = []
    for k, joint in enumerate(joints):
        j = names.index(joint)
        ax = fig.add_subplot(grid[0, k], sharex=top[0] if top else None)
        prescribed = None
        if joint == motion:
            prescribed = np.asarray(run["prescribed_deg"])
        elif "rest_deg" in run:
            prescribed = np.full(t.shape, float(np.asarray(run["rest_deg"])[j]))
        if prescribed is not None:
            ax.plot(t, prescribed, "-", color="k", linewidth=1.0, label="prescribed")
        ax.plot(t, angles[:, j], "--", color="tab:blue", label="simulated")
        title = VARONE_JOINT_LABELS.get(joint, joint)
        if assessment is not None:
            ta = np.asarray(assessment["t_s"]) + t[0]
            ax.plot(ta, np.asarray(assessment["filtered_deg"])[:, j], "-", color="tab:red", linewidth=0.9, label="IMU, filtered")
        if joint == motion:
            parts = []
            if "rms_error_deg" in run:
                parts.append(f"RMS {run['rms_error_deg']:.2f} deg")
            if assessment is not None:
                parts.append(f"IMU RMS {assessment['rms_error_deg']:.2f} deg, lag {assessment['lag_s']:.3f} s")
            if parts:
                title += "\n" + "; ".join(parts)
        ax.set_title(title, fontsize="medium")
        ax.set_ylabel("angle (deg)")
        if k == 0:
            ax.legend(fontsize="small")
        top.append(ax)
    for k, joint in enumerate(joints):
        j = names.index(joint)
        tax = fig.add_subplot(grid[1, k], sharex=top[0])
        tax.plot(t, brake[:, j], "-", color="tab:purple", label="brake")
        tax.plot(t, hand[:, j], "-", color="tab:green", linewidth=0.9, label="hand")
        tax.axhline(0.0, color="0.6", linewidth=0.6)
        tax.set_ylabel("torque (N mm)")
        tax.set_xlabel("time (s)")
        if k == 0:
            tax.legend(fontsize="small")
    levels = run.get("levels")
    fig.suptitle(
        f"VARONE: {motion} following {run.get('amplitude_deg', 30.0):g} cos({run.get('rate_prescribed_rad_s', 2.0):g} t) deg"
        + (f", resistance levels {tuple(levels)}" if levels is not None else "")
    )
    return _save(fig, path)


def five_dof_session(log, *, path: Optional[PathLike] = None) -> Figure:
    """A 5-DoF session from its log (``nurse-ctl exercise run NAME --varone-levels P,D,F``;
    ``log`` is the log's path or what ``nurse.read_log`` returned).

    Left: F commanded and measured and the handgrip (``/varone/grip``, NURSE's frame) in the
    table plane. Right, on the run's one clock (s): the distance between commanded and
    measured F (``/end_effector``); the wrist's exercised joint against its prescription
    (``/varone/joints``); each motor's |current| (``/board/status``).
    """
    data = log if isinstance(log, dict) else _nurse.read_log(Path(log))
    channels = data["channels"]
    ee = channels["/end_effector"]
    grip = channels["/varone/grip"]
    joints = channels["/varone/joints"]
    status = channels["/board/status"]
    ride = dict(data["metadata"].get("varone", {}))
    motion = ride.get("motion", "flexion")
    run = dict(data["metadata"].get("configuration", {})).get("run", "exercise")
    fig = Figure(figsize=(12.0, 7.0), layout="constrained")
    grid = fig.add_gridspec(3, 2, width_ratios=[1.0, 1.4])
    plane = fig.add_subplot(grid[:, 0])
    plane.plot(ee["commanded_x_mm"], ee["commanded_y_mm"], "-", color="k", linewidth=1.0, label="F commanded")
    plane.plot(ee["measured_x_mm"], ee["measured_y_mm"], "--", color="tab:blue", label="F measured")
    plane.plot(grip["x_mm"], grip["y_mm"], "-", color="tab:orange", linewidth=0.9, label="handgrip")
    plane.set_aspect("equal", adjustable="datalim")
    plane.set_xlabel("x (mm)")
    plane.set_ylabel("y (mm)")
    plane.set_title("table plane (NURSE's frame)", fontsize="medium")
    plane.legend(fontsize="small")

    error = fig.add_subplot(grid[0, 1])
    error.plot(ee["t_s"], ee["error_mm"], "-", color="tab:blue", label="error at F")
    error.set_ylabel("error at F (mm)")
    wrist = fig.add_subplot(grid[1, 1], sharex=error)
    wrist.plot(joints["t_s"], joints["prescribed_deg"], "-", color="k", linewidth=1.0, label="prescribed")
    wrist.plot(joints["t_s"], joints[f"{motion}_deg"], "--", color="tab:orange", label="simulated")
    wrist.set_ylabel(f"{VARONE_JOINT_LABELS.get(motion, motion)} (deg)")
    wrist.legend(fontsize="small")
    current = fig.add_subplot(grid[2, 1], sharex=error)
    axis = np.asarray(status["axis"])
    t = np.asarray(status["t_s"], dtype=float)
    amps = np.abs(np.asarray(status["current_a"], dtype=float))
    for k, name in enumerate(("M1", "M2")):
        mine = axis == k
        current.plot(t[mine], amps[mine], "-", linewidth=0.8, label=name)
    current.set_ylabel("|current| (A)")
    current.set_xlabel("run time (s)")
    current.legend(fontsize="small")
    levels = ride.get("levels")
    fig.suptitle(
        f"5-DoF session: {run} on NURSE, VARONE {motion}"
        + (f" at levels {levels}" if levels else "")
        + (f", {float(ride['carried_kg']):g} kg carried at F" if "carried_kg" in ride else "")
    )
    return _save(fig, path)


def assisted_run(run: Run, *, path: Optional[PathLike] = None) -> Figure:
    """Assistance and effort in an assisted exercise (``simulate_exercise(..., assist=LEVEL,
    sim_patient=SPEC)``; ``docs/assist.md``), over the exercise (``exercise_window_s``).

    Top: the size of the forces at F, N: the patient's as estimated from the motor currents
    (what the law acts on; on the simulated device also their true force), the robot's whole
    force on the patient (help, the channel's walls, the virtual drag) with its limit
    ``assist_force_n`` as a line, and its help along the path, the assistance. Bottom: the
    positive work each has done on F so far, J (force times F's measured velocity, as the law
    counts it): the patient's effort and the help's, whose ends are the result's
    ``patient_work_j`` and ``robot_work_j``. The title gives the level, how the exercise ended
    and the result's ``patient_work_share``.
    """
    assist = run.result.get("assist")
    if assist is None:
        raise ValueError("not an assisted run: simulate_exercise(..., assist=LEVEL) below 100")
    s = run.series
    window = s["exercise_window_s"]
    if window is None:
        raise ValueError("the run never reached the exercise")
    t = s["t_s"]
    inside = (t >= window[0]) & (t <= window[1])
    t_ex = t[inside] - window[0]
    velocity_mm_s = np.gradient(s["f_measured_mm"], t, axis=0)[inside]

    def magnitude(key: str) -> np.ndarray:
        return np.hypot(*s[key][inside].T)

    def positive_work_j(key: str) -> np.ndarray:
        power_w = np.nansum(s[key][inside] * velocity_mm_s, axis=1) * 1e-3
        dt = np.diff(t_ex, prepend=t_ex[0] if len(t_ex) else 0.0)
        return np.cumsum(np.clip(power_w, 0.0, None) * dt)

    fig = Figure(figsize=(9.0, 6.5), layout="constrained")
    forces = fig.add_subplot(2, 1, 1)
    forces.plot(t_ex, magnitude("force_hand_n"), "-", color="tab:green", linewidth=0.9, label="patient (estimated)")
    if np.isfinite(s["force_true_n"][inside]).any():
        forces.plot(t_ex, magnitude("force_true_n"), ":", color="tab:green", linewidth=0.9, label="patient (true)")
    forces.plot(t_ex, magnitude("force_assist_n"), "-", color="tab:purple", linewidth=0.9, label="robot")
    forces.plot(t_ex, magnitude("force_help_n"), "-", color="tab:orange", linewidth=1.2, label="robot's help")
    forces.axhline(assist["assist_force_n"], color="0.4", linestyle="--", linewidth=0.8, label="assist_force_n")
    forces.set_ylabel("force at F (N)")
    forces.legend(fontsize="small")
    work = fig.add_subplot(2, 1, 2, sharex=forces)
    work.plot(t_ex, positive_work_j("force_hand_n"), "-", color="tab:green", label="patient")
    work.plot(t_ex, positive_work_j("force_help_n"), "-", color="tab:orange", label="robot's help")
    work.set_ylabel("positive work on F (J)")
    work.set_xlabel("exercise time (s)")
    work.legend(fontsize="small")
    fig.suptitle(
        f"{run.result['exercise']} at assist level {assist['level']}: {assist['outcome']}, "
        f"the patient's share of the work {100.0 * assist['patient_work_share']:.0f} %"
    )
    return _save(fig, path)
