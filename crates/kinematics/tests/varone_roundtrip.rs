//! VARONE round trips over random postures: forward after inverse returns the pose, inverse
//! after forward returns the angles, the gimbal lock is reported, and the geometric Jacobian
//! agrees with finite differences of the forward kinematics.

use core::f64::consts::{FRAC_PI_2, PI};

use nurse_kinematics::varone::{
    Mat3, Rotation, Transform, VaroneGeometry, VaroneParams, Vec3, WristAngles, WristIkError,
};
use proptest::prelude::*;

/// Away from the gimbal lock by more than 1e-3 rad, within the inverse's branch
/// |theta3| < pi/2; theta2 and theta4 anywhere in (-pi, pi).
fn regular_angles() -> impl Strategy<Value = WristAngles> {
    (
        -PI + 1e-9..PI - 1e-9,
        prop_oneof![-FRAC_PI_2 + 1e-6..-1e-3, 1e-3..FRAC_PI_2 - 1e-6],
        -PI + 1e-9..PI - 1e-9,
    )
        .prop_map(|(a, b, c)| WristAngles::new(a, b, c))
}

/// Plausible wrist dimensions around the prototype's, so that nothing depends on its values.
fn geometry() -> impl Strategy<Value = VaroneGeometry> {
    (
        5.0..100.0,
        5.0..150.0,
        5.0..80.0,
        20.0..90.0,
        20.0..120.0,
        -PI..PI,
    )
        .prop_map(|(a1_mm, d1_mm, a2_mm, a3_mm, a4_mm, theta1_rad)| {
            VaroneGeometry::new(VaroneParams {
                a1_mm,
                d1_mm,
                a2_mm,
                a3_mm,
                a4_mm,
                theta1_rad,
            })
            .unwrap()
        })
}

fn pose_error(a: &Transform, b: &Transform) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).amax(),
        (a.rotation.matrix() - b.rotation.matrix()).amax(),
    )
}

/// Angle difference wrapped into (-pi, pi], so that -pi and pi count as equal.
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    if d > PI { d - 2.0 * PI } else { d }
}

/// `vee(R' R^T)`: the angular velocity whose skew matrix is the rotation's time derivative
/// times its transpose.
fn angular_velocity(r_plus: &Rotation, r_minus: &Rotation, r: &Rotation, h: f64) -> Vec3 {
    let dr = (r_plus.matrix() - r_minus.matrix()) / (2.0 * h);
    let w = dr * r.matrix().transpose();
    Vec3::new(
        0.5 * (w[(2, 1)] - w[(1, 2)]),
        0.5 * (w[(0, 2)] - w[(2, 0)]),
        0.5 * (w[(1, 0)] - w[(0, 1)]),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(5_000))]

    #[test]
    fn forward_after_inverse_returns_the_pose(g in geometry(), q in regular_angles()) {
        let target = g.forward(q);
        let back = g.inverse(&target).unwrap();
        let (dp, dr) = pose_error(&g.forward(back), &target);
        prop_assert!(dp < 1e-9 && dr < 1e-9, "{q:?} -> {back:?}: {dp:e} mm, {dr:e}");
    }

    #[test]
    fn inverse_after_forward_returns_the_angles(q in regular_angles()) {
        let g = VaroneGeometry::PROTOTYPE;
        let back = g.inverse(&g.forward(q)).unwrap();
        // theta2 and theta4 lose digits like eps / sin(theta3) next to the gimbal lock.
        let tol = 1e-12 / q.theta3_rad.sin().abs();
        prop_assert!(angle_diff(back.theta2_rad, q.theta2_rad).abs() < tol, "{q:?} -> {back:?}");
        prop_assert!((back.theta3_rad - q.theta3_rad).abs() < 1e-12, "{q:?} -> {back:?}");
        prop_assert!(angle_diff(back.theta4_rad, q.theta4_rad).abs() < tol, "{q:?} -> {back:?}");
    }

    #[test]
    fn gimbal_lock_is_reported_with_the_sum(g in geometry(), t2 in -PI..PI, t4 in -PI..PI) {
        let q = WristAngles::new(t2, 0.0, t4);
        match g.inverse(&g.forward(q)) {
            Err(WristIkError::Singular { theta2_plus_theta4_rad, .. }) => {
                prop_assert!(angle_diff(theta2_plus_theta4_rad, t2 + t4).abs() < 1e-9);
            }
            other => prop_assert!(false, "expected Singular, got {other:?}"),
        }
    }

    #[test]
    fn jacobian_matches_finite_differences(g in geometry(), q in regular_angles()) {
        let jac = g.jacobian(q);
        let h = 1e-6;
        let scale = g.params().a2_mm + g.params().a3_mm + g.params().a4_mm;
        for k in 0..3 {
            let (mut qp, mut qm) = (q.to_array(), q.to_array());
            qp[k] += h;
            qm[k] -= h;
            let tp = g.forward(WristAngles::from_array(qp));
            let tm = g.forward(WristAngles::from_array(qm));
            let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
            let w = angular_velocity(&tp.rotation, &tm.rotation, &g.forward(q).rotation, h);
            // 1e-6 relative to the chain's size (a column can be near zero).
            prop_assert!((v - jac.linear.column(k)).amax() < 1e-6 * scale, "linear {k}");
            prop_assert!((w - jac.angular.column(k)).amax() < 1e-6, "angular {k}");
        }
    }

    #[test]
    fn never_panics_on_any_input(entries in proptest::array::uniform12(any::<f64>())) {
        let e = entries;
        let target = Transform::from_parts(
            Vec3::new(e[9], e[10], e[11]).into(),
            Rotation::from_matrix_unchecked(Mat3::from_row_slice(&e[..9])),
        );
        let g = VaroneGeometry::PROTOTYPE;
        let _ = g.inverse(&target);
        let q = WristAngles::new(e[0], e[1], e[2]);
        let _ = g.forward(q);
        let _ = g.jacobian(q);
    }
}

/// A pose with a proper rotation but a position that no posture reaches is refused, not
/// approximated.
#[test]
fn an_inconsistent_pose_is_refused() {
    let g = VaroneGeometry::PROTOTYPE;
    let mut target = g.forward(WristAngles::from_degrees(10.0, 25.0, -20.0));
    target.translation.vector += Vec3::new(0.0, 0.0, 0.01);
    assert!(matches!(
        g.inverse(&target),
        Err(WristIkError::PoseMismatch { .. })
    ));
}
