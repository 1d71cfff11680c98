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
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use anyhow::Context as _;
use mcap::records::{MessageHeader, Metadata};
use serde::Serialize;

pub use schemas::Topic;

/// Messages between chunk closes: about a second of a 100 Hz run with all topics.
pub const FLUSH_EVERY: u32 = 1000;

/// An open run log.
pub struct RunLog {
    writer: mcap::Writer<BufWriter<File>>,
    channel_ids: BTreeMap<Topic, u16>,
    /// Wall-clock time of run time zero, ns since the Unix epoch: Foxglove shows log times as
    /// dates, and the run loop's clock (virtual on the simulator) counts from zero.
    epoch_ns: u64,
    sequence: u32,
    since_flush: u32,
    path: PathBuf,
}

impl RunLog {
    /// Creates `path` and writes the schemas, the channels and the `configuration` metadata.
    ///
    /// # Errors
    /// The file cannot be created or written.
    pub fn create(path: &Path, configuration: &BTreeMap<String, String>) -> anyhow::Result<Self> {
        Self::create_with_topics(path, configuration, &Topic::ALL)
    }

    /// [`RunLog::create`] with only `topics` as channels (a VARONE log has its own).
    ///
    /// # Errors
    /// The file cannot be created or written.
    pub fn create_with_topics(
        path: &Path,
        configuration: &BTreeMap<String, String>,
        topics: &[Topic],
    ) -> anyhow::Result<Self> {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("cannot create the log folder {}", parent.display()))?;
        }
        let file =
            File::create(path).with_context(|| format!("cannot create log {}", path.display()))?;
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("");
        let mut writer = options
            .create(BufWriter::new(file))
            .with_context(|| format!("cannot start log {}", path.display()))?;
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
        Ok(Self {
            writer,
            channel_ids,
            epoch_ns,
            sequence: 0,
            since_flush: 0,
            path: path.to_owned(),
        })
    }

    /// Where the log is being written.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes `message` on `topic` at run time `t`.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn write<M: Serialize>(
        &mut self,
        topic: Topic,
        t: Duration,
        message: &M,
    ) -> anyhow::Result<()> {
        let data = serde_json::to_vec(message)?;
        let log_time = self.epoch_ns + t.as_nanos() as u64;
        self.sequence = self.sequence.wrapping_add(1);
        self.writer.write_to_known_channel(
            &MessageHeader {
                channel_id: self.channel_ids[&topic],
                sequence: self.sequence,
                log_time,
                publish_time: log_time,
            },
            &data,
        )?;
        self.since_flush += 1;
        if self.since_flush >= FLUSH_EVERY {
            self.flush()?;
        }
        Ok(())
    }

    /// Closes the current chunk and flushes it to disk, so that everything written so far
    /// survives a crash.
    ///
    /// # Errors
    /// The file cannot be written.
    pub fn flush(&mut self) -> anyhow::Result<()> {
        self.writer.flush()?;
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
    /// The file cannot be written.
    pub fn finish(mut self) -> anyhow::Result<PathBuf> {
        self.writer
            .finish()
            .with_context(|| format!("cannot finish log {}", self.path.display()))?;
        Ok(self.path)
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

    fn temp_log(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("nurse-runlog-{}-{name}.mcap", std::process::id()))
    }

    #[test]
    fn a_finished_log_has_every_channel_schema_and_message() {
        let path = temp_log("finished");
        let config = BTreeMap::from([("geometry.h_mm".to_owned(), "180".to_owned())]);
        let mut log = RunLog::create(&path, &config).unwrap();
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
        let mut log = RunLog::create(&path, &BTreeMap::new()).unwrap();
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

        let bytes = std::fs::read(&path).unwrap();
        let recovered = mcap::MessageStream::new(&bytes)
            .unwrap()
            .take_while(Result::is_ok)
            .count();
        assert_eq!(recovered, 25);
        std::fs::remove_file(path).unwrap();
    }
}
