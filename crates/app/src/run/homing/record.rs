//! The data folder's homing records: what the host needs to trust the boards' counters again
//! in a later process, one file per serial port under [`HOMING_FOLDER`].
//!
//! Keyed by the port because the data folder may serve more than one robot (one at a time:
//! the run lock), and each robot's boards keep their own counters: a record must never vouch
//! for another robot's. Name a robot's port by a stable name (`/dev/serial/by-id/...`) so that
//! its record follows it when the adapters are plugged in another order.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use nurse_store::folder;

/// The folder of homing records in the data folder.
pub const HOMING_FOLDER: &str = "homing";

/// The version of the record's format; a record of another one is not trusted (format 1 had
/// no [`HomingRecord::home_positions`], so its device must be homed again).
pub const RECORD_FORMAT: u32 = 2;

/// How a device was last homed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HomedBy {
    /// Zeroed at the home alignment mark, each zero refined to its encoder's index pulse.
    IndexPulse,
    /// `home --commission`: zeroed at the mark itself, the index angles measured from it.
    Commissioning,
}

/// A board as the record knows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordedBoard {
    /// Its bus address.
    pub address: u8,
    /// Module type.
    pub device_type: u8,
    /// Firmware version.
    pub version: u8,
}

/// What the host last knew of one device's counters.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct HomingRecord {
    /// [`RECORD_FORMAT`].
    pub format: u32,
    /// The serial port, its canonical path (see [`RecordPlace::new`]).
    pub port: String,
    /// When it was homed, seconds since the Unix epoch.
    pub homed_at_unix_s: u64,
    /// How.
    pub homed_by: HomedBy,
    /// The boards found when it was homed.
    pub boards: Vec<RecordedBoard>,
    /// The encoder counts of M1 and M2 when the record was last written.
    pub last_counts: [i32; 2],
    /// When the record was last written, seconds since the Unix epoch.
    pub recorded_at_unix_s: u64,
    /// The process that had the device when the record was last written, while it had it
    /// (a run or a homing under way); `None` once it closed the bus with the motors at rest.
    pub under_way_pid: Option<u32>,
    /// Whether that process is homing (its counters are then not yet known).
    pub homing_under_way: bool,
    /// Each board's Home Position register as `home` left it: the index count its capture
    /// latched, in the counter's frame of that moment. The register is cleared at power-up and
    /// written only by a Set Homing capture, which nothing but `home` arms, so boards that
    /// still hold these two values have not restarted since (`docs/device.md`, "Home").
    pub home_positions: [i32; 2],
}

/// The encoder index of each motor, measured once per device by `home --commission`: where it
/// lies, in counts from the home alignment mark (counts at the joint, M1 and M2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Commissioning {
    /// [`RECORD_FORMAT`].
    pub format: u32,
    /// Each motor's index pulse, counts from the mark.
    pub index_counts: [i32; 2],
    /// When it was measured, seconds since the Unix epoch.
    pub commissioned_at_unix_s: u64,
}

/// Now, seconds since the Unix epoch.
#[must_use]
pub fn unix_now_s() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// The file name of `port`'s records: every character outside `[A-Za-z0-9._-]` becomes `_`
/// (the port itself is kept inside the record and checked on reading).
fn file_stem(port: &str) -> String {
    port.trim_start_matches('/')
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Where one port's records live.
#[derive(Debug, Clone)]
pub struct RecordPlace {
    folder: PathBuf,
    port: String,
}

/// A record that is there but cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// It cannot be looked at.
    #[error("cannot read the homing record {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// It is not a record of this format and port.
    #[error("the homing record {} is damaged or not this port's ({reason})", path.display())]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// It cannot be written.
    #[error("cannot write the homing record {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
}

impl RecordPlace {
    /// `port`'s records in the data folder `data_dir`, keyed by the port's canonical path
    /// (`std::fs::canonicalize`: links such as `/dev/serial/by-id/...` resolved), so that every
    /// spelling of one port names one robot's record; a port that cannot be resolved is kept as
    /// given.
    #[must_use]
    pub fn new(data_dir: &Path, port: &str) -> Self {
        let port = std::fs::canonicalize(port)
            .ok()
            .and_then(|p| p.to_str().map(str::to_owned))
            .unwrap_or_else(|| port.to_owned());
        Self {
            folder: data_dir.join(HOMING_FOLDER),
            port,
        }
    }

    /// The port.
    #[must_use]
    pub fn port(&self) -> &str {
        &self.port
    }

    /// The homing record's file.
    #[must_use]
    pub fn record_path(&self) -> PathBuf {
        self.folder.join(format!("{}.json", file_stem(&self.port)))
    }

    /// The commissioning file.
    #[must_use]
    pub fn commissioning_path(&self) -> PathBuf {
        self.folder
            .join(format!("{}.commissioning.json", file_stem(&self.port)))
    }

    /// The homing record, if there is one.
    ///
    /// # Errors
    /// One that cannot be read or is damaged (a device is then treated as not homed).
    pub fn load(&self) -> Result<Option<HomingRecord>, RecordError> {
        let path = self.record_path();
        let Some(record) = read_json::<HomingRecord>(&path)? else {
            return Ok(None);
        };
        if record.format != RECORD_FORMAT || record.port != self.port {
            return Err(RecordError::Damaged {
                path,
                reason: format!("format {} for port {}", record.format, record.port),
            });
        }
        Ok(Some(record))
    }

    /// Writes `record`, durably (see [`folder::replace_file_durably`]).
    ///
    /// # Errors
    /// It cannot be written.
    pub fn save(&self, record: &HomingRecord) -> Result<(), RecordError> {
        write_json(&self.folder, &self.record_path(), record)
    }

