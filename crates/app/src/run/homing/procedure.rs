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
    /// The index found lies too far from the commissioned one to be the same pulse.
    #[error(
        "M{motor}: the index was found {correction_deg:.2} deg from where commissioning put it, \
         beyond the {MAX_CORRECTION_DEG} deg a hand's error at the mark can explain (it may be \
         the neighbouring index): put the arm at the home alignment mark again, with care, and \
         home again"
    )]
    CorrectionTooLarge {
        /// 1 or 2.
        motor: usize,
        /// The correction it would have needed, degrees at the joint.
        correction_deg: f64,
    },
    /// A capture latched exactly count 0, which a power-up leaves in the register too, so it
    /// cannot tell the boards' restart from their homing.
    #[error(
        "M{motor}: the index capture latched count 0, which cannot vouch for the boards \
         (a power-up clears the home register to 0): move the arm slightly off the mark and \
         home again"
    )]
    CaptureAtZero {
        /// 1 or 2.
        motor: usize,
    },
}

/// The largest correction `home` applies to the hand-set zero, degrees at the joint. The index
/// comes every 360/71 = 5.07 deg; commissioning and each homing are set at the mark by hand
/// within 1.5 deg each, so the right index lies within 3.0 deg of the commissioned count and a
/// wrong one at least 5.07 - 3.0 = 2.07 deg from it. A correction beyond 2.0 deg is refused
/// (the operator puts the arm at the mark again) rather than trusted.
pub const MAX_CORRECTION_DEG: f64 = 2.0;

