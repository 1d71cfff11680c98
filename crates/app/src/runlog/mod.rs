//! The log of one run: an MCAP file of JSON messages with JSON schemas, readable by Foxglove
//! and by the `mcap` Python package without custom code.
//!
//! Each topic has one message type ([`messages`]); the linkage is also published as
//! `foxglove.FrameTransforms` (z = 0, rotations about z) so Foxglove's 3D panel draws it. The
//! configuration goes in a metadata record. Chunks are closed every [`FLUSH_EVERY`] messages,
//! so a process killed mid-run leaves a file readable up to its last closed chunk; the summary
//! is written by [`RunLog::finish`].

pub mod messages;
mod schemas;

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek as _};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use mcap::records::{MessageHeader, Metadata};
use serde::Serialize;

use crate::failure::Refusal;

pub use schemas::Topic;

/// Messages between chunk closes: about a second of a 100 Hz run with all topics.
pub const FLUSH_EVERY: u32 = 1000;

/// Where a run's log goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogPlace {
    /// The file the user named (`--log`): it must not exist yet.
    Given(PathBuf),
    /// A new file in `folder` (the data folder's `logs/`), named after the time, the run and
    /// the process, so that two runs never share a name.
    InFolder {
        /// The folder.
        folder: PathBuf,
        /// The run's name, for the file name.
        run_name: String,
    },
}

/// An open run log.
///
/// A log is always a new file: [`RunLog::create`] refuses a path that exists, whatever it is
/// (a database, a device, another log). A write that fails (a full disk, a file-size limit)
/// leaves the log failed: later writes fail at once with the same reason, and the file is cut
/// back to its last complete chunk, so that what was logged before stays readable.
pub struct RunLog {
    writer: Option<mcap::Writer<BufWriter<File>>>,
    /// The same open file as the writer's, for its length.
    file: File,
    /// The file's length after the last chunk that reached it whole.
    complete_len: u64,
    /// Why the log stopped taking messages.
    failed: Option<String>,
    channel_ids: BTreeMap<Topic, u16>,
    /// Wall-clock time of run time zero, ns since the Unix epoch: Foxglove shows log times as
    /// dates, and the run loop's clock (virtual on the simulator) counts from zero.
    epoch_ns: u64,
    sequence: u32,
    since_flush: u32,
    path: PathBuf,
}

/// A file name part made of the characters every file system takes.
fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

impl LogPlace {
    /// Creates the log file.
    fn create(&self) -> Result<(File, PathBuf), Refusal> {
        match self {
            Self::Given(path) => Ok((crate::output::create_new_file(path, "--log")?, path.clone())),
            Self::InFolder { folder, run_name } => {
                let refuse = |what: String, e: std::io::Error| {
                    Refusal::new(format!(
                        "the log folder {}: {what}: {e}; choose another data folder with --data-dir",
                        folder.display()
                    ))
                };
                // Private (0700) whatever the umask, as the whole data folder is.
                nurse_store::folder::create_private_folder(folder)
                    .map_err(|e| refuse("cannot create it".into(), e))?;
                let stamp = SystemTime::now()
                    .duration_since(UNIX_EPOCH)
                    .map_or(0, |d| d.as_millis());
                let stem = format!("{stamp}-{}-{}", file_safe(run_name), std::process::id());
                for attempt in 0u32.. {
                    let name = if attempt == 0 {
                        format!("{stem}.mcap")
                    } else {
                        format!("{stem}-{attempt}.mcap")
                    };
                    let path = folder.join(name);
                    match nurse_store::folder::create_private(&path) {
                        Ok(file) => return Ok((file, path)),
                        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                        Err(e) => {
                            return Err(refuse(format!("cannot create {}", path.display()), e));
                        }
                    }
                }
                unreachable!("some attempt finds a free name")
            }
        }
    }
}

impl RunLog {
    /// Creates the log at `place` with every topic of a NURSE run, and writes the schemas, the
    /// channels and the `configuration` metadata through to the disk.
    ///
    /// # Errors
    /// A [`Refusal`]: the file exists, or cannot be created or written (nothing is left behind).
    pub fn create(
        place: &LogPlace,
        configuration: &BTreeMap<String, String>,
    ) -> Result<Self, Refusal> {
        Self::create_with_topics(place, configuration, &Topic::ALL)
    }

