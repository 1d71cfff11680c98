use nurse_kinematics::{Encoder, Geometry, Point, Unreachable};

use super::*;
use crate::path::Trajectory;

fn build(kind: ExerciseKind, params: &ExerciseParams) -> Exercise {
    Exercise::new(kind, params).unwrap()
}

fn samples(ex: &Exercise, n: usize) -> impl Iterator<Item = (f64, Point)> + '_ {
    let d = ex.duration_s();
    (0..=n).map(move |i| {
        let t = d * i as f64 / n as f64;
        (t, ex.position(t))
    })
}

#[test]
fn every_library_exercise_passes_on_both_arms_and_lasts_its_period() {
    let g = Geometry::prototype();
    for kind in ExerciseKind::ALL {
        for side in [ArmSide::Right, ArmSide::Left] {
            let params = ExerciseParams {
                repetitions: 2,
                side,
                ..ExerciseParams::defaults(kind)
            };
            let checked = build(kind, &params)
                .check(&g, &WorkspaceCheck::DEFAULT)
                .unwrap_or_else(|e| panic!("{kind} ({side:?}) refused: {e}"));
            assert_eq!(checked.duration_s(), 2.0 * kind.default_period_s());
            assert_eq!(checked.exercise().name(), kind.name());
            for t in [0.0, checked.duration_s()] {
                let v = checked.exercise().motion(t).velocity_mm_s.norm();
                assert!(v < 1e-9, "{kind} moves at {v} mm/s at t = {t} s");
                let rates = checked.setpoint(t).unwrap().rates_rad_s;
                assert!(rates[0].abs() < 1e-9 && rates[1].abs() < 1e-9);
            }
        }
    }
}

#[test]
fn shoulder_exercise_is_an_arc_about_the_shoulder_through_the_centre() {
    let params = ExerciseParams::defaults(ExerciseKind::Shoulder);
    let ex = build(ExerciseKind::Shoulder, &params);
    let shoulder = params.arm.shoulder(params.centre);
    for (t, p) in samples(&ex, 300) {
        assert!(
            (p.distance(shoulder) - 450.0).abs() < 1e-9,
            "off the arc at t = {t}"
        );
    }
    // Mid-sweep of the outward stroke (a quarter period) is the centre.
    assert!(ex.position(1.5).distance(params.centre) < 1e-9);
    // Sweep of 60 degrees: the ends are 2 r sin(30 deg) = r apart.
    assert!((ex.position(0.0).distance(ex.position(3.0)) - 450.0).abs() < 1e-9);
}

#[test]
fn elbow_exercise_keeps_the_upper_arm_still() {
    let params = ExerciseParams {
        scale: 0.5,
        ..ExerciseParams::defaults(ExerciseKind::Elbow)
    };
    let ex = build(ExerciseKind::Elbow, &params);
    let elbow = params.arm.elbow(params.centre);
    for (t, p) in samples(&ex, 300) {
        assert!(
            (p.distance(elbow) - 347.5).abs() < 1e-9,
            "off the arc at t = {t}"
        );
    }
    // Scale 0.5: a 30 degree sweep, chord 2 r sin(15 deg).
    let chord = 2.0 * 347.5 * 15f64.to_radians().sin();
    assert!((ex.position(0.0).distance(ex.position(3.0)) - chord).abs() < 1e-9);
}

#[test]
fn left_arm_is_the_mirror_image_about_the_centre() {
    for kind in ExerciseKind::ALL {
        let right = ExerciseParams {
            centre: Point::new(40.0, 430.0),
            ..ExerciseParams::defaults(kind)
        };
        let left = ExerciseParams {
            side: ArmSide::Left,
            ..right
        };
        let (r, l) = (build(kind, &right), build(kind, &left));
        for i in 0..=50 {
            let t = r.duration_s() * f64::from(i) / 50.0;
            let (mr, ml) = (r.motion(t), l.motion(t));
            assert!((ml.position.x_mm - (80.0 - mr.position.x_mm)).abs() < 1e-9);
            assert_eq!(ml.position.y_mm, mr.position.y_mm);
            assert_eq!(ml.velocity_mm_s.x_mm, -mr.velocity_mm_s.x_mm);
        }
    }
}

#[test]
fn default_figure_eight_drives_both_motors_through_about_twenty_degrees() {
    let g = Geometry::prototype();
    let ex = build(
        ExerciseKind::FigureEight,
        &ExerciseParams::defaults(ExerciseKind::FigureEight),
    );
    let mut range = [(f64::MAX, f64::MIN); 2];
    for (_, p) in samples(&ex, 800) {
        let q = g.inverse(p).unwrap().to_array();
        for j in 0..2 {
            range[j] = (range[j].0.min(q[j]), range[j].1.max(q[j]));
        }
    }
    for (lo, hi) in range {
        let span_deg = (hi - lo).to_degrees();
        assert!((15.0..=30.0).contains(&span_deg), "span {span_deg} deg");
    }
}

