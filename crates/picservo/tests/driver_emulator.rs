//! The host driver against emulated boards: in virtual time on the emulator's bus, and
//! through a real pseudo-terminal with the emulator paced to the wall clock.

mod driver_support;

use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use driver_support::ready;
use nurse_picservo::codec::{
    AccelerationWord, Counts, LoadTrajectory, StatusFlags, StatusItems, TrajectoryFlags,
    VelocityWord,
};
use nurse_picservo::driver::{Clock, Network, NetworkConfig, SerialTransport, Timing, Transport};
use nurse_picservo::emulator::{Bus, IdealPlant, serve_pty};

fn move_to(counts: i32, start_now: bool) -> LoadTrajectory {
    let mut flags = TrajectoryFlags::SERVO_ON;
    if start_now {
        flags.insert(TrajectoryFlags::START_NOW);
    }
    LoadTrajectory {
        flags,
        position: Some(Counts::new(counts)),
        velocity: Some(VelocityWord::from_counts_per_s(20_000.0).unwrap().into()),
        acceleration: Some(
            AccelerationWord::from_counts_per_s2(100_000.0)
                .unwrap()
                .into(),
        ),
        pwm: None,
    }
}

/// The plant axis wired to the driver's axis `axis`. The address chain gives address 1 to the
/// board furthest from the host, which is the emulator's last board, and the driver's axis 0
/// is address 1.
fn plant_axis(axis: usize) -> usize {
    1 - axis
}

fn wait_done<T: Transport>(network: &mut Network<T>, axis: usize) {
    for _ in 0..400 {
        if network
            .axis(axis)
            .unwrap()
            .status()
            .unwrap()
            .status
            .contains(StatusFlags::MOVE_DONE)
        {
            return;
        }
        network.transport_mut().delay(Duration::from_millis(5));
    }
    panic!("axis {axis} never reported MOVE_DONE");
}

fn position<T: Transport>(network: &mut Network<T>, axis: usize) -> i32 {
    network
        .axis(axis)
        .unwrap()
        .status()
        .unwrap()
        .position
        .unwrap()
        .get()
}

#[test]
fn init_finds_two_sc_boards_and_raises_the_bus_speed() {
    let network = ready(Bus::new(IdealPlant::new(2), 2).unwrap(), 115_200);
    let boards = network.boards();
    assert_eq!(boards.len(), 2);
    assert!(boards.iter().all(|b| b.device.is_picservo_sc()));
    assert_eq!([boards[0].address.get(), boards[1].address.get()], [1, 2]);
    assert_eq!(network.bits_per_second(), 115_200);
    assert_eq!(network.transport().host_bits_per_second(), 115_200);
    assert!(
        network
            .transport()
            .boards()
            .iter()
            .all(|b| b.baud().bits_per_second() == 115_200)
    );
}

#[test]
fn a_missing_board_is_reported_with_the_count() {
    let config = NetworkConfig::NURSE;
    let err = Network::init(
        Bus::new(IdealPlant::new(2), 1).unwrap(),
        &config,
        Timing::default(),
    )
    .err()
    .expect("one board is not enough");
    assert!(err.to_string().contains("found 1"), "{err}");
}

#[test]
fn one_axis_moves_to_within_a_count_and_the_other_holds() {
    let mut network = ready(Bus::new(IdealPlant::new(2), 2).unwrap(), 115_200);
    network
        .axis(0)
        .unwrap()
        .load_trajectory(move_to(5000, true))
        .unwrap();
    wait_done(&mut network, 0);
    network.transport_mut().delay(Duration::from_millis(200));
    assert!((position(&mut network, 0) - 5000).abs() <= 1);
    assert!(position(&mut network, 1).abs() <= 1);
}

