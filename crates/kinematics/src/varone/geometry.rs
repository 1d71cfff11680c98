//! VARONE's dimensions and joint angles, validated once so that the forward and inverse
//! kinematics can rely on them.

use super::dh::DhRow;
use super::error::{VaroneGeometryError, WristDimension};

/// VARONE's Denavit-Hartenberg constants as a user writes them down; turn them into a
/// [`VaroneGeometry`] with [`VaroneGeometry::new`].
///
/// The VARONE paper publishes the DH table's symbols but no numbers. The prototype values in
/// [`VaroneParams::PROTOTYPE`] are this project's estimates for an adult hand on a gimbal, not
/// measurements; replace them once the printed parts are measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VaroneParams {
    /// a1: reach of the mount bracket from F's vertical axis to the pronosupination axis,
    /// along x1, mm.
    pub a1_mm: f64,
    /// d1: height of the pronosupination axis above NURSE's end-effector plane, mm.
    pub d1_mm: f64,
    /// a2: offset of the deviation bearing from the pronosupination axis, along x2, mm.
    pub a2_mm: f64,
    /// a3: offset of the flexion/extension axis from the deviation axis, along x3; the DH table
    /// also shifts by -a3 along z2, mm.
    pub a3_mm: f64,
    /// a4: from the flexion/extension axis to the handgrip frame (the centre of the grip), mm.
    pub a4_mm: f64,
    /// theta1: the constant mount angle about NURSE's vertical axis at F, rad. 0 puts the
    /// pronosupination axis z1 along NURSE's +Y, the line of a forearm resting on the device
    /// for a patient seated beyond F.
    pub theta1_rad: f64,
}

impl VaroneParams {
    /// This project's estimate of the prototype's dimensions, for an adult hand. The one
    /// constraint the estimates must meet: pronosupination turns the hand about the forearm's
    /// own axis, which runs through the grasped handle, so at the neutral posture (deviation
    /// and flexion 0, DH theta3 = 90 deg) the handgrip centre lies on the pronosupination axis
    /// z1. In frame 1 it sits at `(a2, a3)` off that axis there (the deviation bearing's offset
    /// and the flexion axis's), whatever theta2, so a2 and a3 are the small offsets of a gimbal
    /// whose three axes nearly cross at the wrist, not the rings' radii:
    ///
    /// - d1 = 80 mm: the forearm rests on a trough above the end-effector plate, so the
    ///   forearm's axis (about which it pronates) sits some 80 mm above F's plane.
    /// - a1 = 40 mm: the bracket from F's vertical axis to the trough's centre line.
    /// - a2 = 5 mm: the deviation bearing's offset from the forearm's axis.
    /// - a3 = 5 mm: the flexion axis's offset from the deviation axis (table 2 also shifts by
    ///   -a3 along it). With a2, the handgrip centre is sqrt(a2^2 + a3^2) = 7.1 mm from the
    ///   pronosupination axis at neutral (the earlier a2 = 30, a3 = 55 mm read a3 as the ring's
    ///   radius and put it 63 mm off, 155 mm at the old 15 deg rest posture).
    /// - a4 = 60 mm: from the wrist's flexion axis to the centre of the grasped handle, about
    ///   the distance from the wrist crease to the middle of an adult palm.
    /// - theta1 = 0: the forearm along NURSE's Y axis.
    pub const PROTOTYPE: VaroneParams = VaroneParams {
        a1_mm: 40.0,
        d1_mm: 80.0,
        a2_mm: 5.0,
        a3_mm: 5.0,
        a4_mm: 60.0,
        theta1_rad: 0.0,
    };
}

impl Default for VaroneParams {
    fn default() -> Self {
        Self::PROTOTYPE
    }
}

/// A validated VARONE wrist: every length positive and finite, the mount angle finite.
/// Construct with [`VaroneGeometry::new`] or take [`VaroneGeometry::PROTOTYPE`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VaroneGeometry {
    params: VaroneParams,
}

impl Default for VaroneGeometry {
    fn default() -> Self {
        Self::PROTOTYPE
    }
}

impl VaroneGeometry {
    /// The project's estimate of the prototype ([`VaroneParams::PROTOTYPE`]).
    pub const PROTOTYPE: VaroneGeometry = VaroneGeometry {
        params: VaroneParams::PROTOTYPE,
    };

