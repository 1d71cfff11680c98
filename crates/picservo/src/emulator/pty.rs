//! Real-time mode: a [`Bus`] at the far end of a pseudo-terminal, paced by the wall clock, so
//! that any serial client (the driver over its serial transport, Kerr's tools, a terminal) can
//! talk to emulated boards.

use std::collections::VecDeque;
use std::io::{ErrorKind, Read as _, Write as _};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serialport::{SerialPort as _, TTYPort};

use super::bus::Bus;
use super::error::EmulatorError;
use super::mechanism::Mechanism;
use crate::driver::LineNoise;

/// How long one wait for host bytes may block: the pacing granularity of real-time mode.
pub const POLL_INTERVAL: Duration = Duration::from_millis(1);

/// Serves `bus` on `port` (normally the slave side of `TTYPort::pair()`, the host opening the
/// other end) until `stop` is set.
///
/// Bus time follows the wall clock from the call on: bytes read from the port are fed to the
/// bus at the wall time they were read, the bus is advanced to the wall time, and reply bytes
/// that have arrived are written back. The loop blocks at most [`POLL_INTERVAL`] waiting for
/// input, so it neither spins nor lags by more than about a millisecond.
///
/// A pseudo-terminal has no line rate, but it does carry the host's termios setting, so the
/// bus's host rate follows the port's *changes*: whatever the port says when serving starts
/// (a fresh pair reports 38400) means "the rate the bus has", and any later setting is the
/// host switching its port. So after a Set Baud, a host that does not switch its port talks
/// past the boards, as on a real bus.
///
/// # Errors
/// Reading or writing the port failed.
pub fn serve_pty<M: Mechanism>(
    bus: &mut Bus<M>,
    port: &mut TTYPort,
    stop: &AtomicBool,
) -> Result<(), EmulatorError> {
    serve_pty_with(bus, port, stop, None, |_| Ok(()))
}

/// [`serve_pty`], calling `each` with the bus once per turn of the loop (at least every
/// [`POLL_INTERVAL`] or so, between a read and the bus's advance to the wall clock): for what
/// happens to the device from outside the bus (a power cut, a hand on the arm, a file that
/// reports its pose). An error from `each` ends the serving.
///
/// With `latency`, every reply reaches the host that much later ([`LineNoise::read_delay`]:
/// its `delay`, plus a fresh draw of up to its `jitter`), in order, as behind a USB adapter
/// that holds the bytes it received for a while before it hands them on.
///
/// # Errors
/// Reading or writing the port failed, or `each` did.
pub fn serve_pty_with<M: Mechanism>(
    bus: &mut Bus<M>,
    port: &mut TTYPort,
    stop: &AtomicBool,
    mut latency: Option<LineNoise>,
    mut each: impl FnMut(&mut Bus<M>) -> Result<(), EmulatorError>,
) -> Result<(), EmulatorError> {
    port.set_timeout(POLL_INTERVAL)
        .map_err(|e| EmulatorError::Io(e.into()))?;
    let wall_start = Instant::now();
    let bus_start = bus.now();
    let mut input = [0u8; 256];
    let mut output = [0u8; 256];
    let mut port_rate = port.baud_rate().ok();
    // Reply bytes held back by `latency`, each with the wall time it may go.
    let mut held: VecDeque<(Instant, Vec<u8>)> = VecDeque::new();
    while !stop.load(Ordering::Acquire) {
        follow_host_rate(bus, port, &mut port_rate);
        match port.read(&mut input) {
            Ok(count) => {
                bus.advance_to(bus_start + wall_start.elapsed());
                // The host may have switched its port while this read waited: its bytes are
                // then the last at the old rate or the first at the new one.
                let before = bus.host_bits_per_second();
                follow_host_rate(bus, port, &mut port_rate);
                if bus.host_bits_per_second() == before {
                    bus.send(&input[..count]);
                } else {
                    bus.send_at_either(&input[..count], before);
                }
            }
            Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::WouldBlock) => {}
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e.into()),
        }
        each(bus)?;
        bus.advance_to(bus_start + wall_start.elapsed());
        loop {
            let count = bus.take_received(&mut output);
            if count == 0 {
                break;
            }
            match &mut latency {
                None => port.write_all(&output[..count])?,
                Some(noise) => {
                    // Never before the bytes held already: a link keeps its order.
                    let now = Instant::now();
                    let due = held
                        .back()
                        .map_or(now, |(at, _)| *at)
                        .max(now + noise.read_delay());
                    held.push_back((due, output[..count].to_vec()));
                }
            }
        }
        while let Some((due, _)) = held.front() {
            if *due > Instant::now() {
                break;
            }
            if let Some((_, bytes)) = held.pop_front() {
                port.write_all(&bytes)?;
            }
        }
        port.flush()?;
    }
    Ok(())
}

/// Sets the bus's host rate to the port's if the port's setting changed since `last_rate`.
fn follow_host_rate<M: Mechanism>(bus: &mut Bus<M>, port: &TTYPort, last_rate: &mut Option<u32>) {
    let Ok(bits_per_second) = port.baud_rate() else {
        return;
    };
    if *last_rate != Some(bits_per_second) {
        *last_rate = Some(bits_per_second);
        if bits_per_second != 0 {
            bus.set_host_bits_per_second(bits_per_second);
        }
    }
}
