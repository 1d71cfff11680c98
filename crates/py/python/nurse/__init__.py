"""NURSE from Python: the arm-rehabilitation robot's kinematics, exercise library, simulated
device and run logs, the VARONE wrist (``varone_*``), with the plots of the NURSE and VARONE
papers (``nurse.plot``).

Thin bindings over the Rust workspace (``nurse-kinematics``, ``nurse-controller``, the
simulator and ``nurse-ctl``'s own command functions): every number comes from the same code
``nurse-ctl`` runs. Units are in the names: millimetres for lengths and points, radians for
angles (``nurse-ctl`` prints degrees), seconds.

>>> import nurse
>>> g = nurse.Geometry.prototype()
>>> q = g.inverse([[0.0, 424.0], [-496.0, 700.0]])   # (2, 2) motor angles, rad
>>> g.forward_f(q).round(6).tolist()
[[0.0, 424.0], [-496.0, 700.0]]

VARONE, the 3-DoF passive wrist (angles ``[theta2, theta3, theta4]``: pronosupination,
ulnar/radial deviation, flexion/extension). Its kinematics take and give radians; its
simulated runs and assessments give angle series in degrees, as its log channels do, with
``_deg`` in every such name:

>>> import numpy as np
>>> pose = nurse.varone_fk(np.radians([20.0, -15.0, 36.8]))
>>> np.degrees(nurse.varone_ik(pose["quaternion"])).round(9).tolist()
[20.0, -15.0, 36.8]
>>> run = nurse.varone_simulate("flexion", level=6, duration_s=6.3)
>>> a = nurse.varone_assess(run["t_s"], run["imu_quaternion"], run["imu_rate_rad_s"], motion="flexion")
>>> bool(abs(a["rms_error_deg"] - run["rms_error_deg"]) < 0.1)
True
"""

from nurse._nurse import (
    DETACH_MIN_ROWS,
    LIMIT_NAMES,
    VARONE_JOINTS,
    VARONE_MAX_LEVEL,
    Exercise,
    ExerciseError,
    Geometry,
    InvalidGeometryError,
    LogError,
    NurseError,
    SimulationError,
    UnreachableError,
    VaroneError,
    VaroneGeometry,
    WorkspaceMap,
    __version__,
    exercises,
    read_log,
    varone_assess,
    varone_fk,
    varone_ik,
    varone_prescribed,
    varone_recover_angles,
    varone_resistance_nmm,
    varone_simulate,
)
from nurse.simulation import (
    Run,
    log_series,
    simulate_exercise,
    simulate_repeatability,
    varone_log_series,
)

__all__ = [
    "DETACH_MIN_ROWS",
    "LIMIT_NAMES",
    "Exercise",
    "ExerciseError",
    "Geometry",
    "InvalidGeometryError",
    "LogError",
    "NurseError",
    "Run",
    "SimulationError",
    "UnreachableError",
    "VARONE_JOINTS",
    "VARONE_MAX_LEVEL",
    "VaroneError",
    "VaroneGeometry",
    "WorkspaceMap",
    "__version__",
    "exercises",
    "log_series",
    "read_log",
    "simulate_exercise",
    "simulate_repeatability",
    "varone_assess",
    "varone_fk",
    "varone_ik",
    "varone_log_series",
    "varone_prescribed",
    "varone_recover_angles",
    "varone_resistance_nmm",
    "varone_simulate",
]
