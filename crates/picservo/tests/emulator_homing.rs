//! Home capture on the encoder index, with the automatic abrupt stop.

mod emulator_support;

use std::time::Duration;

use emulator_support::*;
use nurse_picservo::emulator::{Bus, IdealPlant};

/// Load Trajectory 0x97 to `goal` at `velocity`, acceleration 100, for module 1.
fn move_to(goal: i32, velocity: u32) -> Vec<u8> {
    let mut data = vec![0x97];
    data.extend_from_slice(&goal.to_le_bytes());
    data.extend_from_slice(&velocity.to_le_bytes());
    data.extend_from_slice(&100u32.to_le_bytes());
    packet(0x01, 0xD4, &data)
}

#[test]
fn index_capture_latches_home_and_stops() {
    let mut bus = two_board_bus();
    nmc_init_two_boards(&mut bus);
    enable_servo(&mut bus, 0x01);
    // Off the index at count 0 first.
    exchange(&mut bus, &move_to(100, 65_536), 2);
    poll_until_move_done(&mut bus, 0x01, Duration::from_secs(2));
    bus.advance(Duration::from_millis(200));
    // Set Homing: capture on the index (0x08), stop abruptly (0x10).
    let reply = exchange(&mut bus, &packet(0x01, 0x19, &[0x18]), 2);
    assert_ne!(reply[0] & 0x80, 0, "HOME_IN_PROG set once armed");
    // Half a count per tick toward 5000: the index of the plant is at every 2000 counts.
    exchange(&mut bus, &move_to(5000, 32_768), 2);
    bus.advance(Duration::from_secs(5));
    // Read Status home (0x10) + position (0x01).
    let reply = exchange(&mut bus, &packet(0x01, 0x13, &[0x11]), 10);
    assert_eq!(reply.len(), 10);
    assert_eq!(reply[0] & 0x80, 0, "HOME_IN_PROG clear after the capture");
    let position = i32::from_le_bytes(reply[1..5].try_into().unwrap());
    let home = i32::from_le_bytes(reply[5..9].try_into().unwrap());
    assert!((home - 2000).abs() <= 1, "home captured at {home}");
    assert!(
        (position - home).abs() <= 10,
        "stopped at {position}, near home"
    );
}

/// Read Status of the home position (item 0x10) at `address`.
fn home_at(bus: &mut Bus<IdealPlant>, address: u8) -> i32 {
    let reply = exchange(bus, &packet(address, 0x13, &[0x10]), 6);
    assert_eq!(reply.len(), 6, "{reply:?}");
    i32::from_le_bytes(reply[1..5].try_into().unwrap())
}

/// The host's token of a homing (docs/device.md, "Home"): the Home Position register keeps a
/// capture through moves and host sessions, and a power-up clears it, as the datasheet says.
#[test]
fn the_home_register_is_kept_until_a_power_up_clears_it() {
    let mut bus = two_board_bus();
    nmc_init_two_boards(&mut bus);
    enable_servo(&mut bus, 0x01);
    assert_eq!(home_at(&mut bus, 0x01), 0, "cleared at power-up");
    // Off the index at count 0 first.
    exchange(&mut bus, &move_to(100, 65_536), 2);
    poll_until_move_done(&mut bus, 0x01, Duration::from_secs(2));
    bus.advance(Duration::from_millis(200));
    exchange(&mut bus, &packet(0x01, 0x19, &[0x18]), 2);
    exchange(&mut bus, &move_to(3000, 32_768), 2);
    bus.advance(Duration::from_secs(4));
    let captured = home_at(&mut bus, 0x01);
    assert!((captured - 2000).abs() <= 1, "captured at {captured}");
    // A move elsewhere with no capture armed leaves it.
    exchange(&mut bus, &move_to(-500, 65_536), 2);
    poll_until_move_done(&mut bus, 0x01, Duration::from_secs(4));
    assert_eq!(home_at(&mut bus, 0x01), captured);
    // The logic supply cut and restored: back to 0 (the board answers at address 0 again).
    bus.power_cycle_boards();
    bus.advance(Duration::from_millis(200));
    assert_eq!(home_at(&mut bus, 0x00), 0);
}
