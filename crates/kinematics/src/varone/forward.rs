//! Forward kinematics: wrist angles -> the handgrip frame, by chaining the four DH transforms of
//! the paper's table 2 (its equations (1)-(2)).
//!
//! Frame 0 is VARONE's base: origin at NURSE's end-effector F, axes parallel to NURSE's (X to
//! the right, Y towards the patient, Z up from the table). Frame 4 is the handgrip's; its
//! rotation columns are the paper's U, V, W and its origin the paper's q.

use super::dh::{Transform, Vec3};
use super::geometry::{VaroneGeometry, WristAngles};

impl VaroneGeometry {
    /// Every frame of the chain in frame 0: `[0T0, 0T1, 0T2, 0T3, 0T4]`. 0T0 is the identity;
    /// joint i turns about the z axis of entry i-1. The Jacobian and the dynamics need them all.
    #[must_use]
    pub fn frames(&self, angles: WristAngles) -> [Transform; 5] {
        let rows = self.dh_table(angles);
        let mut frames = [Transform::identity(); 5];
        for (i, row) in rows.iter().enumerate() {
            frames[i + 1] = frames[i] * row.transform();
        }
        frames
    }

    /// The handgrip frame 0T4 for `angles`: its origin (mm) and axes in VARONE's base frame.
    /// Any finite angles are accepted; the passive joints' range of motion is the patient's,
    /// not the mechanism's.
    #[must_use]
    pub fn forward(&self, angles: WristAngles) -> Transform {
        self.frames(angles)[4]
    }

    /// The mount frame 0T1, fixed because theta1 is constant: the pronosupination axis z1 and
    /// the plane in which the inverse kinematics works.
    #[must_use]
    pub fn mount(&self) -> Transform {
        self.dh_table(WristAngles::default())[0].transform()
    }

    /// The wrist point: the origin of frame 3, on the flexion/extension axis, in frame 0, mm.
    /// It does not depend on theta4.
    #[must_use]
    pub fn wrist_point_mm(&self, angles: WristAngles) -> Vec3 {
        self.frames(angles)[3].translation.vector
    }
}

#[cfg(test)]
mod tests {
    use super::super::dh::{Mat3, Rotation};
    use super::*;
    use crate::math::{cos, sin};

    /// All angles zero, worked by hand from table 2 with theta1 = 0:
    ///
    /// - A1 = Trans_z(d1) Trans_x(a1) Rot_x(-pi/2): origin (a1, 0, d1), axes x1 = X,
    ///   y1 = -Z, z1 = Y.
    /// - A2 = Trans_x(a2) Rot_x(pi/2), A3 = Trans_z(-a3) Trans_x(a3) Rot_x(-pi/2),
    ///   A4 = Trans_x(a4): the two quarter twists cancel, so 1T4 has identity rotation and
    ///   origin (a2 + a3 + a4, a3, 0) in frame 1 (the -a3 along z2 = -y1 lands on +y1).
    /// - In frame 0: x = a1 + a2 + a3 + a4, y = 0 (z1 component), z = d1 - a3 (y1 = -Z).
    ///
    /// With the prototype's a1, d1, a2, a3, a4 = 40, 80, 5, 5, 60 mm: (110, 0, 75) mm,
    /// rotation = rot of A1; the wrist point (without a4) at (50, 0, 75) mm.
    #[test]
    fn zero_pose_matches_the_hand_computation() {
        let g = VaroneGeometry::PROTOTYPE;
        let t = g.forward(WristAngles::default());
        assert!((t.translation.vector - Vec3::new(110.0, 0.0, 75.0)).amax() < 1e-12);
        let expected = Mat3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0);
        assert!((t.rotation.matrix() - expected).amax() < 1e-15);
        let w = g.wrist_point_mm(WristAngles::default());
        assert!((w - Vec3::new(50.0, 0.0, 75.0)).amax() < 1e-12);
    }

    /// The neutral posture (DH theta3 = 90 deg), by hand: in frame 1 the handgrip is at
    /// (a2, a3, a3 + a4), so in frame 0 at (a1 + a2, a3 + a4, d1 - a3) = (45, 65, 75) mm,
    /// 7.1 mm from the pronosupination axis (x = a1, z = d1), the hand along the forearm.
    #[test]
    fn neutral_pose_matches_the_hand_computation() {
        let g = VaroneGeometry::PROTOTYPE;
        let t = g.forward(super::super::AnatomicalAngles::NEUTRAL.to_dh());
        assert!((t.translation.vector - Vec3::new(45.0, 65.0, 75.0)).amax() < 1e-12);
        // U, the handgrip's x axis (flexion axis to grip centre), along the forearm (+Y).
        assert!((t.rotation.matrix().column(0) - Vec3::new(0.0, 1.0, 0.0)).amax() < 1e-15);
    }

    /// The closed form of 1T4 (A2 A3 A4) expanded by hand, which the inverse kinematics reads
    /// back; with ci = cos(theta_i), si = sin(theta_i):
    ///
    /// ```text
    /// U = (c2 c3 c4 - s2 s4,  s2 c3 c4 + c2 s4,  s3 c4)
    /// W = (-c2 s3, -s2 s3, c3)
    /// q = (a2 c2 - a3 s2 + a3 c2 c3 + a4 Ux,  a2 s2 + a3 s2 c3 + a3 c2 + a4 Uy,  (a3 + a4 c4) s3)
    /// ```
    #[test]
    fn chain_in_frame_one_matches_the_expanded_closed_form() {
        let g = VaroneGeometry::PROTOTYPE;
        let p = g.params();
        let q = WristAngles::new(0.7, -0.4, 1.9);
        let t14 = g.mount().inverse() * g.forward(q);
        let (s2, c2) = (sin(q.theta2_rad), cos(q.theta2_rad));
        let (s3, c3) = (sin(q.theta3_rad), cos(q.theta3_rad));
        let (s4, c4) = (sin(q.theta4_rad), cos(q.theta4_rad));
        let u = Vec3::new(c2 * c3 * c4 - s2 * s4, s2 * c3 * c4 + c2 * s4, s3 * c4);
        let w = Vec3::new(-c2 * s3, -s2 * s3, c3);
        let pos = Vec3::new(
            p.a2_mm * c2 - p.a3_mm * s2 + p.a3_mm * c2 * c3 + p.a4_mm * u.x,
            p.a2_mm * s2 + p.a3_mm * s2 * c3 + p.a3_mm * c2 + p.a4_mm * u.y,
            (p.a3_mm + p.a4_mm * c4) * s3,
        );
        assert!((t14.rotation.matrix().column(0) - u).amax() < 1e-14);
        assert!((t14.rotation.matrix().column(2) - w).amax() < 1e-14);
        assert!((t14.translation.vector - pos).amax() < 1e-12);
    }

    #[test]
    fn mount_angle_turns_the_whole_chain_about_f() {
        let turned = VaroneGeometry::new(super::super::VaroneParams {
            theta1_rad: 0.5,
            ..super::super::VaroneParams::PROTOTYPE
        })
        .unwrap();
        let q = WristAngles::new(0.3, 0.2, -0.6);
        let a = VaroneGeometry::PROTOTYPE.forward(q);
        let b = turned.forward(q);
        let rz = Rotation::from_axis_angle(&Vec3::z_axis(), 0.5);
        assert!((rz * a.translation.vector - b.translation.vector).amax() < 1e-12);
        assert!(((rz * a.rotation).matrix() - b.rotation.matrix()).amax() < 1e-14);
    }
}
