//! `Network::find` against emulated boards: the boards are found as a previous process left
//! them (closed at 19200, killed at the configured rate with the servos on, at power-up, one
//! board browned out), brought to the configured rate, addresses and items, and their position
//! counters are never reset; a damaged line does not end the bring-up.

mod driver_support;

use std::time::Duration;

use driver_support::ready;
use nurse_picservo::codec::{Address, AuxStatus, BaudRate, LoadTrajectory, Request, SetBaud};
use nurse_picservo::driver::{
    BusFound, Clock, DriverError, FaultInjector, Faults, Network, NetworkConfig, Timing, Transport,
};
use nurse_picservo::emulator::{Bus, IdealPlant};

/// A count a move can leave the counters off by after a smooth stop from rest: the servo's
/// hunting about its goal.
const HOLD_TOLERANCE_COUNTS: i32 = 2;

fn bus() -> Bus<IdealPlant> {
    Bus::new(IdealPlant::new(2), 2).unwrap()
}

/// Brought up with Hard Reset, both axes moved to `goals` and left there with the servos on.
fn moved_to<T: Transport + Clock>(transport: T, goals: [i32; 2]) -> Network<T> {
    let mut network = ready(transport, 115_200);
    let loads = goals.map(|g| LoadTrajectory::trapezoidal(g, 50_000.0, 500_000.0).unwrap());
    network.move_together(&loads).unwrap();
    network.transport_mut().delay(Duration::from_millis(1_500));
    network
}

fn positions<T: Transport>(network: &mut Network<T>) -> [i32; 2] {
    network.read_positions().unwrap().try_into().unwrap()
}

fn find<T: Transport>(transport: T) -> (Network<T>, BusFound) {
    Network::find(transport, &NetworkConfig::NURSE, Timing::default())
        .unwrap_or_else(|e| panic!("find: {e}"))
}

/// What every successful find leaves: both boards at 115200, addresses 1 and 2, the NURSE
/// items defined, one group with the first axis leading, the motors off.
fn assert_configured(network: &mut Network<Bus<IdealPlant>>) {
    assert_eq!(network.bits_per_second(), 115_200);
    assert_eq!(network.status_items(), NetworkConfig::NURSE.status_items);
    let bus = network.transport();
    for (index, board) in bus.boards().iter().enumerate() {
        // Board 1 (chain order) is the far end: address 1.
        assert_eq!(board.address(), Address::new(2 - index as u8));
        assert_eq!(board.baud().bits_per_second(), 115_200);
        assert_eq!(board.defined_items(), NetworkConfig::NURSE.status_items);
        assert_eq!(board.group().0, NetworkConfig::NURSE.group);
    }
    for axis in 0..2 {
        let reply = network.axis(axis).unwrap().status().unwrap();
        assert!(!reply.aux.unwrap().contains(AuxStatus::SERVO_ON));
    }
}

#[test]
fn boards_at_power_up_are_found_fresh_and_addressed() {
    let (mut network, found) = find(bus());
    assert!(found.fresh);
    assert_eq!(found.boards_found, 2);
    assert_eq!(found.rate_found_bps, 19_200);
    assert!(found.boards.iter().all(|b| b.fresh && !b.servo_was_on));
    assert_configured(&mut network);
}

#[test]
fn boards_a_host_closed_are_found_at_19200_with_their_counters() {
    let network = moved_to(bus(), [40_000, -25_000]);
    let mut bus = network.close().map_err(|(e, _)| e).unwrap();
    bus.delay(Duration::from_millis(100));
    let before = [1, 0].map(|board| bus.boards()[board].position_counts());
    let (mut network, found) = find(bus);
    assert!(!found.fresh);
    assert_eq!(found.rate_found_bps, 19_200);
    assert_eq!(found.positions_counts(), before.to_vec());
    assert!(
        (before[0] - 40_000).abs() <= HOLD_TOLERANCE_COUNTS,
        "{before:?}"
    );
    assert_eq!(positions(&mut network), before);
    assert_configured(&mut network);
}

