//! The rolling resistance under F resists F's motion with coefficient x load.

use std::time::Duration;

use nurse_kinematics::JointAngles;
use nurse_sim::{Axis, Plant, PlantConfig};

#[test]
fn rolling_resistance_at_f_opposes_its_motion() {
    let mut plant = Plant::new(
        PlantConfig::default(),
        JointAngles::from_degrees(120.0, 60.0),
    )
    .unwrap();
    plant.set_duty(Axis::M1, 0.03).unwrap();
    plant.set_duty(Axis::M2, 0.03).unwrap();
    plant.advance(Duration::from_millis(200));
    let v = plant.f_velocity_mm_s();
    let f = plant.table_force_f_n();
    eprintln!("v {v:?} mm/s, table force {f:?} N");
    assert!(v.norm() > 10.0, "F barely moves: {v:?}");
    // 0.01 x 37 N = 0.37 N, against the motion.
    assert!((f.norm() - 0.37).abs() < 0.02, "{f:?}");
    let cos = (f.x_mm * v.x_mm + f.y_mm * v.y_mm) / (f.norm() * v.norm());
    assert!(cos < -0.99, "force not against the motion: cos {cos}");
}
