//! `nurse-ctl patient ...` and `session ...` against a database in a scratch data folder.

mod common;

use common::{Scratch, refused};

#[test]
fn patients_are_added_listed_shown_and_prescribed() {
    let data = Scratch::new("patients");
    let added = data.json(&[
        "patient",
        "add",
        "P-001",
        "--name",
        "Ada",
        "--arm",
        "left",
        "--upper-arm-mm",
        "300",
    ]);
    assert_eq!(added["arm"], "left");
    assert_eq!(added["forearm_mm"], 347.5);
    assert!(data.0.as_path().join("nurse.sqlite3").exists());
    data.json(&["patient", "add", "P-002"]);
    let list = data.json(&["patient", "list"]);
    assert_eq!(list.as_array().unwrap().len(), 2);
    let rx = data.json(&[
        "patient",
        "prescribe",
        "P-001",
        "figure-eight",
        "--scale",
        "0.8",
        "--center",
        "-20,430",
        "--repeat",
        "3",
    ]);
    assert_eq!(rx["center_mm"], serde_json::json!([-20.0, 430.0]));
    let shown = data.json(&["patient", "show", "P-001"]);
    assert_eq!(shown["prescriptions"][0]["repetitions"], 3);
    assert_eq!(shown["sessions"], 0);
}

#[test]
fn bad_patient_input_is_refused_with_the_reason() {
    let data = Scratch::new("bad-patients");
    refused(&data.run(&["patient", "add", "no spaces"]), "patient id");
    refused(
        &data.run(&["patient", "add", "P1", "--forearm-mm", "35"]),
        "--forearm-mm 35",
    );
    refused(
        &data.run(&["patient", "add", "P1", "--arm", "middle"]),
        "middle",
    );
    data.json(&["patient", "add", "P1"]);
    refused(&data.run(&["patient", "add", "P1"]), "exists already");
    refused(&data.run(&["patient", "show", "P9"]), "'P9' does not exist");
    refused(
        &data.run(&[
            "patient",
            "prescribe",
            "P1",
            "figure-eight",
            "--scale",
            "-1",
        ]),
        "greater than zero",
    );
    refused(
        &data.run(&[
            "patient",
            "prescribe",
            "P1",
            "figure-eight",
            "--center",
            "12",
        ]),
        "X_MM,Y_MM",
    );
    // A prescription the device could not play is refused as `exercise run` would refuse
    // it, and nothing is stored.
    refused(
        &data.run(&["patient", "prescribe", "P1", "circle", "--center", "0,850"]),
        "leaves the workspace",
    );
    refused(
        &data.run(&[
            "patient",
            "prescribe",
            "P1",
            "figure-eight",
            "--duration",
            "0.5",
        ]),
        "exercise figure-eight",
    );
    assert_eq!(
        data.json(&["patient", "show", "P1"])["prescriptions"],
        serde_json::json!([])
    );
    refused(&data.run(&["session", "progress", "P9"]), "does not exist");
}

#[test]
fn an_empty_history_reports_no_progress() {
    let data = Scratch::new("sessions");
    data.json(&["patient", "add", "P1"]);
    assert_eq!(data.json(&["session", "list"]), serde_json::json!([]));
    let progress = data.json(&["session", "progress", "P1"]);
    assert_eq!(progress["sessions"], serde_json::json!([]));
    assert!(progress["rms_error_trend_mm_per_session"].is_null());
}
