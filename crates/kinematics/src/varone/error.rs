//! Why a VARONE geometry or a wrist pose is refused. Small `Copy` values carrying the numbers
//! involved, like the rest of the crate's errors.

use core::fmt;

/// A dimension of VARONE, for naming it in an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WristDimension {
    /// a1, the mount's reach from F along x1.
    A1,
    /// d1, the mount's height above F.
    D1,
    /// a2, the pronosupination link.
    A2,
    /// a3, the deviation gimbal's radius (also the offset -a3 along z2).
    A3,
    /// a4, from the flexion axis to the handgrip frame.
    A4,
    /// theta1, the constant mount angle.
    Theta1,
}

impl fmt::Display for WristDimension {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            WristDimension::A1 => "a1",
            WristDimension::D1 => "d1",
            WristDimension::A2 => "a2",
            WristDimension::A3 => "a3",
            WristDimension::A4 => "a4",
            WristDimension::Theta1 => "theta1",
        })
    }
}

/// Why a [`VaroneParams`](super::VaroneParams) cannot be a VARONE wrist.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VaroneGeometryError {
    /// A length that is not a positive finite number (the closed-form inverse divides by a3,
    /// and every other length is a physical offset of the prototype).
    BadLength {
        /// Which length.
        dimension: WristDimension,
        /// The value given, mm.
        value_mm: f64,
    },
    /// A mount angle that is not a finite number.
    BadMountAngle {
        /// The value given, rad.
        value_rad: f64,
    },
}

impl fmt::Display for VaroneGeometryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            VaroneGeometryError::BadLength {
                dimension,
                value_mm,
            } => write!(
                f,
                "VARONE length {dimension} is {value_mm} mm; it must be a positive number"
            ),
            VaroneGeometryError::BadMountAngle { value_rad } => write!(
                f,
                "VARONE mount angle theta1 is {value_rad} rad; it must be a finite number"
            ),
        }
    }
}

/// Why the closed-form inverse kinematics returns no wrist angles. Nothing is clamped
/// silently: every refusal names the reason and the numbers behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WristIkError {
    /// A coordinate or matrix entry is NaN or infinite.
    NonFinite,
    /// The rotation block is not a proper rotation (not orthonormal, or a reflection).
    NotARotation {
        /// Largest entry of `R^T R - I` (infinite for a reflection).
        defect: f64,
    },
    /// The wrist point lies farther from the pronosupination plane than the deviation gimbal
    /// reaches: |z of the wrist point in frame 1| > a3, so equation (4) has no angle.
    DeviationOutOfReach {
        /// The wrist point's z in frame 1, mm.
        offset_mm: f64,
        /// a3, mm.
        a3_mm: f64,
    },
    /// theta3 = 0 (gimbal lock): the pronosupination and flexion axes coincide, so the
    /// orientation fixes only theta2 + theta4 and equation (5) divides by sin(theta3) = 0.
    Singular {
        /// The deviation angle found, rad (|theta3| below
        /// [`SINGULAR_THETA3_RAD`](super::SINGULAR_THETA3_RAD)).
        theta3_rad: f64,
        /// theta2 + theta4, the one combination the pose still determines, rad in (-pi, pi].
        theta2_plus_theta4_rad: f64,
    },
    /// The pose is not one the three joints can take: after solving, the forward kinematics
    /// misses the target by more than the tolerance (a 6-number pose over-determines three
    /// angles; the position and the orientation disagree).
    PoseMismatch {
        /// Distance between the target and the reached handgrip origin, mm.
        position_error_mm: f64,
        /// Largest entry of the difference between the two rotation matrices.
        rotation_error: f64,
    },
}

impl WristIkError {
    /// A short, stable name of the reason, for JSON and logs.
    #[must_use]
    pub const fn reason_name(&self) -> &'static str {
        match self {
            WristIkError::NonFinite => "non_finite",
            WristIkError::NotARotation { .. } => "not_a_rotation",
            WristIkError::DeviationOutOfReach { .. } => "deviation_out_of_reach",
            WristIkError::Singular { .. } => "singular",
            WristIkError::PoseMismatch { .. } => "pose_mismatch",
        }
    }
}

impl fmt::Display for WristIkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            WristIkError::NonFinite => {
                f.write_str("VARONE inverse: non-finite input, every value must be a number")
            }
            WristIkError::NotARotation { defect } => write!(
                f,
                "VARONE inverse: the orientation is not a rotation matrix (|R^T R - I| = {defect:.3e})"
            ),
            WristIkError::DeviationOutOfReach { offset_mm, a3_mm } => write!(
                f,
                "VARONE inverse: the wrist point is {offset_mm:.3} mm off the pronosupination plane, beyond a3 = {a3_mm:.3} mm"
            ),
            WristIkError::Singular {
                theta3_rad,
                theta2_plus_theta4_rad,
            } => write!(
                f,
                "VARONE inverse: gimbal lock at {:.3} deg of deviation (DH theta3 = {:.3e} deg, the flexion axis along the forearm's); only pronosupination + flexion = {:.3} deg is determined",
                (theta3_rad - super::anatomical::NEUTRAL_THETA3_RAD).to_degrees(),
                theta3_rad.to_degrees(),
                theta2_plus_theta4_rad.to_degrees()
            ),
            WristIkError::PoseMismatch {
                position_error_mm,
                rotation_error,
            } => write!(
                f,
                "VARONE inverse: the wrist cannot take this pose (misses it by {position_error_mm:.3e} mm, rotation by {rotation_error:.3e})"
            ),
        }
    }
}

impl core::error::Error for VaroneGeometryError {}
impl core::error::Error for WristIkError {}
