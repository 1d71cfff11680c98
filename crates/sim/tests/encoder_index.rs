//! The encoder index on the simulated device: one pulse per motor turn at each motor's own
//! phase, on the boards' ENC_INDEX pins, so that Set Homing on the index captures the Home
//! position at the pulse's count, whichever way the motor turns through it (datasheet, Homing:
//! "any change in the state of ... the ENC_INDEX pin", looked at once per servo cycle).

use std::time::Duration;

use nurse_kinematics::JointAngles;
use nurse_picservo::codec::{AdcReading, AuxStatus};
use nurse_picservo::codec::{HomingFlags, LoadTrajectory, SetGain, StatusFlags, StatusItems};
use nurse_picservo::driver::{
    IndexSearch, IndexSearchError, Network, NetworkConfig, Timing, Transport as _,
};
use nurse_sim::{
    Axis, BOARD_AXES, CommandLimits, DeviceFault, FaultPlan, PlantConfig, ScheduledFault,
    SimulatedBus, SimulatedDevice, simulated_bus,
};

/// The index is high for one count interval.
const INDEX_WIDTH_COUNTS: i32 = 1;

/// Counts per motor turn: a 1000-line encoder in quadrature.
const COUNTS_PER_TURN: i32 = 4000;

/// Slow enough for the capture to be exact: under one count per physics step (1 ms), the
/// datasheet's "less than one encoder count per servo cycle" with the plant's coarser step.
const SEARCH_SPEED_COUNTS_PER_S: f64 = 600.0;

fn home() -> JointAngles {
    JointAngles::new(135f64.to_radians(), 45f64.to_radians())
}

fn up() -> Network<SimulatedBus> {
    ready(simulated_bus(PlantConfig::default(), home()).unwrap())
}

/// The bus found on `transport`, gains set, both servos on.
fn ready<T: nurse_picservo::driver::Transport>(transport: T) -> Network<T> {
    let (mut network, _) =
        Network::find(transport, &NetworkConfig::NURSE, Timing::default()).unwrap();
    for axis in 0..2 {
        let mut a = network.axis(axis).unwrap();
        a.set_gains(SetGain::NURSE).unwrap();
        a.clear_bits().unwrap();
        a.enable().unwrap();
    }
    network
}

fn chain_index(axis: Axis) -> usize {
    BOARD_AXES.iter().position(|&a| a == axis).unwrap()
}

/// The board count at which the index of `axis` comes next, moving `direction` (+1 or -1)
/// from where the motor is: the encoder's count of the pulse, in the board's frame.
fn next_index_board_counts(network: &Network<SimulatedBus>, axis: Axis, direction: i32) -> i32 {
    let bus = network.transport();
    let encoder = bus.plant().encoder_counts(axis);
    let offset = bus.boards()[chain_index(axis)].position_counts() - encoder;
    let phase = i32::try_from(bus.plant().index_phase_counts(axis)).unwrap();
    let from_index = (encoder - phase).rem_euclid(COUNTS_PER_TURN);
    assert_ne!(
        from_index, 0,
        "{axis:?} starts on its index: move it off first"
    );
    let index = if direction > 0 {
        encoder - from_index + COUNTS_PER_TURN
    } else {
        encoder - from_index
    };
    index + offset
}

fn search(direction: i32) {
    let mut network = up();
    let axes = [Axis::M1, Axis::M2];
    let expected = axes.map(|axis| next_index_board_counts(&network, axis, direction));
    for driver_axis in 0..2 {
        let reply = network
            .axis(driver_axis)
            .unwrap()
            .set_homing(HomingFlags::ON_INDEX)
            .unwrap();
        assert!(reply.status.contains(StatusFlags::HOME_IN_PROGRESS));
    }
    let start: [i32; 2] = network.read_positions().unwrap().try_into().unwrap();
    // A little more than one motor turn: the index is crossed exactly once.
    let goals = start.map(|s| s + direction * (COUNTS_PER_TURN + 200));
    let loads =
        goals.map(|g| LoadTrajectory::trapezoidal(g, SEARCH_SPEED_COUNTS_PER_S, 20_000.0).unwrap());
    network.move_together(&loads).unwrap();
    network
        .transport_mut()
        .delay(Duration::from_secs_f64(7.5 + 1.0));
    for (driver_axis, axis) in axes.iter().enumerate() {
        let reply = network
            .axis(driver_axis)
            .unwrap()
            .read_status(StatusItems::HOME | StatusItems::POSITION)
            .unwrap();
        assert!(
            !reply.status.contains(StatusFlags::HOME_IN_PROGRESS),
            "{axis:?}: the index was crossed"
        );
        let home = reply.home.unwrap().get();
        let offset = home - expected[driver_axis];
        assert!(
            (0..INDEX_WIDTH_COUNTS).contains(&offset),
            "{axis:?} moving {direction:+}: home {home}, index at {}",
            expected[driver_axis]
        );
        let position = reply.position.unwrap().get();
        assert!(
            (position - goals[driver_axis]).abs() <= 20,
            "{axis:?} reached its goal: {position} against {}",
            goals[driver_axis]
        );
    }
    network.stop_smoothly(Duration::from_secs(2)).unwrap();
}

