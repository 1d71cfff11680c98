//! Encoder mapping, no-load speed and current sense of the drive train in the linkage.

use std::time::Duration;

use nurse_kinematics::{Encoder, JointAngles};
use nurse_sim::{Axis, BarSection, ContactParams, Plant, PlantConfig, PwmCommand};

fn frictionless(q0: JointAngles) -> Plant {
    let config = PlantConfig {
        contact: ContactParams::FRICTIONLESS,
        ..PlantConfig::default()
    };
    Plant::new(config, q0).unwrap()
}

#[test]
fn encoder_count_follows_the_proximal_angle_within_one_count() {
    let mut plant = Plant::new(
        PlantConfig::default(),
        JointAngles::from_degrees(115.0, 55.0),
    )
    .unwrap();
    plant.set_duty(Axis::M1, 0.08).unwrap();
    plant.set_duty(Axis::M2, -0.05).unwrap();
    let enc = Encoder::PROTOTYPE;
    let mut moved = [0_i32; 2];
    let start = [
        plant.encoder_counts(Axis::M1),
        plant.encoder_counts(Axis::M2),
    ];
    for _ in 0..300 {
        plant.step();
        let q = plant.joint_angles().to_array();
        for axis in Axis::BOTH {
            let expected = enc.counts_from_rad(q[axis.index()]).unwrap();
            let got = plant.encoder_counts(axis);
            assert!(
                (got - expected).abs() <= 1,
                "{axis}: {got} counts, expected {expected}"
            );
            moved[axis.index()] = got - start[axis.index()];
        }
    }
    // The motion spanned thousands of counts in the commanded directions.
    assert!(moved[0] > 2000 && moved[1] < -2000, "moved {moved:?}");

    // Reset position makes the present place count 0.
    plant.reset_encoder(Axis::M1);
    assert!(plant.encoder_counts(Axis::M1).abs() <= 1);
}

#[test]
fn constant_pwm_gives_the_no_load_speed() {
    // The pantograph's inertia, reflected to the motors, dwarfs the rotors' and couples the
    // two axes, so with real links the speeds take seconds to settle, longer than the five-bar
    // can turn before the pantograph is stretched. Links of a hundredth of the density leave
    // the drive's own time constant (about 5 ms) in charge.
    let config = PlantConfig {
        contact: ContactParams::FRICTIONLESS,
        section: BarSection {
            density_kg_m3: 27.0,
            ..BarSection::PROTOTYPE
        },
        ..PlantConfig::default()
    };
    let mut plant = Plant::new(config, JointAngles::from_degrees(130.0, 50.0)).unwrap();
    let pwm = PwmCommand {
        magnitude: 26,
        reverse: true,
    };
    // Both motors at the same duty turn the five-bar about O without changing its shape.
    plant.set_pwm(Axis::M1, pwm);
    plant.set_pwm(Axis::M2, pwm);
    plant.advance(Duration::from_millis(100));
    let expected = plant
        .drive_params(Axis::M1)
        .no_load_output_speed_rad_s(pwm.duty());
    let c0 = [
        plant.encoder_counts(Axis::M1),
        plant.encoder_counts(Axis::M2),
    ];
    plant.advance(Duration::from_millis(50));
    let c1 = [
        plant.encoder_counts(Axis::M1),
        plant.encoder_counts(Axis::M2),
    ];
    for i in 0..2 {
        let measured = f64::from(c1[i] - c0[i]) / 0.050 / 284_000.0 * std::f64::consts::TAU;
        eprintln!(
            "axis {i}: {:.2} deg/s, expected {:.2} deg/s",
            measured.to_degrees(),
            expected.to_degrees()
        );
        let rel = (measured - expected).abs() / expected.abs();
        assert!(rel < 0.01, "axis {i}: {measured} rad/s vs {expected} rad/s");
    }
    // 26/255 of 818.87 deg/s, less the friction current's resistive drop.
    assert!(
        (expected.to_degrees() + 81.03).abs() < 0.05,
        "{}",
        expected.to_degrees()
    );
    // Running free the motor draws only its no-load current.
    let i = plant.current_a(Axis::M1);
    assert!((i.abs() - 0.040).abs() < 0.005, "{i} A");
    assert_eq!(plant.current_adc(Axis::M1), 2);
}

#[test]
fn stalled_motor_current_reads_on_the_adc() {
    // Push the two proximal links against each other: they cannot both turn the same
    // five-bar apart, so a small opposite drive on both ends near a stall.
    let mut plant = frictionless(JointAngles::from_degrees(120.0, 60.0));
    plant.set_duty(Axis::M1, 0.05).unwrap();
    plant.set_duty(Axis::M2, 0.05).unwrap();
    plant.step();
    plant.step();
    // Early on the shaft barely turns: the current is near the stall value 1.2 V / 2 ohm.
    let i = plant.current_a(Axis::M1);
    assert!(i > 0.4 && i < 0.61, "{i} A");
    let adc = plant.current_adc(Axis::M1);
    assert_eq!(adc, (i * 39.0).round() as u8);
    assert!(plant.output_torque_nm(Axis::M1) > 0.0);
}