    /// [`RunLog::create`] with only `topics` as channels (a VARONE log has its own).
    ///
    /// # Errors
    /// As [`RunLog::create`].
    pub fn create_with_topics(
        place: &LogPlace,
        configuration: &BTreeMap<String, String>,
        topics: &[Topic],
    ) -> Result<Self, Refusal> {
        let (file, path) = place.create()?;
        let started = Self::start(file, &path, configuration, topics);
        started.map_err(|e| {
            let _ = std::fs::remove_file(&path);
            Refusal::new(format!(
                "cannot write the log {}: {e:#}; free some space or choose another place for it",
                path.display()
            ))
        })
    }

    fn start(
        file: File,
        path: &Path,
        configuration: &BTreeMap<String, String>,
        topics: &[Topic],
    ) -> anyhow::Result<Self> {
        let length_of = file.try_clone()?;
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("");
        let mut writer = options.create(BufWriter::new(file))?;
        let mut channel_ids = BTreeMap::new();
        for &topic in topics {
            let schema = serde_json::to_vec(&topic.schema()).expect("schemas serialise");
            let schema_id = writer.add_schema(topic.schema_name(), "jsonschema", &schema)?;
            let channel_id =
                writer.add_channel(schema_id, topic.name(), "json", &BTreeMap::new())?;
            channel_ids.insert(topic, channel_id);
        }
        writer.write_metadata(&Metadata {
            name: "configuration".into(),
            metadata: configuration.clone(),
        })?;
        let epoch_ns = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        let mut log = Self {
            writer: Some(writer),
            file: length_of,
            complete_len: 0,
            failed: None,
            channel_ids,
            epoch_ns,
            sequence: 0,
            since_flush: 0,
            path: path.to_owned(),
        };
        log.flush()?;
        Ok(log)
    }

    /// Whether the log has a channel for `topic` (it was created with it).
    #[must_use]
    pub fn has(&self, topic: Topic) -> bool {
        self.channel_ids.contains_key(&topic)
    }

    /// Where the log is being written.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Closes the log and removes its file: for a run that ended before it logged anything,
    /// whose log is no record.
    pub fn discard(self) {
        let path = self.path.clone();
        drop(self);
        let _ = std::fs::remove_file(path);
    }

    /// Why the log stopped taking messages, if it did.
    #[must_use]
    pub fn failure(&self) -> Option<&str> {
        self.failed.as_deref()
    }

    /// Marks the log failed for `e`, drops what did not reach the disk whole and cuts the file
    /// back to its last complete chunk. Returns the error for the caller.
    fn fail(&mut self, e: impl std::error::Error) -> anyhow::Error {
        // The OS's reason ("No space left on device") is at the end of the chain.
        let mut reason = format!("cannot write the log {}: {e}", self.path.display());
        let mut source = e.source();
        while let Some(cause) = source {
            reason.push_str(&format!(": {cause}"));
            source = cause.source();
        }
        if self.failed.is_none() {
            self.failed = Some(reason.clone());
            // The writer's own drop tries to finish the file; whatever that leaves is cut.
            drop(self.writer.take());
            let _ = self.file.set_len(self.complete_len);
            let _ = self.file.sync_all();
        }
        anyhow::anyhow!(self.failed.clone().unwrap_or(reason))
    }

    fn writer(&mut self) -> anyhow::Result<&mut mcap::Writer<BufWriter<File>>> {
        match (&self.failed, self.writer.as_mut()) {
            (None, Some(w)) => Ok(w),
            (Some(reason), _) => Err(anyhow::anyhow!(reason.clone())),
            (None, None) => Err(anyhow::anyhow!("the log {} is closed", self.path.display())),
        }
    }