    /// Checks `params` and returns the geometry, or the first reason it cannot be built.
    ///
    /// # Errors
    /// A length that is not a positive finite number, or a non-finite mount angle.
    pub fn new(params: VaroneParams) -> Result<Self, VaroneGeometryError> {
        let lengths = [
            (WristDimension::A1, params.a1_mm),
            (WristDimension::D1, params.d1_mm),
            (WristDimension::A2, params.a2_mm),
            (WristDimension::A3, params.a3_mm),
            (WristDimension::A4, params.a4_mm),
        ];
        for (dimension, value_mm) in lengths {
            if !(value_mm.is_finite() && value_mm > 0.0) {
                return Err(VaroneGeometryError::BadLength {
                    dimension,
                    value_mm,
                });
            }
        }
        if !params.theta1_rad.is_finite() {
            return Err(VaroneGeometryError::BadMountAngle {
                value_rad: params.theta1_rad,
            });
        }
        Ok(Self { params })
    }

    /// The dimensions this geometry was built from.
    #[must_use]
    pub const fn params(&self) -> &VaroneParams {
        &self.params
    }

    /// The paper's table 2 filled in for `angles`, one row per joint (theta1 from the
    /// geometry, the other three from `angles`).
    #[must_use]
    pub fn dh_table(&self, angles: WristAngles) -> [DhRow; 4] {
        use core::f64::consts::FRAC_PI_2;
        let p = &self.params;
        [
            DhRow {
                alpha_rad: -FRAC_PI_2,
                a_mm: p.a1_mm,
                d_mm: p.d1_mm,
                theta_rad: p.theta1_rad,
            },
            DhRow {
                alpha_rad: FRAC_PI_2,
                a_mm: p.a2_mm,
                d_mm: 0.0,
                theta_rad: angles.theta2_rad,
            },
            DhRow {
                alpha_rad: -FRAC_PI_2,
                a_mm: p.a3_mm,
                d_mm: -p.a3_mm,
                theta_rad: angles.theta3_rad,
            },
            DhRow {
                alpha_rad: 0.0,
                a_mm: p.a4_mm,
                d_mm: 0.0,
                theta_rad: angles.theta4_rad,
            },
        ]
    }
}

/// The three passive joint angles of the wrist as the DH chain has them (theta1 is the mount's
/// constant and lives in [`VaroneParams`]). Kinematics-internal: deviation is theta3 - 90 deg,
/// and what a person reads is [`AnatomicalAngles`](super::AnatomicalAngles).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WristAngles {
    /// theta2, forearm pronosupination, rad.
    pub theta2_rad: f64,
    /// theta3, the deviation joint's DH angle, rad (90 deg at neutral deviation; 0 is the
    /// gimbal lock).
    pub theta3_rad: f64,
    /// theta4, flexion/extension, rad.
    pub theta4_rad: f64,
}

impl WristAngles {
    /// Angles in radians.
    #[must_use]
    pub const fn new(theta2_rad: f64, theta3_rad: f64, theta4_rad: f64) -> Self {
        Self {
            theta2_rad,
            theta3_rad,
            theta4_rad,
        }
    }

    /// Angles in degrees, as a user types them.
    #[must_use]
    pub fn from_degrees(theta2_deg: f64, theta3_deg: f64, theta4_deg: f64) -> Self {
        Self::new(
            theta2_deg.to_radians(),
            theta3_deg.to_radians(),
            theta4_deg.to_radians(),
        )
    }

    /// The angles as `[theta2, theta3, theta4]`, rad.
    #[must_use]
    pub const fn to_array(self) -> [f64; 3] {
        [self.theta2_rad, self.theta3_rad, self.theta4_rad]
    }

    /// The angles from `[theta2, theta3, theta4]`, rad.
    #[must_use]
    pub const fn from_array(q: [f64; 3]) -> Self {
        Self::new(q[0], q[1], q[2])
    }

    /// Whether every angle is a finite number.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prototype_is_valid() {
        assert_eq!(
            VaroneGeometry::new(VaroneParams::PROTOTYPE),
            Ok(VaroneGeometry::PROTOTYPE)
        );
    }

    #[test]
    fn refuses_each_kind_of_bad_dimension() {
        let p = VaroneParams::PROTOTYPE;
        assert_eq!(
            VaroneGeometry::new(VaroneParams { a3_mm: 0.0, ..p }),
            Err(VaroneGeometryError::BadLength {
                dimension: WristDimension::A3,
                value_mm: 0.0
            })
        );
        assert!(matches!(
            VaroneGeometry::new(VaroneParams {
                d1_mm: f64::INFINITY,
                ..p
            }),
            Err(VaroneGeometryError::BadLength {
                dimension: WristDimension::D1,
                ..
            })
        ));
        assert!(matches!(
            VaroneGeometry::new(VaroneParams { a4_mm: -1.0, ..p }),
            Err(VaroneGeometryError::BadLength {
                dimension: WristDimension::A4,
                ..
            })
        ));
        assert!(matches!(
            VaroneGeometry::new(VaroneParams {
                theta1_rad: f64::NAN,
                ..p
            }),
            Err(VaroneGeometryError::BadMountAngle { .. })
        ));
    }
}
