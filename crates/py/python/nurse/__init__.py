"""NURSE from Python: the arm-rehabilitation robot's kinematics, exercise library, simulated
device and run logs, the VARONE wrist (``nurse.varone``), with the plots of the NURSE and
VARONE papers (``nurse.plot``).

Thin bindings over the Rust workspace (``nurse-kinematics``, ``nurse-controller``, the
simulator and ``nurse-ctl``'s own command functions): every number comes from the same code
``nurse-ctl`` runs. Units are in the names: millimetres for lengths and points, radians for
angles (``nurse-ctl`` prints degrees), seconds.

>>> import nurse
>>> g = nurse.Geometry.prototype()
>>> q = g.inverse([[0.0, 424.0], [-496.0, 700.0]])   # (2, 2) motor angles, rad
>>> g.forward_f(q).round(6).tolist()
[[0.0, 424.0], [-496.0, 700.0]]

Vectorised calls read a C-contiguous float64 array in place (any other array-like is
converted once) and write their answers straight into new numpy arrays.

VARONE, the 3-DoF passive wrist, is the submodule ``nurse.varone`` (``varone.fk``,
``varone.ik``, ``varone.simulate``, ``varone.assess``, ...):

>>> import numpy as np
>>> from nurse import varone
>>> np.degrees(varone.ik(varone.fk(np.radians([20.0, -15.0, 36.8]))["quaternion"])).round(9).tolist()
[20.0, -15.0, 36.8]

The flat names of earlier releases (``nurse.varone_fk``, ``nurse.VaroneGeometry``,
``nurse.VARONE_JOINTS``, ...) still resolve, with a ``DeprecationWarning`` naming the new one.
"""

import warnings as _warnings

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
    VaroneError,
    WorkspaceMap,
    __version__,
    exercises,
    read_log,
)
from nurse.simulation import (
    Run,
    acceleration_error_deg_s2,
    log_series,
    simulate_exercise,
    simulate_repeatability,
)
from nurse import varone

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
    "VaroneError",
    "WorkspaceMap",
    "__version__",
    "exercises",
    "acceleration_error_deg_s2",
    "log_series",
    "read_log",
    "simulate_exercise",
    "simulate_repeatability",
    "varone",
]

#: The flat VARONE names of earlier releases and their places in ``nurse.varone``.
_MOVED_TO_VARONE = {
    "VARONE_JOINTS": "JOINTS",
    "VARONE_MAX_LEVEL": "MAX_LEVEL",
    "VaroneGeometry": "Geometry",
    "varone_assess": "assess",
    "varone_fk": "fk",
    "varone_ik": "ik",
    "varone_log_series": "log_series",
    "varone_prescribed": "prescribed",
    "varone_recover_angles": "recover_angles",
    "varone_resistance_nmm": "resistance_nmm",
    "varone_simulate": "simulate",
}


def __getattr__(name: str):
    new = _MOVED_TO_VARONE.get(name)
    if new is None:
        raise AttributeError(f"module 'nurse' has no attribute '{name}'")
    _warnings.warn(f"nurse.{name} is now nurse.varone.{new}", DeprecationWarning, stacklevel=2)
    return getattr(varone, new)
