"""Type stubs of the compiled module ``nurse._nurse`` (re-exported by ``nurse``)."""

import os
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

# The compiled submodule ``varone``, typed where ``nurse.varone`` re-exports it.
from nurse import varone as varone

_F64 = NDArray[np.float64]
_PathLike = Union[str, os.PathLike[str]]

__version__: str
#: Limit names of ``WorkspaceMap.limit``'s codes, as ``nurse-ctl --json`` reports them.
LIMIT_NAMES: list[str]
#: From this many rows on, a vectorised call runs with the GIL released.
DETACH_MIN_ROWS: int

class NurseError(Exception):
    """Base class of every error raised by the nurse bindings."""

class UnreachableError(NurseError):
    """A point or a pose breaks a limit of the linkage."""

    limit: str
    """The limit's stable name: one of ``LIMIT_NAMES``."""
    details: dict[str, Any]
    """The numbers involved, keyed by name and unit (distance_mm, max_mm, joint, angle_rad, ...)."""
    index: Optional[Tuple[int, ...]]
    """Index of the offending row in the input's leading shape, None for a single value."""
    value: Tuple[float, float]
    """The offending input row (F in mm, or angles in rad)."""

class InvalidGeometryError(NurseError):
    """Link lengths or joint limits that cannot make a NURSE linkage."""

    limit: str

class ExerciseError(NurseError):
    """An exercise that cannot be built, or that leaves the workspace (then with the refused
    sample's ``limit``, ``details``, ``t_s``, ``sample`` and ``point_mm``)."""

    limit: str
    details: dict[str, Any]
    t_s: float
    sample: int
    point_mm: Tuple[float, float]

class SimulationError(NurseError):
    """A simulated run refused (``refused`` True, nothing moved) or failed."""

    limit: Optional[str]
    refused: bool

class LogError(NurseError):
    """An MCAP log that cannot be read."""

class VaroneError(NurseError):
    """A VARONE input the Rust crates refuse: an orientation or pose the wrist's inverse
    kinematics cannot solve, a quaternion that is not a unit one, a resistance level above the
    scale, or an IMU stream that cannot be assessed."""

    limit: Optional[str]
    """Stable name: for the inverse kinematics the one ``nurse-ctl varone ik --json`` reports
    (``singular``, ``not_a_rotation``, ``deviation_out_of_reach``, ``pose_mismatch``,
    ``non_finite``); ``not_unit`` (quaternion norm), ``bad_level``, ``bad_command``,
    ``bad_parameter``, ``time_not_increasing``, ``uneven_sampling``, ``too_few_samples``,
    ``not_positive``, ``length_mismatch``."""
    details: dict[str, Any]
    """The numbers involved (``theta2_plus_theta4_rad`` at the gimbal lock, ``norm``,
    ``level`` and ``max``, ``worst_ratio``, ...)."""
    index: Optional[Tuple[int, ...]]
    """Index of the offending row or sample, None when the error is about the whole input."""

class WorkspaceMap:
    """Reachable set and transmission index on a grid, arrays indexed [row, column] = [y, x]."""

    x_mm: _F64
    y_mm: _F64
    reachable: NDArray[np.bool_]
    ti: _F64
    theta1_rad: _F64
    theta2_rad: _F64
    limit: NDArray[np.int8]
    limit_names: list[str]
    step_mm: float
    points: int
    grid_points: int
    ti_min: float
    ti_mean: float
    ti_ge_0_8_fraction: float
    area_mm2: float
    bounds_mm: Tuple[float, float, float, float]

