//! `nurse-ctl ui` under systemd's service protocol (`nurse.service`, `docs/install.md`), with
//! `NOTIFY_SOCKET` pointed at a datagram socket this test reads as systemd would: `READY=1`
//! once it listens, `WATCHDOG=1` at least four times per `WATCHDOG_USEC`, none while the
//! server's loop does not turn (the process stopped with SIGSTOP: systemd would end it at the
//! interval), the pings back once it turns again, and `STOPPING=1` on SIGTERM.

mod common;
mod ui_common;

use std::os::unix::net::UnixDatagram;
use std::time::{Duration, Instant};

use ui_common::UiServer;

/// The watchdog interval the test asks for (systemd's `WatchdogSec`).
const INTERVAL: Duration = Duration::from_secs(1);

/// The messages that arrive on `socket` within `window`, each with when it came.
fn messages(socket: &UnixDatagram, window: Duration) -> Vec<(Instant, String)> {
    let end = Instant::now() + window;
    let mut got = Vec::new();
    let mut buf = [0u8; 512];
    while let Some(left) = end.checked_duration_since(Instant::now()) {
        socket
            .set_read_timeout(Some(left.max(Duration::from_millis(1))))
            .unwrap();
        match socket.recv(&mut buf) {
            Ok(n) => got.push((
                Instant::now(),
                String::from_utf8_lossy(&buf[..n]).into_owned(),
            )),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(e) => panic!("the notify socket: {e}"),
        }
    }
    got
}

fn pings(got: &[(Instant, String)]) -> Vec<Instant> {
    got.iter()
        .filter(|(_, m)| m.lines().any(|l| l == "WATCHDOG=1"))
        .map(|(at, _)| *at)
        .collect()
}

#[test]
fn a_server_whose_loop_stops_turning_stops_the_watchdog_pings() {
    let dir = std::env::temp_dir().join(format!("nurse-watchdog-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("notify");
    let socket = UnixDatagram::bind(&path).unwrap();
    let usec = INTERVAL.as_micros().to_string();
    let server = UiServer::start_with(
        "watchdog",
        "127.0.0.1:0",
        &[
            ("NOTIFY_SOCKET", path.to_str().unwrap()),
            ("WATCHDOG_USEC", &usec),
        ],
    );
    // The addresses are printed before READY=1: it comes at once.
    let first = messages(&socket, INTERVAL);
    assert!(
        first.iter().any(|(_, m)| m.lines().any(|l| l == "READY=1")),
        "READY=1 once listening: {first:?}"
    );
    let running = pings(&messages(&socket, 2 * INTERVAL));
    assert!(
        running.len() >= 6,
        "about 4 pings per interval: {running:?}"
    );
    let widest = running.windows(2).map(|w| w[1] - w[0]).max().unwrap();
    assert!(
        widest < INTERVAL / 2,
        "pings at most half an interval apart: {widest:?}"
    );

    // The loop no longer turns: no ping for longer than the interval, so systemd ends it.
    common::signal(server.pid(), "STOP");
    // A ping already sent before the stop may still be read: skip the first 50 ms.
    let _ = messages(&socket, Duration::from_millis(50));
    let stopped = pings(&messages(&socket, INTERVAL + INTERVAL / 2));
    common::signal(server.pid(), "CONT");
    assert!(
        stopped.is_empty(),
        "no ping from a stopped loop: {stopped:?}"
    );
    let again = pings(&messages(&socket, INTERVAL));
    assert!(!again.is_empty(), "the pings come back once the loop turns");

    common::signal(server.pid(), "TERM");
    let last = messages(&socket, Duration::from_secs(3));
    assert!(
        last.iter()
            .any(|(_, m)| m.lines().any(|l| l == "STOPPING=1")),
        "STOPPING=1 on SIGTERM: {last:?}"
    );
    drop(server);
    std::fs::remove_dir_all(&dir).unwrap();
}
