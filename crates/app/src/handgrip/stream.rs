//! The handgrip's stream, one read of its port at a time: the bytes cut into frames, each
//! frame's sequence number tracked, its sample decoded, and the stream's health counted (bad
//! frames, a port joined mid-frame, gaps, reordered and duplicated frames, the longest
//! silence), until the stream ends: a silent sensor, a closed port or a restarted handgrip.

use std::collections::BTreeMap;
use std::io::Read as _;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use nurse_controller::varone::ImuSample;
use nurse_handgrip::frame::{FrameReader, Piece, START};
use nurse_handgrip::sequence::{Arrival, SequenceCounts, SequenceTracker};
use serde::Serialize;

use crate::failure::Refusal;

/// How long a sensor may send nothing before it is silent, s, unless the reader says
/// otherwise (`varone live --silence`): a hundred samples at 100 Hz.
pub const DEFAULT_SILENCE_S: f64 = 1.0;

/// Why a stream ended.
#[derive(Debug, Clone, PartialEq)]
pub enum End {
    /// The reader had what it asked for.
    Duration,
    /// A stop signal.
    Stopped,
    /// No frame for `since_s`, after sequence `last_seq` (none: never a frame).
    Silent {
        /// How long nothing came, s.
        since_s: f64,
        /// The newest frame's sequence number, if any came.
        last_seq: Option<u16>,
    },
    /// The port closed or failed, and why.
    Closed(String),
    /// The sequence started again: the handgrip restarted.
    Restart {
        /// The newest sequence number before.
        from: u16,
        /// The one that came.
        to: u16,
    },
}

impl End {
    /// The word of the result and the log.
    #[must_use]
    pub const fn word(&self) -> &'static str {
        match self {
            End::Duration => "duration",
            End::Stopped => "stopped",
            End::Silent { .. } => "silent",
            End::Closed(_) => "closed",
            End::Restart { .. } => "restart",
        }
    }

    /// The fault of an end that cut the stream short, with what to check; `None` for a
    /// planned end. `silence_s` is the silence that ends a stream.
    #[must_use]
    pub fn fault(&self, silence_s: f64) -> Option<String> {
        match self {
            End::Duration | End::Stopped => None,
            End::Silent {
                since_s,
                last_seq: None,
            } => Some(format!(
                "the sensor is silent: no frame in {since_s:.2} s since the port was opened (the limit is {silence_s} s); check that the handgrip is on and paired"
            )),
            End::Silent {
                since_s,
                last_seq: Some(seq),
            } => Some(format!(
                "the sensor fell silent: no frame for {since_s:.2} s after sequence {seq} (the limit is {silence_s} s); check the handgrip's battery and radio link"
            )),
            End::Closed(why) => Some(format!(
                "the handgrip's port closed ({why}); check the wireless module"
            )),
            End::Restart { from, to } => Some(format!(
                "the handgrip restarted: sequence {to} after {from}; start a new session"
            )),
        }
    }
}

/// The stream's health, as reported.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Health {
    /// Frames, gaps, missing frames, reordered and duplicated frames.
    #[serde(flatten)]
    pub counts: SequenceCounts,
    /// Pieces between delimiters that were not a frame.
    pub bad_frames: u64,
    /// A piece before the first delimiter that was not a frame (the port opened mid-frame).
    pub joined_mid_frame: u64,
    /// Longest time between two frames, s (wall clock).
    pub longest_silence_s: f64,
    /// The silence that ends the stream, s.
    pub silence_limit_s: f64,
}

impl Health {
    /// The health of a stream that sent nothing, with a silence limit of `silence_limit_s`.
    #[must_use]
    pub fn none(silence_limit_s: f64) -> Self {
        Self {
            counts: SequenceCounts::default(),
            bad_frames: 0,
            joined_mid_frame: 0,
            longest_silence_s: 0.0,
            silence_limit_s,
        }
    }

    /// The `stream_health` metadata record of a log: how the stream `ended` (and the
    /// `reason`, for an end that cut it short) and the counts.
    #[must_use]
    pub fn log_metadata(&self, end: &End, reason: Option<&str>) -> BTreeMap<String, String> {
        let c = self.counts;
        let mut metadata = BTreeMap::from([
            ("ended".to_owned(), end.word().to_owned()),
            ("frames".to_owned(), c.frames.to_string()),
            ("bad_frames".to_owned(), self.bad_frames.to_string()),
            ("gaps".to_owned(), c.gaps.to_string()),
            ("missing_frames".to_owned(), c.missing_frames.to_string()),
            ("out_of_order".to_owned(), c.out_of_order.to_string()),
            ("duplicates".to_owned(), c.duplicates.to_string()),
        ]);
        if let Some(reason) = reason {
            metadata.insert("reason".to_owned(), reason.to_owned());
        }
        metadata
    }