#[test]
fn a_coordinated_move_starts_both_axes_together() {
    let mut network = ready(Bus::new(IdealPlant::new(2), 2).unwrap(), 115_200);
    let before = network
        .move_together(&[move_to(3000, true), move_to(-2000, true)])
        .unwrap();
    // Loading did not start either axis (START_NOW is cleared): both still reported MOVE_DONE.
    assert!(
        before
            .iter()
            .all(|r| r.status.contains(StatusFlags::MOVE_DONE))
    );
    network.transport_mut().delay(Duration::from_millis(20));
    let speeds = [0, 1].map(|a| {
        network
            .transport()
            .plant()
            .speed_counts_per_s(plant_axis(a))
    });
    assert!(
        speeds[0] > 1000.0 && speeds[1] < -1000.0,
        "both moving: {speeds:?}"
    );
    wait_done(&mut network, 0);
    wait_done(&mut network, 1);
    network.transport_mut().delay(Duration::from_millis(200));
    assert!((position(&mut network, 0) - 3000).abs() <= 1);
    assert!((position(&mut network, 1) + 2000).abs() <= 1);
    let stats = network.link_stats();
    assert_eq!(stats.retries, 0, "{stats:?}");
}

#[test]
fn a_smooth_stop_brings_both_axes_to_rest_and_the_motors_off() {
    let mut network = ready(Bus::new(IdealPlant::new(2), 2).unwrap(), 115_200);
    network
        .move_together(&[move_to(100_000, true), move_to(100_000, true)])
        .unwrap();
    network.transport_mut().delay(Duration::from_millis(100));
    network.stop_smoothly(Duration::from_secs(2)).unwrap();
    for axis in 0..2 {
        let status = network.axis(axis).unwrap().status().unwrap();
        assert!(status.status.contains(StatusFlags::MOVE_DONE));
        let aux = network
            .axis(axis)
            .unwrap()
            .read_status(StatusItems::AUX_STATUS)
            .unwrap();
        assert!(
            !aux.aux
                .unwrap()
                .contains(nurse_picservo::codec::AuxStatus::SERVO_ON)
        );
        assert!(
            network
                .transport()
                .plant()
                .speed_counts_per_s(plant_axis(axis))
                .abs()
                < 1000.0
        );
    }
}

#[test]
fn close_leaves_the_boards_at_19200_baud() {
    let network = ready(Bus::new(IdealPlant::new(2), 2).unwrap(), 115_200);
    let bus = network.close().map_err(|(e, _)| e).unwrap();
    assert!(
        bus.boards()
            .iter()
            .all(|b| b.baud().bits_per_second() == 19_200)
    );
}

/// `TTYPort::pair()` is not thread-safe.
static PTY_PAIR: Mutex<()> = Mutex::new(());

#[test]
fn the_driver_runs_two_boards_through_a_pseudo_terminal() {
    let (master, mut slave) = {
        let _guard = PTY_PAIR.lock().unwrap();
        serialport::TTYPort::pair().expect("a pty pair")
    };
    let stop = Arc::new(AtomicBool::new(false));
    let server = {
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || {
            let mut bus = Bus::new(IdealPlant::new(2), 2).unwrap();
            serve_pty(&mut bus, &mut slave, &stop).map(|()| bus)
        })
    };
    let transport = SerialTransport::from_port(master);
    let mut network = ready(transport, 115_200);
    network
        .move_together(&[move_to(4000, true), move_to(-4000, true)])
        .unwrap();
    wait_done(&mut network, 0);
    wait_done(&mut network, 1);
    std::thread::sleep(Duration::from_millis(200));
    assert!((position(&mut network, 0) - 4000).abs() <= 1);
    assert!((position(&mut network, 1) + 4000).abs() <= 1);
    assert!(network.transport().now() > Duration::ZERO);
    let master = network.close().map_err(|(e, _)| e).unwrap();
    // Set Baud has no reply: give the server, a thread on a loaded machine, time to take the
    // last bytes before it is stopped.
    std::thread::sleep(Duration::from_millis(300));
    stop.store(true, Ordering::Release);
    let bus = server.join().unwrap().expect("the server stops cleanly");
    drop(master);
    assert!(
        bus.boards()
            .iter()
            .all(|b| b.baud().bits_per_second() == 19_200)
    );
}
