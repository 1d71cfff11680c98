//! Codec throughput: the two hot paths of the run loop.
//!
//! Each control cycle the driver encodes one Load Trajectory per axis and decodes one status
//! reply per axis, so these two figures bound the codec's share of the cycle budget.
//!
//! Run with `cargo bench -p nurse-picservo --bench codec`.
//!
//! Latest figures (median, shared 2-core x86_64 development machine, release profile):
//! `encode_load_trajectory` 29 ns, `decode_full_status_reply` 31 ns. At 115,200 baud the
//! 17 + 19 bytes of one such exchange take about 3.1 ms on the wire, so the codec is
//! five orders of magnitude below the bus.

use divan::black_box;
use nurse_picservo::codec::{
    Acceleration, Address, Command, Counts, LoadTrajectory, Request, StatusItems, StatusReply,
    TrajectoryFlags, Velocity, frame::MAX_PACKET_LEN, status::MAX_REPLY_LEN,
};

fn main() {
    divan::main();
}

/// A full trapezoidal Load Trajectory (17 bytes on the wire).
#[divan::bench]
fn encode_load_trajectory(bencher: divan::Bencher) {
    let request = Request {
        address: Address::new(1),
        command: Command::from(LoadTrajectory {
            flags: TrajectoryFlags::SERVO_ON | TrajectoryFlags::START_NOW,
            position: Some(Counts::new(-1024)),
            velocity: Some(Velocity::from_raw(100_000)),
            acceleration: Some(Acceleration::from_raw(100)),
            pwm: None,
        }),
    };
    let mut buf = [0u8; MAX_PACKET_LEN];
    bencher.bench_local(|| black_box(&request).encode(black_box(&mut buf)));
}

/// A reply with every status item (19 bytes on the wire).
#[divan::bench]
fn decode_full_status_reply(bencher: divan::Bencher) {
    let bytes: [u8; MAX_REPLY_LEN] = [
        0xFF, 0xFE, 0xFF, 0xFF, 0xFF, 0x35, 0xFF, 0xFF, 0x14, 0x04, 0x03, 0x02, 0x01, 0x00, 0x0B,
        0x2C, 0x01, 0x80, 0x03,
    ];
    bencher.bench_local(|| StatusReply::decode(black_box(&bytes), black_box(StatusItems::all())));
}
