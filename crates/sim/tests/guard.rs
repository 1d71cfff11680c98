//! The device-side bus monitor: commands within the limits pass, a goal past a joint limit or
//! a speed or acceleration above the limit is caught, judged from the plant's own state.

use std::f64::consts::PI;
use std::time::Duration;

use nurse_kinematics::JointAngles;
use nurse_picservo::codec::{LoadTrajectory, TrajectoryFlags};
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
