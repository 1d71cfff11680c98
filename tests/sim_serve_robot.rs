//! `sim serve` is one robot, not a fresh start per host (issue 24): through its
//! pseudo-terminal, a second host finds the boards' counters, addresses and rates as the first
//! left them, the linkage where it was; SIGUSR1 restarts the boards as at power-up
//! (`Network::find` reports them fresh) with the linkage left alone; SIGUSR2 has an operator
//! move the arm by hand to the home mark, within 1.5 deg per motor, and the counters move by
//! exactly what the linkage moved. The pose file is the physics' pose, valid JSON throughout.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::{KillOnDrop, Scratch, one_real_time_run_at_a_time, serve_with, signal, stop_server};
use nurse_picservo::codec::{LoadTrajectory, SetGain};
use nurse_picservo::driver::{
    BusFound, Network, NetworkConfig, POWER_UP_BAUD, SerialTransport, Timing, Transport as _,
};
use serde_json::Value;

/// Encoder counts per degree of joint: 4000 counts a motor turn through 71:1.
const COUNTS_PER_DEG: f64 = 4000.0 * 71.0 / 360.0;

/// The home pose the robot is born in, deg.
const HOME_DEG: [f64; 2] = [135.0, 45.0];

/// How far an operator may leave a motor from the home mark, deg.
const HAND_ERROR_DEG: f64 = 1.5;

/// The hosts' timing: three times the default reply slack, because the served robot runs in
/// real time on a machine other builds load, and a late reply is not what these tests are
/// about.
fn timing() -> Timing {
    Timing {
        reply_slack: Duration::from_millis(60),
        ..Timing::default()
    }
}

/// A count or two of play between what the physics says and what a counter counted: the
/// counter floors the shaft's angle, and the pose file is up to a quarter second old.
const COUNT_TOLERANCE: f64 = 3.0;

/// A served robot in a scratch folder of its own, its turn at the real-time machine held.
struct Robot {
    server: KillOnDrop,
    link: PathBuf,
    pose_file: PathBuf,
    _scratch: Scratch,
    _turn: std::sync::MutexGuard<'static, ()>,
}

impl Robot {
    fn serve(name: &str) -> Self {
        let turn = one_real_time_run_at_a_time();
        let s = Scratch::new(name);
        let link = s.0.join("robot.pty");
        let pose_file = s.0.join("pose.json");
        let server = serve_with(
            &s,
            &link,
            &["--pose-file", pose_file.to_str().unwrap(), "--seed", "7"],
            Some(&pose_file),
        );
        Self {
            server,
            link,
            pose_file,
            _scratch: s,
            _turn: turn,
        }
    }

    /// A host opens the port and finds the boards as they are.
    fn host(&self) -> (Network<SerialTransport>, BusFound) {
        let port = SerialTransport::open(self.link.to_str().unwrap(), POWER_UP_BAUD).unwrap();
        Network::find(port, &NetworkConfig::NURSE, timing()).unwrap_or_else(|e| panic!("find: {e}"))
    }

    /// A host finds the boards, moves both motors by `by` counts and closes the port; returns
    /// the counters it left and the pose the arm came to rest in.
    fn moved_by_a_host(&self, by: [i32; 2]) -> ([i32; 2], [f64; 4]) {
        let (mut network, _) = self.host();
        move_by(&mut network, by);
        let counts = counters(&mut network);
        drop(network.close().map_err(|(e, _)| e).unwrap());
        (counts, settled_pose(self))
    }

    /// The pose file: theta1, theta2 in deg, and F.
    fn pose(&self) -> [f64; 4] {
        pose_of(&self.pose_file)
    }

    /// The last host closes the port, then the server is stopped with Ctrl-C.
    fn finish(self, network: Network<SerialTransport>) {
        drop(network.close().map_err(|(e, _)| e).unwrap());
        stop_server(self.server, "INT");
        // Written at exit too, and still whole.
        let _ = pose_of(&self.pose_file);
    }
}

fn pose_of(path: &Path) -> [f64; 4] {
    let text = std::fs::read_to_string(path).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{text}: {e}"));
    ["theta1_deg", "theta2_deg", "x_mm", "y_mm"].map(|k| {
        v[k].as_f64()
            .unwrap_or_else(|| panic!("{k} missing from {text}"))
    })
}

fn counters(network: &mut Network<SerialTransport>) -> [i32; 2] {
    network.read_positions().unwrap().try_into().unwrap()
}

/// Servos on where the motors are, both moved by `by` counts, and the host waits it out.
fn move_by(network: &mut Network<SerialTransport>, by: [i32; 2]) {
    let start = counters(network);
    for axis in 0..2 {
        let mut a = network.axis(axis).unwrap();
        a.set_gains(SetGain::NURSE).unwrap();
        a.clear_bits().unwrap();
        a.enable().unwrap();
    }
    let loads = [0, 1].map(|axis| {
        LoadTrajectory::trapezoidal(start[axis] + by[axis], 20_000.0, 100_000.0).unwrap()
    });
    network.move_together(&loads).unwrap();
    network.transport_mut().delay(Duration::from_millis(1_500));
}

