//! The VARONE brakes over random commands and rates: the torque never helps the motion, is 0
//! at rest, and grows with the resistance level.

use nurse_controller::varone::{ElectromagnetCommand, LevelScale, WristJoint, WristResistance};
use proptest::prelude::*;

fn duty() -> impl Strategy<Value = ElectromagnetCommand> {
    (0.0..=1.0f64).prop_map(|d| ElectromagnetCommand::from_duty(d).unwrap())
}

proptest! {
    #[test]
    fn the_torque_opposes_the_rate_and_vanishes_at_rest(
        u in duty(),
        rates in prop::array::uniform3(-5.0..5.0f64),
    ) {
        let r = WristResistance::PROTOTYPE;
        let t = r.torques_nmm([u; 3], rates);
        for i in 0..3 {
            prop_assert!(t[i] * rates[i] <= 0.0, "joint {i}: {} at {}", t[i], rates[i]);
        }
        prop_assert!(r.dissipation_w([u; 3], rates) >= 0.0);
        prop_assert_eq!(r.torques_nmm([u; 3], [0.0; 3]), [0.0; 3]);
        // Smooth through zero: a tiny rate gives a tiny torque, no jump.
        let tiny = r.torques_nmm([u; 3], [1e-9; 3]);
        prop_assert!(tiny.iter().all(|v| v.abs() < 1e-4));
    }

    #[test]
    fn a_higher_level_resists_more_at_any_rate(
        level in 0u8..10,
        rate in prop_oneof![-5.0..-1e-3f64, 1e-3..5.0f64],
    ) {
        let scale = LevelScale::DEFAULT;
        let (lo, hi) = (scale.command(level).unwrap(), scale.command(level + 1).unwrap());
        let r = WristResistance::PROTOTYPE;
        for joint in WristJoint::ALL {
            let i = joint.index();
            let (a, b) = (r.joints[i].torque_nmm(lo, rate), r.joints[i].torque_nmm(hi, rate));
            prop_assert!(b.abs() > a.abs(), "{joint:?} level {level}: {a} then {b}");
        }
    }
}

#[test]
fn equal_level_steps_are_equal_torque_steps() {
    // The brake part grows with the square of the coil current, and the levels take the
    // square root, so a friction joint's torque is linear in the level.
    let r = WristResistance::PROTOTYPE;
    let flexion = WristJoint::Flexion.index();
    let t: Vec<f64> = (0..=10)
        .map(|l| {
            let u = LevelScale::DEFAULT.command(l).unwrap();
            -r.joints[flexion].torque_nmm(u, 1.0)
        })
        .collect();
    let step = t[1] - t[0];
    for w in t.windows(2) {
        assert!(((w[1] - w[0]) - step).abs() < 1e-9, "{t:?}");
    }
    assert!((step - 16.0).abs() < 1e-6, "{step}");
}
