//! The device-side bus monitor: commands within the limits pass, a goal past a joint limit or
//! a speed or acceleration above the limit is caught, judged from the plant's own state; path
//! points are judged as the path they make, and a buffer asked to hold too many is caught.

use std::f64::consts::PI;
use std::time::Duration;

use nurse_kinematics::JointAngles;
use nurse_picservo::codec::{
    LoadTrajectory, PathPoint, PathPoints, PathRate, PathWord, TrajectoryFlags,
};
use nurse_picservo::driver::{Network, NetworkConfig, Timing, Transport};
use nurse_sim::{CommandLimits, FaultPlan, PlantConfig, SimulatedDevice, ViolationKind};

/// Encoder counts per output radian of the prototype's drive (4000 x 71 per turn).
const COUNTS_PER_RAD: f64 = 284_000.0 / (2.0 * PI);

const LIMITS: CommandLimits = CommandLimits {
    joint_min_rad: 0.0,
    joint_max_rad: PI,
    max_rate_rad_s: 120.0 * PI / 180.0,
    max_accel_rad_s2: 360.0 * PI / 180.0,
};

fn device() -> Network<SimulatedDevice> {
    let home = JointAngles::new(135f64.to_radians(), 45f64.to_radians());
    let device =
        SimulatedDevice::new(PlantConfig::default(), home, LIMITS, &FaultPlan::none()).unwrap();
    Network::init(device, &NetworkConfig::NURSE, Timing::default()).unwrap()
}

fn trajectory(goal_counts: i32, rate_rad_s: f64, accel_rad_s2: f64) -> LoadTrajectory {
    LoadTrajectory {
        flags: TrajectoryFlags::SERVO_ON | TrajectoryFlags::START_NOW,
        ..LoadTrajectory::trapezoidal(
            goal_counts,
            rate_rad_s * COUNTS_PER_RAD,
            accel_rad_s2 * COUNTS_PER_RAD,
        )
        .unwrap()
    }
}

#[test]
fn commands_within_the_limits_pass() {
    let mut network = device();
    // Axis 0 is motor 1 at 135 degrees: 40 degrees more is 175, inside the 180 limit.
    let goal = (40f64.to_radians() * COUNTS_PER_RAD) as i32;
    network
        .axis(0)
        .unwrap()
        .load_trajectory(trajectory(goal, 1.0, 3.0))
        .unwrap();
    network.transport_mut().delay(Duration::from_millis(50));
    let guard = network.transport().guard();
    assert!(guard.checked() >= 1);
    assert_eq!(guard.violation_count(), 0, "{:?}", guard.violations());
}

#[test]
fn a_goal_past_a_joint_limit_is_caught_with_its_angle() {
    let mut network = device();
    // 50 degrees more than 135 is 185: 5 degrees past the limit.
    let goal = (50f64.to_radians() * COUNTS_PER_RAD) as i32;
    network
        .axis(0)
        .unwrap()
        .load_trajectory(trajectory(goal, 1.0, 3.0))
        .unwrap();
    network.transport_mut().delay(Duration::from_millis(5));
    let guard = network.transport().guard();
    let v = guard.violations();
    assert_eq!(v.len(), 1, "{v:?}");
    assert_eq!(v[0].board, 1, "motor 1 is on the far board");
    let ViolationKind::Position { goal_rad } = v[0].kind else {
        panic!("{v:?}");
    };
    assert!((goal_rad.to_degrees() - 185.0).abs() < 0.01, "{goal_rad}");
    // The emulated board obeys regardless: the monitor reports, it does not filter.
}

