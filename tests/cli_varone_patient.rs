//! A patient's VARONE levels end to end: `patient prescribe ... --varone-levels P,D,F` stores
//! them, `patient show` names them, `varone simulate --patient ID` runs at them and records a
//! session whose VARONE figures `session list` and `session show` print beside NURSE's; the
//! `[varone]` configuration section gives the levels of a patient who has none; refusals exit
//! 2 with nothing written.

mod common;

use common::{Scratch, refused};

fn add_patient(s: &Scratch, id: &str) {
    s.json(&[
        "patient",
        "add",
        id,
        "--upper-arm-mm",
        "300",
        "--forearm-mm",
        "360",
    ]);
}

#[test]
fn prescribed_levels_drive_the_wrist_session_and_show_in_the_history() {
    let s = Scratch::new("varone-patient");
    add_patient(&s, "P1");
    let rx = s.json(&[
        "patient",
        "prescribe",
        "P1",
        "circle",
        "--varone-levels",
        "2,4,6",
    ]);
    assert_eq!(rx["varone_levels"], serde_json::json!([2, 4, 6]), "{rx}");
    let shown = s.json(&["patient", "show", "P1"]);
    assert_eq!(
        shown["varone_levels"],
        serde_json::json!([2, 4, 6]),
        "{shown}"
    );

    // No --level: the patient's stored levels.
    let sim = s.json(&[
        "varone",
        "simulate",
        "--motion",
        "flexion",
        "--duration",
        "1",
        "--patient",
        "P1",
    ]);
    let levels: Vec<u64> = sim["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["level"].as_u64().unwrap())
        .collect();
    assert_eq!(levels, [2, 4, 6], "{sim}");
    let session = sim["session"].as_i64().expect("a session number");
    let rms = sim["rms_error_deg"].as_f64().unwrap();

    let list = s.json(&["session", "list", "--patient", "P1"]);
    let row = &list.as_array().unwrap()[0];
    assert_eq!(row["id"].as_i64(), Some(session));
    assert_eq!(row["exercise"], "varone-flexion");
    assert_eq!(row["stopped"], "completed");
    assert_eq!(row["varone"]["motion"], "flexion");
    assert_eq!(row["varone"]["levels"], serde_json::json!([2, 4, 6]));
    assert!((row["varone"]["rms_error_deg"].as_f64().unwrap() - rms).abs() < 1e-12);
    let text = s.run(&["session", "show", &session.to_string()]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("varone flexion at levels 2,4,6"), "{text}");

    // --level still wins over the stored levels.
    let sim = s.json(&[
        "varone",
        "simulate",
        "--duration",
        "1",
        "--patient",
        "P1",
        "--level",
        "0",
    ]);
    assert_eq!(sim["level"], 0);

    // Levels beyond the scale are refused, and nothing is stored.
    refused(
        &s.run(&[
            "patient",
            "prescribe",
            "P1",
            "circle",
            "--varone-levels",
            "2,11,6",
        ]),
        "level 11 is above the top level 10",
    );
    let shown = s.json(&["patient", "show", "P1"]);
    assert_eq!(shown["prescriptions"].as_array().unwrap().len(), 1);
    assert_eq!(shown["varone_levels"], serde_json::json!([2, 4, 6]));
    // An unknown patient is refused before any simulation or log.
    refused(
        &s.run(&["varone", "simulate", "--duration", "1", "--patient", "P9"]),
        "P9",
    );
    assert_eq!(
        s.json(&["session", "list"]).as_array().unwrap().len(),
        2,
        "only the two wrist sessions"
    );
}

#[test]
fn the_configuration_gives_the_levels_of_a_patient_without_any() {
    let s = Scratch::new("varone-config");
    add_patient(&s, "P2");
    let config = s.0.join("nurse.toml");
    std::fs::write(
        &config,
        "[varone]\npronosupination_level = 1\ndeviation_level = 3\nflexion_level = 5\n",
    )
    .unwrap();
    let config = config.to_str().unwrap();
    let sim = s.json(&[
        "--config",
        config,
        "varone",
        "simulate",
        "--duration",
        "1",
        "--patient",
        "P2",
    ]);
    assert_eq!(sim["level"], 5, "flexion's level: {sim}");
    assert_eq!(sim["joints"][1]["level"], 3);

    let bad = s.0.join("bad.toml");
    std::fs::write(&bad, "[varone]\ndeviation_level = 11\n").unwrap();
    refused(
        &s.run(&[
            "--config",
            bad.to_str().unwrap(),
            "varone",
            "fk",
            "0",
            "0",
            "0",
        ]),
        "[varone] deviation_level = 11 must be a level from 0 to 10",
    );
    std::fs::write(&bad, "[varone]\ncutoff_hz = 60.0\n").unwrap();
    refused(
        &s.run(&[
            "--config",
            bad.to_str().unwrap(),
            "varone",
            "fk",
            "0",
            "0",
            "0",
        ]),
        "cutoff_hz = 60 must be between 1 and 20 Hz",
    );
}
