//! Regression (issue 24's safety review): a power cycle went unnoticed once another process
//! had addressed the fresh boards. `status` with another data folder (or a failed bring-up,
//! or a process killed after Set Address) addressed them, so they no longer answered as at
//! power-up, and the next bring-up with the robot's own data folder trusted counters that had
//! restarted at 0: a record at rest at home (counters within 20 counts) or a record "held" by a
//! killed run (only the joint limits checked). The boards' Home Position registers, cleared at
//! power-up and written only by `home`'s capture, now tell.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Duration;

use common::{Scratch, one_real_time_run_at_a_time, refused, signal};

fn on(s: &Scratch, link: &Path, data_dir: &Path, args: &[&str]) -> Output {
    let mut all = vec![
        "--json",
        "--data-dir",
        data_dir.to_str().unwrap(),
        "--port",
        link.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    s.run(&all)
}

/// The boards' supply cut and restored (`sim serve` takes SIGUSR1 between two ticks), then
/// `status` from another data folder, which addresses the fresh boards.
fn power_cycle_then_status_elsewhere(s: &Scratch, server_pid: u32, link: &Path) {
    signal(server_pid, "USR1");
    std::thread::sleep(Duration::from_millis(300));
    let other = s.0.join("other-data");
    let out = on(s, link, &other, &["status"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["fresh"], true, "{v}");
    assert_eq!(v["homed"], false, "{v}");
}

fn refused_as_restarted(out: &Output) {
    refused(out, "the arm must be homed before it moves");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("has restarted"), "{stderr}");
}

/// A served robot, commissioned and homed with the scratch folder (the robot's own data
/// folder), and the link to its port.
fn homed_robot(name: &str) -> (Scratch, PathBuf, common::KillOnDrop) {
    let s = Scratch::new(name);
    let link = s.0.join("nurse.pty");
    let server = common::serve_on(&s, &link);
    (s, link, server)
}

#[test]
fn a_power_cycle_after_a_run_at_rest_is_refused_after_another_folders_status() {
    let _turn = one_real_time_run_at_a_time();
    let (s, link, server) = homed_robot("power-cycle-at-rest");
    let home_dir = s.0.clone();
    // The record at rest at home: counters about 0, as they are again after the power cycle.
    let v = on(&s, &link, &home_dir, &["status"]);
    assert!(v.status.success());
    power_cycle_then_status_elsewhere(&s, server.id(), &link);
    // The boards no longer look fresh; the home register still tells.
    refused_as_restarted(&on(&s, &link, &home_dir, &["goto", "0", "500"]));
    // Refused for good (the record is gone), under any spelling of the port.
    let canonical = std::fs::canonicalize(&link).unwrap();
    let out = on(&s, &canonical, &home_dir, &["goto", "0", "500"]);
    refused(&out, "has not been homed");
    common::stop_server(server, "INT");
}

#[test]
fn a_power_cycle_after_a_killed_run_is_refused_after_another_folders_status() {
    let _turn = one_real_time_run_at_a_time();
    let (s, link, server) = homed_robot("power-cycle-held");
    let home_dir = s.0.clone();
    // A run killed mid-exercise leaves the record "held": only the joint limits were checked.
    let mut killed = common::spawn_exercise(&s, &link, "circle");
    std::thread::sleep(Duration::from_secs(3));
    killed.kill().unwrap();
    killed.wait().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    power_cycle_then_status_elsewhere(&s, server.id(), &link);
    refused_as_restarted(&on(&s, &link, &home_dir, &["goto", "0", "500"]));
    common::stop_server(server, "INT");
}
