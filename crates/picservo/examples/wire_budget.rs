//! How fast NURSE can update both motors: the bytes of one coordinated set-point (a Load
//! Trajectory per axis and one group Start Motion, each answered with the run loop's status
//! items), the update rate those bytes and the datasheet's reply latency allow at each bus
//! speed, and the same measured on the emulated bus in virtual time.
//!
//! Run with `cargo run --release -p nurse-picservo --example wire_budget`.

use nurse_picservo::codec::{Address, LoadTrajectory, Request, StartMotion};
use nurse_picservo::driver::{
    Network, NetworkConfig, REPLY_LATENCY, Timing, coordinated_update_time, wire_time,
};
use nurse_picservo::emulator::{Bus, IdealPlant};

fn trajectory(counts: i32) -> LoadTrajectory {
    LoadTrajectory::trapezoidal(counts, 20_000.0, 284_000.0).unwrap()
}

fn main() {
    let items = NetworkConfig::NURSE.status_items;
    let load = Request::new(Address::new(1), trajectory(1000)).encoded_len();
    let start = Request::new(Address::new(0x80), StartMotion).encoded_len();
    let reply = items.reply_len();
    let out_bytes = 2 * load + start;
    let in_bytes = 3 * reply;
    println!(
        "one coordinated update: {out_bytes} bytes out (2 x {load} Load Trajectory + {start} Start Motion), {in_bytes} bytes back (3 x {reply}-byte replies)"
    );
    println!(
        "| baud | wire time | + 3 reply latencies (worst) | max update rate (computed) | measured on the emulator | measured rate |"
    );
    println!("|---|---|---|---|---|---|");
    for baud in [19_200u32, 115_200] {
        let wire = wire_time(out_bytes + in_bytes, baud);
        let worst = coordinated_update_time(2, reply, baud);
        assert_eq!(worst, wire + 3 * REPLY_LATENCY);
        let config = NetworkConfig {
            bits_per_second: baud,
            ..NetworkConfig::NURSE
        };
        let bus = Bus::new(IdealPlant::new(2), 2).expect("two boards");
        let mut network = Network::init(bus, &config, Timing::default()).expect("bus comes up");
        let updates = 200u32;
        let t0 = network.transport().now();
        for i in 0..updates {
            let c = i32::try_from(i).unwrap() * 10;
            network
                .move_together(&[trajectory(c), trajectory(-c)])
                .expect("update");
        }
        let per_update = (network.transport().now() - t0) / updates;
        println!(
            "| {baud} | {:.2} ms | {:.2} ms | {:.1} Hz | {:.2} ms | {:.1} Hz |",
            wire.as_secs_f64() * 1e3,
            worst.as_secs_f64() * 1e3,
            1.0 / worst.as_secs_f64(),
            per_update.as_secs_f64() * 1e3,
            1.0 / per_update.as_secs_f64()
        );
    }
}
