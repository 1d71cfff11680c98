//! Assist as needed through the command line (`exercise run --assist LEVEL`, `--sim-patient`,
//! `[limits] assist_force_n`; `docs/assist.md`): the run loop plays the assist law on the
//! simulated device, streamed, on the soft assist gains, with a simulated patient who tries;
//! passive guidance stays as it was (the golden snapshots of `tests/golden_run.rs` pin it).

mod common;

use std::path::Path;

use common::{Scratch, messages, refused};
use serde_json::Value;

/// The default `[limits] assist_force_n`: 1657 N mm nominal per motor through k H = 720 mm.
const CONTINUOUS_FORCE_N: f64 = 1657.0 / 720.0;

fn assisted(s: &Scratch, strength: &str, level: &str) -> Value {
    s.json(&[
        "--sim-patient",
        &format!("strength={strength},seed=7"),
        "exercise",
        "run",
        "figure-eight",
        "--assist",
        level,
    ])
}

fn number(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is a number in {v}"))
}

/// Patients of 0, 1, 3 and 10 N at level 50 all complete the figure eight without a trip; the
/// share of the work that is theirs lies between 0 and 1 and rises with strength (from the
/// carried 0 N patient's few per cent to the 10 N patient's whole); the robot's force on them
/// never passes `assist_force_n`; the run is streamed and its log carries the forces every
/// cycle, within that limit for the robot's and within the level's share of it for its help.
#[test]
fn assisted_patients_complete_and_their_share_rises_with_strength() {
    let s = Scratch::new("assist-strengths");
    let mut shares = Vec::new();
    for strength in ["0", "1", "3", "10"] {
        let v = assisted(&s, strength, "50");
        assert_eq!(v["stopped"], "completed", "strength {strength}: {v}");
        assert_eq!(v["reason"], Value::Null, "{v}");
        let a = &v["assist"];
        assert_eq!(a["level"], 50, "{v}");
        assert_eq!(a["outcome"], "completed", "strength {strength}: {v}");
        let share = number(a, "patient_work_share");
        assert!((0.0..=1.0).contains(&share), "{a}");
        let limit = number(a, "assist_force_n");
        assert!((limit - CONTINUOUS_FORCE_N).abs() < 1e-9, "{a}");
        let peak = number(a, "peak_robot_force_n");
        assert!(peak > 0.1 && peak <= limit + 1e-9, "{a}");
        // The patient sets the pace: the 0 N patient is carried round more slowly than the
        // 8 s prescribed, but within the law's allowance of twice that.
        let took = number(&v, "duration_s");
        assert!(took > 7.0 && took < 16.0, "strength {strength}: {v}");
        shares.push(share);

        let log = v["log"].as_str().unwrap();
        let hand = messages(Path::new(log), "/force/hand");
        let robot = messages(Path::new(log), "/force/assist");
        let samples = v["samples"].as_u64().unwrap() as usize;
        assert!(
            hand.len() + 2 >= samples && hand.len() <= samples + 2,
            "{} hand forces for {samples} samples",
            hand.len()
        );
        assert_eq!(hand.len(), robot.len());
        for m in &robot {
            let f = number(m, "x_n").hypot(number(m, "y_n"));
            assert!(f <= limit + 1e-9, "{m}");
        }
        // The help, the part of it along the path: the level's half of the limit at most.
        let help = messages(Path::new(log), "/force/help");
        assert_eq!(help.len(), robot.len());
        for m in &help {
            let f = number(m, "x_n").hypot(number(m, "y_n"));
            assert!(f <= 0.5 * limit + 1e-9, "{m}");
        }
        let safety = messages(Path::new(log), "/safety");
        assert!(safety.is_empty(), "no trip, no stop: {safety:?}");
    }
    assert!(shares[0] < 0.1, "{shares:?}");
    assert!(shares[1] > 0.2 && shares[1] < 0.8, "{shares:?}");
    assert!(shares.windows(2).all(|w| w[1] >= w[0] - 0.01), "{shares:?}");
    assert!(shares[3] > shares[1] + 0.3, "{shares:?}");
}

