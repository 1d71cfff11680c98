"""VARONE, the passive 3-DoF wrist: its kinematics, brakes, simulated exercise and the paper's
assessment of an IMU stream, over the same Rust code as ``nurse-ctl varone``.

Angles are anatomical, ``[pronosupination, deviation, flexion]`` (``JOINTS``), each zero at the
neutral posture (deviation = DH theta3 - 90 deg; the gimbal lock is at -90 deg of deviation,
``docs/device.md``). The kinematics take and give radians and millimetres; the simulated runs
and the assessment give angle series in degrees, as the VARONE log channels do, with ``_deg``
in every such name. Quaternions are ``[w, x, y, z]``, the handgrip frame in VARONE's base
frame. Refusals raise ``VaroneError`` (``nurse.VaroneError``).

>>> import numpy as np
>>> from nurse import varone
>>> pose = varone.fk(np.radians([20.0, -15.0, 36.8]))
>>> np.degrees(varone.ik(pose["quaternion"])).round(9).tolist()
[20.0, -15.0, 36.8]
>>> run = varone.simulate("flexion", level=6, duration_s=6.3)
>>> a = varone.assess(run["t_s"], run["imu_quaternion"], run["imu_rate_rad_s"], motion="flexion")
>>> bool(abs(a["rms_error_deg"] - run["rms_error_deg"]) < 0.1)
True
"""

from __future__ import annotations

from pathlib import Path
from typing import Union

import numpy as np

from nurse import _nurse
from nurse._nurse import VaroneError
from nurse.simulation import PathLike

_compiled = _nurse.varone

Geometry = _compiled.Geometry
JOINTS = _compiled.JOINTS
MAX_LEVEL = _compiled.MAX_LEVEL
fk = _compiled.fk
ik = _compiled.ik
recover_angles = _compiled.recover_angles
assess = _compiled.assess
simulate = _compiled.simulate
resistance_nmm = _compiled.resistance_nmm
prescribed = _compiled.prescribed
jacobian = _compiled.jacobian
dynamics = _compiled.dynamics
on_nurse = _compiled.on_nurse

__all__ = [
    "JOINTS",
    "MAX_LEVEL",
    "Geometry",
    "VaroneError",
    "assess",
    "dynamics",
    "fk",
    "ik",
    "jacobian",
    "log_series",
    "on_nurse",
    "prescribed",
    "recover_angles",
    "resistance_nmm",
    "simulate",
]


def log_series(log: Union[PathLike, dict]) -> dict:
    """A ``nurse-ctl varone simulate`` log (or any log with a ``/varone/imu`` channel) as the
    arrays ``simulate`` returns, ready for ``assess`` and ``nurse.plot.varone_tracking``. ``log`` is a path or what ``read_log`` returned.

    Keys: ``t_s`` (N,), ``imu_quaternion`` (N, 4) ``[w, x, y, z]``, ``imu_rate_rad_s`` (N, 3);
    when the log has the simulator's ``/varone/joints`` channel (on the IMU's time stamps),
    the truth ``angles_deg`` (N, 3), ``prescribed_deg`` (N,), ``resistance_nmm`` and
    ``hand_nmm`` (N, 3); from the log's configuration ``motion``, ``levels``,
    ``amplitude_deg``, ``rate_prescribed_rad_s`` and the prescription's ``rest_deg`` (3,);
    and ``configuration`` (str -> str).
    """
    data = log if isinstance(log, dict) else _nurse.read_log(Path(log))
    channels = data["channels"]
    configuration = dict(data["metadata"].get("configuration", {}))
    imu = channels["/varone/imu"]
    out = {
        "t_s": np.asarray(imu["t_s"], dtype=float),
        "imu_quaternion": np.stack([np.asarray(imu[f"orientation.{c}"], dtype=float) for c in "wxyz"], axis=-1),
        "imu_rate_rad_s": np.stack([np.asarray(imu[f"rate_{c}_rad_s"], dtype=float) for c in "xyz"], axis=-1),
        "configuration": configuration,
    }
    motion = configuration.get("varone.motion")
    if motion is not None:
        prescription = prescribed(motion)
        out["motion"] = motion
        out["rest_deg"] = prescription["rest_deg"]
        out["amplitude_deg"] = float(configuration.get("varone.amplitude_deg", prescription["amplitude_deg"]))
        out["rate_prescribed_rad_s"] = float(configuration.get("varone.rate_rad_s", prescription["rate_rad_s"]))
    if "varone.levels" in configuration:
        out["levels"] = tuple(int(v) for v in configuration["varone.levels"].split(","))
    joints = channels.get("/varone/joints")
    if joints is not None:
        out["angles_deg"] = np.stack([np.asarray(joints[f"{j}_deg"], dtype=float) for j in JOINTS], axis=-1)
        out["prescribed_deg"] = np.asarray(joints["prescribed_deg"], dtype=float)
        for key in ("resistance_nmm", "hand_nmm"):
            out[key] = np.stack([np.asarray(joints[f"{key}.{i}"], dtype=float) for i in range(3)], axis=-1)
    return out