#[test]
fn boards_a_killed_host_left_servoing_at_115200_are_stopped_and_keep_their_counters() {
    let network = moved_to(bus(), [30_000, 12_000]);
    // Killed: no close, the boards stay at 115200 in their group, holding with the servos on.
    let bus = network.into_transport();
    assert!(bus.boards().iter().all(|b| b.servo().amplifier_enabled()));
    let (mut network, found) = find(bus);
    assert!(!found.fresh);
    assert_eq!(found.rate_found_bps, 115_200);
    assert!(found.boards.iter().all(|b| b.servo_was_on));
    let now = positions(&mut network);
    for (axis, goal) in [30_000, 12_000].into_iter().enumerate() {
        assert!(
            (now[axis] - goal).abs() <= HOLD_TOLERANCE_COUNTS,
            "axis {axis}: {now:?}"
        );
        assert!((found.boards[axis].position_counts - now[axis]).abs() <= HOLD_TOLERANCE_COUNTS);
    }
    assert_configured(&mut network);
}

#[test]
fn boards_left_at_another_rate_unaddressed_are_found_there() {
    // A host that changed the rate before addressing (a Set Baud to 0xFF at power-up) and
    // died: the far board, the only one listening, at 57600 and address 0; the near one still
    // deaf at 19200 until the far one is addressed.
    let mut bus = bus();
    let mut packet = [0u8; 16];
    let set_baud = Request::new(
        Address::UNIVERSAL,
        SetBaud {
            rate: BaudRate::B57600,
        },
    );
    let len = set_baud.encode(&mut packet).unwrap();
    bus.send(&packet[..len]);
    bus.advance(Duration::from_millis(10));
    assert_eq!(bus.boards()[1].baud().bits_per_second(), 57_600);
    assert_eq!(bus.boards()[0].baud().bits_per_second(), 19_200);
    let (mut network, found) = find(bus);
    assert!(found.fresh);
    assert_eq!(found.rate_found_bps, 57_600);
    assert_eq!(found.boards[1].rate_found_bps, 19_200);
    assert_configured(&mut network);
}

#[test]
fn a_board_that_browned_out_is_fresh_and_the_other_keeps_its_counter() {
    let network = moved_to(bus(), [20_000, 8_000]);
    let mut bus = network.into_transport();
    // The far board (axis 0) restarts: its ADDR_OUT goes high and the near board stops
    // listening until the far one is addressed again.
    bus.board_mut(1).unwrap().power_cycle();
    let near_before = bus.boards()[0].position_counts();
    let (mut network, found) = find(bus);
    assert!(found.fresh);
    assert!(found.boards[0].fresh);
    assert_eq!(found.boards[0].rate_found_bps, 19_200);
    assert_eq!(found.boards[0].position_counts, 0);
    assert!(!found.boards[1].fresh);
    assert_eq!(found.boards[1].rate_found_bps, 115_200);
    assert!((positions(&mut network)[1] - near_before).abs() <= HOLD_TOLERANCE_COUNTS);
    assert_configured(&mut network);
}