#[test]
fn too_fast_or_too_brisk_a_trajectory_is_caught() {
    let mut network = device();
    network
        .axis(1)
        .unwrap()
        .load_trajectory(trajectory(100, LIMITS.max_rate_rad_s * 1.1, 3.0))
        .unwrap();
    network
        .axis(1)
        .unwrap()
        .load_trajectory(trajectory(100, 1.0, LIMITS.max_accel_rad_s2 * 1.1))
        .unwrap();
    network.transport_mut().delay(Duration::from_millis(5));
    let kinds: Vec<_> = network
        .transport()
        .guard()
        .violations()
        .iter()
        .map(|v| v.kind)
        .collect();
    assert!(
        matches!(kinds.as_slice(), [ViolationKind::Speed { rate_rad_s }, ViolationKind::Acceleration { accel_rad_s2 }]
            if (rate_rad_s / LIMITS.max_rate_rad_s - 1.1).abs() < 1e-3
            && (accel_rad_s2 / LIMITS.max_accel_rad_s2 - 1.1).abs() < 1e-3),
        "{kinds:?}"
    );
}

/// Path points on one board, seven at most per packet, as differences at 60 Hz.
fn add_path(network: &mut Network<SimulatedDevice>, axis: usize, deltas: &[i16]) {
    for batch in deltas.chunks(PathPoints::MAX) {
        let words: Vec<PathWord> = batch
            .iter()
            .map(|&d| PathWord::new(PathPoint::new(d, PathRate::Hz60), false).unwrap())
            .collect();
        network
            .axis(axis)
            .unwrap()
            .add_path_points(PathPoints::new(&words).unwrap())
            .unwrap();
    }
}

fn kinds(network: &Network<SimulatedDevice>) -> Vec<ViolationKind> {
    network
        .transport()
        .guard()
        .violations()
        .iter()
        .map(|v| v.kind)
        .collect()
}

#[test]
fn a_gentle_path_passes() {
    let mut network = device();
    add_path(&mut network, 0, &[10, 20, 30, 40, 50, 60, 70, 70, 60, 50]);
    network.start_path_group().unwrap();
    network.transport_mut().delay(Duration::from_millis(200));
    let guard = network.transport().guard();
    assert!(guard.checked() >= 2);
    assert_eq!(guard.violation_count(), 0, "{:?}", guard.violations());
}

#[test]
fn a_path_point_past_a_joint_limit_is_caught_without_a_rate_violation() {
    let mut network = device();
    // Motor 1 (axis 0) at 135 degrees, 45 degrees (35,500 counts) below its 180-degree limit:
    // ramp up within the acceleration limit (70 counts more a segment, under its 76), cruise
    // under the speed limit (1500 counts a segment, under its 1551), until past the limit.
    let mut deltas = Vec::new();
    let (mut delta, mut travelled) = (0i16, 0i32);
    while travelled < 36_000 {
        delta = (delta + 70).min(1500);
        travelled += i32::from(delta);
        deltas.push(delta);
    }
    add_path(&mut network, 0, &deltas);
    network.transport_mut().delay(Duration::from_millis(5));
    let kinds = kinds(&network);
    assert!(!kinds.is_empty());
    assert!(
        kinds
            .iter()
            .all(|k| matches!(k, ViolationKind::Position { goal_rad }
            if goal_rad.to_degrees() > 180.0 && goal_rad.to_degrees() < 183.0)),
        "{kinds:?}"
    );
}

#[test]
fn a_path_segment_too_fast_or_too_sudden_is_caught() {
    let mut network = device();
    // 2000 counts in one 60 Hz segment is 155 deg/s, over the 120 limit, and reaching it from
    // rest in one segment is far over the acceleration limit.
    add_path(&mut network, 1, &[2000]);
    network.transport_mut().delay(Duration::from_millis(5));
    let kinds = kinds(&network);
    assert!(
        matches!(kinds.as_slice(), [ViolationKind::Speed { rate_rad_s }, ViolationKind::Acceleration { .. }]
            if (rate_rad_s.to_degrees() - 154.5).abs() < 1.0),
        "{kinds:?}"
    );
}

#[test]
fn a_path_buffer_overfilled_is_caught() {
    let mut network = device();
    // 19 packets of 7 standing points: the 19th would make 133 of 128.
    add_path(&mut network, 0, &[0; 7 * 19]);
    network.transport_mut().delay(Duration::from_millis(5));
    let kinds = kinds(&network);
    assert_eq!(
        kinds.as_slice(),
        [ViolationKind::PathOverfill { points: 133 }],
        "{kinds:?}"
    );
}
