//! The emulated handgrip: a simulated exercise (`nurse_sim::varone`, the hand following the
//! prescription against the brakes, read by the simulated IMU) framed and sent in real time on
//! a pseudo-terminal, as the wireless module delivers it, with faults injected by sequence
//! number: bad frames (one byte changed), gaps (frames never sent), reordering (two frames
//! swapped) and a pulled link (the port closes, or the stream goes silent).

use std::io::{Read as _, Write as _};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nurse_controller::varone::ImuSample;

use super::frame::{ImuFrame, START, WIRE_LEN};

/// What goes wrong with the emulated stream, by sequence number.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Injections {
    /// Frames sent with one byte changed.
    pub bad: Vec<u16>,
    /// `(first, count)`: frames never sent.
    pub gaps: Vec<(u16, u16)>,
    /// Frames sent after the one that follows them (each swapped with the next).
    pub reorder: Vec<u16>,
    /// The link is pulled instead of sending this frame.
    pub pull_at: Option<u16>,
    /// How: the port closes (`true`), or the stream goes silent with the port open.
    pub pull_closes: bool,
}

/// How an emulated stream ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Served {
    /// Every sample was sent.
    AllSent,
    /// The link was pulled, closing the port.
    Closed,
    /// The link was pulled, the stream silent until the stop.
    Silent,
    /// A stop signal, before the host asked for the stream or during it.
    Stopped,
}

/// The order in which frames leave: `0..count` with each reordered frame swapped with the
/// next, and the gaps left out.
#[must_use]
pub fn send_order(count: usize, injections: &Injections) -> Vec<usize> {
    let mut order: Vec<usize> = (0..count).collect();
    for &k in &injections.reorder {
        let k = usize::from(k);
        if k + 1 < count {
            order.swap(k, k + 1);
        }
    }
    order.retain(|&k| {
        !injections.gaps.iter().any(|&(first, n)| {
            let first = usize::from(first);
            (first..first + usize::from(n)).contains(&k)
        })
    });
    order
}

/// The wire bytes of `frame`, with one byte changed if it is to arrive bad: a byte in the
/// middle, changed to another non-zero value, so that the frame stays one piece on the wire.
#[must_use]
pub fn wire_bytes(frame: &ImuFrame, bad: bool) -> [u8; WIRE_LEN] {
    let mut wire = frame.encode();
    if bad {
        let at = WIRE_LEN / 2;
        wire[at] ^= if wire[at] == 1 { 2 } else { 1 };
    }
    wire
}

/// Waits for the host's start byte on `port`, then sends `samples` (taken every `period`) in
/// real time with `injections`, until they are all sent, the link is pulled, or `stop` is set.
///
/// # Errors
/// The port fails while the host is waited for.
pub fn serve(
    port: &mut serialport::TTYPort,
    samples: &[ImuSample],
    period: Duration,
    injections: &Injections,
    stop: &AtomicBool,
) -> std::io::Result<Served> {
    // The host asks for the stream with one zero byte; anything before it is ignored.
    let mut byte = [0u8; 1];
    loop {
        if stop.load(Ordering::Relaxed) {
            return Ok(Served::Stopped);
        }
        match port.read(&mut byte) {
            Ok(1) if byte[0] == START => break,
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            // No one has the other end open yet.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                std::thread::sleep(Duration::from_millis(20));
            }
            Err(e) => return Err(e),
        }
    }
    let start = Instant::now();
    let order = send_order(samples.len(), injections);
    for (slot, &k) in order.iter().enumerate() {
        #[allow(clippy::cast_possible_truncation)] // Sequence numbers wrap on the wire.
        let seq = k as u16;
        if injections.pull_at == Some(seq) {
            if injections.pull_closes {
                // The frames already sent reach the host before the port goes.
                linger(port);
                return Ok(Served::Closed);
            }
            while !stop.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(20));
            }
            return Ok(Served::Silent);
        }
        let due = start + period * u32::try_from(slot).unwrap_or(u32::MAX);
        // The stop is looked at before every frame, also when the stream is behind its
        // schedule (a host that does not read makes each write wait for the port's
        // timeout): before, only the wait for a frame's due time looked, and a stream behind
        // schedule sent on for its whole length after a SIGTERM.
        loop {
            if stop.load(Ordering::Relaxed) {
                return Ok(Served::Stopped);
            }
            let now = Instant::now();
            if now >= due {
                break;
            }
            std::thread::sleep((due - now).min(Duration::from_millis(20)));
        }
        let t_us = u32::try_from(
            (period * u32::try_from(k).unwrap_or(u32::MAX)).as_micros() % (1u128 << 32),
        )
        .unwrap_or(0);
        let frame = ImuFrame::of_sample(seq, t_us, &samples[k]);
        let wire = wire_bytes(&frame, injections.bad.contains(&seq));
        // A host that is not reading loses the bytes, as on the radio link.
        let _ = port.write_all(&wire);
    }
    linger(port);
    Ok(Served::AllSent)
}

/// Lets the host read what was sent before the port closes: a closed master hangs up the
/// host's end at once, with bytes it has not read yet.
fn linger(port: &mut serialport::TTYPort) {
    let _ = port.flush();
    std::thread::sleep(LINGER);
}

/// How long the port stays open after the last frame: several of the host's reads.
const LINGER: Duration = Duration::from_millis(200);

#[cfg(test)]
mod tests {
    use super::super::frame::{FrameReader, Piece};
    use super::*;

    #[test]
    fn the_send_order_swaps_and_leaves_out() {
        let injections = Injections {
            reorder: vec![2],
            gaps: vec![(5, 2)],
            ..Injections::default()
        };
        assert_eq!(send_order(9, &injections), vec![0, 1, 3, 2, 4, 7, 8]);
    }

    #[test]
    fn a_bad_frame_is_one_bad_piece() {
        let mut reader = FrameReader::new();
        reader.push(0);
        for seq in 0..2000u16 {
            let frame = ImuFrame {
                seq,
                t_us: u32::from(seq) * 997,
                orientation_wxyz: [1.0, 0.0, 0.0, 0.0],
                rate_rad_s: [f32::from(seq) * 1e-3, 0.0, -1.0],
            };
            let pieces: Vec<Piece> = wire_bytes(&frame, true)
                .iter()
                .filter_map(|&b| reader.push(b))
                .collect();
            assert!(
                matches!(pieces.as_slice(), [Piece::Bad(_)]),
                "{seq}: {pieces:?}"
            );
        }
    }
}