class Geometry:
    """The NURSE linkage. Lengths in mm, joint limits in degrees; angles in and out of the
    methods in radians. Vectorised methods take shape (..., 2) and keep the leading shape,
    reading a C-contiguous float64 array in place and answering in new C-contiguous arrays;
    ``strict=False`` turns refused rows into NaN instead of raising ``UnreachableError``."""

    def __init__(
        self,
        *,
        h_mm: float = 180.0,
        l5_mm: float = 180.0,
        l6_mm: float = 360.0,
        ab_mm: float = 90.0,
        l7_mm: float = 270.0,
        l8_mm: float = 90.0,
        l9_mm: float = 360.0,
        joint_min_deg: float = 0.0,
        joint_max_deg: float = 180.0,
        pantograph_side: str = "right",
    ) -> None: ...
    @staticmethod
    def prototype() -> Geometry: ...
    @property
    def params(self) -> dict[str, Any]: ...
    @property
    def amplification(self) -> float: ...
    @property
    def pivot_a_mm(self) -> Tuple[float, float]: ...
    def reach_window(self) -> Tuple[float, float, float, float]: ...
    def inverse(self, points_mm: ArrayLike, *, strict: bool = True) -> _F64:
        """(theta1, theta2) rad for F (..., 2) mm."""
    def inverse_with_ti(self, points_mm: ArrayLike, *, strict: bool = True) -> Tuple[_F64, _F64]:
        """(angles (..., 2) rad, transmission index (...))."""
    def forward(self, angles_rad: ArrayLike, *, strict: bool = True) -> dict[str, _F64]:
        """Joint points O, P1, P2, E, A, B, C, D, F, each (..., 2) mm."""
    def forward_f(self, angles_rad: ArrayLike, *, strict: bool = True) -> _F64:
        """F (..., 2) mm."""
    def jacobian(self, angles_rad: ArrayLike) -> _F64:
        """dF/dtheta (..., 2, 2) mm/rad: rows (x, y), columns (theta1, theta2)."""
    def transmission_index(self, angles_rad: ArrayLike) -> _F64:
        """|sin(theta2 - theta1)| (...)."""
    def singularity_distance_mm(self, angles_rad: ArrayLike) -> _F64:
        """Distance at F to the nearest five-bar singularity (...), mm."""
    def workspace(
        self, step_mm: float = 2.0, window: Optional[Tuple[float, float, float, float]] = None
    ) -> WorkspaceMap: ...

class Exercise:
    """A library exercise customised for a patient and accepted by the workspace check. Its dose
    (scale, centre, period, repetitions) passes the one check ``nurse-ctl`` makes first: a
    scale below 0.05, a period below 0.1 s, repetitions outside 1 to 1000 or a run longer than
    four hours raise ``ExerciseError`` naming the keyword, the value and the limit."""

    def __init__(
        self,
        name: str,
        *,
        centre_mm: Tuple[float, float] = (0.0, 424.0),
        scale: float = 1.0,
        period_s: Optional[float] = None,
        repetitions: int = 1,
        side: str = "right",
        upper_arm_mm: float = 320.0,
        forearm_mm: float = 347.5,
        shoulder_from_centre_mm: Tuple[float, float] = (0.0, 450.0),
        geometry: Optional[Geometry] = None,
        joint_margin_deg: Optional[float] = None,
    ) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def params(self) -> dict[str, Any]: ...
    def sample(self, rate_hz: float = 100.0) -> dict[str, _F64]:
        """t_s (N,), f_mm, velocity_mm_s, acceleration_mm_s2, angles_rad, rates_rad_s (N, 2)."""

def exercises() -> list[dict[str, Any]]:
    """The library: name, description, period_s, base_size."""

def run_exercise(
    name: str,
    *,
    data_dir: _PathLike,
    repetitions: Optional[int] = None,
    scale: Optional[float] = None,
    centre_mm: Optional[Tuple[float, float]] = None,
    period_s: Optional[float] = None,
    patient: Optional[str] = None,
    assist: Optional[int] = None,
    sim_patient: Optional[str] = None,
    config: Optional[_PathLike] = None,
) -> dict[str, Any]:
    """``nurse-ctl exercise run``'s ``--json`` document as Python objects (use
    ``nurse.simulate_exercise``): ``joints`` is a tuple (M1, M2) of dicts; a number JSON would
    print as null (not finite) is a float NaN here."""

def run_repeatability(
    *,
    data_dir: _PathLike,
    cycles: int = 30,
    speed_deg_s: float = 30.0,
    load_kg: float = 0.529,
    backlash_deg: float = 0.0,
    config: Optional[_PathLike] = None,
) -> dict[str, Any]:
    """result, names, targets_mm (5, 2), attained_mm (5, cycles, 2) (use ``nurse.simulate_repeatability``)."""

def read_log(path: _PathLike) -> dict[str, Any]:
    """{"channels": {topic: {field: array or list}}, "metadata": {name: {key: value}}}."""