    /// One line of counts, for progress and results.
    #[must_use]
    pub fn line(&self) -> String {
        let c = self.counts;
        format!(
            "{} frames, {} bad, {} gaps ({} frames missing), {} out of order, {} duplicates; longest silence {:.3} s",
            c.frames,
            self.bad_frames,
            c.gaps,
            c.missing_frames,
            c.out_of_order,
            c.duplicates,
            self.longest_silence_s
        )
    }
}

/// What the stream is read from: the serial port, or a test's scripted bytes. A read that
/// finds nothing returns [`std::io::ErrorKind::TimedOut`] within a short wait (the serial
/// port's [`super::port::READ_TIMEOUT`]), so that the silence is looked at.
pub trait HandgripPort: std::io::Read + std::io::Write + Send {}

impl<T: std::io::Read + std::io::Write + Send + ?Sized> HandgripPort for T {}

/// The handgrip's stream on its port.
pub struct HandgripStream {
    port: Box<dyn HandgripPort>,
    path: String,
    silence: Duration,
    reader: FrameReader,
    tracker: SequenceTracker,
    bad_frames: u64,
    joined: u64,
    last_frame: Instant,
    longest_silence: Duration,
    buf: [u8; 512],
}

impl HandgripStream {
    /// The handgrip's port at `path`, opened ([`super::port::open`]); nothing is asked of it
    /// yet. A sensor that sends nothing for `silence_s` after [`HandgripStream::start`] is
    /// silent.
    ///
    /// # Errors
    /// As [`super::port::open`].
    pub fn open(path: &str, baud: u32, silence_s: f64) -> Result<Self, Refusal> {
        Ok(Self::on(
            Box::new(super::port::open(path, baud)?),
            path,
            silence_s,
        ))
    }

    /// The stream on `port`, called `path` in messages.
    #[must_use]
    pub fn on(port: Box<dyn HandgripPort>, path: &str, silence_s: f64) -> Self {
        Self {
            port,
            path: path.to_owned(),
            silence: Duration::from_secs_f64(silence_s),
            reader: FrameReader::new(),
            tracker: SequenceTracker::new(),
            bad_frames: 0,
            joined: 0,
            last_frame: Instant::now(),
            longest_silence: Duration::ZERO,
            buf: [0; 512],
        }
    }

    /// Asks the handgrip for its stream; the silence counts from now.
    ///
    /// # Errors
    /// The port cannot be written.
    pub fn start(&mut self) -> anyhow::Result<()> {
        self.port
            .write_all(&[START])
            .with_context(|| format!("cannot ask {} for the stream", self.path))?;
        self.last_frame = Instant::now();
        Ok(())
    }

    /// One read of the port (at most [`super::port::READ_TIMEOUT`]): the samples of the
    /// frames that came, each stamped with the sensor's time from its first frame, appended to
    /// `out` in the order they arrived.
    ///
    /// # Errors
    /// The [`End`] of the stream: the port closed or failed, the handgrip restarted (the
    /// samples before the restart are in `out`), or no frame came for the silence.
    pub fn read(&mut self, out: &mut Vec<ImuSample>) -> Result<(), End> {
        let n = match self.port.read(&mut self.buf) {
            Ok(0) => return Err(End::Closed("end of file".into())),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => 0,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => 0,
            Err(e) => return Err(End::Closed(e.to_string())),
        };
        let now = Instant::now();
        for i in 0..n {
            match self.reader.push(self.buf[i]) {
                None => {}
                Some(Piece::Bad(_)) => self.bad_frames += 1,
                Some(Piece::Joined) => self.joined += 1,
                Some(Piece::Frame(frame)) => {
                    let (arrival, t_s) = self.tracker.accept(&frame);
                    if let Arrival::Restart { from, to } = arrival {
                        return Err(End::Restart { from, to });
                    }
                    let Some(t_s) = t_s else { continue };
                    self.longest_silence = self.longest_silence.max(now - self.last_frame);
                    self.last_frame = now;
                    match frame.sample(t_s) {
                        Some(sample) => out.push(sample),
                        None => self.bad_frames += 1,
                    }
                }
            }
        }
        let quiet = now - self.last_frame;
        if quiet >= self.silence {
            return Err(End::Silent {
                since_s: quiet.as_secs_f64(),
                last_seq: self.tracker.newest(),
            });
        }
        Ok(())
    }

    /// The stream's health so far.
    #[must_use]
    pub fn health(&self) -> Health {
        Health {
            counts: self.tracker.counts(),
            bad_frames: self.bad_frames,
            joined_mid_frame: self.joined,
            longest_silence_s: self.longest_silence.as_secs_f64(),
            silence_limit_s: self.silence.as_secs_f64(),
        }
    }

    /// The silence that ends the stream, s.
    #[must_use]
    pub fn silence_s(&self) -> f64 {
        self.silence.as_secs_f64()
    }