#[test]
fn the_index_is_captured_at_its_count_moving_up() {
    search(1);
}

#[test]
fn the_index_is_captured_at_its_count_moving_down() {
    search(-1);
}

#[test]
fn each_motor_has_its_own_phase_fixed_by_the_robot_seed() {
    let plant = |seed| {
        simulated_bus(
            PlantConfig {
                encoder_index_seed: seed,
                ..PlantConfig::default()
            },
            home(),
        )
        .unwrap()
    };
    let a = plant(24);
    let phases =
        |bus: &SimulatedBus| [Axis::M1, Axis::M2].map(|axis| bus.plant().index_phase_counts(axis));
    assert_ne!(phases(&a)[0], phases(&a)[1]);
    assert_eq!(phases(&a), phases(&plant(24)));
    assert_ne!(phases(&a), phases(&plant(25)));
}

/// One motor turn at a third of the capture's speed limit, the current capped at 3 A (39
/// readings an amp).
fn slow_search(span_counts: i32) -> IndexSearch {
    IndexSearch {
        span_counts,
        counts_per_turn: 4000,
        speed_counts_per_s: SEARCH_SPEED_COUNTS_PER_S,
        acceleration_counts_per_s2: 20_000.0,
        max_current: AdcReading::new(117),
        timeout: Duration::from_secs(10),
    }
}

#[test]
fn the_driver_s_index_search_finds_each_motor_s_index_either_way() {
    let mut network = up();
    for direction in [1, -1] {
        for (driver_axis, axis) in [Axis::M1, Axis::M2].into_iter().enumerate() {
            let expected = next_index_board_counts(&network, axis, direction);
            let found = network
                .search_index(driver_axis, slow_search(direction * COUNTS_PER_TURN))
                .unwrap_or_else(|e| panic!("{axis:?} {direction:+}: {e}"));
            let offset = found.index_counts - expected;
            assert!(
                (0..INDEX_WIDTH_COUNTS).contains(&offset),
                "{axis:?} {direction:+}: {found:?}, index at {expected}"
            );
            // The board stopped itself smoothly just past the capture, and holds there.
            let past = (found.stopped_at_counts - found.index_counts) * direction;
            assert!((0..400).contains(&past), "{found:?}");
            let reply = network.axis(driver_axis).unwrap().status().unwrap();
            assert!(reply.aux.unwrap().contains(AuxStatus::SERVO_ON));
        }
    }
    // More than a turn is refused before anything moves.
    let err = network.search_index(0, slow_search(4001)).unwrap_err();
    assert!(matches!(err, IndexSearchError::BadSearch { .. }), "{err}");
}

#[test]
fn a_search_against_a_blocked_arm_stops_with_the_reason_and_the_motor_off() {
    let limits = CommandLimits {
        joint_min_rad: 0.0,
        joint_max_rad: std::f64::consts::PI,
        max_rate_rad_s: 120f64.to_radians(),
        max_accel_rad_s2: 360f64.to_radians(),
    };
    let plan = FaultPlan {
        faults: vec![ScheduledFault {
            at: Duration::from_secs(2),
            fault: DeviceFault::ArmBlocked,
        }],
        ..FaultPlan::none()
    };
    let device = SimulatedDevice::new(PlantConfig::default(), home(), limits, &plan).unwrap();
    let mut network = ready(device);
    network.transport_mut().delay(Duration::from_secs(2));
    let err = network
        .search_index(0, slow_search(COUNTS_PER_TURN))
        .unwrap_err();
    assert!(
        matches!(
            err,
            IndexSearchError::Overcurrent { .. } | IndexSearchError::FollowingError { .. }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("something holds the arm"), "{err}");
    let reply = network.axis(0).unwrap().status().unwrap();
    assert!(
        !reply.aux.unwrap().contains(AuxStatus::SERVO_ON),
        "{reply:?}"
    );
    assert!(!reply.status.contains(StatusFlags::HOME_IN_PROGRESS));
}
