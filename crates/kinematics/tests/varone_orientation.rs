//! The IMU's view of VARONE over random postures: a rotation survives the trip through a unit
//! quaternion, and the orientation-only inverse gives back the angles (the twin nearest the
//! hint) or, with the other hint, a posture with the same orientation.

use core::f64::consts::{FRAC_PI_2, PI};

use nurse_kinematics::varone::{VaroneGeometry, VaroneParams, WristAngles, quaternion};
use proptest::prelude::*;

/// theta3 at least 1e-3 rad from the lock, |theta2| < pi/2 - 0.01 so that the hint 0 picks
/// this posture rather than its twin (theta2 + pi).
fn angles() -> impl Strategy<Value = WristAngles> {
    (
        -FRAC_PI_2 + 0.01..FRAC_PI_2 - 0.01,
        prop_oneof![-PI + 1e-3..-1e-3, 1e-3..PI - 1e-3],
        -PI + 1e-9..PI - 1e-9,
    )
        .prop_map(|(a, b, c)| WristAngles::new(a, b, c))
}

fn geometry() -> impl Strategy<Value = VaroneGeometry> {
    (-PI..PI).prop_map(|theta1_rad| {
        VaroneGeometry::new(VaroneParams {
            theta1_rad,
            ..VaroneParams::PROTOTYPE
        })
        .unwrap()
    })
}

proptest! {
    #[test]
    fn quaternions_carry_the_handgrip_orientation(g in geometry(), q in angles()) {
        let r = g.forward(q).rotation;
        let q = quaternion::from_rotation(&r);
        prop_assert!(q.w >= 0.0);
        let back = q.to_rotation_matrix();
        prop_assert!((back.matrix() - r.matrix()).amax() < 1e-13);
    }

    #[test]
    fn orientation_alone_gives_back_the_angles(g in geometry(), q in angles()) {
        let r = quaternion::from_rotation(&g.forward(q).rotation).to_rotation_matrix();
        let back = g.inverse_orientation(&r, 0.0).unwrap();
        // Error grows like 1 / sin(theta3) near the lock: 1e-13 / 1e-3.
        for (a, b) in back.to_array().iter().zip(q.to_array()) {
            prop_assert!((a - b).abs() < 1e-9, "{:?} vs {:?}", back, q);
        }
        let twin = g.inverse_orientation(&r, PI).unwrap();
        prop_assert!((twin.theta3_rad + q.theta3_rad).abs() < 1e-9);
        prop_assert!((g.forward(twin).rotation.matrix() - r.matrix()).amax() < 1e-12);
    }
}