    /// Writes `message` on `topic` at run time `t`.
    ///
    /// # Errors
    /// The file cannot be written (or could not be before); the log is then failed.
    pub fn write<M: Serialize>(
        &mut self,
        topic: Topic,
        t: Duration,
        message: &M,
    ) -> anyhow::Result<()> {
        let data = serde_json::to_vec(message)?;
        let log_time = self.epoch_ns + t.as_nanos() as u64;
        self.sequence = self.sequence.wrapping_add(1);
        let header = MessageHeader {
            channel_id: self.channel_ids[&topic],
            sequence: self.sequence,
            log_time,
            publish_time: log_time,
        };
        let written = self.writer()?.write_to_known_channel(&header, &data);
        if let Err(e) = written {
            return Err(self.fail(e));
        }
        self.since_flush += 1;
        if self.since_flush >= FLUSH_EVERY {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes a metadata record `name` (such as the session and the pseudonymous patient id,
    /// known only once the run's session row exists) and flushes it to disk.
    ///
    /// # Errors
    /// The file cannot be written (or could not be before); the log is then failed.
    pub fn write_metadata(
        &mut self,
        name: &str,
        metadata: BTreeMap<String, String>,
    ) -> anyhow::Result<()> {
        let written = self.writer()?.write_metadata(&Metadata {
            name: name.to_owned(),
            metadata,
        });
        if let Err(e) = written {
            return Err(self.fail(e));
        }
        self.flush()
    }

    /// Closes the current chunk and flushes it to disk, so that everything written so far
    /// survives a crash.
    ///
    /// # Errors
    /// The file cannot be written; the log is then failed.
    pub fn flush(&mut self) -> anyhow::Result<()> {
        if let Err(e) = self.writer()?.flush() {
            return Err(self.fail(e));
        }
        match self.file.stream_position() {
            Ok(len) => self.complete_len = len,
            Err(e) => return Err(self.fail(e)),
        }
        self.since_flush = 0;
        Ok(())
    }

    /// The time stamp Foxglove expects in a message, for run time `t`.
    #[must_use]
    pub fn stamp(&self, t: Duration) -> messages::Stamp {
        messages::Stamp::from_nanos(self.epoch_ns + t.as_nanos() as u64)
    }

    /// Writes the summary and closes the file.
    ///
    /// # Errors
    /// The file cannot be written, or a write failed before: the file then holds every chunk
    /// that reached the disk whole, without a summary (readers take it up to its last chunk).
    pub fn finish(mut self) -> anyhow::Result<PathBuf> {
        let finished = self.writer()?.finish();
        if let Err(e) = finished {
            return Err(self.fail(e));
        }
        // The summary and the footer are still in the buffer: a drop would lose a failed write.
        let mut buffered = self
            .writer
            .take()
            .expect("a writer until finished or failed")
            .into_inner();
        if let Err(e) = std::io::Write::flush(&mut buffered) {
            return Err(self.fail(e));
        }
        drop(buffered);
        if let Err(e) = self.file.sync_all() {
            return Err(self.fail(e));
        }
        Ok(self.path.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::messages::{FrameTransforms, Joints};
    use super::*;

    fn joints(t_s: f64) -> Joints {
        Joints {
            t_s,
            theta1_deg: 120.0,
            theta2_deg: 60.0,
            theta1_counts: 94_667,
            theta2_counts: 47_333,
        }
    }

    /// How many messages a reader gets from `path`, up to the first record that does not parse.
    fn readable_messages(path: &Path) -> usize {
        let bytes = std::fs::read(path).unwrap();
        mcap::MessageStream::new(&bytes)
            .unwrap()
            .take_while(Result::is_ok)
            .count()
    }

    fn temp_log(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("nurse-runlog-{}-{name}.mcap", std::process::id()))
    }

    #[test]
    fn a_finished_log_has_every_channel_schema_and_message() {
        let path = temp_log("finished");
        let config = BTreeMap::from([("geometry.h_mm".to_owned(), "180".to_owned())]);
        let mut log = RunLog::create(&LogPlace::Given(path.clone()), &config).unwrap();
        for i in 0..10 {
            log.write(
                Topic::JointCommand,
                Duration::from_millis(10 * i),
                &joints(0.01 * i as f64),
            )
            .unwrap();
        }
        let pose = nurse_kinematics::Geometry::prototype()
            .forward(nurse_kinematics::JointAngles::from_degrees(135.0, 45.0))
            .unwrap();
        let stamp = log.stamp(Duration::ZERO);
        log.write(
            Topic::Linkage,
            Duration::ZERO,
            &FrameTransforms::of_pose(&pose, stamp),
        )
        .unwrap();
        log.finish().unwrap();

        let bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
        assert_eq!(summary.channels.len(), Topic::ALL.len());
        let messages: Vec<_> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(messages.len(), 11);
        let first: serde_json::Value = serde_json::from_slice(&messages[0].data).unwrap();
        assert_eq!(first["theta1_deg"], 120.0);
        let tf = messages.iter().find(|m| m.channel.topic == "/tf").unwrap();
        assert_eq!(
            tf.channel.schema.as_ref().unwrap().name,
            "foxglove.FrameTransforms"
        );
        let tf: serde_json::Value = serde_json::from_slice(&tf.data).unwrap();
        assert_eq!(tf["transforms"].as_array().unwrap().len(), 9);
        std::fs::remove_file(path).unwrap();
    }

    #[test]
    fn a_log_cut_off_after_a_flush_keeps_what_was_flushed() {
        let path = temp_log("cut");
        let mut log = RunLog::create(&LogPlace::Given(path.clone()), &BTreeMap::new()).unwrap();
        for i in 0..25 {
            log.write(Topic::JointMeasured, Duration::from_millis(i), &joints(0.0))
                .unwrap();
        }
        log.flush().unwrap();
        log.write(
            Topic::JointMeasured,
            Duration::from_millis(99),
            &joints(0.0),
        )
        .unwrap();
        // As if the process were killed: no finish, no drop.
        std::mem::forget(log);

        assert_eq!(readable_messages(&path), 25);
        std::fs::remove_file(path).unwrap();
    }

    #[test]
    fn a_log_never_writes_over_a_file() {
        let path = temp_log("exists");
        std::fs::write(&path, b"a patient database").unwrap();
        let err = RunLog::create(&LogPlace::Given(path.clone()), &BTreeMap::new())
            .err()
            .expect("refused");
        assert!(err.message.contains("exists already"), "{}", err.message);
        assert_eq!(std::fs::read(&path).unwrap(), b"a patient database");
        std::fs::remove_file(path).unwrap();
    }

    #[test]
    fn logs_of_one_run_name_in_one_folder_get_names_of_their_own() {
        let folder = temp_log("folder");
        let place = LogPlace::InFolder {
            folder: folder.clone(),
            run_name: "circle/1".into(),
        };
        let paths: Vec<_> = (0..5)
            .map(|_| {
                RunLog::create(&place, &BTreeMap::new())
                    .unwrap()
                    .finish()
                    .unwrap()
            })
            .collect();
        let unique: std::collections::BTreeSet<_> = paths.iter().collect();
        assert_eq!(unique.len(), 5, "{paths:?}");
        for path in &paths {
            let name = path.file_name().unwrap().to_str().unwrap();
            assert!(name.contains("-circle_1-"), "{name}");
            let mode = std::os::unix::fs::PermissionsExt::mode(
                &std::fs::metadata(path).unwrap().permissions(),
            );
            assert_eq!(mode & 0o777, 0o600, "{name}");
        }
        std::fs::remove_dir_all(folder).unwrap();
    }

    #[test]
    fn a_failed_log_is_cut_back_to_its_complete_chunks_and_takes_no_more() {
        let path = temp_log("failed");
        let mut log = RunLog::create(&LogPlace::Given(path.clone()), &BTreeMap::new()).unwrap();
        for i in 0..25 {
            log.write(Topic::JointMeasured, Duration::from_millis(i), &joints(0.0))
                .unwrap();
        }
        log.flush().unwrap();
        for i in 0..500 {
            log.write(Topic::JointMeasured, Duration::from_millis(i), &joints(0.0))
                .unwrap();
        }
        // As a full disk would: the next write fails.
        let err = log.fail(std::io::Error::from_raw_os_error(28));
        assert!(err.to_string().contains("No space left"), "{err}");
        assert!(
            log.write(Topic::JointMeasured, Duration::ZERO, &joints(0.0))
                .is_err()
        );
        assert!(log.failure().is_some());
        assert!(log.finish().is_err());
        assert_eq!(readable_messages(&path), 25);
        std::fs::remove_file(path).unwrap();
    }
}