#[test]
fn a_missing_board_is_an_error_that_says_how_many_answered() {
    let one = Bus::new(IdealPlant::new(1), 1).unwrap();
    let Err(err) = Network::find(one, &NetworkConfig::NURSE, Timing::default()) else {
        panic!("one board cannot pass for two");
    };
    assert!(
        matches!(
            err,
            DriverError::BoardCount {
                expected: 2,
                found: 1
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("found 1"), "{err}");
}

#[test]
fn find_survives_a_corrupting_line_whatever_the_boards_were_left_as() {
    // One byte in a thousand with a bit flipped, both ways; the seeds of the line-noise
    // regression (0, the default, 8 and 13) and a few more.
    let noise = Faults {
        corrupt: 1e-3,
        ..Faults::NONE
    };
    for seed in [0, 8, 13, 1, 2, 3, 4, 5] {
        // At power-up.
        let (mut network, found) = find(FaultInjector::new(bus(), noise, seed));
        assert!(found.fresh, "seed {seed}");
        assert_eq!(network.bits_per_second(), 115_200);
        assert_eq!(positions(&mut network), [0, 0], "seed {seed}");
        // Then a host that moved them and closed, then one killed mid-run.
        let network = moved_to(network.into_transport(), [10_000, -10_000]);
        let transport = network.close().map_err(|(e, _)| e).unwrap();
        let (network, found) = Network::find(transport, &NetworkConfig::NURSE, Timing::default())
            .unwrap_or_else(|e| panic!("seed {seed}, after a close: {e}"));
        assert!(!found.fresh, "seed {seed}");
        let network = moved_to(network.into_transport(), [15_000, -5_000]);
        let (mut network, found) = Network::find(
            network.into_transport(),
            &NetworkConfig::NURSE,
            Timing::default(),
        )
        .unwrap_or_else(|e| panic!("seed {seed}, after a kill: {e}"));
        assert!(!found.fresh, "seed {seed}");
        let now = positions(&mut network);
        assert!(
            (now[0] - 15_000).abs() <= HOLD_TOLERANCE_COUNTS
                && (now[1] + 5_000).abs() <= HOLD_TOLERANCE_COUNTS,
            "seed {seed}: {now:?}"
        );
    }
}

/// The bus with every reply lost, from the first Set Address to the power-up address 0 on,
/// for `lose` reads: a Set Address the board took, its reply lost, then reads at the new
/// address lost too.
struct LostAfterSetAddress {
    bus: Bus<IdealPlant>,
    lose: u32,
    armed: bool,
}

impl Transport for LostAfterSetAddress {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), nurse_picservo::driver::TransportError> {
        // Header 0xAA, address 0, Set Address (command 0x1, two data bytes).
        if !self.armed && bytes.len() >= 3 && bytes[..3] == [0xAA, 0x00, 0x21] {
            self.armed = true;
        }
        self.bus.write_all(bytes)
    }

    fn read(
        &mut self,
        buf: &mut [u8],
        timeout: Duration,
    ) -> Result<usize, nurse_picservo::driver::TransportError> {
        if self.armed && self.lose > 0 {
            self.lose -= 1;
            while self.bus.read(buf, timeout)? > 0 {}
            return Ok(0);
        }
        self.bus.read(buf, timeout)
    }

    fn set_baud(
        &mut self,
        bits_per_second: u32,
    ) -> Result<(), nurse_picservo::driver::TransportError> {
        self.bus.set_baud(bits_per_second)
    }

    fn clear_input(&mut self) -> Result<(), nurse_picservo::driver::TransportError> {
        self.bus.clear_input()
    }

    fn delay(&mut self, duration: Duration) {
        self.bus.delay(duration);
    }
}

/// The bug: a Set Address that was taken, its reply and the two reads at the new address lost,
/// was sent again, and the next board in the chain (listening at 0 since the first left it)
/// took the same address.
#[test]
fn a_taken_set_address_whose_read_back_is_lost_twice_is_not_sent_again() {
    let transport = LostAfterSetAddress {
        bus: bus(),
        lose: 3,
        armed: false,
    };
    let (network, found) = Network::find(transport, &NetworkConfig::NURSE, Timing::default())
        .unwrap_or_else(|e| panic!("find: {e}"));
    assert_eq!(found.boards_found, 2);
    let mut addresses: Vec<u8> = network
        .transport()
        .bus
        .boards()
        .iter()
        .map(|b| b.address().get())
        .collect();
    addresses.sort_unstable();
    assert_eq!(addresses, [1, 2], "each board its own address");
}
