"""NURSE from Python: the arm-rehabilitation robot's kinematics, exercise library, simulated
device and run logs, with the plots of the NURSE papers (``nurse.plot``).

Thin bindings over the Rust workspace (``nurse-kinematics``, ``nurse-controller``, the
simulator and ``nurse-ctl``'s own command functions): every number comes from the same code
``nurse-ctl`` runs. Units are in the names: millimetres for lengths and points, radians for
angles (``nurse-ctl`` prints degrees), seconds.

>>> import nurse
>>> g = nurse.Geometry.prototype()
>>> q = g.inverse([[0.0, 424.0], [-496.0, 700.0]])   # (2, 2) motor angles, rad
>>> g.forward_f(q).round(6).tolist()
[[0.0, 424.0], [-496.0, 700.0]]
"""

from nurse._nurse import (
    DETACH_MIN_ROWS,
    LIMIT_NAMES,
    Exercise,
    ExerciseError,
    Geometry,
    InvalidGeometryError,
    LogError,
    NurseError,
    SimulationError,
    UnreachableError,
    WorkspaceMap,
    __version__,
    exercises,
    read_log,
)
from nurse.simulation import (
    Run,
    log_series,
    simulate_exercise,
    simulate_repeatability,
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
    "WorkspaceMap",
    "__version__",
    "exercises",
    "log_series",
    "read_log",
    "simulate_exercise",
    "simulate_repeatability",
]