    /// Removes the homing record: the device is not homed from now on.
    ///
    /// # Errors
    /// It is there and cannot be removed.
    pub fn forget(&self) -> Result<(), RecordError> {
        let path = self.record_path();
        match std::fs::remove_file(&path) {
            Ok(()) => std::fs::File::open(&self.folder)
                .and_then(|f| f.sync_all())
                .map_err(|source| RecordError::Write { path, source }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(source) => Err(RecordError::Write { path, source }),
        }
    }

    /// The commissioning, if there is one.
    ///
    /// # Errors
    /// One that cannot be read or is damaged.
    pub fn load_commissioning(&self) -> Result<Option<Commissioning>, RecordError> {
        let path = self.commissioning_path();
        let found = read_json::<Commissioning>(&path)?;
        match found {
            Some(c) if c.format != RECORD_FORMAT => Err(RecordError::Damaged {
                path,
                reason: format!("format {}", c.format),
            }),
            other => Ok(other),
        }
    }

    /// Writes the commissioning, durably.
    ///
    /// # Errors
    /// It cannot be written.
    pub fn save_commissioning(&self, commissioning: &Commissioning) -> Result<(), RecordError> {
        write_json(&self.folder, &self.commissioning_path(), commissioning)
    }
}

/// The largest record file read (a record is a few hundred bytes).
const MAX_RECORD_BYTES: u64 = 64 * 1024;

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Option<T>, RecordError> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => {
            return Err(RecordError::Read {
                path: path.to_owned(),
                source,
            });
        }
        Ok(_) => {}
    }
    let damaged = |reason: String| RecordError::Damaged {
        path: path.to_owned(),
        reason,
    };
    let bytes = crate::input::read_user_file(path, "the homing record", MAX_RECORD_BYTES)
        .map_err(|r| damaged(r.message))?;
    serde_json::from_slice(&bytes)
        .map(Some)
        .map_err(|e| damaged(e.to_string()))
}

fn write_json<T: Serialize>(folder: &Path, path: &Path, value: &T) -> Result<(), RecordError> {
    let bytes = serde_json::to_vec_pretty(value).expect("a record serialises");
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .expect("record files have plain names");
    folder::replace_file_durably(folder, name, &bytes).map_err(|source| RecordError::Write {
        path: path.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use std::os::unix::fs::PermissionsExt as _;

    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("nurse-homing-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    fn record(port: &str) -> HomingRecord {
        HomingRecord {
            format: RECORD_FORMAT,
            port: port.into(),
            homed_at_unix_s: 1_700_000_000,
            homed_by: HomedBy::IndexPulse,
            boards: vec![RecordedBoard {
                address: 1,
                device_type: 0,
                version: 10,
            }],
            last_counts: [12, -34],
            recorded_at_unix_s: 1_700_000_100,
            under_way_pid: None,
            homing_under_way: false,
            home_positions: [1234, -987],
        }
    }

    #[test]
    fn every_spelling_of_a_port_names_one_record() {
        let dir = scratch("spelling");
        let _ = std::fs::create_dir_all(&dir);
        let device = dir.join("ttyUSB7");
        std::fs::write(&device, b"").unwrap();
        let link = dir.join("usb-FTDI_by-id");
        std::os::unix::fs::symlink(&device, &link).unwrap();
        let by_link = RecordPlace::new(&dir, link.to_str().unwrap());
        let by_name = RecordPlace::new(&dir, device.to_str().unwrap());
        let dotted = RecordPlace::new(&dir, dir.join(".").join("ttyUSB7").to_str().unwrap());
        assert_eq!(by_link.record_path(), by_name.record_path());
        assert_eq!(dotted.record_path(), by_name.record_path());
        by_link.save(&record(by_link.port())).unwrap();
        assert_eq!(by_name.load().unwrap(), Some(record(by_name.port())));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_record_is_written_private_read_back_and_forgotten() {
        let dir = scratch("roundtrip");
        let place = RecordPlace::new(&dir, "/dev/serial/by-id/usb-FTDI_SSA-485-if00");
        assert_eq!(place.load().unwrap(), None);
        place.save(&record(place.port())).unwrap();
        assert_eq!(place.load().unwrap(), Some(record(place.port())));
        let path = place.record_path();
        assert_eq!(
            path.file_name().unwrap(),
            "dev_serial_by-id_usb-FTDI_SSA-485-if00.json"
        );
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&path), 0o600);
        assert_eq!(mode(&dir.join(HOMING_FOLDER)), 0o700);
        // Nothing but the record is left in the folder (no temporary file).
        assert_eq!(
            std::fs::read_dir(dir.join(HOMING_FOLDER)).unwrap().count(),
            1
        );
        place.forget().unwrap();
        assert_eq!(place.load().unwrap(), None);
        place.forget().unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn another_ports_or_a_damaged_record_is_not_trusted() {
        let dir = scratch("damaged");
        // Two ports whose names map to one file: the record names its own port.
        let one = RecordPlace::new(&dir, "/dev/tty:A");
        let other = RecordPlace::new(&dir, "/dev/tty_A");
        assert_eq!(one.record_path(), other.record_path());
        one.save(&record(one.port())).unwrap();
        assert!(matches!(other.load(), Err(RecordError::Damaged { .. })));
        std::fs::write(one.record_path(), b"{\"format\": 1").unwrap();
        assert!(matches!(one.load(), Err(RecordError::Damaged { .. })));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
