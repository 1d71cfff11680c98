use super::*;
use crate::exercise::{ArmModel, ArmSide, ExerciseKind, ExerciseParams};

#[test]
fn a_dose_inside_the_limits_keeps_its_numbers() {
    let d = Dose::new("circle", 0.8, Some([10.0, 400.0]), Some(5.0), 3).unwrap();
    assert_eq!(d.exercise(), ExerciseKind::Circle);
    assert!((d.scale() - 0.8).abs() < 1e-12);
    assert_eq!(d.centre_mm(), Some([10.0, 400.0]));
    assert_eq!(d.period_s(), Some(5.0));
    assert_eq!(d.repetitions(), 3);
    // The limits themselves are doses.
    assert!(
        Dose::new(
            "circle",
            MIN_SCALE,
            None,
            Some(MIN_PERIOD_S),
            MAX_REPETITIONS
        )
        .is_ok()
    );
}

#[test]
fn each_limit_is_refused_naming_the_value_and_the_limit() {
    let refused = |d: Result<Dose, DoseError>| d.unwrap_err().to_string();
    assert_eq!(
        refused(Dose::new("juggling", 1.0, None, None, 1)),
        "unknown exercise 'juggling': the library has shoulder, elbow, figure-eight, circle"
    );
    assert_eq!(
        refused(Dose::new("circle", 1e-9, None, None, 1)),
        "scale 0.000000001 is below the smallest, 0.05"
    );
    assert_eq!(
        refused(Dose::new("circle", 1.0, None, Some(0.01), 1)),
        "duration_s 0.01 s is shorter than the shortest repetition, 0.1 s"
    );
    for n in [0_i64, -1, 1001, i64::from(u32::MAX) + 1] {
        assert_eq!(
            refused(Dose::new("circle", 1.0, None, None, n)),
            format!("{n} repetitions is outside 1..=1000")
        );
    }
    assert_eq!(
        refused(Dose::new("circle", f64::NAN, None, None, 1)),
        "scale NaN is not a finite number"
    );
    assert_eq!(
        refused(Dose::new(
            "circle",
            1.0,
            Some([0.0, f64::INFINITY]),
            None,
            1
        )),
        "centre (0, inf) mm is not finite"
    );
    assert!(
        refused(Dose::new("circle", 1.0, None, Some(600.0), 1000))
            .contains("longer than the 14400 s")
    );
    // Left out, the exercise's own repetition time counts toward the whole.
    assert!(Dose::new("circle", 1.0, None, None, 1000).is_ok());
}

#[test]
fn the_fields_are_named_as_the_caller_names_them() {
    let e = Dose::new("circle", 1.0, None, None, 0).unwrap_err();
    assert_eq!(e.field(), Some(DoseField::Repetitions));
    let cli = |f: DoseField| match f {
        DoseField::Repetitions => "--repeat",
        _ => "other",
    };
    assert_eq!(e.named(cli).to_string(), "--repeat 0 is outside 1..=1000");
}

#[test]
fn changes_are_checked_with_the_dose_they_make() {
    let d = Dose::defaults(ExerciseKind::FigureEight);
    let bigger = d
        .changed(&DoseChanges {
            scale: Some(0.5),
            repetitions: Some(4),
            ..DoseChanges::default()
        })
        .unwrap();
    assert!((bigger.scale() - 0.5).abs() < 1e-12);
    assert_eq!(bigger.repetitions(), 4);
    assert_eq!(bigger.period_s(), None);
    let too_many = DoseChanges {
        repetitions: Some(5_000_000_000),
        ..DoseChanges::default()
    };
    assert_eq!(
        d.changed(&too_many),
        Err(DoseError::Repetitions(5_000_000_000))
    );
    assert_eq!(d.changed(&DoseChanges::default()), Ok(d));
}

#[test]
fn params_take_the_dose_and_the_exercise_s_own_for_what_it_leaves_out() {
    let kind = ExerciseKind::Shoulder;
    let own = ExerciseParams::defaults(kind);
    let p = Dose::new("shoulder", 0.7, None, None, 2)
        .unwrap()
        .params(ArmSide::Left, ArmModel::MEAN_ADULT);
    assert_eq!(p.centre, own.centre);
    assert!((p.period_s - own.period_s).abs() < 1e-12);
    assert!((p.scale - 0.7).abs() < 1e-12);
    assert_eq!((p.repetitions, p.side), (2, ArmSide::Left));
    let q = Dose::new("shoulder", 1.0, Some([5.0, 410.0]), Some(3.0), 1)
        .unwrap()
        .params(ArmSide::Right, ArmModel::MEAN_ADULT);
    assert!((q.centre.x_mm - 5.0).abs() < 1e-12 && (q.centre.y_mm - 410.0).abs() < 1e-12);
    assert!((q.period_s - 3.0).abs() < 1e-12);
}

#[cfg(feature = "serde")]
#[test]
fn json_has_one_spelling_and_reads_the_old_keys() {
    let d = Dose::new("circle", 0.8, Some([1.0, 420.0]), Some(6.0), 3).unwrap();
    let json = serde_json::to_value(d).unwrap();
    assert_eq!(
        json,
        serde_json::json!({
            "exercise": "circle", "scale": 0.8, "center_mm": [1.0, 420.0],
            "duration_s": 6.0, "repetitions": 3
        })
    );
    let old: Dose = serde_json::from_value(serde_json::json!({
        "exercise": "circle", "scale": 0.8, "centre_mm": [1.0, 420.0],
        "period_s": 6.0, "repeat": 3
    }))
    .unwrap();
    assert_eq!(old, d);
    let bad = serde_json::from_value::<Dose>(serde_json::json!({
        "exercise": "circle", "scale": 1e-9, "center_mm": null,
        "duration_s": null, "repetitions": 1
    }))
    .unwrap_err();
    assert!(
        bad.to_string()
            .contains("scale 0.000000001 is below the smallest, 0.05"),
        "{bad}"
    );
}
