//! The homing procedure of `nurse-ctl home`, once the operator has put the arm at the home
//! alignment mark with the motors off and confirmed it: the only code that sends Hard Reset
//! and zeroes the boards' counters.
//!
//! 1. The record is marked "homing under way" (a process killed from here on leaves the
//!    device refused until homed).
//! 2. The bus is brought up with Hard Reset (`Network::init`), each counter zeroed at the mark,
//!    the gains set and the servos switched on where the motors are.
//! 3. Each motor in turn: the index search ([`search::find_index`]) about the index angle
//!    recorded at commissioning (about the mark itself when commissioning).
//! 4. With the motors off, each counter is shifted so that its index reads the commissioned
//!    count (commissioning records the counts found instead and shifts nothing).
//! 5. Both motors are driven back to count zero, the home pose, and switched off; the bus is
//!    closed and the record written with the counts at rest.
//!
//! Any failure stops both motors smoothly and switches them off; the record stays "homing
//! under way", so the device stays refused.

use nurse_picservo::codec::{Counts, StatusItems};
use nurse_picservo::driver::{Clock, DriverError, Network, NetworkConfig, Timing, Transport};
use serde::Serialize;

use super::record::{Commissioning, HomedBy, HomingRecord, RECORD_FORMAT, unix_now_s};
use super::search::{self, SearchError, SearchSettings};
use super::{Keeper, RecordError, RecordPlace, RecordedBoard};
use crate::run::RunSettings;

/// One motor's homing.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct AxisHomed {
    /// 1 or 2.
    pub motor: usize,
    /// Where its index pulse was found, counts from the hand-set zero at the mark.
    pub index_found_counts: i32,
    /// Where commissioning put it, counts from home.
    pub index_commissioned_counts: i32,
    /// How far the counter was shifted: the hand's error at the mark, counts (0 when
    /// commissioning).
    pub correction_counts: i32,
    /// The same at the joint, degrees.
    pub correction_deg: f64,
}

/// What `home` did.
#[derive(Debug, Clone, Serialize)]
pub struct HomeReport {
    /// The serial port.
    pub port: String,
    /// Whether this was the commissioning (`--commission`).
    pub commissioned: bool,
    /// Each motor.
    pub axes: [AxisHomed; 2],
    /// The counters with the arm back at home and the motors off.
    pub counts_at_home: [i32; 2],
}