#[test]
fn refusal_names_the_first_sample_past_the_reach() {
    let g = Geometry::prototype();
    let params = ExerciseParams {
        scale: 5.0,
        ..ExerciseParams::defaults(ExerciseKind::FigureEight)
    };
    let check = WorkspaceCheck::DEFAULT;
    // The left tip, (-750, 424) mm, is 789 mm from A: out of reach at t = 0.
    let err = build(ExerciseKind::FigureEight, &params)
        .check(&g, &check)
        .unwrap_err();
    let CheckError::Refused(r) = err else {
        panic!("expected a refusal, got {err}")
    };
    assert_eq!((r.sample, r.t_s), (0, 0.0));
    assert_eq!(r.point, Point::new(-750.0, 424.0));
    assert_eq!(r.reason, g.inverse(r.point).unwrap_err());

    // A circle that starts inside and leaves later: the sample before the refused one is fine.
    let circle = ExerciseParams {
        // Radius 310 mm: the top, at s = 3/4, is 730 mm from A, past the 720 mm reach.
        centre: Point::new(0.0, 600.0),
        scale: 3.1,
        ..ExerciseParams::defaults(ExerciseKind::Circle)
    };
    let ex = build(ExerciseKind::Circle, &circle);
    let CheckError::Refused(r) = ex.clone().check(&g, &check).unwrap_err() else {
        panic!("expected a refusal")
    };
    assert!(r.sample > 0);
    let before = ex.position((r.sample - 1) as f64 / check.rate_hz);
    assert!(g.inverse(before).is_ok());
    assert_eq!(ex.position(r.t_s), r.point);
    assert_eq!(r.reason.limit_name(), "pantograph_reach");
    assert!(r.t_s > 0.5 * ex.duration_s());
}

#[test]
fn joint_margin_refuses_just_past_the_closest_approach_and_not_before() {
    let g = Geometry::prototype();
    let ex = build(
        ExerciseKind::Shoulder,
        &ExerciseParams::defaults(ExerciseKind::Shoulder),
    );
    let check = WorkspaceCheck::DEFAULT;
    // Closest approach to a joint limit over the check's own samples.
    let n = libm::ceil(ex.duration_s() * check.rate_hz) as usize;
    let closest_rad = (0..=n)
        .map(|i| {
            g.inverse(ex.position(i as f64 / check.rate_hz))
                .unwrap()
                .to_array()
        })
        .flat_map(|q| q.into_iter().map(|a| a.min(core::f64::consts::PI - a)))
        .fold(f64::MAX, f64::min);
    assert!(
        ex.clone()
            .check(&g, &WorkspaceCheck::with_margin(closest_rad - 1e-9))
            .is_ok()
    );
    let err = ex
        .check(&g, &WorkspaceCheck::with_margin(closest_rad + 1e-9))
        .unwrap_err();
    assert!(matches!(
        err,
        CheckError::Refused(OutOfReach {
            reason: Unreachable::JointLimit { .. },
            ..
        })
    ));
}

#[test]
fn malformed_checks_and_customisations_are_refused() {
    let g = Geometry::prototype();
    let kind = ExerciseKind::Circle;
    let ex = build(kind, &ExerciseParams::defaults(kind));
    let bad_rate = WorkspaceCheck {
        rate_hz: 0.0,
        ..WorkspaceCheck::DEFAULT
    };
    assert_eq!(
        ex.clone().check(&g, &bad_rate),
        Err(CheckError::BadRate { rate_hz: 0.0 })
    );
    assert!(matches!(
        ex.check(&g, &WorkspaceCheck::with_margin(2.0)),
        Err(CheckError::BadMargin { .. })
    ));
    let zero_scale = ExerciseParams {
        scale: 0.0,
        ..ExerciseParams::defaults(kind)
    };
    assert_eq!(
        Exercise::new(kind, &zero_scale),
        Err(ExerciseError::NotPositive {
            what: "scale",
            value: 0.0
        })
    );
}

#[test]
fn setpoints_convert_to_encoder_counts() {
    let g = Geometry::prototype();
    let kind = ExerciseKind::FigureEight;
    let checked = build(kind, &ExerciseParams::defaults(kind))
        .check(&g, &WorkspaceCheck::DEFAULT)
        .unwrap();
    let enc = Encoder::new(284_000, 0.0).unwrap();
    let sp = checked.setpoint(2.0).unwrap();
    let counts = sp.counts(&[enc, enc]).unwrap();
    for (c, a) in counts.iter().zip(sp.angles.to_array()) {
        assert!((enc.rad_from_counts(*c) - a).abs() <= enc.rad_per_count());
    }
}
