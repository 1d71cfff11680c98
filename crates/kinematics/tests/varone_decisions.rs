//! The two VARONE decisions of issue 17, checked on the prototype's estimated dimensions
//! (`docs/device.md`, "VARONE, the passive wrist"):
//!
//! - deviation zero: anatomical deviation = DH theta3 - 90 deg, so the neutral posture has its
//!   three axes orthogonal and the gimbal lock (theta3 = 0) lies at -90 deg of deviation, far
//!   from the wrist's range of about -30 (ulnar) to +20 (radial) deg;
//! - dimensions: the handgrip centre lies on the pronosupination axis (within 10 mm) at the
//!   neutral posture, whatever the pronosupination, as the forearm's axis runs through the grip.
//!
//! If either test fails, a change of dimensions or of the angle convention has broken what the
//! assessment and the simulation rely on: a wrist that works near the lock, or a hand swung
//! round the forearm on a lever arm by pronosupination.

use nurse_kinematics::varone::{AnatomicalAngles, VaroneGeometry, WristDynamics};

/// The angles of `from..=to` in whole degrees.
fn degrees(from: i32, to: i32) -> impl Iterator<Item = f64> {
    (from..=to).map(f64::from)
}

/// The condition number of the angular Jacobian (the three joint axes): 1 with orthogonal
/// axes, infinite at the lock. For a gimbal (each axis perpendicular to its neighbour) it is
/// sqrt((1 + |cos phi|) / (1 - |cos phi|)), phi the angle between the outer two axes.
fn angular_condition(g: &VaroneGeometry, a: AnatomicalAngles) -> f64 {
    let svd = g.jacobian(a.to_dh()).angular.svd(false, false);
    let s = svd.singular_values;
    s.max() / s.min()
}

#[test]
fn the_neutral_posture_has_orthogonal_axes() {
    let g = VaroneGeometry::PROTOTYPE;
    for p in degrees(-80, 80).step_by(10) {
        for f in degrees(-60, 60).step_by(10) {
            let a = AnatomicalAngles::from_degrees(p, 0.0, f);
            assert!((angular_condition(&g, a) - 1.0).abs() < 1e-9, "{a:?}");
        }
    }
}

#[test]
fn the_wrists_range_stays_far_from_the_gimbal_lock() {
    let g = VaroneGeometry::PROTOTYPE;
    // Over the range of deviation, |sin(theta3)| >= sin(60 deg) = 0.866 (at -30 deg ulnar), and
    // the axes' condition number <= sqrt(3) = 1.732 (cos phi = 0.5); at the lock both would be
    // 0 and infinite.
    let mut worst_sin = f64::INFINITY;
    let mut worst_condition = 0.0f64;
    for d in degrees(-30, 20) {
        for p in degrees(-80, 80).step_by(20) {
            for f in degrees(-60, 60).step_by(20) {
                let a = AnatomicalAngles::from_degrees(p, d, f);
                worst_sin = worst_sin.min(a.to_dh().theta3_rad.sin().abs());
                worst_condition = worst_condition.max(angular_condition(&g, a));
            }
        }
    }
    assert!(worst_sin >= 0.866, "{worst_sin}");
    assert!(worst_condition <= 1.733, "{worst_condition}");
    // And the lock is where the convention says: deviation -90 deg.
    let lock = AnatomicalAngles::from_degrees(0.0, -90.0, 0.0);
    assert!(lock.to_dh().theta3_rad.abs() < 1e-15);
    assert!(angular_condition(&g, lock) > 1e6);
}

/// Distance of a point (frame 0) from the pronosupination axis z1, mm.
fn off_axis_mm(g: &VaroneGeometry, p: nurse_kinematics::varone::Vec3) -> f64 {
    let mount = g.mount();
    let axis = mount.rotation.matrix().column(2).into_owned();
    let r = p - mount.translation.vector;
    (r - axis * r.dot(&axis)).norm()
}

#[test]
fn the_grip_lies_on_the_pronosupination_axis() {
    let g = VaroneGeometry::PROTOTYPE;
    let mut worst = 0.0f64;
    for p in degrees(-90, 90) {
        let a = AnatomicalAngles::from_degrees(p, 0.0, 0.0);
        let grip = g.forward(a.to_dh()).translation.vector;
        worst = worst.max(off_axis_mm(&g, grip));
    }
    // sqrt(a2^2 + a3^2) = sqrt(5^2 + 5^2) mm.
    assert!(worst < 10.0, "{worst} mm");
    assert!((worst - 50f64.sqrt()).abs() < 1e-9, "{worst} mm");
}

#[test]
fn the_hand_holds_little_against_gravity_on_pronosupination() {
    // With the grip on the axis, gravity has almost no lever about it: the 0.506 kg hand and
    // grip 7.1 mm off the axis (plus the rings near it) need at most about 40 N mm, where the
    // old 155 mm lever needed about 780 N mm.
    let d = WristDynamics::prototype(VaroneGeometry::PROTOTYPE);
    let mut worst = 0.0f64;
    for p in degrees(-90, 90) {
        let g = d.gravity_nmm(AnatomicalAngles::from_degrees(p, 0.0, 0.0).to_dh());
        worst = worst.max(g[0].abs());
    }
    assert!(worst < 50.0, "{worst} N mm");
    assert!(worst > 1.0, "{worst} N mm");
}