/// Refuses a `correction_counts` of `motor` (1 or 2) larger than [`MAX_CORRECTION_DEG`] at
/// `rad_per_count`, else gives it in degrees.
///
/// # Errors
/// [`HomeError::CorrectionTooLarge`].
pub fn checked_correction_deg(
    motor: usize,
    correction_counts: i32,
    rad_per_count: f64,
) -> Result<f64, HomeError> {
    let correction_deg = (f64::from(correction_counts) * rad_per_count).to_degrees();
    if correction_deg.abs() > MAX_CORRECTION_DEG {
        return Err(HomeError::CorrectionTooLarge {
            motor,
            correction_deg,
        });
    }
    Ok(correction_deg)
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
        home_positions: [0; 2],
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
    let home_positions = read_home_positions(&mut network);
    let boards = recorded_boards(&network);
    let closed = network.close().map(drop).map_err(|(e, _)| e);
    let axes = result?;
    let counts = closing.and(counts).and_then(|c| closed.map(|()| c));
    let counts = counts.map_err(|e| SearchError::Driver {
        motor: 0,
        source: e,
    })?;
    let home_positions = home_positions.map_err(|e| SearchError::Driver {
        motor: 0,
        source: e,
    })?;
    // The registers hold the captured index counts (the counter's frame before any shift):
    // the token every later bring-up compares with the record.
    if let Some(axis) = home_positions.iter().position(|&h| h == 0) {
        return Err(HomeError::CaptureAtZero { motor: axis + 1 });
    }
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
    Keeper::homed(place.clone(), homed_by, boards, counts, home_positions)?.at_rest(counts)?;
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

/// Both boards' Home Position registers (the token of [`HomingRecord::home_positions`]).
///
/// # Errors
/// A failed exchange.
pub fn read_home_positions<T: Transport>(
    network: &mut Network<T>,
) -> Result<[i32; 2], DriverError> {
    let mut home = [0; 2];
    for (axis, h) in home.iter_mut().enumerate() {
        let reply = network.axis(axis)?.read_status(StatusItems::HOME)?;
        *h = reply.home.map_or(0, Counts::get);
    }
    Ok(home)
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
    let encoders = settings.encoders();
    let mut found = [0; 2];
    let mut correction_deg = [0.0; 2];
    for axis in 0..2 {
        found[axis] =
            search::find_index(network, axis, expected[axis], search, stopped)?.index_counts;
        if commissioning.is_some() {
            correction_deg[axis] = checked_correction_deg(
                axis + 1,
                found[axis] - expected[axis],
                encoders[axis].rad_per_count(),
            )?;
        }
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
    Ok([0, 1].map(|axis| AxisHomed {
        motor: axis + 1,
        index_found_counts: found[axis],
        index_commissioned_counts: if commissioning.is_some() {
            expected[axis]
        } else {
            found[axis]
        },
        correction_counts: correction[axis],
        correction_deg: correction_deg[axis],
    }))
}

#[cfg(test)]
mod tests {
    use nurse_picservo::codec::{Gains, SetGain};
    use nurse_picservo::emulator::{Bus, IdealAxisParameters, IdealPlant};

    use super::*;

    /// Counts at the joint per degree (284,000 counts a turn).
    const COUNTS_PER_DEG: f64 = 284_000.0 / 360.0;

    /// Where the home alignment mark lies on the ideal plant's encoder, counts: its index
    /// pulses come every 4000 counts (one motor turn), at 0, so 700 counts below the mark.
    const MARK_COUNTS: f64 = 700.0;

    fn counts(deg: f64) -> i32 {
        (deg * COUNTS_PER_DEG).round() as i32
    }

    fn settings() -> RunSettings {
        let mut settings = RunSettings::prototype();
        settings.gains = SetGain {
            gains: Gains {
                ki: 0,
                integration_limit: 0,
                ..Gains::EXAMPLE
            },
            step_multiplier: Some(1),
        };
        settings.amps_per_adc_count = 1.0 / 39.0;
        settings
    }

    /// `home` on an ideal plant whose arm the operator left `homing_deg` off the mark, the
    /// index commissioned with the arm `commissioning_deg` off it.
    fn home_with(
        name: &str,
        commissioning_deg: f64,
        homing_deg: f64,
    ) -> Result<HomeReport, HomeError> {
        let params = IdealAxisParameters {
            index_period_counts: 4000,
            ..IdealAxisParameters::DEFAULT
        };
        let mut plant = IdealPlant::with_parameters(vec![params; 2]);
        for axis in 0..2 {
            plant.place(axis, MARK_COUNTS + f64::from(counts(homing_deg)));
        }
        let bus = Bus::new(plant, 2).unwrap();
        let dir = std::env::temp_dir().join(format!(
            "nurse-homing-procedure-{name}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        let place = RecordPlace::new(&dir, "/dev/ttyIDEAL");
        // The index as commissioning saw it, counts from its hand-set zero.
        let commissioned = -(MARK_COUNTS as i32 + counts(commissioning_deg));
        let commissioning = Commissioning {
            format: RECORD_FORMAT,
            index_counts: [commissioned; 2],
            commissioned_at_unix_s: 1,
        };
        let settings = settings();
        let result = home(
            bus,
            NetworkConfig::NURSE.bits_per_second,
            &settings,
            &place,
            Some(commissioning),
            &|| false,
        );
        let record = place.load();
        let _ = std::fs::remove_dir_all(&dir);
        if let Ok(report) = &result {
            let record = record.unwrap().unwrap();
            assert!(!record.homing_under_way);
            // The token: each board's capture, in the frame of its hand-set zero.
            assert_eq!(
                record.home_positions,
                report.axes.map(|a| a.index_found_counts)
            );
        } else {
            // A refused homing leaves the device not homed.
            assert!(record.unwrap().unwrap().homing_under_way);
        }
        result
    }

    #[test]
    fn hand_errors_a_correction_within_the_limit_apart_find_the_right_index() {
        // +1.0 deg at commissioning, -0.9 deg now: 1.9 deg apart.
        let report = home_with("right", 1.0, -0.9).unwrap();
        let expected = counts(1.0) - counts(-0.9);
        for axis in report.axes {
            assert!(
                (axis.correction_counts - expected).abs() <= 2,
                "M{}: corrected by {} counts, the hands were {expected} apart",
                axis.motor,
                axis.correction_counts
            );
            assert!((axis.correction_deg - 1.9).abs() < 0.01, "{axis:?}");
        }
    }

    /// The bug: the pass of one turn centred on the commissioned index found the neighbouring
    /// index when the two hand-set zeros lay more than half a turn (2.53 deg) apart, and the
    /// counter was shifted by it, a whole turn (5.07 deg) off.
    #[test]
    fn hand_errors_beyond_half_a_turn_apart_never_lock_onto_the_neighbouring_index() {
        for (name, commissioning_deg, homing_deg) in [
            ("wide", 1.4, -1.4),
            ("widest", 1.5, -1.53),
            ("wide-up", -1.5, 1.53),
        ] {
            let err = home_with(name, commissioning_deg, homing_deg).unwrap_err();
            let HomeError::CorrectionTooLarge {
                motor,
                correction_deg,
            } = err
            else {
                panic!("{name}: {err}");
            };
            assert_eq!(motor, 1, "{name}");
            // The neighbour's correction: the hands' difference less a whole turn.
            let turn_deg = 360.0 / 71.0;
            let neighbour = commissioning_deg - homing_deg;
            let neighbour = neighbour - turn_deg * neighbour.signum();
            assert!(
                (correction_deg - neighbour).abs() < 0.01,
                "{name}: {correction_deg} deg, the neighbour at {neighbour}"
            );
            let line = err.to_string();
            assert!(
                line.contains("put the arm at the home alignment mark again"),
                "{line}"
            );
        }
    }
}
