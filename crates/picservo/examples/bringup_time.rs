//! How long bringing up NURSE's bus takes, in the emulated bus's virtual time (what the wire
//! and the reply timeouts cost, not the host's computing): the Hard Reset bring-up
//! (`Network::init`, homing only) against the one that keeps the counters (`Network::find`),
//! the latter for each state a previous process can leave the boards in.
//!
//! Run with `cargo run -p nurse-picservo --example bringup_time` (virtual time: the build
//! profile changes nothing).

use std::time::Duration;

use nurse_picservo::codec::LoadTrajectory;
use nurse_picservo::driver::{Network, NetworkConfig, Timing};
use nurse_picservo::emulator::{Bus, IdealPlant};

fn bus() -> Bus<IdealPlant> {
    Bus::new(IdealPlant::new(2), 2).expect("two boards")
}

/// Brings up `bus` with `init`, moves both axes and leaves them holding (servo on).
fn used(bus: Bus<IdealPlant>) -> Network<Bus<IdealPlant>> {
    let mut network = Network::init(bus, &NetworkConfig::NURSE, Timing::default()).expect("up");
    for axis in 0..2 {
        network.axis(axis).unwrap().enable().unwrap();
    }
    let load = LoadTrajectory::trapezoidal(5_000, 50_000.0, 500_000.0).unwrap();
    network.move_together(&[load, load]).unwrap();
    network
}

/// Virtual time `bring_up` takes on `bus`.
fn timed(
    mut bus: Bus<IdealPlant>,
    bring_up: impl FnOnce(Bus<IdealPlant>) -> Network<Bus<IdealPlant>>,
) -> Duration {
    bus.advance(Duration::from_millis(500));
    let start = bus.now();
    let network = bring_up(bus);
    network.transport().now() - start
}

fn find(bus: Bus<IdealPlant>) -> Network<Bus<IdealPlant>> {
    Network::find(bus, &NetworkConfig::NURSE, Timing::default())
        .expect("found")
        .0
}

fn main() {
    let config = NetworkConfig::NURSE;
    let init = |bus: Bus<IdealPlant>| Network::init(bus, &config, Timing::default()).expect("up");
    let closed = || {
        used(bus())
            .close()
            .map_err(|(e, _)| e)
            .expect("closed at 19200")
    };
    let killed = || used(bus()).into_transport();
    let browned_out = || {
        let mut bus = used(bus()).into_transport();
        bus.power_cycle_boards();
        bus
    };
    println!("| bring-up | boards as left by | virtual time |");
    println!("|---|---|---|");
    let rows: [(&str, &str, Duration); 5] = [
        ("`init` (Hard Reset)", "power-up", timed(bus(), init)),
        ("`find`", "power-up (fresh)", timed(bus(), find)),
        (
            "`find`",
            "a host that closed the bus (19200)",
            timed(closed(), find),
        ),
        (
            "`find`",
            "a host killed mid-move (115200, grouped, servos on; stopped smoothly)",
            timed(killed(), find),
        ),
        (
            "`find`",
            "a power cut after a host left them at 115200 (fresh)",
            timed(browned_out(), find),
        ),
    ];
    for (how, state, time) in rows {
        println!("| {how} | {state} | {:.0} ms |", time.as_secs_f64() * 1e3);
    }
}