    /// The port's path, as given.
    #[must_use]
    pub fn path(&self) -> &str {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nurse_handgrip::emulator::wire_bytes;
    use nurse_handgrip::frame::ImuFrame;
    use nurse_kinematics::varone::{Vec3, quaternion};
    use std::collections::VecDeque;

    /// A port that hands out `reads` one at a time (a read times out after a short wait once
    /// they are used up, or ends the file if `then_eof`), and takes what the host writes.
    struct Scripted {
        reads: VecDeque<Vec<u8>>,
        then_eof: bool,
    }

    impl std::io::Read for Scripted {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            match self.reads.pop_front() {
                Some(bytes) => {
                    buf[..bytes.len()].copy_from_slice(&bytes);
                    Ok(bytes.len())
                }
                None if self.then_eof => Ok(0),
                None => {
                    std::thread::sleep(Duration::from_millis(5));
                    Err(std::io::ErrorKind::TimedOut.into())
                }
            }
        }
    }

    impl std::io::Write for Scripted {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// Frame `seq` at 100 Hz on the wire, bad if asked.
    fn wire(seq: u16, bad: bool) -> Vec<u8> {
        let sample = ImuSample {
            t_s: 0.0,
            orientation: quaternion::from_wxyz(1.0, 0.0, 0.0, 0.0).unwrap(),
            rate_rad_s: Vec3::new(0.1, 0.0, 0.0),
        };
        wire_bytes(
            &ImuFrame::of_sample(seq, u32::from(seq) * 10_000, &sample),
            bad,
        )
        .to_vec()
    }

    fn stream(reads: Vec<Vec<u8>>, then_eof: bool) -> HandgripStream {
        let port = Scripted {
            reads: reads.into(),
            then_eof,
        };
        HandgripStream::on(Box::new(port), "scripted", 0.05)
    }

    /// Reads until the stream ends, returning every sample and the end.
    fn read_to_end(s: &mut HandgripStream) -> (Vec<ImuSample>, End) {
        let mut out = Vec::new();
        loop {
            if let Err(end) = s.read(&mut out) {
                return (out, end);
            }
        }
    }

    #[test]
    fn bad_frames_and_gaps_are_counted_and_the_samples_stamped_from_the_first_frame() {
        // Frames 0..10, frame 3 bad, 6 and 7 never sent; two frames in one read.
        let mut reads: Vec<Vec<u8>> = (0..10u16)
            .filter(|seq| !matches!(seq, 6 | 7))
            .map(|seq| wire(seq, seq == 3))
            .collect();
        let last = reads.pop().unwrap();
        reads.last_mut().unwrap().extend(last);
        let mut s = stream(reads, false);
        s.start().unwrap();
        let (samples, end) = read_to_end(&mut s);
        let h = s.health();
        assert_eq!(h.bad_frames, 1);
        assert_eq!(h.counts.gaps, 2);
        assert_eq!(h.counts.missing_frames, 3);
        assert_eq!(samples.len(), 7);
        assert!((samples[6].t_s - 0.09).abs() < 1e-9, "{}", samples[6].t_s);
        // Then nothing: silent after the newest frame, within a read or two of the limit.
        match end {
            End::Silent { since_s, last_seq } => {
                assert_eq!(last_seq, Some(9));
                assert!((0.05..0.2).contains(&since_s), "{since_s}");
            }
            other => panic!("{other:?}"),
        }
        assert!(end.fault(0.05).unwrap().contains("after sequence 9"));
    }

    #[test]
    fn a_closed_port_and_a_restart_end_the_stream() {
        let mut s = stream(vec![wire(0, false), wire(1, false)], true);
        s.start().unwrap();
        let (samples, end) = read_to_end(&mut s);
        assert_eq!(samples.len(), 2);
        assert_eq!(end.word(), "closed");
        // A number far behind the newest: the handgrip started again.
        let mut reads: Vec<Vec<u8>> = (0..40u16).map(|seq| wire(seq, false)).collect();
        reads.push(wire(0, false));
        let mut s = stream(reads, false);
        s.start().unwrap();
        let (samples, end) = read_to_end(&mut s);
        assert_eq!(samples.len(), 40);
        assert_eq!(end, End::Restart { from: 39, to: 0 });
    }

    #[test]
    fn a_sensor_that_never_speaks_is_silent() {
        let mut s = stream(Vec::new(), false);
        s.start().unwrap();
        let (samples, end) = read_to_end(&mut s);
        assert!(samples.is_empty());
        assert!(matches!(end, End::Silent { last_seq: None, .. }), "{end:?}");
        assert!(
            end.fault(0.05)
                .unwrap()
                .contains("since the port was opened")
        );
        assert_eq!(s.health().silence_limit_s, 0.05);
    }
}
