//! Each scheduled fault does to the simulated device what it says, at the time it says, as the
//! driver sees it.

use std::f64::consts::PI;
use std::time::Duration;

use nurse_kinematics::JointAngles;
use nurse_picservo::codec::{LoadTrajectory, SetGain, StatusFlags, TrajectoryFlags};
use nurse_picservo::driver::{Clock, DriverError, Network, NetworkConfig, Timing, Transport};
use nurse_sim::{
    Axis, CommandLimits, DeviceFault, FaultPlan, PlantConfig, ScheduledFault, SimulatedDevice,
};

const LIMITS: CommandLimits = CommandLimits {
    joint_min_rad: 0.0,
    joint_max_rad: PI,
    max_rate_rad_s: 120.0 * PI / 180.0,
    max_accel_rad_s2: 360.0 * PI / 180.0,
};

/// Bus time by which the network is up (it takes about 0.3 s).
const UP: Duration = Duration::from_secs(1);

/// The simulated device with `fault` striking at [`UP`], brought up and both servos on.
fn device_with(fault: DeviceFault) -> Network<SimulatedDevice> {
    let home = JointAngles::new(135f64.to_radians(), 45f64.to_radians());
    let plan = FaultPlan {
        faults: vec![ScheduledFault { at: UP, fault }],
        ..FaultPlan::none()
    };
    let device = SimulatedDevice::new(PlantConfig::default(), home, LIMITS, &plan).unwrap();
    let mut network = Network::init(device, &NetworkConfig::NURSE, Timing::default()).unwrap();
    for axis in 0..2 {
        let mut a = network.axis(axis).unwrap();
        a.set_gains(SetGain::NURSE).unwrap();
        a.clear_bits().unwrap();
        a.enable().unwrap();
    }
    assert!(network.transport().now() < UP, "the fault is still to come");
    assert!(network.transport().fired().is_empty());
    network
}

/// Lets the device's clock pass the fault.
fn past_the_fault(network: &mut Network<SimulatedDevice>) {
    let now = network.transport().now();
    network
        .transport_mut()
        .delay(UP.saturating_sub(now) + Duration::from_millis(20));
    let fired = network.transport().fired();
    assert_eq!(fired.len(), 1);
    assert_eq!(fired[0].scheduled.at, UP);
}

#[test]
fn a_pulled_cable_silences_every_board() {
    let mut network = device_with(DeviceFault::CablePulled);
    past_the_fault(&mut network);
    for axis in 0..2 {
        let err = network.axis(axis).unwrap().status().unwrap_err();
        assert!(matches!(err, DriverError::Timeout { .. }), "{err}");
    }
}

#[test]
fn a_mute_board_obeys_without_answering() {
    // Board 1 (the far one) drives motor 1, which is the driver's axis 0.
    let mut network = device_with(DeviceFault::BoardMute { board: 1 });
    past_the_fault(&mut network);
    assert!(network.axis(1).unwrap().status().is_ok());
    let goal = LoadTrajectory {
        flags: TrajectoryFlags::SERVO_ON | TrajectoryFlags::START_NOW,
        ..LoadTrajectory::trapezoidal(2000, 20_000.0, 100_000.0).unwrap()
    };
    assert!(network.axis(0).unwrap().load_trajectory(goal).is_err());
    network.transport_mut().delay(Duration::from_millis(500));
    let board = &network.transport().bus().boards()[1];
    assert!(
        (board.position_counts() - 2000).abs() < 50,
        "{}",
        board.position_counts()
    );
}

#[test]
fn a_reset_board_is_back_at_its_power_up_defaults() {
    let mut network = device_with(DeviceFault::BoardReset { board: 0 });
    past_the_fault(&mut network);
    let board = &network.transport().bus().boards()[0];
    assert_eq!(board.address().get(), 0);
    assert_eq!(board.baud().bits_per_second(), 19_200);
    assert!(!board.addr_out_low());
    assert!(network.axis(1).unwrap().status().is_err());
}

#[test]
fn a_lost_supply_clears_power_on_and_the_drive() {
    let mut network = device_with(DeviceFault::SupplyLost { board: None });
    past_the_fault(&mut network);
    for axis in 0..2 {
        let status = network.axis(axis).unwrap().status().unwrap();
        assert!(!status.status.contains(StatusFlags::POWER_ON), "{status:?}");
    }
    assert!(
        network
            .transport()
            .bus()
            .boards()
            .iter()
            .all(|b| b.drive().pwm == 0)
    );
}

#[test]
fn an_encoder_jump_shifts_the_count_by_its_size() {
    let mut network = device_with(DeviceFault::EncoderJump {
        axis: Axis::M2,
        counts: 700,
    });
    let counts =
        |n: &Network<SimulatedDevice>| n.transport().bus().plant().encoder_counts(Axis::M2);
    let now = network.transport().now();
    network
        .transport_mut()
        .delay(UP.saturating_sub(now) - Duration::from_micros(500));
    let before = counts(&network);
    network.transport_mut().delay(Duration::from_millis(1));
    let after = counts(&network);
    // Within a millisecond the motor itself turns a few counts at most.
    assert!((after - before - 700).abs() <= 5, "{before} -> {after}");
}

#[test]
fn a_blocked_arm_holds_f_until_the_board_gives_up_on_its_profile() {
    let mut network = device_with(DeviceFault::ArmBlocked);
    past_the_fault(&mut network);
    let f0 = network.transport().bus().plant().f_mm();
    let goal = LoadTrajectory {
        flags: TrajectoryFlags::SERVO_ON | TrajectoryFlags::START_NOW,
        ..LoadTrajectory::trapezoidal(20_000, 20_000.0, 100_000.0).unwrap()
    };
    network.axis(0).unwrap().load_trajectory(goal).unwrap();
    network.transport_mut().delay(Duration::from_millis(500));
    let plant = network.transport().bus().plant();
    let moved = (plant.f_mm() - f0).norm();
    assert!(moved < 2.0, "F moved {moved} mm against the obstacle");
    // The motor cannot follow its profile, and the board's own position-error limit (4000
    // counts) switches its servo off.
    let status = network.axis(0).unwrap().status().unwrap();
    assert!(status.status.contains(StatusFlags::POS_ERROR), "{status:?}");
}
