//! End to end through a real pseudo-terminal: raw bytes written to the master get the same
//! replies as the same bytes in virtual time.

mod emulator_support;

use std::io::{Read as _, Write as _};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::{Duration, Instant};

use emulator_support::*;
use nurse_picservo::emulator::serve_pty;
use serialport::{SerialPort as _, TTYPort};

/// `TTYPort::pair()` is not thread-safe: tests that open pairs take this first.
static PTY_PAIR: Mutex<()> = Mutex::new(());

/// The exchanges of the test: bytes sent, and the reply length read back.
const SCRIPT: [(&[u8], usize); 5] = [
    (&[0xAA, 0x00, 0x21, 0x01, 0xFF, 0x21], 2),
    (&[0xAA, 0x01, 0x13, 0x20, 0x34], 4),
    (&[0xAA, 0x00, 0x21, 0x02, 0xFF, 0x22], 2),
    (&[0xAA, 0x02, 0x13, 0xFF, 0x14], 19),
    (&[0xAA, 0x02, 0x0E, 0x10], 2),
];

fn read_from(port: &mut TTYPort, len: usize, timeout: Duration) -> Vec<u8> {
    let deadline = Instant::now() + timeout;
    let mut reply = Vec::new();
    let mut buf = [0u8; 32];
    while reply.len() < len && Instant::now() < deadline {
        match port.read(&mut buf[..len - reply.len()]) {
            Ok(count) => reply.extend_from_slice(&buf[..count]),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            Err(e) => panic!("reading the pty: {e}"),
        }
    }
    reply
}

/// The two-board bus served behind a pseudo-terminal pair, on its master (as `sim serve`
/// serves it) or its slave (as the driver's tests have it); the other end is the host's.
struct Served {
    stop: Arc<AtomicBool>,
    server: thread::JoinHandle<Result<Duration, nurse_picservo::emulator::EmulatorError>>,
}

impl Served {
    /// A new pair and its server; returns the host's end.
    fn start(server_on_master: bool) -> (Self, TTYPort) {
        let (master, slave) = {
            let _guard = PTY_PAIR
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner());
            TTYPort::pair().expect("a pseudo-terminal pair")
        };
        let (mut served, host) = if server_on_master {
            (master, slave)
        } else {
            (slave, master)
        };
        let stop = Arc::new(AtomicBool::new(false));
        let server = {
            let stop = Arc::clone(&stop);
            thread::spawn(move || {
                let mut bus = two_board_bus();
                serve_pty(&mut bus, &mut served, &stop).map(|()| bus.now())
            })
        };
        (Self { stop, server }, host)
    }

    /// Stops the server; how much bus time it served.
    fn finish(self) -> Duration {
        self.stop.store(true, Ordering::Release);
        self.server
            .join()
            .expect("server thread")
            .expect("served cleanly")
    }
}

#[test]
fn raw_bytes_through_a_pty_get_the_virtual_time_replies() {
    let mut virtual_bus = two_board_bus();
    let expected: Vec<Vec<u8>> = SCRIPT
        .iter()
        .map(|(bytes, len)| exchange(&mut virtual_bus, bytes, *len))
        .collect();
    assert_eq!(expected[3].len(), 19);

    let (served, mut master) = Served::start(false);
    master.set_timeout(Duration::from_millis(20)).unwrap();
    let mut got = Vec::new();
    for (bytes, len) in SCRIPT {
        master.write_all(bytes).unwrap();
        master.flush().unwrap();
        got.push(read_from(&mut master, len, Duration::from_secs(2)));
    }
    // Nobody answers a No Op to address 3.
    master.write_all(&[0xAA, 0x03, 0x0E, 0x11]).unwrap();
    assert!(read_from(&mut master, 1, Duration::from_millis(200)).is_empty());

    // Set Baud 115200 for everyone; the host switches its port and is answered at the new
    // rate, which the server reads from the pseudo-terminal's setting.
    master.write_all(&[0xAA, 0xFF, 0x1A, 0x0A, 0x23]).unwrap();
    assert!(read_from(&mut master, 1, Duration::from_millis(100)).is_empty());
    master.write_all(&[0xAA, 0x02, 0x0E, 0x10]).unwrap();
    assert!(
        read_from(&mut master, 1, Duration::from_millis(200)).is_empty(),
        "a host still at the old rate talks past the boards"
    );
    master.set_baud_rate(115_200).unwrap();
    thread::sleep(Duration::from_millis(20));
    master.clear(serialport::ClearBuffer::Input).unwrap();
    master.write_all(&[0xAA, 0x02, 0x0E, 0x10]).unwrap();
    assert_eq!(read_from(&mut master, 2, Duration::from_secs(2)).len(), 2);

    let served_for = served.finish();
    assert_eq!(got, expected);
    assert!(
        served_for > Duration::from_millis(200),
        "bus time follows the wall clock"
    );
}

