//! Issue 27: the dose's validators disagreed. A prescription's scale of 1e-9 passed the store's
//! own check (any positive number) and the clinic's schema (`scale > 0`), was pulled to the
//! device, and was refused only when the preflight met it (below 0.05). There is one check now,
//! `Dose::new`, and each of the three refuses the same number with the same words.

mod common;

use common::{Scratch, refused};
use nurse_clinic::pull::PrescriptionRecord;

/// What all three say of the scale.
const WHY: &str = "scale 0.000000001 is below the smallest, 0.05";

#[test]
fn a_scale_of_1e_9_passed_the_store_and_was_refused_by_preflight() {
    // The preflight, as `exercise run --scale 1e-9` meets it.
    let preflight = nurse_app::preflight::checked_dose("circle", 1e-9, None, None, 1)
        .unwrap_err()
        .to_string();
    assert_eq!(
        preflight,
        "exercise circle: --scale 0.000000001 is below the smallest, 0.05"
    );
    assert!(preflight.ends_with(&WHY["scale".len()..]));

    // The clinic's pull: the record is refused where it enters the device.
    let record = PrescriptionRecord {
        id: uuid::Uuid::from_u128(1),
        patient_id: uuid::Uuid::from_u128(2),
        exercise: "circle".into(),
        scale: 1e-9,
        center_mm: None,
        duration_s: None,
        repetitions: 1,
    };
    assert_eq!(record.pulled().unwrap_err().to_string(), WHY);

    // The store: a row edited to 1e-9 is damaged, for `patient show` and for a session alike.
    let data = Scratch::new("dose-1e-9");
    data.json(&["patient", "add", "P1"]);
    data.json(&["patient", "prescribe", "P1", "circle"]);
    rusqlite::Connection::open(data.0.join("nurse.sqlite3"))
        .unwrap()
        .execute("UPDATE prescriptions SET scale = 1e-9", [])
        .unwrap();
    refused(&data.run(&["patient", "show", "P1"]), WHY);
    refused(
        &data.run(&["exercise", "run", "circle", "--patient", "P1"]),
        WHY,
    );
}
