//! Regression: on a noisy line (`--sim-fault drop=1e-4`) an assisted figure eight tripped the
//! supervisor on the commanded acceleration (378 deg/s^2 against 360) after a retried
//! exchange. The exchange came back 44 ms late, and the cycles run back to back to catch up
//! (7.7 ms apart) carried the law's set-points; the supervisor placed each set-point a cycle
//! after the exchange that sent it, so the rate change the law had made over the late cycle's
//! 31 ms was judged over 7.7 ms. Set-points are now placed at the instants they are for, and
//! the rule takes their change over those instants (`Cycle::commanded_t_s`; a change too fast
//! in that time still trips, `safety::tests`). RELIABILITY.md, "Assisted exercises".

mod common;

use std::path::Path;

use common::{Scratch, messages};

#[test]
fn a_retried_exchange_no_longer_trips_the_commanded_acceleration() {
    let s = Scratch::new("retried-exchange-acceleration");
    let out = s.run(&[
        "--json",
        "--sim-fault",
        "drop=1e-4",
        "--sim-patient",
        "strength=3,seed=7",
        "exercise",
        "run",
        "figure-eight",
        "--assist",
        "50",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(out.status.code(), Some(0), "{v}");
    assert_eq!(v["stopped"], "completed", "{v}");
    // The premise: the line did lose bytes and the driver retried.
    assert!(v["bus"]["retries"].as_u64().unwrap() >= 1, "{v}");
    let log = v["log"].as_str().unwrap();
    let safety = messages(Path::new(log), "/safety");
    assert!(
        safety.iter().all(|e| e["kind"] != "acceleration"),
        "{safety:?}"
    );
    // The run played on past where it tripped (5.4 s into the exercise).
    assert!(v["duration_s"].as_f64().unwrap() > 6.0, "{v}");
}
