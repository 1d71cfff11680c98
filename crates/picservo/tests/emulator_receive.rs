//! The receive state machine seen from the host: garbage, split packets, bad checksums.

mod emulator_support;

use std::time::Duration;

use emulator_support::*;
use nurse_picservo::codec::AuxStatus;
use nurse_picservo::driver::Transport;

/// CKSUM_ERROR in the status byte.
const CKSUM_ERROR: u8 = 0x02;
/// SERVO_ON in the auxiliary status byte.
const SERVO_ON: u8 = 0x04;

#[test]
fn garbage_between_packets_is_ignored() {
    let mut bus = two_board_bus();
    nmc_init_two_boards(&mut bus);
    let mut bytes = vec![0x00, 0x13, 0x55, 0xFF];
    bytes.extend_from_slice(&[0xAA, 0x01, 0x0E, 0x0F]);
    let reply = exchange(&mut bus, &bytes, 2);
    assert_eq!(reply, [POWER_UP_STATUS, POWER_UP_STATUS]);
}

#[test]
fn a_packet_written_in_pieces_with_pauses_is_one_packet() {
    let mut bus = two_board_bus();
    nmc_init_two_boards(&mut bus);
    // Read Status (device id) in three writes, with 3 ms between them (several servo ticks).
    for piece in [&[0xAA][..], &[0x01, 0x13], &[0x20, 0x34]] {
        bus.write_all(piece).unwrap();
        bus.delay(Duration::from_millis(3));
    }
    assert_eq!(read_reply(&mut bus, 4), [POWER_UP_STATUS, 0x00, 0x0A, 0x23]);
}

#[test]
fn bad_checksum_is_answered_with_cksum_error_and_not_executed() {
    let mut bus = two_board_bus();
    nmc_init_two_boards(&mut bus);
    // Define Status aux (0x08) with a wrong checksum (0x1A; the right one is 0x1B).
    let reply = exchange(&mut bus, &[0xAA, 0x01, 0x12, 0x08, 0x1A], 2);
    assert_eq!(
        reply.len(),
        2,
        "the defined items (none) come back, not the asked ones"
    );
    assert_ne!(reply[0] & CKSUM_ERROR, 0);
    assert!(reply_checksum_ok(&reply));
    // Stop 0x05 (servo on) with a bad checksum: refused, the servo stays off.
    let reply = exchange(&mut bus, &[0xAA, 0x01, 0x17, 0x05, 0x00], 2);
    assert_ne!(reply[0] & CKSUM_ERROR, 0);
    assert!(
        !bus.boards()[1]
            .servo()
            .aux_status()
            .contains(AuxStatus::SERVO_ON)
    );
    // A good packet clears the flag; reading aux proves Define Status never ran.
    let reply = exchange(&mut bus, &[0xAA, 0x01, 0x13, 0x08, 0x1C], 3);
    assert_eq!(reply.len(), 3);
    assert_eq!(reply[0] & CKSUM_ERROR, 0);
    assert_eq!(reply[1] & SERVO_ON, 0);
    let reply = exchange(&mut bus, &[0xAA, 0x01, 0x0E, 0x0F], 2);
    assert_eq!(reply.len(), 2, "still only the status byte defined");
}

#[test]
fn bad_checksum_for_another_address_is_ignored() {
    let mut bus = two_board_bus();
    nmc_init_two_boards(&mut bus);
    assert_silent(&mut bus, &[0xAA, 0x07, 0x0E, 0x00]);
    // Neither board flags it.
    let reply = exchange(&mut bus, &[0xAA, 0x01, 0x0E, 0x0F], 2);
    assert_eq!(reply[0] & CKSUM_ERROR, 0);
}

#[test]
fn a_well_formed_packet_that_is_no_command_is_answered_but_not_run() {
    let mut bus = two_board_bus();
    nmc_init_two_boards(&mut bus);
    // Load Trajectory whose control byte 0x97 announces 13 bytes, with only one sent.
    let reply = exchange(&mut bus, &packet(0x01, 0x14, &[0x97]), 2);
    assert_eq!(reply, [POWER_UP_STATUS, POWER_UP_STATUS]);
    assert!(
        !bus.boards()[1]
            .servo()
            .aux_status()
            .contains(AuxStatus::SERVO_ON)
    );
}
