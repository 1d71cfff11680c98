//! Homing: the boards' position counters are the one memory of where the arm is, and this
//! module decides when the host may believe them (`docs/device.md`, "Home").
//!
//! - [`record`]: the data folder's homing record and commissioning, one pair per port, written
//!   durably.
//! - [`trust`]: the rules that turn what bring-up found and the record into homed or not.
//! - [`search`]: `nurse-ctl home`'s refinement of each zero to its encoder's index pulse.
//! - [`procedure`]: the homing itself, on a transport.
//! - [`plan`]: a homing checked, then carried out under the run lock and the emergency stop
//!   (`nurse-ctl home` and the interface's device panel).
//!
//! Only `nurse-ctl home` zeroes a counter or sends Hard Reset. Every other process finds the
//! boards as they are, judges them with [`trust::judge`] before anything is energised, marks
//! the record as held while it drives them ([`Keeper`]), and writes the counts at rest when it
//! closes the bus. The in-process simulated device (no `--port`) is built at home for every
//! run: it is born homed, brought up and zeroed at connection as it always was (a device that
//! exists for one run), and keeps no record.

pub mod plan;
pub mod procedure;
pub mod record;
pub mod search;
pub mod trust;

pub use record::{Commissioning, HomedBy, HomingRecord, RecordError, RecordPlace, RecordedBoard};
pub use trust::{BusSeen, Homed, NotHomed, TOLERANCE_COUNTS};

/// Brings the bus up on `transport` as a previous process left it, keeping the counters
/// (`Network::find`), and says whether the boards answered as at power-up (`fresh`).
///
/// # Errors
/// The bus does not come up, or not with the configured number of boards.
pub fn find_bus<T: nurse_picservo::driver::Transport>(
    transport: T,
    config: &nurse_picservo::driver::NetworkConfig,
) -> Result<(nurse_picservo::driver::Network<T>, bool), nurse_picservo::driver::DriverError> {
    nurse_picservo::driver::Network::find(
        transport,
        config,
        nurse_picservo::driver::Timing::default(),
    )
    .map(|(network, found)| (network, found.fresh))
}

/// How long the arm is left to settle with the motors off before its counts are read for
/// the record (or a counter is shifted).
pub const SETTLE: std::time::Duration = std::time::Duration::from_millis(100);

/// Whose word the counters are taken on when a device is connected.
#[derive(Debug, Clone)]
pub enum Trust {
    /// The in-process simulated device: built at home, counters zero, for this run alone.
    BornHomed,
    /// A device on a serial port: its homing record in the data folder, and the joint limits
    /// its counters must lie within after a run that did not close the bus.
    Record {
        /// The port's records.
        place: RecordPlace,
        /// Lowest motor angle, rad.
        joint_min_rad: f64,
        /// Highest motor angle, rad.
        joint_max_rad: f64,
    },
}

/// A bring-up that failed: with [`Trust::Record`] the device is not homed and loses its
/// record, whatever failed (a board that does not answer may have lost its supply, and a
/// bring-up that failed after addressing fresh boards leaves them looking addressed), as
/// `status` does; the in-process simulated device's failure is the bus's.
#[must_use]
pub fn refuse_failed_bring_up(
    trust: &Trust,
    e: nurse_picservo::driver::DriverError,
) -> crate::run::device::ConnectError {
    use crate::run::device::ConnectError;
    match trust {
        Trust::Record { place, .. } => {
            let why = match e {
                nurse_picservo::driver::DriverError::BoardCount { .. } => {
                    NotHomed::BoardMissing(e.to_string())
                }
                _ => NotHomed::BringUpFailed(e.to_string()),
            };
            ConnectError::NotHomed(forget_for(place, &why).err().unwrap_or(why))
        }
        Trust::BornHomed => ConnectError::Driver(e),
    }
}

/// Each board's lowest and highest count between the motor angles `min_rad` and `max_rad`
/// (the joint limits), for [`trust::judge`].
///
/// # Errors
/// A limit whose count does not fit the boards' position register.
pub fn range_counts(
    encoders: &[nurse_kinematics::Encoder; 2],
    min_rad: f64,
    max_rad: f64,
) -> Result<[(i32, i32); 2], nurse_kinematics::EncoderError> {
    let mut range = [(0, 0); 2];
    for (r, encoder) in range.iter_mut().zip(encoders) {
        let (a, b) = (
            encoder.counts_from_rad(min_rad)?,
            encoder.counts_from_rad(max_rad)?,
        );
        *r = (a.min(b), a.max(b));
    }
    Ok(range)
}

/// Judges what bring-up found on `place`'s port (see [`trust::judge`]). A device found not
/// homed loses its record, durably, before this returns: boards that came up as at power-up
/// are addressed by this very bring-up and would not look fresh to the next one, so the
/// refusal must stick until `nurse-ctl home` writes a new record.
///
/// # Errors
/// Why the device is not homed (with the record's removal failing added to it).
pub fn check(
    place: &RecordPlace,
    seen: &BusSeen,
    range_counts: [(i32, i32); 2],
) -> Result<Homed, NotHomed> {
    let judged = trust::judge(place.load(), place.port(), seen, range_counts);
    if let Err(not_homed) = &judged {
        forget_for(place, not_homed)?;
    }
    judged
}