/// Waits until the pose file has not changed for a while (the arm at rest).
fn settled_pose(robot: &Robot) -> [f64; 4] {
    let deadline = Instant::now() + Duration::from_secs(15);
    let mut last = robot.pose();
    loop {
        std::thread::sleep(Duration::from_millis(600));
        let now = robot.pose();
        if (now[0] - last[0]).abs() < 1e-3 && (now[1] - last[1]).abs() < 1e-3 {
            return now;
        }
        assert!(Instant::now() < deadline, "the arm never came to rest");
        last = now;
    }
}

#[test]
fn a_second_host_finds_the_robot_as_the_first_left_it() {
    let robot = Robot::serve("robot-kept");
    let born = robot.pose();
    assert!((born[0] - HOME_DEG[0]).abs() < 0.01 && (born[1] - HOME_DEG[1]).abs() < 0.01);

    // Born powered up at home: the first host finds the boards fresh.
    let (mut network, found) = robot.host();
    assert!(found.fresh, "{found:?}");
    move_by(&mut network, [8_000, -6_000]);
    let left = counters(&mut network);
    // The first host closes the port properly: motors off, back at 19200.
    drop(network.close().map_err(|(e, _)| e).unwrap());
    let pose = settled_pose(&robot);

    let (mut network, found) = robot.host();
    assert!(!found.fresh, "{found:?}");
    assert_eq!(found.rate_found_bps, 19_200);
    for axis in 0..2 {
        let kept = found.boards[axis].position_counts;
        assert!(
            (kept - left[axis]).abs() <= 2,
            "axis {axis}: {kept} against {left:?}"
        );
        // The counters agree with the physics' pose, counted from home.
        let moved = (pose[axis] - HOME_DEG[axis]) * COUNTS_PER_DEG;
        assert!(
            (f64::from(kept) - moved).abs() <= COUNT_TOLERANCE,
            "axis {axis}: counted {kept}, moved {moved:.1}"
        );
    }
    // This one is killed with the servos on: no close, the boards stay at 115200.
    move_by(&mut network, [-3_000, 2_000]);
    let left = counters(&mut network);
    drop(network.into_transport());
    let (mut network, found) = robot.host();
    assert!(!found.fresh);
    assert_eq!(found.rate_found_bps, 115_200);
    assert!(found.boards.iter().all(|b| b.servo_was_on));
    let now = counters(&mut network);
    for axis in 0..2 {
        assert!(
            (now[axis] - left[axis]).abs() <= 2,
            "{now:?} against {left:?}"
        );
    }
    robot.finish(network);
}

#[test]
fn sigusr1_restarts_the_boards_and_leaves_the_linkage() {
    let robot = Robot::serve("robot-power");
    let (_, before) = robot.moved_by_a_host([5_000, 5_000]);
    signal(robot.server.id(), "USR1");
    std::thread::sleep(Duration::from_millis(300));
    let (mut network, found) = robot.host();
    assert!(found.fresh, "{found:?}");
    assert!(
        found
            .boards
            .iter()
            .all(|b| b.fresh && b.position_counts == 0)
    );
    assert_eq!(counters(&mut network), [0, 0]);
    let after = robot.pose();
    for k in 0..4 {
        assert!(
            (after[k] - before[k]).abs() < 0.01,
            "{before:?} -> {after:?}"
        );
    }
    assert!((after[0] - HOME_DEG[0] - 5_000.0 / COUNTS_PER_DEG).abs() < 0.05);
    robot.finish(network);
}

#[test]
fn sigusr2_moves_the_arm_to_the_home_mark_and_the_counters_count_it() {
    let robot = Robot::serve("robot-hand");
    // Well away from home: about 10 and 7 deg.
    let (before_counts, before) = robot.moved_by_a_host([8_000, -5_500]);
    assert!((before[0] - HOME_DEG[0]).abs() > 5.0, "{before:?}");

    signal(robot.server.id(), "USR2");
    std::thread::sleep(Duration::from_millis(300));
    let after = settled_pose(&robot);
    for axis in 0..2 {
        assert!(
            (after[axis] - HOME_DEG[axis]).abs() <= HAND_ERROR_DEG,
            "motor {}: {} deg, home {}",
            axis + 1,
            after[axis],
            HOME_DEG[axis]
        );
    }
    let (mut network, found) = robot.host();
    assert!(!found.fresh, "the boards kept counting: {found:?}");
    let now = counters(&mut network);
    for axis in 0..2 {
        let counted = f64::from(now[axis] - before_counts[axis]);
        let moved = (after[axis] - before[axis]) * COUNTS_PER_DEG;
        assert!(
            (counted - moved).abs() <= COUNT_TOLERANCE,
            "motor {}: counted {counted}, moved {moved:.1} counts",
            axis + 1
        );
    }
    robot.finish(network);
}
