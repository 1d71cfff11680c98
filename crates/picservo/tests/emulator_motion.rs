//! Moving the ideal plant through the emulated boards, as a host would: gains, enable, Load
//! Trajectory, poll until MOVE_DONE; and a coordinated two-axis start with one group command.

mod emulator_support;

use std::time::Duration;

use emulator_support::*;
use nurse_picservo::codec::Command;
use nurse_picservo::driver::Transport;
use nurse_picservo::emulator::ReceivedCommand;

/// Define Status position (0x01) + position error (0x40), then read the position.
fn position_of(
    bus: &mut nurse_picservo::emulator::Bus<nurse_picservo::emulator::IdealPlant>,
    address: u8,
) -> i32 {
    let reply = exchange(bus, &packet(address, 0x13, &[0x01]), 6);
    assert_eq!(reply.len(), 6);
    assert!(reply_checksum_ok(&reply));
    i32::from_le_bytes([reply[1], reply[2], reply[3], reply[4]])
}

#[test]
fn datasheet_move_to_minus_1024_ends_within_one_count() {
    let mut bus = two_board_bus();
    nmc_init_two_boards(&mut bus);
    enable_servo(&mut bus, 0x01);
    // The datasheet's Load Trajectory: trapezoidal, absolute −1024, v = 100000, a = 100, start
    // now (control 0x97).
    let reply = exchange(
        &mut bus,
        &[
            0xAA, 0x01, 0xD4, 0x97, 0x00, 0xFC, 0xFF, 0xFF, 0xA0, 0x86, 0x01, 0x00, 0x64, 0x00,
            0x00, 0x00, 0xF1,
        ],
        2,
    );
    assert_eq!(reply[0] & 0x01, 0, "MOVE_DONE clears as the move starts");
    // A triangular profile of 2 × sqrt(1024 / a) ticks: about 0.85 s.
    let took = poll_until_move_done(&mut bus, 0x01, Duration::from_secs(2));
    assert!(took > Duration::from_millis(800), "took {took:?}");
    bus.delay(Duration::from_millis(300));
    let position = position_of(&mut bus, 0x01);
    assert!((position + 1024).abs() <= 1, "ended at {position}");
    // The other axis never moved.
    assert_eq!(position_of(&mut bus, 0x02), 0);
    assert!((bus.plant().position_counts(1) + 1024.0).abs() <= 1.5);
}

#[test]
fn one_group_start_motion_starts_both_axes_in_the_same_tick() {
    let mut bus = two_board_bus();
    nmc_init_two_boards(&mut bus);
    enable_servo(&mut bus, 0x01);
    enable_servo(&mut bus, 0x02);
    // Both join group 0x81; module 1 leads it.
    assert_eq!(
        exchange(&mut bus, &[0xAA, 0x01, 0x21, 0x01, 0x01, 0x24], 2).len(),
        2
    );
    assert_eq!(
        exchange(&mut bus, &[0xAA, 0x02, 0x21, 0x02, 0x81, 0xA6], 2).len(),
        2
    );
    // Load without START_NOW (control 0x17): module 1 to 2000, module 2 to −1500.
    let load = |goal: i32| {
        let mut data = vec![0x17];
        data.extend_from_slice(&goal.to_le_bytes());
        data.extend_from_slice(&200_000u32.to_le_bytes());
        data.extend_from_slice(&200u32.to_le_bytes());
        data
    };
    assert_eq!(
        exchange(&mut bus, &packet(0x01, 0xD4, &load(2000)), 2).len(),
        2
    );
    assert_eq!(
        exchange(&mut bus, &packet(0x02, 0xD4, &load(-1500)), 2).len(),
        2
    );
    bus.delay(Duration::from_millis(50));
    assert_eq!(
        bus.plant().position_counts(0),
        0.0,
        "nothing moves before Start Motion"
    );

    bus.log_commands();
    // Start Motion to group 0x81: exactly one reply, from the leader.
    let reply = exchange(&mut bus, &[0xAA, 0x81, 0x05, 0x86], 4);
    assert_eq!(reply.len(), 2);
    let starts: Vec<_> = bus
        .take_commands()
        .into_iter()
        .filter(|record| {
            matches!(record.command, ReceivedCommand::Executed { request, .. }
                if matches!(request.command, Command::StartMotion(_)))
        })
        .map(|record| (record.board, record.time))
        .collect();
    assert_eq!(starts.len(), 2);
    assert_eq!(starts[0].1, starts[1].1, "same servo tick");

    poll_until_move_done(&mut bus, 0x01, Duration::from_secs(3));
    poll_until_move_done(&mut bus, 0x02, Duration::from_secs(3));
    bus.delay(Duration::from_millis(300));
    let (p1, p2) = (position_of(&mut bus, 0x01), position_of(&mut bus, 0x02));
    assert!((p1 - 2000).abs() <= 1, "module 1 at {p1}");
    assert!((p2 + 1500).abs() <= 1, "module 2 at {p2}");
}
