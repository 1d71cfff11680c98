//! The driver over a damaged link to emulated boards: light noise is retried away, a link
//! that falls silent fails within a bounded time, and a command the boards received damaged
//! is never run.

mod driver_support;

use std::time::Duration;

use driver_support::ready;
use nurse_picservo::codec::{LoadTrajectory, StatusFlags};
use nurse_picservo::driver::{Clock, DriverError, FaultInjector, Faults, Transport};
use nurse_picservo::emulator::{Bus, IdealPlant};

fn to(counts: i32) -> LoadTrajectory {
    LoadTrajectory::trapezoidal(counts, 50_000.0, 500_000.0).unwrap()
}

fn damaged_bus(faults: Faults, seed: u64) -> FaultInjector<Bus<IdealPlant>> {
    FaultInjector::new(Bus::new(IdealPlant::new(2), 2).unwrap(), faults, seed)
}

#[test]
fn a_pulled_cable_fails_the_next_exchange_within_a_bounded_time() {
    let mut network = ready(damaged_bus(Faults::NONE, 7), 115_200);
    let now = network.transport().now();
    network.transport_mut().set_faults(Faults {
        silent_after: Some(now),
        ..Faults::NONE
    });
    let err = network.move_together(&[to(1000), to(1000)]).unwrap_err();
    assert!(
        matches!(err, DriverError::Timeout { attempts: 3, .. }),
        "{err}"
    );
    let waited = network.transport().now() - now;
    // Three attempts of (wire time + latency + 20 ms slack) and two resyncs: well under 0.2 s.
    assert!(waited < Duration::from_millis(200), "{waited:?}");
    // A stop on a dead bus reports failure rather than hanging.
    let before = network.transport().now();
    assert!(network.stop_smoothly(Duration::from_secs(2)).is_err());
    assert!(network.transport().now() - before < Duration::from_secs(1));
}

#[test]
fn a_board_that_never_got_its_move_stays_where_it_was() {
    // Every byte to the boards is corrupted: each command fails its checksum on the board,
    // which flags it and does not run it.
    let mut network = ready(damaged_bus(Faults::NONE, 11), 115_200);
    network.transport_mut().set_faults(Faults {
        corrupt: 1.0,
        ..Faults::NONE
    });
    assert!(network.move_together(&[to(5000), to(5000)]).is_err());
    network.transport_mut().set_faults(Faults::NONE);
    network.transport_mut().delay(Duration::from_millis(300));
    for axis in 0..2 {
        let status = network.axis(axis).unwrap().status().unwrap();
        assert!(
            status.position.unwrap().get().abs() <= 1,
            "axis {axis} moved: {status:?}"
        );
        assert!(status.status.contains(StatusFlags::MOVE_DONE));
    }
}

#[test]
fn light_noise_is_retried_and_every_update_lands() {
    // One byte in 10,000 dropped, one flipped and one doubled, both ways: about one update in
    // thirty needs a retry, and three attempts make a lost update a one-in-a-million event.
    let noise = Faults {
        drop: 1e-4,
        corrupt: 1e-4,
        duplicate: 1e-4,
        ..Faults::NONE
    };
    let mut network = ready(damaged_bus(Faults::NONE, 5), 115_200);
    network.clear_all().unwrap();
    network.transport_mut().set_faults(noise);
    for update in 0..1000 {
        let goal = update * 20;
        network
            .move_together(&[to(goal), to(goal)])
            .unwrap_or_else(|e| panic!("update {update}: {e}"));
        network.transport_mut().delay(Duration::from_millis(15));
    }
    let stats = network.link_stats();
    assert!(stats.retries > 0, "the noise did bite: {stats:?}");
    assert!(network.transport().damaged() > 0);
    for axis in 0..2 {
        let status = network.axis(axis).unwrap().status().unwrap();
        assert!(
            !status.status.contains(StatusFlags::POS_ERROR),
            "axis {axis}: {status:?}"
        );
    }
}
