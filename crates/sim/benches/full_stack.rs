//! Simulated seconds per wall second of the whole simulated device as the run loop drives it:
//! the host driver's bytes through two emulated PIC-SERVO SC boards (firmware ticks at
//! 1953.125 Hz) into the physics at 1 kHz, with a coordinated set-point every 20 ms.
//!
//! `one_simulated_second` is 50 control cycles; its median time t gives a speed-up of 1 s / t.
//! Run with `cargo bench -p nurse-sim --bench full_stack`.

use std::time::Duration;

use nurse_kinematics::JointAngles;
use nurse_picservo::codec::{LoadTrajectory, SetGain};
use nurse_picservo::driver::{Network, NetworkConfig, Timing, Transport};
use nurse_sim::{PlantConfig, SimulatedBus, simulated_bus};

fn main() {
    divan::main();
}

fn ready() -> Network<SimulatedBus> {
    let bus = simulated_bus(
        PlantConfig::default(),
        JointAngles::from_degrees(135.0, 45.0),
    )
    .expect("device");
    let mut network = Network::init(bus, &NetworkConfig::NURSE, Timing::default()).expect("bus");
    for axis in 0..2 {
        let mut a = network.axis(axis).expect("axis");
        a.set_gains(SetGain::NURSE).expect("gains");
        a.reset_position().expect("reset");
        a.enable().expect("enable");
    }
    network
}

#[divan::bench(sample_count = 10)]
fn one_simulated_second(bencher: divan::Bencher<'_, '_>) {
    let cycle = Duration::from_millis(20);
    bencher
        .with_inputs(ready)
        .bench_local_values(|mut network| {
            let t0 = network.transport().now();
            for k in 1..=50i32 {
                // A slow sweep of both motors, 100 counts per cycle.
                let goal = |sign: i32| {
                    LoadTrajectory::trapezoidal(sign * 100 * k, 5_000.0, 284_000.0).unwrap()
                };
                network.move_together(&[goal(1), goal(-1)]).expect("update");
                let next = t0 + cycle * k.unsigned_abs();
                let now = network.transport().now();
                if next > now {
                    network.transport_mut().delay(next - now);
                }
            }
            network
        });
}
