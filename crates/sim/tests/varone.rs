//! The simulated VARONE wrist: the hand falls further behind and pushes harder at a higher
//! resistance level, energy balances, a seeded run repeats, and the assessment recovers the
//! simulated angles from the IMU stream.

use nurse_controller::varone::{
    AssessmentParams, LevelScale, PrescribedMotion, WristJoint, assess, recover_angles,
};
use nurse_sim::varone::{ImuNoise, WristRun, WristRunConfig, simulate_wrist};

fn run(joint: WristJoint, level: u8, duration_s: f64, noise: ImuNoise) -> WristRun {
    let command = LevelScale::DEFAULT.command(level).unwrap();
    let mut config =
        WristRunConfig::prototype(PrescribedMotion::paper(joint), [command; 3], duration_s);
    config.noise = noise;
    simulate_wrist(&config).unwrap()
}

#[test]
fn a_higher_level_means_more_error_and_more_torque() {
    for joint in [WristJoint::Pronosupination, WristJoint::Flexion] {
        let j = joint.index();
        let runs: Vec<WristRun> = [0, 5, 10]
            .into_iter()
            .map(|level| run(joint, level, 3.2, ImuNoise::default()))
            .collect();
        let rms: Vec<f64> = runs.iter().map(WristRun::rms_error_deg).collect();
        let brake: Vec<f64> = runs.iter().map(|r| r.peak_resistance_nmm()[j]).collect();
        eprintln!("{joint:?}: rms {rms:?} deg, brake peak {brake:?} N mm");
        assert!(rms[0] < rms[1] && rms[1] < rms[2], "{joint:?} {rms:?}");
        assert!(
            brake[0] < brake[1] && brake[1] < brake[2],
            "{joint:?} {brake:?}"
        );
        // At level 0 only bearing drag and the inertia of the hand are left; with the grip on
        // the pronosupination axis (issue 17) that is well under 0.3 deg on every joint.
        assert!(rms[0] < 0.3, "{joint:?} at level 0: {rms:?}");
    }
}

#[test]
fn energy_balances_and_the_brakes_only_take() {
    let r = run(WristJoint::Flexion, 6, 2.0, ImuNoise::default());
    let change = r.energy_j[1] - r.energy_j[0];
    let balance = r.hand_work_j - r.dissipated_j - change;
    eprintln!(
        "hand {:.5} J, brakes {:.5} J, change {:.5} J, residual {:.2e} J",
        r.hand_work_j, r.dissipated_j, change, balance
    );
    assert!(r.dissipated_j > 0.0);
    assert!(balance.abs() < 0.02 * r.hand_work_j.abs(), "{balance}");
}

#[test]
fn a_seeded_run_repeats_exactly() {
    let noise = ImuNoise {
        orientation_deg: 0.2,
        rate_deg_s: 1.0,
        seed: 42,
    };
    let a = run(WristJoint::Deviation, 3, 0.5, noise);
    let b = run(WristJoint::Deviation, 3, 0.5, noise);
    assert_eq!(a, b);
    let c = run(
        WristJoint::Deviation,
        3,
        0.5,
        ImuNoise { seed: 43, ..noise },
    );
    assert_ne!(a.records, c.records);
}

/// Largest and RMS |recovered - true| angle over a run, deg, joint by joint.
fn angle_errors_deg(
    r: &WristRun,
    recovered: &[nurse_kinematics::varone::AnatomicalAngles],
) -> ([f64; 3], [f64; 3]) {
    let mut worst = [0.0f64; 3];
    let mut sq = [0.0f64; 3];
    for (rec, q) in r.records.iter().zip(recovered) {
        for i in 0..3 {
            let e = (q.to_array()[i] - rec.anatomical().to_array()[i])
                .to_degrees()
                .abs();
            worst[i] = worst[i].max(e);
            sq[i] += e * e;
        }
    }
    let n = r.records.len() as f64;
    (worst, sq.map(|s| (s / n).sqrt()))
}

#[test]
fn exact_readings_give_back_the_simulated_angles() {
    let g = nurse_kinematics::varone::VaroneGeometry::PROTOTYPE;
    for joint in WristJoint::ALL {
        let r = run(joint, 4, 3.2, ImuNoise::default());
        let (angles, held) = recover_angles(&g, &r.imu(), 5.0).unwrap();
        let (worst, _) = angle_errors_deg(&r, &angles);
        let held = held.iter().filter(|h| **h).count();
        eprintln!("{joint:?}: worst {worst:?} deg, {held} held");
        // Deviation swings +-30 deg about neutral, 60 deg or more from the gimbal lock at
        // -90 deg: no sample is held and every recovery is exact.
        assert!(worst.iter().all(|e| *e < 1e-6), "{joint:?}: {worst:?}");
        assert_eq!(held, 0, "{joint:?}");
    }
}

#[test]
fn a_noisy_imu_is_assessed_within_a_stated_tolerance() {
    // 0.2 deg of orientation noise per axis and 1 deg/s of gyro noise: about an MPU-9250's
    // fused output at rest.
    let noise = ImuNoise {
        orientation_deg: 0.2,
        rate_deg_s: 1.0,
        seed: 7,
    };
    let g = nurse_kinematics::varone::VaroneGeometry::PROTOTYPE;
    for (joint, level) in [(WristJoint::Flexion, 8), (WristJoint::Pronosupination, 2)] {
        let r = run(joint, level, 6.4, noise);
        let motion = PrescribedMotion::paper(joint);
        let a = assess(&g, &r.imu(), &motion, &AssessmentParams::DEFAULT).unwrap();
        let (worst, rms) = angle_errors_deg(&r, &a.filtered);
        let truth = r.rms_error_deg();
        eprintln!(
            "{joint:?} level {level}: filtered angle error worst {worst:?}, rms {rms:?} deg; tracking rms {:.3} (truth {truth:.3}) deg, lag {:.3} s, SPARC {:.3}",
            a.tracking.rms_error_deg, a.tracking.lag_s, a.smoothness.value
        );
        // At neutral deviation the axes are orthogonal, so orientation noise reaches theta2
        // and theta4 unamplified (1 / sin(theta3) = 1, where the old 15 deg DH rest amplified
        // it 3.9 times); the filter brings it down. Stated tolerance: every filtered angle
        // within 0.15 deg RMS and 1 deg at worst (the ends, where the zero-phase filter has
        // only one side) of the truth, the exercised joint's tracking RMS within 0.1 deg of
        // the true one.
        assert!(rms.iter().all(|e| *e < 0.15), "{joint:?}: {rms:?}");
        assert!(worst.iter().all(|e| *e < 1.0), "{joint:?}: {worst:?}");
        assert!((a.tracking.rms_error_deg - truth).abs() < 0.1, "{joint:?}");
        let j = joint.index();
        assert!(a.range[j].span_rad().to_degrees() > 55.0);
    }
}
