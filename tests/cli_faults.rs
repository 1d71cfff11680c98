//! The fault campaign, end to end: `nurse-ctl --sim-fault ... exercise run figure-eight` on
//! the simulated device, one fault per run, struck mid-exercise (the approach to the figure
//! eight's start takes the first few seconds). For each: the exit status, the reason, the
//! safety event in the log, the session row, and how soon both motors had no drive and the
//! linkage was at rest, as the simulated hardware saw it (the `injected_fault` event).
//! RELIABILITY.md is the table of these runs.

mod common;

use std::path::Path;

use common::Scratch;
use serde_json::Value;

/// On the device's clock, which runs about 0.27 s ahead of the run's: the approach to the
/// figure eight's start ends at about 5.0 s of run time and the figure eight at 13.0 s, so
/// this strikes 0.7 s into the exercise.
const AT: &str = "6";

/// Just after the figure eight's last path point has played and the boards' buffers have run
/// out, while the run winds up and switches the motors off (deterministic: the device runs on
/// virtual time).
const AS_IT_ENDS: &str = "13.39";

/// What one faulty run left behind.
struct Outcome {
    status: Option<i32>,
    stderr: String,
    result: Value,
    events: Vec<Value>,
    sessions: Value,
}

impl Outcome {
    fn event(&self, kind: &str) -> &Value {
        self.events
            .iter()
            .find(|e| e["kind"] == kind)
            .unwrap_or_else(|| panic!("no {kind} event in {:?}", self.events))
    }

    /// The `injected_fault` message's "X s later" figure after `what`, if it has one.
    fn seconds_after(&self, what: &str) -> Option<f64> {
        let message = self.event("injected_fault")["message"].as_str().unwrap();
        let rest = message.split(what).nth(1)?;
        rest.split_whitespace().next()?.parse().ok()
    }
}

fn safety_events(log: &Path) -> Vec<Value> {
    let bytes = std::fs::read(log).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == "/safety")
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect()
}

