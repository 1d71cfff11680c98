//! The driver's exchange engine against a scripted far end: framing over partial reads,
//! retries with resynchronisation, refusal to repeat what is not safe to repeat, and errors
//! that name the command and the address.

use nurse_picservo::codec::{
    Acceleration, Address, Counts, GroupAddress, LoadTrajectory, NoOp, Request, SetAddress,
    StatusFlags, StatusItems, TrajectoryFlags, Velocity,
};
use nurse_picservo::driver::{DriverError, Link, ScriptedTransport, Timing};

/// The reply `09 D0 07 00 00 E0` (`docs/protocol.md`): status 0x09, position 2000.
const POSITION_2000: [u8; 6] = [0x09, 0xD0, 0x07, 0x00, 0x00, 0xE0];

fn is_command(bytes: &[u8]) -> bool {
    bytes.first() == Some(&0xAA)
}

#[test]
fn a_reply_split_over_many_reads_is_framed() {
    let transport = ScriptedTransport::new(|_| POSITION_2000.to_vec()).in_chunks_of(1);
    let mut link = Link::new(transport, 19_200, Timing::default());
    let reply = link
        .exchange(&Request::new(Address::new(1), NoOp), StatusItems::POSITION)
        .unwrap();
    assert_eq!(reply.position, Some(Counts::new(2000)));
    assert_eq!(link.stats().retries, 0);
}

#[test]
fn a_corrupt_reply_is_retried_after_a_resync() {
    let mut sent = 0;
    let transport = ScriptedTransport::new(move |bytes| {
        if !is_command(bytes) {
            return Vec::new(); // resync nulls
        }
        sent += 1;
        let mut reply = POSITION_2000.to_vec();
        if sent == 1 {
            reply[5] ^= 0x40; // checksum broken on the way back
        }
        reply
    });
    let mut link = Link::new(transport, 19_200, Timing::default());
    let reply = link
        .exchange(&Request::new(Address::new(1), NoOp), StatusItems::POSITION)
        .unwrap();
    assert_eq!(reply.position, Some(Counts::new(2000)));
    let stats = link.stats();
    assert_eq!((stats.retries, stats.resyncs, stats.exchanges), (1, 1, 1));
    // The resync is 30 nulls between the two commands.
    let written = link.transport_mut().written().to_vec();
    assert_eq!(written.len(), 3);
    assert_eq!(written[1], vec![0u8; 30]);
}

#[test]
fn a_board_reported_checksum_error_is_resent_without_resync() {
    let mut sent = 0;
    let transport = ScriptedTransport::new(move |_| {
        sent += 1;
        let status = if sent == 1 { 0x09 | 0x02 } else { 0x09 };
        vec![status, status]
    });
    let mut link = Link::new(transport, 19_200, Timing::default());
    let reply = link
        .exchange(&Request::new(Address::new(1), NoOp), StatusItems::empty())
        .unwrap();
    assert!(!reply.status.contains(StatusFlags::CKSUM_ERROR));
    assert_eq!((link.stats().retries, link.stats().resyncs), (1, 0));
}

#[test]
fn silence_ends_in_a_bounded_timeout_that_names_the_command() {
    let transport = ScriptedTransport::new(|_| Vec::new());
    let mut link = Link::new(transport, 115_200, Timing::default());
    let err = link
        .exchange(&Request::new(Address::new(2), NoOp), StatusItems::POSITION)
        .unwrap_err();
    assert!(
        matches!(
            err,
            DriverError::Timeout {
                attempts: 3,
                got: 0,
                expected: 6,
                ..
            }
        ),
        "{err:?}"
    );
    let message = err.to_string();
    assert!(
        message.contains("No Op") || message.contains("NoOp"),
        "{message}"
    );
    assert!(message.contains("0x02"), "{message}");
    // Three waits of (wire time + latency + 20 ms slack) plus two resyncs: well under a second.
    assert!(link.transport_mut().elapsed().as_millis() < 200);
}

#[test]
fn a_relative_move_whose_reply_is_lost_is_not_sent_twice() {
    let transport = ScriptedTransport::new(|_| Vec::new());
    let mut link = Link::new(transport, 19_200, Timing::default());
    let relative = LoadTrajectory {
        flags: TrajectoryFlags::SERVO_ON | TrajectoryFlags::RELATIVE | TrajectoryFlags::START_NOW,
        position: Some(Counts::new(500)),
        velocity: Some(Velocity::from_raw(100_000)),
        acceleration: Some(Acceleration::from_raw(100)),
        pwm: None,
    };
    let err = link
        .exchange(
            &Request::new(Address::new(1), relative),
            StatusItems::empty(),
        )
        .unwrap_err();
    assert!(matches!(err, DriverError::NotRetried { .. }), "{err:?}");
    let commands = link
        .transport_mut()
        .written()
        .iter()
        .filter(|w| is_command(w))
        .count();
    assert_eq!(commands, 1);

    let assign = SetAddress {
        address: Address::new(1),
        group: GroupAddress::ALL,
        leader: false,
    };
    let err = link
        .exchange(
            &Request::new(Address::POWER_UP, assign),
            StatusItems::empty(),
        )
        .unwrap_err();
    assert!(matches!(err, DriverError::NotRetried { .. }), "{err:?}");
}

#[test]
fn probing_an_empty_address_is_silence_not_an_error() {
    let transport = ScriptedTransport::new(|_| Vec::new());
    let mut link = Link::new(transport, 19_200, Timing::default());
    let assign = SetAddress {
        address: Address::new(3),
        group: GroupAddress::ALL,
        leader: false,
    };
    let answer = link.probe(
        &Request::new(Address::POWER_UP, assign),
        StatusItems::empty(),
    );
    assert!(matches!(answer, Ok(None)), "{answer:?}");
}
