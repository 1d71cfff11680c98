"""Runs on the simulated device and their time series.

``simulate_exercise`` and ``simulate_repeatability`` call the same library functions as
``nurse-ctl exercise run`` and ``nurse-ctl repeatability`` (two emulated PIC-SERVO SC boards
driving the rapier2d model over the wire protocol), then read the MCAP log the run wrote.
``log_series`` turns such a log into aligned numpy arrays (``nurse.varone.log_series`` does
the same for a ``nurse-ctl varone simulate`` log).
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Optional, Tuple, Union

import numpy as np

from nurse import _nurse

PathLike = Union[str, "os.PathLike[str]"]


@contextlib.contextmanager
def _keep_sigint() -> Iterator[None]:
    """Gives Python its Ctrl-C handler back after a run.

    During a run Ctrl-C is the run's emergency stop (as in ``nurse-ctl``: a smooth stop, then
    motors off); the Rust side installs that handler once per process, and without this
    Python would lose KeyboardInterrupt for good.
    """
    main = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGINT) if main else None
    try:
        yield
    finally:
        if main and previous is not None:
            signal.signal(signal.SIGINT, previous)


def _data_dir(data_dir: Optional[PathLike]) -> Path:
    if data_dir is not None:
        return Path(data_dir)
    return Path(tempfile.mkdtemp(prefix="nurse-sim-"))


@dataclass
class Run:
    """A simulated exercise run.

    Attributes:
        result: ``nurse-ctl exercise run --json``'s document (exercise, samples, rms_error_mm,
            max_error_mm, joints, stopped, reason, log, session, ...).
        log: the MCAP log the run wrote.
        data_dir: the data folder (database ``nurse.sqlite3`` and ``logs/``).
        series: ``log_series`` of the log.
    """

    result: dict
    log: Path
    data_dir: Path
    series: dict


def simulate_exercise(
    name: str,
    *,
    data_dir: Optional[PathLike] = None,
    repetitions: Optional[int] = None,
    scale: Optional[float] = None,
    centre_mm: Optional[Tuple[float, float]] = None,
    period_s: Optional[float] = None,
    patient: Optional[str] = None,
    assist: Optional[int] = None,
    sim_patient: Optional[str] = None,
    config: Optional[PathLike] = None,
) -> Run:
    """Plays a library exercise on the simulated device, as ``nurse-ctl --data-dir DATA_DIR
    exercise run NAME`` does (the approach to the start, then the exercise), and returns its
    result and time series.

    ``data_dir`` defaults to a new temporary folder, kept so that the log stays readable.
    Options left as None take the patient's prescription, else the library default.
    ``assist`` is ``--assist LEVEL`` (-100 to 100, ``docs/assist.md``; None: the patient's
    stored level, else 100, passive guidance) and ``sim_patient`` is ``--sim-patient SPEC``, a
    simulated patient who tries (``"strength=3,delay=0.15,seed=7"``); an assisted run's
    result has an ``assist`` block and its series the forces at F. A run that stops on a fault
    or an emergency stop still returns (``result["stopped"]`` and ``result["reason"]`` say
    so); input that would be refused raises ``SimulationError``.
    """
    folder = _data_dir(data_dir)
    with _keep_sigint():
        result = _nurse.run_exercise(
            name,
            data_dir=folder,
            repetitions=repetitions,
            scale=scale,
            centre_mm=centre_mm,
            period_s=period_s,
            patient=patient,
            assist=assist,
            sim_patient=sim_patient,
            config=None if config is None else Path(config),
        )
    log = Path(result["log"])
    return Run(result=result, log=log, data_dir=folder, series=log_series(log))


def simulate_repeatability(
    *,
    data_dir: Optional[PathLike] = None,
    cycles: int = 30,
    speed_deg_s: float = 30.0,
    load_kg: float = 0.529,
    backlash_deg: float = 0.0,
    config: Optional[PathLike] = None,
) -> dict:
    """The ISO 9283 pose test at the five critical positions A..E on the simulated device, as
    ``nurse-ctl repeatability`` runs it.

    Returns a dict: ``result`` (the ``--json`` document: accuracy and repeatability per
    position, ``log``), ``names`` (A..E), ``targets_mm`` (5, 2), ``attained_mm`` (5, cycles,
    2; NaN for visits a stopped run did not make) and ``data_dir``.
    """
    folder = _data_dir(data_dir)
    with _keep_sigint():
        out = _nurse.run_repeatability(
            data_dir=folder,
            cycles=cycles,
            speed_deg_s=speed_deg_s,
            load_kg=load_kg,
            backlash_deg=backlash_deg,
            config=None if config is None else Path(config),
        )
    out["data_dir"] = folder
    return out


def _on(t: np.ndarray, channel: dict, key: str) -> np.ndarray:
    """Channel ``key`` at times ``t`` (its own samples where they coincide, else linear
    interpolation between them; NaN if the channel has no value at all)."""
    ts, v = np.asarray(channel["t_s"]), np.asarray(channel[key], dtype=float)
    ok = np.isfinite(v)
    if not ok.any():
        return np.full(t.shape, np.nan)
    return np.interp(t, ts[ok], v[ok])


def log_series(log: Union[PathLike, dict]) -> dict:
    """A run log as time series on the measured joints' time base (one sample per control
    cycle). ``log`` is a path or what ``read_log`` returned.

    Keys (arrays of N rows; pairs are (M1, M2) or (x, y)):

    - ``t_s``: run time, s.
    - ``theta_commanded_rad``, ``theta_measured_rad`` (N, 2): motor angles.
    - ``velocity_rad_s``, ``acceleration_rad_s2`` (N, 2): first and second time derivatives
      of the measured angles by finite differences (``numpy.gradient``); the log does not
      carry rates. ``commanded_acceleration_rad_s2`` (N, 2): the commanded angles' second
      derivative, the same way.
    - ``f_commanded_mm``, ``f_measured_mm`` (N, 2) and ``error_mm`` (N,): the end-effector.
    - ``current_a`` (N, 2): each board's motor current from its CUR_SENSE reading, A. The
      reading is a magnitude, so it is never negative.
    - ``torque_nmm`` (N, 2): output torque estimated from that current,
      current x ``device.torque_nmm_per_a`` of the run's configuration (the same estimate as
      ``peak_torque_nmm`` in the run's result): a magnitude as well.
    - ``force_hand_n``, ``force_assist_n``, ``force_help_n``, ``force_true_n`` (N, 2): in an
      assisted run (``assist`` below 100) the patient's force at F estimated from the currents,
      the robot's force on the patient, the part of it that helps along the path (the
      assistance the level gives), and (on the simulated device) the patient's true force from
      the physics, N; NaN where the run has none (passive guidance, the approach).
    - ``modes``: list of (t_s, mode, reason) mode changes; ``exercise_window_s``: (start,
      end) of the exercise mode (passive or assisted), or None when the run never reached it.
    - ``configuration``: the run's settings (str -> str).
    """
    data = log if isinstance(log, dict) else _nurse.read_log(Path(log))
    channels = data["channels"]
    configuration = data["metadata"].get("configuration", {})
    measured = channels["/joints/measured"]
    command = channels.get("/joints/command", measured)
    end_effector = channels["/end_effector"]
    status = channels.get("/board/status")
    t = np.asarray(measured["t_s"], dtype=float)

    def pair(channel: dict, a: str, b: str) -> np.ndarray:
        return np.stack([_on(t, channel, a), _on(t, channel, b)], axis=-1)

    theta_measured = np.radians(pair(measured, "theta1_deg", "theta2_deg"))
    theta_commanded = np.radians(pair(command, "theta1_deg", "theta2_deg"))
    if len(t) > 1:
        velocity = np.gradient(theta_measured, t, axis=0)
        acceleration = np.gradient(velocity, t, axis=0)
        commanded_acceleration = np.gradient(np.gradient(theta_commanded, t, axis=0), t, axis=0)
    else:
        velocity = np.zeros_like(theta_measured)
        acceleration = np.zeros_like(theta_measured)
        commanded_acceleration = np.zeros_like(theta_commanded)
    current = np.full((len(t), 2), np.nan)
    if status is not None:
        axis = np.asarray(status["axis"])
        for j in range(2):
            rows = axis == j
            sub = {"t_s": np.asarray(status["t_s"])[rows], "current_a": np.asarray(status["current_a"])[rows]}
            if rows.any():
                current[:, j] = _on(t, sub, "current_a")
    torque_per_a = float(configuration.get("device.torque_nmm_per_a", "nan"))
    modes = []
    mode_channel = channels.get("/mode")
    if mode_channel is not None:
        modes = list(zip(mode_channel["t_s"].tolist(), mode_channel["mode"], mode_channel["reason"]))
    window = None
    for i, (t0, mode, _) in enumerate(modes):
        if mode in ("exercise", "assisted"):
            t1 = modes[i + 1][0] if i + 1 < len(modes) else float(t[-1]) if len(t) else t0
            window = (t0, t1)
            break
    def force(topic: str) -> np.ndarray:
        channel = channels.get(topic)
        if channel is None or not len(channel["t_s"]):
            return np.full((len(t), 2), np.nan)
        ts = np.asarray(channel["t_s"], dtype=float)
        # Only inside the channel's own span: before and after it there is no force.
        inside = (t >= ts[0]) & (t <= ts[-1])
        values = pair(channel, "x_n", "y_n")
        values[~inside] = np.nan
        return values

    return {
        "t_s": t,
        "theta_commanded_rad": theta_commanded,
        "theta_measured_rad": theta_measured,
        "velocity_rad_s": velocity,
        "acceleration_rad_s2": acceleration,
        "commanded_acceleration_rad_s2": commanded_acceleration,
        "f_commanded_mm": pair(end_effector, "commanded_x_mm", "commanded_y_mm"),
        "f_measured_mm": pair(end_effector, "measured_x_mm", "measured_y_mm"),
        "error_mm": _on(t, end_effector, "error_mm"),
        "current_a": current,
        "torque_nmm": current * torque_per_a,
        "force_hand_n": force("/force/hand"),
        "force_assist_n": force("/force/assist"),
        "force_help_n": force("/force/help"),
        "force_true_n": force("/sim/hand"),
        "modes": modes,
        "exercise_window_s": window,
        "configuration": dict(configuration),
    }


def acceleration_error_deg_s2(series: dict) -> np.ndarray:
    """RMS over the exercise (``exercise_window_s``) of the measured minus the commanded joint
    acceleration, both by ``numpy.gradient`` twice over the 50 Hz samples of ``log_series``:
    how much the joints are shaken beyond the motion asked of them, (M1, M2) in deg/s^2.

    This is a wider difference stencil than the run result's ``rms_acc_error_deg_s2`` (a central
    difference of the rates between consecutive samples), so it weighs less the velocity steps
    at each path point that a 50 Hz sampling cannot resolve; ``BENCHMARKS.md`` gives both.
    """
    window = series["exercise_window_s"]
    if window is None:
        raise ValueError("the run never reached the exercise")
    t = series["t_s"]
    inside = (t >= window[0]) & (t <= window[1])
    error = np.degrees(series["acceleration_rad_s2"] - series["commanded_acceleration_rad_s2"])
    return np.sqrt(np.mean(error[inside] ** 2, axis=0))
