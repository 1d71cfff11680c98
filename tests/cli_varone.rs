//! `nurse-ctl varone ...` as a user runs it: simulate an exercise into a log and a CSV,
//! assess both, the kinematics round trip, and the refusals (exit 2, one line).

mod common;

use common::{Scratch, refused};
use serde_json::Value;

fn number(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing or not a number in {v}"))
}

#[test]
fn simulate_then_assess_the_log_and_the_csv() {
    let scratch = Scratch::new("varone-roundtrip");
    let log = scratch.0.join("wrist.mcap");
    let csv = scratch.0.join("wrist.csv");
    let (log_s, csv_s) = (log.to_str().unwrap(), csv.to_str().unwrap());
    let sim = scratch.json(&[
        "varone",
        "simulate",
        "--motion",
        "pronosupination",
        "--level",
        "3",
        "--duration",
        "4",
        "--noise-deg",
        "0.1",
        "--csv",
        csv_s,
        "--log",
        log_s,
    ]);
    assert_eq!(sim["motion"], "pronosupination");
    assert_eq!(sim["level"], 3);
    assert_eq!(sim["samples"], 401);
    assert_eq!(sim["log"], log_s);
    assert_eq!(sim["csv"], csv_s);
    let joints = sim["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 3);
    assert_eq!(joints[0]["joint"], "pronosupination");
    for key in [
        "min_deg",
        "max_deg",
        "peak_resistance_nmm",
        "peak_hand_torque_nmm",
    ] {
        assert!(joints[0][key].is_number(), "{key} in {sim}");
    }

    // The log's metadata names the motion, so assess needs no --motion.
    let from_log = scratch.json(&["varone", "assess", log_s]);
    assert_eq!(from_log["format"], "mcap");
    assert_eq!(from_log["motion"], "pronosupination");
    assert_eq!(from_log["samples"], 401);
    assert_eq!(from_log["filter"]["kind"], "butterworth2_zero_phase");
    assert_eq!(number(&from_log["filter"], "cutoff_hz"), 5.0);
    // The assessed RMS is the simulated (true) one, to within the noise left after filtering.
    let rms = number(&from_log, "rms_error_deg");
    assert!(
        (rms - number(&sim, "rms_error_deg")).abs() < 0.1,
        "{from_log} vs {sim}"
    );
    let rom = &from_log["joints"][0];
    assert!((55.0..65.0).contains(&number(rom, "rom_deg")), "{rom}");
    for key in [
        "max_error_deg",
        "lag_s",
        "sparc",
        "sparc_cutoff_hz",
        "amplitude_deg",
        "held_samples",
    ] {
        assert!(from_log[key].is_number(), "{key} in {from_log}");
    }

    // The CSV holds the same readings, so the same assessment (to the last digit or so:
    // serde_json's default float parsing is not always correctly rounded).
    let from_csv = scratch.json(&["varone", "assess", csv_s, "--motion", "pronosupination"]);
    assert_eq!(from_csv["format"], "csv");
    assert!((number(&from_csv, "rms_error_deg") - rms).abs() < 1e-9);
    for (a, b) in from_csv["joints"]
        .as_array()
        .unwrap()
        .iter()
        .zip(from_log["joints"].as_array().unwrap())
    {
        assert_eq!(a["joint"], b["joint"]);
        assert!((number(a, "rom_deg") - number(b, "rom_deg")).abs() < 1e-9);
    }
}

#[test]
fn per_joint_levels_set_each_brake() {
    let scratch = Scratch::new("varone-levels");
    let log = scratch.0.join("levels.mcap");
    let v = scratch.json(&[
        "varone",
        "simulate",
        "--motion",
        "flexion",
        "--levels",
        "0,0,10",
        "--duration",
        "1",
        "--log",
        log.to_str().unwrap(),
    ]);
    assert_eq!(v["level"], 10);
    let joints = v["joints"].as_array().unwrap();
    assert_eq!(joints[0]["level"], 0);
    assert_eq!(joints[2]["level"], 10);
    // Full flexion friction (3 + 160 N mm) once the joint moves.
    assert!(
        (number(&joints[2], "peak_resistance_nmm") - 163.0).abs() < 0.5,
        "{v}"
    );
}

#[test]
fn fk_and_ik_round_trip_through_the_command_line() {
    let scratch = Scratch::new("varone-kin");
    let fk = scratch.json(&["varone", "fk", "20", "-15", "36.8"]);
    let q: Vec<String> = fk["quaternion"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.to_string())
        .collect();
    let ik = scratch.json(&["varone", "ik", &q[0], &q[1], &q[2], &q[3]]);
    assert!(
        (number(&ik, "pronosupination_deg") - 20.0).abs() < 1e-9,
        "{ik}"
    );
    assert!((number(&ik, "deviation_deg") + 15.0).abs() < 1e-9, "{ik}");
    assert!((number(&ik, "flexion_deg") - 36.8).abs() < 1e-9, "{ik}");
    // The neutral posture is regular (orthogonal axes) and comes back as zeros.
    let neutral = scratch.json(&["varone", "fk", "0", "0", "0"]);
    let q: Vec<String> = neutral["quaternion"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.to_string())
        .collect();
    let ik = scratch.json(&["varone", "ik", &q[0], &q[1], &q[2], &q[3]]);
    for name in ["pronosupination_deg", "deviation_deg", "flexion_deg"] {
        assert!(number(&ik, name).abs() < 1e-9, "{ik}");
    }
    // -90 deg of deviation (DH theta3 = 0) is the gimbal lock.
    let zero = scratch.json(&["varone", "fk", "0", "-90", "0"]);
    let q: Vec<String> = zero["quaternion"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.to_string())
        .collect();
    refused(
        &scratch.run(&["varone", "ik", &q[0], &q[1], &q[2], &q[3]]),
        "gimbal lock",
    );
    refused(&scratch.run(&["varone", "ik", "2", "0", "0", "0"]), "norm");
}

#[test]
fn bad_input_is_refused_in_one_line() {
    let scratch = Scratch::new("varone-refusals");
    let sim = |extra: &[&str]| {
        let mut args = vec!["varone", "simulate"];
        args.extend_from_slice(extra);
        scratch.run(&args)
    };
    refused(&sim(&["--duration=-1"]), "greater than zero");
    refused(&sim(&["--duration", "NaN"]), "not a finite number");
    refused(&sim(&["--motion", "wave"]), "wave");
    refused(&sim(&["--level", "11"]), "11");
    refused(&sim(&["--levels", "1,2"]), "three levels");
    refused(&sim(&["--levels", "1,2,12"]), "above the top level");
    refused(
        &sim(&["--rate-hz", "300"]),
        "whole number of integration steps",
    );
    refused(&sim(&["--noise-deg=-0.5"]), "non-negative");

    let csv = scratch.0.join("bad.csv");
    std::fs::write(
        &csv,
        "t_s,qw,qx,qy,qz,wx_rad_s,wy_rad_s,wz_rad_s\n0,1,0,0,0,0,0,0\n0.01,1,0,oops,0,0,0,0\n",
    )
    .unwrap();
    let csv_s = csv.to_str().unwrap();
    refused(
        &scratch.run(&["varone", "assess", csv_s]),
        "line 3 column 4 (qy): 'oops' is not a number",
    );
    std::fs::write(
        &csv,
        "t_s,qw,qx,qy,qz,wx_rad_s,wy_rad_s,wz_rad_s\n0,1,0,0,0,0,0,0\n",
    )
    .unwrap();
    refused(&scratch.run(&["varone", "assess", csv_s]), "needs at least");
    let missing = scratch.0.join("missing.csv");
    refused(
        &scratch.run(&["varone", "assess", missing.to_str().unwrap()]),
        "cannot read",
    );
    let not_mcap = scratch.0.join("fake.mcap");
    std::fs::write(&not_mcap, "hello").unwrap();
    refused(
        &scratch.run(&["varone", "assess", not_mcap.to_str().unwrap()]),
        "not a readable MCAP log",
    );
}
