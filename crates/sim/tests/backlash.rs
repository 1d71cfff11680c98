//! Gearhead backlash: the motor turns through the play before the link follows.

use std::time::Duration;

use nurse_kinematics::JointAngles;
use nurse_sim::{Axis, DriveParams, GearheadParams, Plant, PlantConfig};

const PLAY_RAD: f64 = 0.0175; // 1 degree at the output

#[test]
fn reversing_crosses_a_dead_zone_of_the_configured_width() {
    let drive = DriveParams {
        gearhead: GearheadParams {
            backlash_rad: PLAY_RAD,
            ..GearheadParams::PROTOTYPE
        },
        ..DriveParams::PROTOTYPE
    };
    let config = PlantConfig {
        drives: [drive, DriveParams::PROTOTYPE],
        ..PlantConfig::default()
    };
    let mut plant = Plant::new(config, JointAngles::from_degrees(120.0, 60.0)).unwrap();
    let play = |p: &Plant| p.rotor_angle_rad(Axis::M1) - p.joint_angles().theta1_rad;

    // Push forward until the play is taken up on the positive side.
    plant.set_duty(Axis::M1, 0.04).unwrap();
    plant.advance(Duration::from_millis(300));
    let forward = play(&plant);

    // Reverse: the rotor crosses the play while the link stays put, then drags it back.
    plant.set_duty(Axis::M1, -0.04).unwrap();
    let link_at_reversal = plant.joint_angles().theta1_rad;
    let rotor_at_reversal = plant.rotor_angle_rad(Axis::M1);
    let mut rotor_travel_before_link_moved = None;
    for _ in 0..300 {
        plant.step();
        let link_back = link_at_reversal - plant.joint_angles().theta1_rad;
        if rotor_travel_before_link_moved.is_none() && link_back > 2e-4 {
            rotor_travel_before_link_moved =
                Some(rotor_at_reversal - plant.rotor_angle_rad(Axis::M1));
        }
    }
    let backward = play(&plant);
    let width = forward - backward;
    eprintln!(
        "play forward {forward:.5}, backward {backward:.5}, width {width:.5} rad; rotor travel before the link moved {rotor_travel_before_link_moved:?}"
    );
    assert!(
        (width - PLAY_RAD).abs() < 0.05 * PLAY_RAD,
        "dead zone {width} rad"
    );
    let travel = rotor_travel_before_link_moved.expect("the link followed in the end");
    assert!(
        travel > 0.9 * PLAY_RAD,
        "link moved after {travel} rad of rotor travel"
    );
    // Without play the rotor is the link.
    assert_eq!(
        plant.rotor_angle_rad(Axis::M2),
        plant.joint_angles().theta2_rad
    );
}