/// A patient stronger than the robot: in passive guidance a 5 N pull trips the current limit
/// (the robot holds the path), while at level 50 the 10 N patient who tries moves the arm
/// without a trip, the motors' current staying under it.
#[test]
fn a_strong_patient_moves_the_arm_with_assistance_and_trips_passive_guidance() {
    let s = Scratch::new("assist-strong");
    let v = assisted(&s, "10", "50");
    assert_eq!(v["stopped"], "completed", "{v}");
    assert_eq!(v["assist"]["outcome"], "completed", "{v}");
    let log = v["log"].as_str().unwrap();
    let peak_a = messages(Path::new(log), "/board/status")
        .iter()
        .filter_map(|m| m["current_a"].as_f64())
        .fold(0.0, f64::max);
    assert!(peak_a < 2.5, "{peak_a} A");

    let out = s.run(&[
        "--json",
        "--sim-fault",
        "hand=5",
        "exercise",
        "run",
        "figure-eight",
    ]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let passive: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(passive["stopped"], "fault", "{passive}");
    assert!(
        passive["reason"].as_str().unwrap().contains("current"),
        "{passive}"
    );
    assert!(passive.get("assist").is_none(), "{passive}");
}

/// The law's smooth stops end the exercise early with their names, no supervisor rule
/// tripping: at level 0 a patient who does not move stalls (after twice the prescribed 8 s);
/// a strong patient under resistance, pulling across a lobe of the figure eight towards the
/// target ahead, leaves the channel. Each is a `/safety` event of its own kind.
#[test]
fn the_laws_smooth_stops_end_the_exercise_with_their_reasons() {
    let s = Scratch::new("assist-stops");
    for (level, strength, reason) in [("0", "0", "stalled"), ("-50", "10", "left_channel")] {
        let v = assisted(&s, strength, level);
        assert_eq!(v["stopped"], "completed", "{v}");
        let a = &v["assist"];
        assert_eq!(a["outcome"], reason, "{v}");
        assert!(a["stop_reason"].is_string(), "{v}");
        assert!(number(a, "peak_robot_force_n") <= number(a, "assist_force_n") + 1e-9);
        let log = v["log"].as_str().unwrap();
        let safety = messages(Path::new(log), "/safety");
        assert_eq!(safety.len(), 1, "{safety:?}");
        assert_eq!(safety[0]["kind"], reason, "{safety:?}");
        assert_eq!(safety[0]["action"], "assist_smooth_stop", "{safety:?}");
        if reason == "stalled" {
            let took = number(&v, "duration_s");
            assert!((took - 16.0).abs() < 0.5, "{v}");
            assert!(number(a, "patient_work_share") < 0.05, "{v}");
        }
    }
}

/// A blocked arm (`--sim-fault block@T`: the simulated device's obstacle holds F where it is)
/// ends the repetition with the no-progress smooth stop at most two seconds after the arm last
/// advanced with the robot's help whole, long before the stall's 16 s, whether it strikes early in the figure eight or at
/// speed; no supervisor rule trips. A slow patient who moves (the 0 N patient carried at level
/// 40, 1.8 times the prescribed time) is not stopped by it.
#[test]
fn a_blocked_arm_ends_the_repetition_for_no_progress() {
    let s = Scratch::new("assist-blocked");
    // The approach takes the device clock's first 5.3 s: these strike 2.7 and 6.7 s into it.
    for block in ["block@8", "block@12"] {
        let v = s.json(&[
            "--sim-patient",
            "strength=0,seed=7",
            "--sim-fault",
            block,
            "exercise",
            "run",
            "figure-eight",
            "--assist",
            "50",
        ]);
        assert_eq!(v["stopped"], "completed", "{block}: {v}");
        let a = &v["assist"];
        assert_eq!(a["outcome"], "no_progress", "{block}: {v}");
        assert!(
            a["stop_reason"].as_str().unwrap().contains("no progress"),
            "{v}"
        );
        let struck_s = block[6..].parse::<f64>().unwrap() - 5.3;
        let took = number(&v, "duration_s");
        // The help was whole already (the 0 N patient is carried a second or more behind):
        // two seconds at most after the arm's last 5 mm, and the stop's last cycles.
        assert!(
            took > struck_s + 1.0 && took < struck_s + 2.5,
            "{block}: {took} s"
        );
        let log = v["log"].as_str().unwrap();
        let safety = messages(Path::new(log), "/safety");
        let stops: Vec<_> = safety
            .iter()
            .filter(|e| e["kind"] != "injected_fault")
            .collect();
        assert_eq!(stops.len(), 1, "{safety:?}");
        assert_eq!(stops[0]["kind"], "no_progress", "{safety:?}");
        assert_eq!(stops[0]["action"], "assist_smooth_stop", "{safety:?}");
    }
    let slow = assisted(&s, "0", "40");
    assert_eq!(slow["assist"]["outcome"], "completed", "{slow}");
    assert!(number(&slow, "duration_s") > 12.0, "{slow}");
}

/// SPARC of F's measured speed over the assisted cycles of the log (from the `/mode` record
/// that starts the assisted exercise to the one that ends it), at the run's 50 Hz.
fn sparc_from_log(log: &str) -> f64 {
    use nurse_controller::analysis::{SparcParams, sparc, speed_profile};
    use nurse_kinematics::Point;
    let modes = messages(Path::new(log), "/mode");
    let from = modes.iter().position(|m| m["mode"] == "assisted").unwrap();
    let (start_s, end_s) = (number(&modes[from], "t_s"), number(&modes[from + 1], "t_s"));
    let hand: Vec<Point> = messages(Path::new(log), "/end_effector")
        .iter()
        .filter(|m| (start_s..end_s).contains(&number(m, "t_s")))
        .map(|m| Point::new(number(m, "measured_x_mm"), number(m, "measured_y_mm")))
        .collect();
    let speed = speed_profile(&hand, 50.0).unwrap();
    sparc(&speed, 50.0, &SparcParams::STANDARD).unwrap().value
}

/// The assist block carries the hand's smoothness, SPARC of F's measured speed (the project's
/// one, `nurse_controller::analysis::sparc`), in the text and in --json, the exercise's and
/// each repetition's: it is the one the log's measured positions give (to 1e-9), a smooth patient's
/// lies near the test host's figures (-1.8 to -2.2), and a tremor of 1 N at 4 to 7 Hz on
/// the same patient makes it markedly more negative.
#[test]
fn the_hands_smoothness_is_reported_and_a_tremor_lowers_it() {
    let s = Scratch::new("assist-sparc");
    let run = |tremor: &str| {
        s.json(&[
            "--sim-patient",
            &format!("strength=3,seed=7,tremor={tremor}"),
            "exercise",
            "run",
            "figure-eight",
            "--assist",
            "50",
        ])
    };
    let smooth = run("0");
    let a = &smooth["assist"];
    let sparc = number(a, "sparc");
    assert!((-2.4..-1.5).contains(&sparc), "{a}");
    assert_eq!(a["repetitions"][0]["sparc"], a["sparc"], "{a}");
    let from_log = sparc_from_log(smooth["log"].as_str().unwrap());
    assert!(
        (sparc - from_log).abs() < 1e-9,
        "{sparc} against {from_log} from the log"
    );
    let shaky = run("1");
    let shaky_sparc = number(&shaky["assist"], "sparc");
    assert!(shaky_sparc < sparc - 0.5, "{shaky_sparc} against {sparc}");

    let out = s.run(&[
        "--sim-patient",
        "strength=3,seed=7",
        "exercise",
        "run",
        "figure-eight",
        "--assist",
        "50",
        "--repeat",
        "2",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("the hand's smoothness (SPARC) -"), "{text}");
}

/// `--assist 100` is the default, passive guidance: the same figures to the bit as without
/// the option, and no assist block.
#[test]
fn assist_100_is_the_passive_default() {
    let s = Scratch::new("assist-passive");
    let plain = s.json(&["exercise", "run", "circle"]);
    let hundred = s.json(&["exercise", "run", "circle", "--assist", "100"]);
    assert!(plain.get("assist").is_none() && hundred.get("assist").is_none());
    for key in [
        "duration_s",
        "samples",
        "rms_error_mm",
        "max_error_mm",
        "joints",
    ] {
        assert_eq!(plain[key], hundred[key], "{key}");
    }
    let log = hundred["log"].as_str().unwrap();
    assert!(messages(Path::new(log), "/force/hand").is_empty());
}

/// Refused before anything moves, exit status 2 and one line naming what is wrong: a level
/// outside the engine's range, an `assist_force_n` above what the device allows (the line
/// names the largest value and the key), `--sim-patient` on a port or beside `hand=N` or
/// badly given, and behind `sim serve`.
#[test]
fn refusals_name_what_is_wrong() {
    let s = Scratch::new("assist-refused");
    refused(
        &s.run(&["exercise", "run", "figure-eight", "--assist", "101"]),
        "-100 ..= 100",
    );
    refused(
        &s.run(&["exercise", "run", "figure-eight", "--assist", "-150"]),
        "assist level -150",
    );
    refused(
        &s.run(&["exercise", "run", "figure-eight", "--assist", "fifty"]),
        "whole number",
    );
    let config = s.0.join("strong.toml");
    std::fs::write(&config, "[limits]\nassist_force_n = 5.0\n").unwrap();
    refused(
        &s.run(&[
            "--config",
            config.to_str().unwrap(),
            "exercise",
            "run",
            "figure-eight",
            "--assist",
            "50",
        ]),
        "assist_force_n = 5 N is more than this device allows: at most 3.68 N",
    );
    refused(
        &s.run(&[
            "--sim-patient",
            "strength=3",
            "--port",
            "/dev/null",
            "exercise",
            "run",
            "figure-eight",
            "--assist",
            "50",
        ]),
        "--sim-patient is a simulated patient on the simulated device only: leave out --port",
    );
    refused(
        &s.run(&[
            "--sim-patient",
            "strength=3",
            "--sim-fault",
            "hand=2",
            "exercise",
            "run",
            "figure-eight",
        ]),
        "both put a hand on F",
    );
    refused(
        &s.run(&[
            "--sim-patient",
            "strength=99",
            "exercise",
            "run",
            "figure-eight",
        ]),
        "strength = '99' is outside 0 ..= 50 N",
    );
    refused(
        &s.run(&["--sim-patient", "strength=3", "sim", "serve"]),
        "--sim-patient acts on the in-process simulated device only",
    );
    // A circle near the outer edge of the workspace plays in passive guidance, but its
    // channel leaves the workspace; a little lower the channel is reachable, but near the
    // singularity the law's acceleration at F would ask a joint for more than the supervisor
    // allows (the run tripped on it before this check).
    refused(
        &s.run(&[
            "exercise", "run", "circle", "--center", "0,780", "--assist", "50",
        ]),
        "the channel of 30 mm around its path leaves the workspace",
    );
    refused(
        &s.run(&[
            "exercise", "run", "circle", "--center", "0,760", "--assist", "50",
        ]),
        "above the 360 deg/s^2 limit (the linkage stretches towards a singularity there)",
    );
    let passive = s.json(&["exercise", "run", "circle", "--center", "0,780"]);
    assert_eq!(passive["stopped"], "completed", "{passive}");
    let logs = s.0.join("logs");
    std::fs::remove_dir_all(&logs).unwrap();
    refused(
        &s.run(&[
            "exercise", "run", "circle", "--center", "0,760", "--assist", "50",
        ]),
        "deg/s^2",
    );
    let left = std::fs::read_dir(&logs).map_or(0, |d| d.count());
    assert_eq!(left, 0, "a refused run leaves no log");
}

fn session(s: &Scratch, strength: f64, assist: Option<&str>) -> Value {
    let spec = format!("strength={strength},seed=7");
    let mut args = vec![
        "--sim-patient",
        &spec,
        "exercise",
        "run",
        "figure-eight",
        "--patient",
        "P1",
    ];
    if let Some(level) = assist {
        args.extend(["--assist", level]);
    }
    s.json(&args)
}

fn stored_level(s: &Scratch) -> Value {
    s.json(&["patient", "show", "P1"])["assist_level"].clone()
}

/// The level is stored per patient and moves by the progression rule after each assisted
/// session: a patient who completes on their own gets a step less help next time, one who
/// stalls a step more, one who completes but slowly keeps theirs; a session without
/// `--assist` plays the stored level; passive guidance and a patient with no stored level are
/// left as they were. Over ten sessions of a patient whose strength grows from 0.5 to 10 N the
/// level falls from 90, never more than one step a session.
#[test]
fn the_patients_level_is_stored_and_progresses_after_each_session() {
    let s = Scratch::new("assist-progression");
    s.json(&["patient", "add", "P1", "--arm", "right"]);
    let first = session(&s, 0.0, None);
    assert!(
        first.get("assist").is_none(),
        "no stored level: passive {first}"
    );
    assert_eq!(stored_level(&s), Value::Null);

    let strong = session(&s, 3.0, Some("50"));
    assert_eq!(strong["assist"]["level"], 50, "{strong}");
    assert_eq!(strong["assist"]["next_level"], 40, "{strong}");
    assert_eq!(stored_level(&s), 40);
    let again = session(&s, 3.0, None);
    assert_eq!(again["assist"]["level"], 40, "{again}");
    assert_eq!(stored_level(&s), 30);
    let still = session(&s, 0.0, None);
    assert_eq!(still["assist"]["outcome"], "stalled", "{still}");
    assert_eq!(stored_level(&s), 40);
    let slow = session(&s, 0.0, None);
    assert_eq!(slow["assist"]["outcome"], "completed", "{slow}");
    assert!(number(&slow, "duration_s") > 1.25 * 8.0, "{slow}");
    assert_eq!(stored_level(&s), 40, "a slow completion holds the level");
    let passive = session(&s, 3.0, Some("100"));
    assert!(passive.get("assist").is_none(), "{passive}");
    assert_eq!(stored_level(&s), 40, "passive guidance leaves the level");

    let mut levels = vec![90];
    for k in 0..10 {
        let strength = 0.5 + 9.5 * f64::from(k) / 9.0;
        let level = levels.last().copied().unwrap();
        let v = session(&s, strength, (k == 0).then_some("90"));
        assert_eq!(v["assist"]["level"], level, "{v}");
        let next = v["assist"]["next_level"].as_i64().unwrap();
        assert!((next - level).abs() <= 10, "{level} -> {next}");
        levels.push(next);
    }
    println!("strength 0.5 -> 10 N over ten sessions: levels {levels:?}");
    assert!(levels[10] < 90, "{levels:?}");
    assert!(levels.windows(2).all(|w| w[1] <= w[0]), "{levels:?}");
}

/// The RMS distance between the estimated force (`/force/hand`) and the simulated patient's
/// true one (`/sim/hand`), cycle by cycle, N.
fn estimate_rms_error_n(log: &str) -> f64 {
    let hand = messages(Path::new(log), "/force/hand");
    let truth = messages(Path::new(log), "/sim/hand");
    assert_eq!(hand.len(), truth.len());
    assert!(!hand.is_empty());
    let sum: f64 = hand
        .iter()
        .zip(&truth)
        .map(|(h, t)| {
            assert_eq!(h["t_s"], t["t_s"]);
            (number(h, "x_n") - number(t, "x_n")).powi(2)
                + (number(h, "y_n") - number(t, "y_n")).powi(2)
        })
        .sum();
    (sum / hand.len() as f64).sqrt()
}

/// The force estimate through the run loop against the simulated patient's true force, both
/// in the log: at rest (a still patient at level 0, whom the wheels' stiction holds), and in
/// motion round the figure eight (carried at level 50, and patients of 1, 3 and 10 N). The
/// estimate is never fed the truth: the truth is the physics', logged beside it on the
/// simulated device only.
#[test]
fn the_force_estimate_is_judged_against_the_simulated_patients_true_force() {
    let s = Scratch::new("assist-estimate");
    for (level, strength, bound_n) in [
        ("0", "0", 0.15),
        ("50", "0", 0.4),
        ("50", "1", 0.8),
        ("50", "3", 1.0),
        ("50", "10", 1.5),
    ] {
        let v = assisted(&s, strength, level);
        let rms = estimate_rms_error_n(v["log"].as_str().unwrap());
        println!("level {level}, strength {strength} N: estimate error {rms:.3} N RMS");
        assert!(rms < bound_n, "level {level}, strength {strength}: {rms} N");
    }
}

/// The law plays one repetition at a time, each from the start (a line back to it after the
/// one before), and the exercise goes on only after a completed repetition: a smooth stop
/// leaves a patient who may still be pulling, whom a stiff line back to the start would fight
/// (a 10 N patient under resistance tripped the current limit on it).
#[test]
fn repetitions_are_played_one_law_at_a_time() {
    let s = Scratch::new("assist-repetitions");
    let run = |strength: &str, level: &str, repeat: &str| {
        s.json(&[
            "--sim-patient",
            &format!("strength={strength},seed=7"),
            "exercise",
            "run",
            "figure-eight",
            "--assist",
            level,
            "--repeat",
            repeat,
        ])
    };
    let three = run("3", "50", "3");
    assert_eq!(three["stopped"], "completed", "{three}");
    assert_eq!(three["assist"]["outcome"], "completed", "{three}");
    let reps = three["assist"]["repetitions"].as_array().unwrap();
    assert_eq!(reps.len(), 3, "{three}");
    for r in reps {
        assert_eq!(r["outcome"], "completed", "{r}");
        let took = number(r, "duration_s");
        assert!((took - 8.0).abs() < 1.0, "{r}");
        assert!(number(r, "patient_work_share") > 0.9, "{r}");
    }
    assert!((number(&three, "planned_s") - 24.0).abs() < 1e-9, "{three}");
    for (strength, level, reason) in [("0", "0", "stalled"), ("10", "-50", "left_channel")] {
        let v = run(strength, level, "2");
        assert_eq!(v["stopped"], "completed", "no trip: {v}");
        assert_eq!(v["assist"]["outcome"], reason, "{v}");
        let reps = v["assist"]["repetitions"].as_array().unwrap();
        assert_eq!(reps.len(), 1, "the second is not played: {v}");
        assert_eq!(reps[0]["outcome"], reason, "{v}");
    }
}

/// A therapist sets the level with the prescription: stored, shown, played by the next
/// session without `--assist`; a prescription whose channel leaves the workspace at its level
/// is refused, though passive guidance would take it.
#[test]
fn a_prescription_sets_the_patients_level() {
    let s = Scratch::new("assist-prescribed");
    s.json(&["patient", "add", "P1", "--arm", "right"]);
    let rx = s.json(&[
        "patient",
        "prescribe",
        "P1",
        "figure-eight",
        "--assist",
        "70",
    ]);
    assert_eq!(rx["assist_level"], 70, "{rx}");
    assert_eq!(stored_level(&s), 70);
    let v = session(&s, 1.0, None);
    assert_eq!(v["assist"]["level"], 70, "{v}");
    refused(
        &s.run(&[
            "patient",
            "prescribe",
            "P1",
            "circle",
            "--center",
            "0,780",
            "--assist",
            "50",
        ]),
        "the channel of 30 mm around its path leaves the workspace",
    );
    let passive = s.json(&["patient", "prescribe", "P1", "circle", "--center", "0,780"]);
    assert!(passive.get("assist_level").is_none(), "{passive}");
    assert_ne!(stored_level(&s), Value::Null);
}

/// A device fault during an assisted exercise ends it as any motion's (exit status 1, the
/// boards stopped and the motors off), its assist block `interrupted` with the work done so
/// far; the patient's stored level does not move, since the fault says nothing of them.
#[test]
fn a_fault_interrupts_an_assisted_exercise_and_leaves_the_level() {
    let s = Scratch::new("assist-fault");
    s.json(&["patient", "add", "P1", "--arm", "right"]);
    s.json(&[
        "patient",
        "prescribe",
        "P1",
        "figure-eight",
        "--assist",
        "60",
    ]);
    let out = s.run(&[
        "--json",
        "--sim-fault",
        "supply@7",
        "--sim-patient",
        "strength=3,seed=7",
        "exercise",
        "run",
        "figure-eight",
        "--patient",
        "P1",
    ]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["stopped"], "fault", "{v}");
    assert!(
        v["reason"].as_str().unwrap().contains("motor supply lost"),
        "{v}"
    );
    let a = &v["assist"];
    assert_eq!(a["level"], 60, "{v}");
    assert_eq!(a["outcome"], "interrupted", "{v}");
    assert!(number(a, "patient_work_j") > 0.0, "the work so far: {v}");
    assert!(a.get("next_level").is_none(), "{v}");
    assert_eq!(stored_level(&s), 60);
    let log = v["log"].as_str().unwrap();
    let safety = messages(Path::new(log), "/safety");
    assert!(
        safety
            .iter()
            .any(|e| e["kind"] == "power_lost" && e["action"] == "smooth_stop_then_motor_off"),
        "{safety:?}"
    );
}
