//! Forces on F against the motors: back-driving with the amplifiers off, and the static
//! balance tau = J^T f with the motors holding.

use std::time::Duration;

mod common;

use nurse_kinematics::{Geometry, JointAngles, Point};
use nurse_sim::{Axis, ContactParams, Patient, Plant, PlantConfig};

#[test]
fn with_the_amplifiers_off_a_hand_on_f_moves_the_linkage() {
    let q0 = JointAngles::from_degrees(120.0, 60.0);
    let push = Point::new(1.5, 1.0);
    let config = PlantConfig {
        patient: Patient::Constant(push),
        ..PlantConfig::default()
    };
    let mut plant = Plant::new(config, q0).unwrap();
    for axis in Axis::BOTH {
        plant.set_amplifier_enabled(axis, false);
    }
    let f0 = plant.f_mm();
    plant.advance(Duration::from_millis(100));
    let moved = plant.f_mm() - f0;
    eprintln!("F moved ({:.1}, {:.1}) mm", moved.x_mm, moved.y_mm);
    // Past the rolling resistance (0.37 N at F, 0.1 N at E) the linkage gives way...
    assert!(moved.norm() > 5.0, "F moved only {} mm", moved.norm());
    // ...with the push (not along it: the linkage's mass matrix at F is far from round).
    let cos = (moved.x_mm * push.x_mm + moved.y_mm * push.y_mm) / (moved.norm() * push.norm());
    assert!(cos > 0.0, "F moved against the push (cos {cos})");
    assert_eq!(plant.current_a(Axis::M1), 0.0);
}

#[test]
fn holding_motors_balance_a_static_force_with_j_transpose() {
    let geometry = Geometry::prototype();
    let q0 = JointAngles::from_degrees(125.0, 50.0);
    let force = Point::new(-2.0, 1.5);
    let config = PlantConfig {
        contact: ContactParams::FRICTIONLESS,
        patient: Patient::Constant(force),
        ..PlantConfig::default()
    };
    let mut plant = Plant::new(config, q0).unwrap();
    // More damping than the tracking servo: holding still is all this loop has to do.
    let hold = common::Servo {
        kp: 5.0e-4,
        kd: 5.0e-6,
    };
    for _ in 0..1500 {
        hold.drive(&mut plant, q0, [0.0, 0.0]);
        plant.step();
    }
    let before = plant.joint_angles();
    for _ in 0..100 {
        hold.drive(&mut plant, q0, [0.0, 0.0]);
        plant.step();
    }
    let q = plant.joint_angles();
    let drift = [
        q.theta1_rad - before.theta1_rad,
        q.theta2_rad - before.theta2_rad,
    ];
    // At rest: less than 5 counts (1.1e-4 rad) in 0.1 s.
    assert!(
        drift.iter().all(|d| d.abs() < 1.1e-4),
        "not at rest: {drift:?} rad"
    );
    let expected_nm = geometry
        .jacobian(q)
        .torques_for_force(force)
        .map(|t| -t * 1e-3);
    for axis in Axis::BOTH {
        let tau = plant.output_torque_nm(axis);
        let want = expected_nm[axis.index()];
        eprintln!("{axis}: {tau:.4} N m, J^T f gives {want:.4} N m");
        // 1 % of the torque plus 2 mN m: the joint solver's residual.
        assert!(
            (tau - want).abs() < 0.01 * want.abs() + 2e-3,
            "{axis}: {tau} N m vs {want} N m"
        );
    }
}
