//! The patient-force estimate against the simulator's true hand force, in closed loop: the
//! host streams set-points at 50 Hz to the emulated boards on the assist gains, and estimates
//! the hand's force from what the boards report (current magnitude, position error, counts)
//! through the drive model, the rigid-body model and J^-T.

mod assist_host;

use assist_host::{Host, rms};
use nurse_controller::path::{FigureEight, SmoothLoop, Timed, Trajectory};
use nurse_kinematics::Point;
use nurse_sim::{Patient, SpringDamperHand};

/// Held at home against a steady push, the estimate settles within 0.5 N of the push on
/// average over the last half second of each hold: at rest the wheels stick to the table,
/// which holds up to 0.37 N at F (and 0.1 N at E, a quarter of that at F) in any direction, so
/// the motors hold that much more or less than the hand alone needs, and nothing the boards
/// report can tell the two apart.
#[test]
fn at_rest_the_estimate_finds_a_steady_push() {
    for push in [
        Point::new(1.5, 0.0),
        Point::new(0.0, -2.0),
        Point::new(-1.0, 1.0),
    ] {
        let mut host = Host::new(Patient::Constant(push));
        let home_f = host.geometry().forward_f(assist_host::home()).unwrap();
        let mut errors = Vec::new();
        let mut mean = Point::ORIGIN;
        for k in 0..100 {
            let m = host.cycle(home_f);
            if k >= 75 {
                errors.push(m.estimate.force_n - m.true_hand_n);
                mean = mean + m.estimate.force_n * (1.0 / 25.0);
            }
        }
        let (err_mean, err_rms) = (mean.distance(push), rms(&errors));
        println!("at rest, push {push:?}: mean {mean:?} ({err_mean:.3} N off), RMS {err_rms:.3} N");
        assert!(err_mean < 0.5, "{push:?}: mean estimate {mean:?}");
        assert!(err_rms < 0.6, "{push:?}: {err_rms} N RMS");
    }
}

/// Along the figure eight (two loops, 16 s) with a hand of up to 2 N pulling towards a
/// wandering target (as `--sim-fault hand=2`): cycle by cycle the error is under 0.8 N RMS
/// (one current sample per board per cycle catches the servo's ripple), and the estimate
/// averaged over 0.2 s, about what the assist law's virtual mass passes, is under 0.5 N RMS
/// (`docs/assist.md` states the figures).
#[test]
fn in_motion_the_estimate_follows_the_hand() {
    let hand = SpringDamperHand {
        centre_mm: Point::new(0.0, 424.0),
        amplitude_mm: Point::new(120.0, 60.0),
        frequency_hz: [0.11, 0.17],
        stiffness_n_per_mm: 0.05,
        damping_n_s_per_mm: 0.002,
        max_force_n: 2.0,
    };
    let mut host = Host::new(Patient::SpringDamper(hand));
    let eight = Timed::new(
        FigureEight::device_default(),
        SmoothLoop::new(8.0, 2).unwrap(),
    );
    host.approach(eight.position(0.0));
    let mut errors = Vec::new();
    let mut truth = Vec::new();
    for k in 1..=800 {
        let m = host.cycle(eight.position(f64::from(k) * 0.02));
        if k > 25 {
            errors.push(m.estimate.force_n - m.true_hand_n);
            truth.push(m.true_hand_n);
        }
    }
    let (err, size) = (rms(&errors), rms(&truth));
    let averaged: Vec<Point> = errors
        .windows(10)
        .map(|w| w.iter().fold(Point::ORIGIN, |a, b| a + *b) * 0.1)
        .collect();
    let err_avg = rms(&averaged);
    println!(
        "figure eight: estimate error {err:.3} N RMS per cycle, {err_avg:.3} N RMS over 0.2 s, the hand {size:.3} N RMS"
    );
    assert!(err < 0.8, "{err} N RMS");
    assert!(err_avg < 0.5, "{err_avg} N RMS averaged");
    assert!(size > 1.5, "the hand pulled only {size} N RMS");
}