/// Set Baud to every board (group 0xFF, nobody answers), as packet bytes.
use nurse_picservo::driver::wire_time;

fn set_baud_packet(rate: nurse_picservo::codec::BaudRate) -> [u8; 5] {
    let (address, cmd, data) = (0xFFu8, 0x1Au8, rate.code());
    [
        0xAA,
        address,
        cmd,
        data,
        address.wrapping_add(cmd).wrapping_add(data),
    ]
}

/// The bus-speed switch as a host library does it: Set Baud, the wait the datasheet asks for,
/// the host's own port switched, and at once the next command, which must be answered at the
/// new rate, at every rate the SC supports (230400 included), five times round; served on
/// either end of the pair (`sim serve` serves the master, the driver's tests the slave).
#[test]
fn a_command_written_at_once_after_the_switch_is_understood_at_every_rate() {
    use nurse_picservo::codec::BaudRate;
    for server_on_master in [false, true] {
        let (served, mut host) = Served::start(server_on_master);
        host.set_timeout(Duration::from_millis(20)).unwrap();
        host.set_baud_rate(19_200).unwrap();
        thread::sleep(Duration::from_millis(20));
        // Address the boards (1 and 2) at the power-up rate.
        for (bytes, len) in &SCRIPT[..3] {
            host.write_all(bytes).unwrap();
            assert_eq!(
                read_from(&mut host, *len, Duration::from_secs(2)).len(),
                *len
            );
        }
        let no_op = [0xAA, 0x02, 0x0E, 0x10];
        let mut failures = Vec::new();
        let mut old_rate = 19_200;
        for round in 0..5 {
            for rate in [
                BaudRate::B57600,
                BaudRate::B115200,
                BaudRate::B230400,
                BaudRate::B9600,
                BaudRate::B19200,
            ] {
                host.write_all(&set_baud_packet(rate)).unwrap();
                host.flush().unwrap();
                // The packet's time on the wire at the old rate (a pseudo-terminal drains at
                // once), then the driver's wait after a command nobody answers
                // (`Timing::unanswered_gap`).
                thread::sleep(wire_time(5, old_rate) + Duration::from_millis(2));
                old_rate = rate.bits_per_second();
                host.set_baud_rate(rate.bits_per_second()).unwrap();
                host.write_all(&no_op).unwrap();
                let reply = read_from(&mut host, 2, Duration::from_millis(500));
                if reply.len() != 2 {
                    failures.push((round, rate.bits_per_second(), reply));
                    // Back in step for the next rate: resend until answered.
                    for _ in 0..10 {
                        host.write_all(&no_op).unwrap();
                        if read_from(&mut host, 2, Duration::from_millis(100)).len() == 2 {
                            break;
                        }
                    }
                }
            }
        }
        served.finish();
        assert!(
            failures.is_empty(),
            "server on the {}: first command after the switch lost (round, rate, reply): {failures:?}",
            if server_on_master { "master" } else { "slave" }
        );
    }
}