/// Why homing stopped.
#[derive(Debug, thiserror::Error)]
pub enum HomeError {
    /// The bus failed.
    #[error("the device did not come up: {0}")]
    BusUp(DriverError),
    /// The search failed (the motors were stopped smoothly and switched off).
    #[error("{0}")]
    Search(#[from] SearchError),
    /// The record could not be written.
    #[error("{0}")]
    Record(#[from] RecordError),
}

/// Runs the procedure on `transport` for `place`'s port. `commissioning` is `None` when
/// commissioning (`--commission`), else the commissioned index angles. `stopped` is the
/// emergency stop.
///
/// # Errors
/// As [`HomeError`]; the motors are off in every case where the bus still answers.
pub fn home<T: Transport + Clock>(
    transport: T,
    baud: u32,
    settings: &RunSettings,
    place: &RecordPlace,
    commissioning: Option<Commissioning>,
    stopped: &dyn Fn() -> bool,
) -> Result<HomeReport, HomeError> {
    place.save(&HomingRecord {
        format: RECORD_FORMAT,
        port: place.port().to_owned(),
        homed_at_unix_s: 0,
        homed_by: HomedBy::IndexPulse,
        boards: Vec::new(),
        last_counts: [0; 2],
        recorded_at_unix_s: unix_now_s(),
        under_way_pid: Some(std::process::id()),
        homing_under_way: true,
    })?;
    let config = NetworkConfig {
        bits_per_second: baud,
        ..NetworkConfig::NURSE
    };
    let mut network =
        Network::init(transport, &config, Timing::default()).map_err(HomeError::BusUp)?;
    let result = search_and_correct(&mut network, settings, commissioning, stopped);
    if result.is_err() {
        let _ = network.stop_smoothly(settings.stop_timeout);
    }
    let closing = network.all_motors_off();
    network.transport_mut().delay(super::SETTLE);
    let counts = read_counts(&mut network);
    let boards = recorded_boards(&network);
    let closed = network.close().map(drop).map_err(|(e, _)| e);
    let axes = result?;
    let counts = closing.and(counts).and_then(|c| closed.map(|()| c));
    let counts = counts.map_err(|e| SearchError::Driver {
        motor: 0,
        source: e,
    })?;
    let commissioned = commissioning.is_none();
    if commissioned {
        place.save_commissioning(&Commissioning {
            format: RECORD_FORMAT,
            index_counts: [axes[0].index_found_counts, axes[1].index_found_counts],
            commissioned_at_unix_s: unix_now_s(),
        })?;
    }
    let homed_by = if commissioned {
        HomedBy::Commissioning
    } else {
        HomedBy::IndexPulse
    };
    Keeper::homed(place.clone(), homed_by, boards, counts)?.at_rest(counts)?;
    Ok(HomeReport {
        port: place.port().to_owned(),
        commissioned,
        axes,
        counts_at_home: counts,
    })
}

/// The boards of `network`, as the record keeps them.
#[must_use]
pub fn recorded_boards<T: Transport>(network: &Network<T>) -> Vec<RecordedBoard> {
    network
        .boards()
        .iter()
        .map(|b| RecordedBoard {
            address: b.address.get(),
            device_type: b.device.device_type.get(),
            version: b.device.version,
        })
        .collect()
}

/// Both boards' encoder counts.
///
/// # Errors
/// A failed exchange.
pub fn read_counts<T: Transport>(network: &mut Network<T>) -> Result<[i32; 2], DriverError> {
    let mut counts = [0; 2];
    for (axis, count) in counts.iter_mut().enumerate() {
        let reply = network.axis(axis)?.read_status(StatusItems::POSITION)?;
        *count = reply.position.map_or(0, Counts::get);
    }
    Ok(counts)
}

fn search_and_correct<T: Transport + Clock>(
    network: &mut Network<T>,
    settings: &RunSettings,
    commissioning: Option<Commissioning>,
    stopped: &dyn Fn() -> bool,
) -> Result<[AxisHomed; 2], HomeError> {
    let driver = |motor: usize| {
        move |source| SearchError::Driver {
            motor: motor + 1,
            source,
        }
    };
    for axis in 0..2 {
        let gains = settings.gains;
        network
            .axis(axis)
            .and_then(|mut a| {
                a.set_gains(gains)?;
                a.reset_position()?;
                a.clear_bits()?;
                a.enable()
            })
            .map_err(driver(axis))?;
    }
    let search = SearchSettings::new(settings.counts_per_rev, settings.amps_per_adc_count);
    let expected = commissioning.map_or([0; 2], |c| c.index_counts);
    let mut found = [0; 2];
    for axis in 0..2 {
        found[axis] =
            search::find_index(network, axis, expected[axis], search, stopped)?.index_counts;
        // Back to the mark before the other motor moves: the linkage keeps its square.
        search::travel(network, axis, 0, search, stopped)?;
    }
    let correction = [0, 1].map(|axis| match commissioning {
        Some(_) => found[axis] - expected[axis],
        None => 0,
    });
    if correction != [0; 2] {
        network.all_motors_off().map_err(driver(0))?;
        network.transport_mut().delay(super::SETTLE);
        for (axis, shift) in correction.into_iter().enumerate() {
            network
                .axis(axis)
                .and_then(|mut a| {
                    let here = a
                        .read_status(StatusItems::POSITION)?
                        .position
                        .map_or(0, Counts::get);
                    a.set_position(Counts::new(here - shift))?;
                    a.enable()
                })
                .map_err(driver(axis))?;
        }
        for axis in 0..2 {
            search::travel(network, axis, 0, search, stopped)?;
        }
    }
    let encoders = settings.encoders();
    Ok([0, 1].map(|axis| AxisHomed {
        motor: axis + 1,
        index_found_counts: found[axis],
        index_commissioned_counts: if commissioning.is_some() {
            expected[axis]
        } else {
            found[axis]
        },
        correction_counts: correction[axis],
        correction_deg: (f64::from(correction[axis]) * encoders[axis].rad_per_count()).to_degrees(),
    }))
}