/// Removes `place`'s record because of `why` (nothing to remove when it was never homed).
///
/// # Errors
/// `why`, with the failure to remove the record added to it.
pub fn forget_for(place: &RecordPlace, why: &NotHomed) -> Result<(), NotHomed> {
    if matches!(why, NotHomed::NeverHomed { .. }) {
        return Ok(());
    }
    place
        .forget()
        .map_err(|e| NotHomed::BadRecord(format!("{why}, and {e}")))
}

/// The homing record of a device this process drives: marked as held (with this process's
/// id) from connection on, so that a process killed while it holds the device leaves a record
/// that says so, and written with the counts at rest when it closes the bus.
#[derive(Debug)]
pub struct Keeper {
    place: RecordPlace,
    record: HomingRecord,
}

impl Keeper {
    /// Marks `homed`'s record as held by this process, the counters at `counts`.
    ///
    /// # Errors
    /// The record cannot be written (the device is then not driven).
    pub fn hold(place: RecordPlace, homed: Homed, counts: [i32; 2]) -> Result<Self, RecordError> {
        let mut keeper = Self {
            place,
            record: homed.record,
        };
        keeper.write(counts, Some(std::process::id()))?;
        Ok(keeper)
    }

    /// A new record for a device just homed, held by this process.
    ///
    /// # Errors
    /// The record cannot be written.
    pub fn homed(
        place: RecordPlace,
        homed_by: HomedBy,
        boards: Vec<RecordedBoard>,
        counts: [i32; 2],
        home_positions: [i32; 2],
    ) -> Result<Self, RecordError> {
        let now = record::unix_now_s();
        let record = HomingRecord {
            format: record::RECORD_FORMAT,
            port: place.port().to_owned(),
            homed_at_unix_s: now,
            homed_by,
            boards,
            last_counts: counts,
            recorded_at_unix_s: now,
            under_way_pid: Some(std::process::id()),
            homing_under_way: false,
            home_positions,
        };
        place.save(&record)?;
        Ok(Self { place, record })
    }

    /// The record as last written.
    #[must_use]
    pub const fn record(&self) -> &HomingRecord {
        &self.record
    }

    /// Writes the counts read with the motors off and at rest, the bus closed: the next
    /// process compares its counters with these.
    ///
    /// # Errors
    /// The record cannot be written (it then still says a process held the device).
    pub fn at_rest(mut self, counts: [i32; 2]) -> Result<HomingRecord, RecordError> {
        self.write(counts, None)?;
        Ok(self.record)
    }

    fn write(&mut self, counts: [i32; 2], pid: Option<u32>) -> Result<(), RecordError> {
        let mut next = self.record.clone();
        next.last_counts = counts;
        next.recorded_at_unix_s = record::unix_now_s();
        next.under_way_pid = pid;
        self.place.save(&next)?;
        self.record = next;
        Ok(())
    }
}

/// Whether the device is homed as far as the data folder knows, without touching the bus
/// (the interface's device panel): the boards themselves are judged when a run starts.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct RecordedState {
    /// A homing record stands for the port (or the device is the in-process simulated one).
    pub homed: bool,
    /// Why not, as a command that moves would refuse.
    pub not_homed: Option<String>,
    /// When it was homed, seconds since the Unix epoch.
    pub homed_at_unix_s: Option<u64>,
    /// The device's index angles are commissioned (`home` can run).
    pub commissioned: bool,
    /// The in-process simulated device, born homed (nothing to home).
    pub born_homed: bool,
}

/// The homing state of `port`'s device (`None`: the in-process simulated device) from the
/// records in `data_dir` alone.
#[must_use]
pub fn recorded_state(data_dir: &std::path::Path, port: Option<&str>) -> RecordedState {
    let Some(port) = port else {
        return RecordedState {
            homed: true,
            not_homed: None,
            homed_at_unix_s: None,
            commissioned: false,
            born_homed: true,
        };
    };
    let place = RecordPlace::new(data_dir, port);
    let commissioned = matches!(place.load_commissioning(), Ok(Some(_)));
    let why = match place.load() {
        Ok(Some(record)) if !record.homing_under_way => {
            return RecordedState {
                homed: true,
                not_homed: None,
                homed_at_unix_s: Some(record.homed_at_unix_s),
                commissioned,
                born_homed: false,
            };
        }
        Ok(Some(_)) => NotHomed::HomingInterrupted,
        Ok(None) => NotHomed::NeverHomed {
            port: port.to_owned(),
        },
        Err(e) => NotHomed::BadRecord(e.to_string()),
    };
    RecordedState {
        homed: false,
        not_homed: Some(why.refusal_line()),
        homed_at_unix_s: None,
        commissioned,
        born_homed: false,
    }
}
