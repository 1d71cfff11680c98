//! The encoder index on the simulated device: one pulse per motor turn at each motor's own
//! phase, on the boards' ENC_INDEX pins, so that Set Homing on the index captures the Home
//! position at the pulse's count, whichever way the motor turns through it (datasheet, Homing:
//! "any change in the state of ... the ENC_INDEX pin", looked at once per servo cycle).

use std::time::Duration;

use nurse_kinematics::JointAngles;
use nurse_picservo::codec::{HomingFlags, LoadTrajectory, SetGain, StatusFlags, StatusItems};
use nurse_picservo::driver::{Network, NetworkConfig, Timing, Transport as _};
use nurse_sim::{Axis, BOARD_AXES, PlantConfig, SimulatedBus, simulated_bus};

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
    let bus = simulated_bus(PlantConfig::default(), home()).unwrap();
    let (mut network, _) = Network::find(bus, &NetworkConfig::NURSE, Timing::default()).unwrap();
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