/// The server late on a loaded machine: the Set Baud (sent at the old rate, 19200), the
/// host's switch and the next command (at the new rate) all come in one read. Fed as sent at
/// either rate, timed at the slower, the Set Baud reaches the boards at the old rate and the
/// command at the new one. Fed at the old rate alone (as before), the command is lost; fed at
/// the new rate alone (re-reading the setting after the read and trusting it), the Set Baud is,
/// and the boards stay behind.
#[test]
fn a_set_baud_read_late_together_with_the_switch_still_moves_the_bus() {
    use nurse_picservo::codec::BaudRate;
    use nurse_picservo::driver::Transport as _;
    for rate in [
        BaudRate::B57600,
        BaudRate::B115200,
        BaudRate::B230400,
        BaudRate::B9600,
    ] {
        for feed in ["either", "old", "new"] {
            let mut bus = two_board_bus();
            for (bytes, len) in &SCRIPT[..3] {
                assert_eq!(exchange(&mut bus, bytes, *len).len(), *len);
            }
            let mut late = set_baud_packet(rate).to_vec();
            late.extend([0xAA, 0x02, 0x0E, 0x10]);
            match feed {
                "either" => {
                    bus.set_host_bits_per_second(rate.bits_per_second());
                    bus.send_at_either(&late, 19_200);
                }
                "old" => {
                    bus.send(&late);
                    bus.set_host_bits_per_second(rate.bits_per_second());
                }
                _ => {
                    bus.set_host_bits_per_second(rate.bits_per_second());
                    bus.send(&late);
                }
            }
            let answered = read_reply(&mut bus, 2).len() == 2;
            assert_eq!(answered, feed == "either", "{rate:?}, fed at {feed}");
            // The boards followed the Set Baud unless it was fed at the new rate alone: a
            // second No Op at the new rate is answered.
            bus.write_all(&[0xAA, 0x02, 0x0E, 0x10]).unwrap();
            let again = read_reply(&mut bus, 2).len() == 2;
            assert_eq!(again, feed != "new", "{rate:?}, fed at {feed}, again");
        }
    }
}

/// A host that does not know the bus's rate, as host libraries do when they start: a simple
/// Hard Reset to the universal address (0xFF) at every rate the SC supports, slowest first,
/// then the network initialisation at the power-up rate (20 null bytes, a wait, the input
/// flushed) and the boards addressed anew. Whatever rate the boards were left at, the one
/// reset sent at that rate resets them, the resets at the other rates are noise to them, and
/// both boards answer at 19200 afterwards.
#[test]
fn a_host_that_scans_every_rate_with_hard_reset_finds_the_boards_again() {
    use nurse_picservo::codec::BaudRate;
    let universal_reset = [0xAA, 0xFF, 0x0F, 0x0E];
    let no_op = [0xAA, 0x02, 0x0E, 0x10];
    for left_at in BaudRate::ALL {
        let (served, mut host) = Served::start(false);
        host.set_timeout(Duration::from_millis(20)).unwrap();
        host.set_baud_rate(19_200).unwrap();
        thread::sleep(Duration::from_millis(20));
        // An earlier host addressed the boards and left them at `left_at`.
        for (bytes, len) in &SCRIPT[..3] {
            host.write_all(bytes).unwrap();
            assert_eq!(
                read_from(&mut host, *len, Duration::from_secs(2)).len(),
                *len
            );
        }
        host.write_all(&set_baud_packet(left_at)).unwrap();
        host.flush().unwrap();
        thread::sleep(wire_time(5, 19_200) + Duration::from_millis(2));
        host.set_baud_rate(left_at.bits_per_second()).unwrap();
        host.write_all(&no_op).unwrap();
        assert_eq!(
            read_from(&mut host, 2, Duration::from_millis(500)).len(),
            2,
            "the boards answer at {}",
            left_at.bits_per_second()
        );

        // A new host: reset at every rate, slowest first; nobody answers a reset.
        for rate in BaudRate::ALL {
            host.set_baud_rate(rate.bits_per_second()).unwrap();
            host.write_all(&universal_reset).unwrap();
            host.flush().unwrap();
            thread::sleep(wire_time(4, rate.bits_per_second()) + Duration::from_millis(2));
        }
        host.set_baud_rate(19_200).unwrap();
        host.write_all(&[0u8; 20]).unwrap();
        host.flush().unwrap();
        thread::sleep(wire_time(20, 19_200) + Duration::from_millis(2));
        let stray = read_from(&mut host, 32, Duration::from_millis(50));
        assert!(
            stray.is_empty(),
            "no board answered a reset or the nulls: {stray:02X?}"
        );
        // Both boards are at address 0 again: address them as at power-up.
        for (bytes, len) in &SCRIPT[..3] {
            host.write_all(bytes).unwrap();
            let reply = read_from(&mut host, *len, Duration::from_secs(2));
            assert_eq!(
                reply.len(),
                *len,
                "left at {}: {bytes:02X?} answered {reply:02X?}",
                left_at.bits_per_second()
            );
        }
        host.write_all(&no_op).unwrap();
        assert_eq!(read_from(&mut host, 2, Duration::from_millis(500)).len(), 2);
        served.finish();
    }
}