fn run_with(name: &str, faults: &[&str]) -> Outcome {
    let s = Scratch::new(name);
    let mut args = vec!["--json"];
    for f in faults {
        args.extend(["--sim-fault", f]);
    }
    args.extend(["exercise", "run", "figure-eight"]);
    let out = s.run(&args);
    let result: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{faults:?}: {e}; stderr {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    let log = result["log"].as_str().unwrap().to_owned();
    Outcome {
        status: out.status.code(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        events: safety_events(Path::new(&log)),
        sessions: s.json(&["session", "list"]),
        result,
    }
}

/// A run that ended on a fault: exit 1, one line on stderr, the session row and the log say
/// so, and the safety event of `kind` says what the device did.
fn stopped_on(o: &Outcome, kind: &str, action: &str) {
    assert_eq!(o.status, Some(1), "{}", o.stderr);
    assert_eq!(o.stderr.trim_end().lines().count(), 1, "{}", o.stderr);
    assert_eq!(o.result["stopped"], "fault");
    let session = &o.sessions[0];
    assert_eq!(session["stopped"], "fault");
    assert_eq!(session["reason"], o.result["reason"]);
    assert_eq!(
        session["log_path"], o.result["log"],
        "the session row points at its log"
    );
    let event = o.event(kind);
    assert_eq!(event["action"], action, "{event}");
    assert!(
        o.events.iter().all(|e| e["kind"] != "bus_monitor"),
        "no command broke a limit: {:?}",
        o.events
    );
}

#[test]
fn a_pulled_cable_leaves_the_boards_braking_to_rest_on_their_own() {
    let o = run_with("cable", &[&format!("cable@{AT}")]);
    // Nothing reaches the boards, so neither the smooth stop nor the motor-off does.
    stopped_on(&o, "communication", "bus_unreachable");
    assert!(o.stderr.contains("no reply"), "{}", o.stderr);
    // Each board plays out the path it holds (the 200 ms horizon) and stops at its last
    // point: at rest within the quarter second path mode is built for. It then holds there
    // with the servo on (on the unloaded simulated arm that hold may need no drive at all,
    // so the "motors without drive" figure says nothing here).
    let rest = o.seconds_after("linkage at rest").expect("at rest");
    assert!(rest < 0.25, "at rest after {rest} s");
}

#[test]
fn a_mute_board_is_stopped_and_switched_off_though_it_cannot_answer() {
    let o = run_with("mute", &[&format!("mute@{AT}:m1")]);
    stopped_on(&o, "communication", "bus_unreachable");
    let off = o.seconds_after("motors without drive").expect("motors off");
    assert!(off < 0.5, "motors off after {off} s");
}

#[test]
fn a_reset_of_the_near_board_ends_in_both_motors_off() {
    let o = run_with("reset-near", &[&format!("reset@{AT}:m2")]);
    stopped_on(&o, "communication", "bus_unreachable");
    let off = o.seconds_after("motors without drive").expect("motors off");
    assert!(off < 0.5, "motors off after {off} s");
}

#[test]
fn a_reset_of_the_far_board_deafens_the_near_one_which_holds_its_goal() {
    // The far board's ADDR_OUT goes high as it resets, and the near board's ADDR_IN follows:
    // the near board hears nothing more, so only the hardware emergency stop can switch it
    // off. It stops at its last goal; the reset board's servo is off.
    let o = run_with("reset-far", &[&format!("reset@{AT}:m1")]);
    stopped_on(&o, "communication", "bus_unreachable");
    assert!(o.seconds_after("motors without drive").is_none());
    assert!(o.seconds_after("linkage at rest").is_some());
}

#[test]
fn a_lost_motor_supply_is_seen_in_the_next_status_and_the_motors_go_off() {
    let o = run_with("supply", &[&format!("supply@{AT}")]);
    stopped_on(&o, "power_lost", "smooth_stop_then_motor_off");
    assert!(o.stderr.contains("POWER_ON"), "{}", o.stderr);
    let off = o.seconds_after("motors without drive").expect("motors off");
    assert!(off < 0.05, "motors off after {off} s");
}

#[test]
fn the_supply_message_names_the_motor_that_lost_it() {
    for (motor, other) in [("m1", "motor 2"), ("m2", "motor 1")] {
        let o = run_with(
            &format!("supply-{motor}"),
            &[&format!("supply@{AT}:{motor}")],
        );
        stopped_on(&o, "power_lost", "smooth_stop_then_motor_off");
        let wanted = format!("board of motor {}", &motor[1..]);
        assert!(o.stderr.contains(&wanted), "{motor}: {}", o.stderr);
        assert!(!o.stderr.contains(other), "{motor}: {}", o.stderr);
    }
}

#[test]
fn a_blocked_arm_trips_the_supervisor_and_stops_smoothly() {
    let o = run_with("block", &[&format!("block@{AT}")]);
    assert_eq!(o.status, Some(1), "{}", o.stderr);
    let kind = o.result["reason"].as_str().unwrap();
    assert!(
        kind.contains("current") || kind.contains("following error"),
        "{kind}"
    );
    let off = o.seconds_after("motors without drive").expect("motors off");
    assert!(off < 0.5, "motors off after {off} s");
}

#[test]
fn an_encoder_jump_trips_the_supervisor() {
    let o = run_with("jump", &[&format!("jump@{AT}:m1:3000")]);
    stopped_on(&o, "rate", "smooth_stop_then_motor_off");
    let off = o.seconds_after("motors without drive").expect("motors off");
    assert!(off < 0.5, "motors off after {off} s");
}

#[test]
fn light_noise_on_the_wire_is_retried_and_the_exercise_completes() {
    for seed in ["1", "2"] {
        let o = run_with(
            &format!("noise-{seed}"),
            &[
                "drop=0.00001",
                "corrupt=0.00001",
                "duplicate=0.00001",
                &format!("seed={seed}"),
            ],
        );
        assert_eq!(o.status, Some(0), "seed {seed}: {}", o.stderr);
        assert!(o.result["rms_error_mm"].as_f64().unwrap() < 1.0);
        assert!(o.events.iter().all(|e| e["kind"] != "bus_monitor"));
    }
}

#[test]
fn heavy_noise_ends_in_a_fault_with_the_motors_off() {
    let o = run_with(
        "heavy-noise",
        // A seed whose noise lets the boards come up (with seed 2 the start-up itself fails).
        &["drop=0.003", "corrupt=0.003", "duplicate=0.003", "seed=1"],
    );
    assert_eq!(o.status, Some(1), "{}", o.stderr);
    assert_eq!(o.sessions[0]["stopped"], "fault");
    let stop = o
        .events
        .iter()
        .find(|e| e["kind"] != "injected_fault")
        .expect("a stop event");
    assert_ne!(stop["action"], "none", "{stop}");
}

#[test]
fn a_cable_pulled_as_the_run_ends_is_a_fault_not_a_completed_run() {
    // The exercise is over, but the motor-off at the end cannot reach the boards.
    let o = run_with("cable-at-end", &[&format!("cable@{AS_IT_ENDS}")]);
    stopped_on(&o, "communication", "bus_unreachable");
    let reason = o.result["reason"].as_str().unwrap();
    assert!(reason.contains("could not be switched off"), "{reason}");
    assert!(
        o.result["samples"].as_u64().unwrap() > 300,
        "the exercise ran"
    );
}

#[test]
fn a_fault_due_after_the_run_is_reported_as_never_struck() {
    let o = run_with("too-late", &["cable@60"]);
    assert_eq!(o.status, Some(0), "{}", o.stderr);
    let message = o.event("injected_fault")["message"].as_str().unwrap();
    assert!(message.contains("never struck"), "{message}");
}

#[test]
fn a_fault_for_the_real_device_is_refused() {
    let s = Scratch::new("fault-port");
    let out = s.run(&[
        "--port",
        "/dev/null",
        "--sim-fault",
        "cable@1",
        "exercise",
        "run",
        "figure-eight",
    ]);
    common::refused(&out, "--sim-fault");
    common::refused(
        &s.run(&["--sim-fault", "melt@1", "exercise", "run", "figure-eight"]),
        "unknown fault 'melt'",
    );
}

/// The bus monitor judges path points: a monitor stricter than the host (its speed limit a
/// tenth of the configuration's, 12 deg/s, under the figure eight's 18) sees path points above
/// its limit, and the run that the host thought completed ends as a fault naming them.
#[test]
fn path_points_the_bus_monitor_refuses_end_the_run_as_a_fault() {
    let o = run_with("monitor", &["monitor=0.1"]);
    assert_eq!(o.status, Some(1), "{}", o.stderr);
    assert_eq!(o.result["stopped"], "fault");
    let reason = o.result["reason"].as_str().unwrap();
    assert!(
        reason.contains("bus monitor")
            && reason.contains("deg/s")
            && reason.contains("above the limit"),
        "{reason}"
    );
    assert_eq!(o.sessions[0]["stopped"], "fault");
    assert!(
        o.events.iter().any(|e| e["kind"] == "bus_monitor"),
        "{:?}",
        o.events
    );
}

/// A bad monitor factor is refused before anything moves.
#[test]
fn a_monitor_factor_out_of_range_is_refused() {
    let s = Scratch::new("monitor-bad");
    let out = s.run(&[
        "--sim-fault",
        "monitor=2",
        "exercise",
        "run",
        "figure-eight",
    ]);
    common::refused(&out, "monitor=2");
}

/// A lost Add Path Points reply where the link's clock is exact (the in-process simulated
/// device): the segments begun are reckoned from the start, the points left say the batch
/// arrived, and the run carries on without sending it again. A batch sent twice (or skipped)
/// would offset every later point by its length: the figure eight would end far off its path.
#[test]
fn a_lost_path_reply_on_an_exact_link_is_resolved_and_the_run_completes() {
    let o = run_with("lost-reply-exact", &[&format!("lostreply@{AT}")]);
    assert_eq!(o.status, Some(0), "{}", o.stderr);
    assert_eq!(o.result["stopped"], "completed");
    let rms = o.result["rms_error_mm"].as_f64().unwrap();
    assert!(rms < 0.3, "RMS {rms} mm: a batch sent twice or skipped");
    let message = o.event("injected_fault")["message"].as_str().unwrap();
    assert!(message.contains("Add Path Points"), "{message}");
    assert!(o.events.iter().all(|e| e["kind"] != "bus_monitor"));
}

/// The same lost reply on a link whose timing is not exact (every read held back, as by a
/// USB adapter), mid-exercise: the clock cannot count the segments begun, but the board's own
/// status can: the points left say which segment it plays under each answer, and its command
/// position lies on only one of them. The run resumes without sending the batch again: it
/// tracks as the late link does without the lost reply (a batch sent twice or skipped would
/// offset every later point).
#[test]
fn a_lost_path_reply_on_a_late_link_is_resolved_from_the_boards_status() {
    let alone = run_with("late-alone", &["delay=3"]);
    assert_eq!(alone.status, Some(0), "{}", alone.stderr);
    let o = run_with("lost-reply-late", &["delay=3", &format!("lostreply@{AT}")]);
    assert_eq!(o.status, Some(0), "{}", o.stderr);
    let rms = |o: &Outcome| o.result["rms_error_mm"].as_f64().unwrap();
    assert!(
        (rms(&o) - rms(&alone)).abs() < 0.005,
        "RMS {} mm against {} mm without the lost reply",
        rms(&o),
        rms(&alone)
    );
    assert!(o.events.iter().all(|e| e["kind"] != "bus_monitor"));
}

/// A reply lost on the late link just after the approach has started, while the path merges
/// in so slowly that the board's command position lies on the segment it would play either
/// way: nothing can tell whether the batch arrived, so it is not sent again, and the run ends
/// in the smooth stop with the motors off and a reason that says so.
#[test]
fn an_undecidable_lost_path_reply_ends_in_a_smooth_stop_with_the_reason() {
    let o = run_with("lost-reply-undecided", &["delay=3", "lostreply@0.4"]);
    stopped_on(&o, "communication", "smooth_stop_then_motor_off");
    let reason = o.result["reason"].as_str().unwrap();
    assert!(
        reason.contains("Add Path Points")
            && reason.contains("the reply was lost")
            && reason.contains("timing is not exact")
            && reason.contains("either way"),
        "{reason}"
    );
    let off = o.seconds_after("motors without drive").expect("motors off");
    assert!(off < 0.5, "motors off after {off} s");
}

/// Without the lost reply, the late link plays the figure eight to the end: the stop above
/// is the lost reply's, not the delay's. And a reply lost before the path starts (the first
/// batch of the approach, armed at power-up) is resolved on the late link too: nothing has
/// played, so the points left are the points taken, whatever the clock.
#[test]
fn a_late_link_completes_and_a_reply_lost_before_the_start_is_resolved() {
    for (name, faults) in [
        ("late-only", &["delay=3"][..]),
        ("lost-before-start", &["delay=3", "lostreply@0"][..]),
    ] {
        let o = run_with(name, faults);
        assert_eq!(o.status, Some(0), "{name}: {}", o.stderr);
        let rms = o.result["rms_error_mm"].as_f64().unwrap();
        assert!(rms < 0.3, "{name}: RMS {rms} mm");
    }
}
