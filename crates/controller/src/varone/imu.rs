//! IMU samples from the handgrip and the wrist angles behind them.
//!
//! The MPU-9250 in the handgrip reports, at each time stamp, its fused orientation (a unit
//! quaternion) and its gyroscope's angular rate. This project's convention: the orientation is
//! the handgrip frame (frame 4) in VARONE's base frame (frame 0), i.e. the IMU has been
//! aligned once with the handgrip and the device's base; the rate is in the handgrip's own
//! frame, as a strapdown gyro measures it.
//!
//! [`AngleTracker`] turns orientations into angles with
//! [`VaroneGeometry::inverse_orientation`], sample after sample, choosing the twin posture
//! nearest the previous one. The wrist's angles come out as the chain's DH angles
//! ([`WristAngles`]); read them anatomically with `WristAngles::anatomical`. Near the gimbal
//! lock (|sin theta3| below the sine of a threshold: DH theta3 near 0, a deviation of -90 deg
//! that no wrist takes, or a mounting mistake) the orientation
//! still fixes theta3 and theta2 + theta4 well but splits them badly (noise on theta2 grows like
//! 1 / sin(theta3)), so there theta2 is held at its last well-determined value and theta3,
//! theta4 solved with it; such samples are reported as held.

use nurse_kinematics::varone::{
    Rotation, UnitQuaternion, VaroneGeometry, Vec3, WristAngles, WristIkError,
};

/// One IMU record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Time stamp, s.
    pub t_s: f64,
    /// The handgrip frame's orientation in VARONE's base frame.
    pub orientation: UnitQuaternion,
    /// Angular rate in the handgrip frame, rad/s.
    pub rate_rad_s: Vec3,
}

/// The angles of one sample and how they were found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Recovered {
    /// The wrist angles, rad.
    pub angles: WristAngles,
    /// Whether theta2 was held because the sample lies near the gimbal lock.
    pub held: bool,
}

/// Default threshold of the held zone: within 5 deg of the gimbal lock (DH theta3 = 0, i.e.
/// -90 deg of deviation), where 0.1 deg of orientation noise already moves theta2 by more than a
/// degree.
pub const NEAR_SINGULAR_DEG: f64 = 5.0;

/// Recovers wrist angles from a stream of orientations, one sample at a time, without
/// allocating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleTracker {
    geometry: VaroneGeometry,
    near_singular_rad: f64,
    last_theta2_rad: f64,
}

impl AngleTracker {
    /// A tracker for `geometry` whose held zone is |sin theta3| < sin(`near_singular_deg`),
    /// starting
    /// from a forearm at neutral (theta2 = 0).
    #[must_use]
    pub fn new(geometry: VaroneGeometry, near_singular_deg: f64) -> Self {
        Self {
            geometry,
            near_singular_rad: near_singular_deg.to_radians(),
            last_theta2_rad: 0.0,
        }
    }

    /// The DH angles of the next orientation.
    ///
    /// # Errors
    /// Only what [`VaroneGeometry::inverse_orientation`] refuses other than the lock (a unit
    /// quaternion's matrix is always a rotation, so in practice nothing).
    pub fn update(&mut self, orientation: UnitQuaternion) -> Result<Recovered, WristIkError> {
        let rotation = orientation.to_rotation_matrix();
        let free = match self
            .geometry
            .inverse_orientation(&rotation, self.last_theta2_rad)
        {
            Ok(q) if libm::fabs(libm::sin(q.theta3_rad)) >= libm::sin(self.near_singular_rad) => {
                Some(q)
            }
            Ok(_) | Err(WristIkError::Singular { .. }) => None,
            Err(e) => return Err(e),
        };
        if let Some(q) = free {
            self.last_theta2_rad = q.theta2_rad;
            return Ok(Recovered {
                angles: q,
                held: false,
            });
        }
        Ok(Recovered {
            angles: self.with_theta2(&rotation, self.last_theta2_rad),
            held: true,
        })
    }

    /// theta3 and theta4 for a known theta2: in frame 1 the rotation is
    /// `Rz(theta2) Ry(-theta3) Rz(theta4)`, so `Rz(-theta2) R14` has `-s3` and `c3` in its third
    /// column (rows 0 and 2) and `(s4, c4)` in its second row; both well-conditioned at
    /// theta3 = 0.
    fn with_theta2(&self, rotation: &Rotation, theta2_rad: f64) -> WristAngles {
        let r14 = self.geometry.mount().rotation.inverse() * rotation;
        let m = Rotation::from_axis_angle(&Vec3::z_axis(), -theta2_rad) * r14;
        let theta3 = libm::atan2(-m[(0, 2)], m[(2, 2)]);
        let theta4 = libm::atan2(m[(1, 0)], m[(1, 1)]);
        WristAngles::new(theta2_rad, theta3, theta4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quat(g: &VaroneGeometry, q: WristAngles) -> UnitQuaternion {
        nurse_kinematics::varone::quaternion::from_rotation(&g.forward(q).rotation)
    }

    #[test]
    fn away_from_the_lock_the_angles_are_exact() {
        let g = VaroneGeometry::PROTOTYPE;
        let mut t = AngleTracker::new(g, NEAR_SINGULAR_DEG);
        let q = WristAngles::from_degrees(20.0, 15.0, -30.0);
        let r = t.update(quat(&g, q)).unwrap();
        assert!(!r.held);
        for (a, b) in r.angles.to_array().iter().zip(q.to_array()) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn through_the_lock_theta2_is_held_and_the_others_follow() {
        let g = VaroneGeometry::PROTOTYPE;
        let mut t = AngleTracker::new(g, NEAR_SINGULAR_DEG);
        // Deviation sweeping through 0 in steps of 1 deg with pronosupination at 10 deg, flexion
        // at -20 deg; half a degree off the whole degrees so that no sample sits on the zone's
        // edge, where round-off of the recovered angle decides.
        for i in -20i32..20 {
            let theta3_deg = f64::from(i) + 0.5;
            let q = WristAngles::from_degrees(10.0, theta3_deg, -20.0);
            let r = t.update(quat(&g, q)).unwrap();
            assert_eq!(r.held, theta3_deg.abs() < 5.0, "{theta3_deg}");
            for (a, b) in r.angles.to_array().iter().zip(q.to_array()) {
                assert!((a - b).abs() < 1e-9, "{i}: {:?} vs {q:?}", r.angles);
            }
        }
    }
}
