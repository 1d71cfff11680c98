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

/// The handgrip's stream on its port.
pub struct HandgripStream {
    port: Box<dyn serialport::SerialPort>,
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
        let port = super::port::open(path, baud)?;
        Ok(Self {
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
        })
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
