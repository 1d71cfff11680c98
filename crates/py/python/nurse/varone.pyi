"""Type stubs of ``nurse.varone`` (the compiled submodule ``nurse._nurse.varone`` and
``log_series``)."""

import os
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nurse._nurse import VaroneError as VaroneError

_F64 = NDArray[np.float64]
_PathLike = Union[str, os.PathLike[str]]

#: VARONE's joints in the chain's order (DH theta2, theta3, theta4): pronosupination, deviation,
#: flexion. The index of every (..., 3) VARONE array.
JOINTS: list[str]
#: The top of VARONE's resistance scale (0 coils off .. this, full current).
MAX_LEVEL: int

class Geometry:
    """VARONE's Denavit-Hartenberg dimensions (the paper's table 2). Lengths in mm, the mount
    angle in degrees; each argument left out takes the prototype's value (this project's
    estimate: a1 40, d1 80, a2 5, a3 5, a4 60 mm, theta1 0 deg)."""

    def __init__(
        self,
        *,
        a1_mm: Optional[float] = None,
        d1_mm: Optional[float] = None,
        a2_mm: Optional[float] = None,
        a3_mm: Optional[float] = None,
        a4_mm: Optional[float] = None,
        theta1_deg: Optional[float] = None,
    ) -> None: ...
    @staticmethod
    def prototype() -> Geometry: ...
    @property
    def params(self) -> dict[str, float]: ...

def fk(angles_rad: ArrayLike, *, geometry: Optional[Geometry] = None) -> dict[str, _F64]:
    """Handgrip frame for anatomical ``[pronosupination, deviation, flexion]`` rad (..., 3): ``position_mm`` (..., 3),
    ``rotation`` (..., 3, 3), ``quaternion`` (..., 4) ``[w, x, y, z]``, ``wrist_point_mm`` (..., 3)."""

def ik(
    orientation: ArrayLike,
    *,
    position_mm: Optional[ArrayLike] = None,
    pronosupination_hint_rad: float = 0.0,
    tolerance: Optional[Tuple[float, float]] = None,
    geometry: Optional[Geometry] = None,
    strict: bool = True,
) -> _F64:
    """Anatomical ``[pronosupination, deviation, flexion]`` rad (..., 3) for quaternions (..., 4) or rotations (..., 3, 3);
    orientation only (the twin nearest ``pronosupination_hint_rad``) or, with ``position_mm``, the
    closed-form inverse of the whole pose within ``tolerance`` (mm, rotation entry)."""

def recover_angles(
    quaternions: ArrayLike,
    *,
    near_singular_deg: Optional[float] = None,
    geometry: Optional[Geometry] = None,
) -> Tuple[_F64, NDArray[np.bool_]]:
    """(angles_rad (N, 3), held (N,)): a stream of orientations as the assessment reads it."""

def assess(
    t_s: ArrayLike,
    quaternions: ArrayLike,
    rates_rad_s: ArrayLike,
    *,
    motion: str = "flexion",
    amplitude_deg: Optional[float] = None,
    rate_rad_s: Optional[float] = None,
    cutoff_hz: Optional[float] = None,
    near_singular_deg: Optional[float] = None,
    geometry: Optional[Geometry] = None,
) -> dict[str, Any]:
    """The paper's assessment (``nurse-ctl varone assess``): motion, samples, duration_s,
    rate_hz, cutoff_hz, held_samples, joints, min_deg / max_deg / rom_deg (3,), rms_error_deg,
    max_error_deg, rms_error_raw_deg, amplitude_deg, offset_deg, lag_s, sparc,
    sparc_cutoff_hz, and t_s (N,), raw_deg, filtered_deg (N, 3), prescribed_deg (N,)."""

def simulate(
    motion: str = "flexion",
    level: int = 0,
    *,
    levels: Optional[Sequence[int]] = None,
    duration_s: float = 10.0,
    rate_hz: float = 100.0,
    noise_deg: float = 0.0,
    gyro_noise_deg_s: float = 0.0,
    seed: int = 1,
) -> dict[str, Any]:
    """A simulated exercise (``nurse-ctl varone simulate``): settings, summary (samples,
    rms_error_deg, peak_resistance_nmm, peak_hand_nmm, hand_work_j, dissipated_j, energy_j)
    and per-sample t_s, imu_quaternion (N, 4), imu_rate_rad_s, angles_deg, rates_rad_s (N, 3),
    prescribed_deg (N,), resistance_nmm, hand_nmm (N, 3)."""

def resistance_nmm(
    rates_rad_s: ArrayLike, level: int = 0, *, levels: Optional[Sequence[int]] = None
) -> _F64:
    """The prototype brakes' torques (..., 3) N mm for joint rates (..., 3) rad/s."""

def prescribed(motion: str = "flexion", t_s: Optional[ArrayLike] = None) -> dict[str, Any]:
    """The paper's prescription on ``motion``: joint, amplitude_deg, rate_rad_s, period_s,
    rest_deg (3,), and angle_deg (...) at ``t_s`` when given."""

def jacobian(angles_rad: ArrayLike, *, geometry: Optional[Geometry] = None) -> dict[str, _F64]:
    """The handgrip origin's geometric Jacobian at anatomical angles (..., 3) rad: ``linear``
    (..., 3, 3) mm/rad and ``angular`` (..., 3, 3), columns pronosupination, deviation,
    flexion, in VARONE's base frame."""

def dynamics(
    angles_rad: ArrayLike, rates_rad_s: Optional[ArrayLike] = None, *, geometry: Optional[Geometry] = None
) -> dict[str, _F64]:
    """M(q) q'' + V(q, q') + G(q) = tau for the prototype's masses: ``mass_kg_mm2`` (..., 3, 3),
    ``velocity_nmm`` (..., 3) and ``gravity_nmm`` (..., 3) at anatomical angles and rates."""

def on_nurse(
    q_rad: ArrayLike, *, geometry: Optional[Geometry] = None, nurse_geometry: Any = None, strict: bool = True
) -> dict[str, _F64]:
    """The 5-DoF chain for ``[motor1, motor2, pronosupination, deviation, flexion]`` rad
    (..., 5): ``position_mm`` (..., 3), ``rotation`` (..., 3, 3) and the Jacobian ``linear``,
    ``angular`` (..., 3, 5), in NURSE's frame."""

def log_series(log: Union[_PathLike, dict[str, Any]]) -> dict[str, Any]:
    """A ``nurse-ctl varone simulate`` log as the arrays ``simulate`` returns: t_s,
    imu_quaternion (N, 4), imu_rate_rad_s (N, 3), and the truth and settings the log holds."""
