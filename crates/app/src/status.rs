//! What `status` reports: the boards on the bus, their status bits and positions, and whether
//! the device is homed. Finds the boards as they are (no reset, the counters kept) and moves
//! nothing; the command line prints it, the interface's device panel serves it.

use nurse_kinematics::JointAngles;
use nurse_picservo::codec::{StatusFlags, StatusItems};
use nurse_picservo::driver::{Network, NetworkConfig, ReplyLatency};
use nurse_sim::PlantConfig;
use serde::Serialize;

use crate::Context;
use crate::config::Config;
use crate::data::data_dir;
use crate::run::homing::{self, BusSeen, NotHomed, RecordPlace};

/// One board on the bus.
#[derive(Debug, Serialize)]
pub struct Board {
    /// Bus address (1 drives M1).
    pub address: u8,
    /// Module type (0 for a PIC-SERVO).
    pub device_type: u8,
    /// Firmware version (10 for the SC).
    pub version: u8,
    /// The status byte.
    pub status: u8,
    /// The set bits of the status byte, by name.
    pub flags: Vec<&'static str>,
    /// Encoder position, counts.
    pub position_counts: i32,
}

/// What `status` reports.
#[derive(Debug, Serialize)]
pub struct StatusResult {
    /// `simulated` or the serial port.
    pub device: String,
    /// Bus speed, baud.
    pub baud: u32,
    /// The boards found.
    pub boards: Vec<Board>,
    /// Whether the host trusts the counters (`docs/device.md`, "Home"): only then may the arm
    /// move.
    pub homed: bool,
    /// Why not, as the refusal of a command that moves would say it.
    pub not_homed: Option<String>,
    /// When it was homed, seconds since the Unix epoch (none for the in-process simulated
    /// device, which is born homed).
    pub homed_at_unix_s: Option<u64>,
    /// The boards answered as at power-up (their counters then mean nothing).
    pub fresh: bool,
    /// Where the host believes the arm is, from the counters, when homed.
    pub believed: Option<Believed>,
    /// The link's reply latency beyond the wire, the worst of a few reads, ms (mostly the USB
    /// adapter's: `docs/install.md`, "The adapter").
    pub link_latency_ms: Option<f64>,
    /// Set when that latency is high enough to make the streamed mode's cycles late.
    pub link_latency_warning: Option<String>,
}

/// Where the counters put the arm.
#[derive(Debug, Serialize)]
pub struct Believed {
    /// Motor M1, degrees.
    pub theta1_deg: f64,
    /// Motor M2, degrees.
    pub theta2_deg: f64,
    /// F, mm.
    pub x_mm: f64,
    /// F, mm.
    pub y_mm: f64,
}

const FLAG_NAMES: [(StatusFlags, &str); 8] = [
    (StatusFlags::MOVE_DONE, "move_done"),
    (StatusFlags::CKSUM_ERROR, "checksum_error"),
    (StatusFlags::OVERCURRENT, "overcurrent"),
    (StatusFlags::POWER_ON, "power_on"),
    (StatusFlags::POS_ERROR, "position_error"),
    (StatusFlags::LIMIT1, "limit1"),
    (StatusFlags::LIMIT2, "limit2"),
    (StatusFlags::HOME_IN_PROGRESS, "home_in_progress"),
];

/// Finds the boards as they are, reads every board's status, judges the counters against the
/// homing record, and closes the bus again (moves nothing, resets nothing): `status`.
///
/// A device found not homed loses its record (see [`homing::check`]), as any bring-up that
/// finds it so.
///
/// # Errors
/// The device does not come up or does not answer.
pub fn read(config: &Config, global: &Context) -> anyhow::Result<StatusResult> {
    let plant = PlantConfig {
        geometry: config.geometry,
        ..PlantConfig::default()
    };
    let link = crate::link::open_link(global, config, plant)?;
    let simulated = link.simulated().is_some();
    let net_config = NetworkConfig {
        bits_per_second: global.baud,
        ..NetworkConfig::NURSE
    };
    let place = global
        .port
        .as_ref()
        .filter(|_| !simulated)
        .map(|port| RecordPlace::new(&data_dir(global), port));
    let (mut network, fresh) = match homing::find_bus(link, &net_config) {
        Ok(up) => up,
        Err(e) => {
            let Some(place) = &place else {
                return Err(anyhow::anyhow!("the device did not come up: {e}"));
            };
            let why = NotHomed::BoardMissing(e.to_string());
            let why = homing::forget_for(place, &why).err().unwrap_or(why);
            return Ok(StatusResult {
                device: place.port().to_owned(),
                baud: 0,
                boards: Vec::new(),
                homed: false,
                not_homed: Some(why.refusal_line()),
                homed_at_unix_s: None,
                fresh: false,
                believed: None,
                link_latency_ms: None,
                link_latency_warning: None,
            });
        }
    };
    // Whatever the reading gives, the bus is closed (boards back at their power-up speed).
    let read = read_boards(&mut network);
    let home_positions = homing::procedure::read_home_positions(&mut network);
    let recorded = homing::procedure::recorded_boards(&network);
    let latency = network.reply_latency(LATENCY_ROUNDS).ok();
    let baud = network.bits_per_second();
    let _ = network.close();
    let read = read.and_then(|boards| Ok((boards, home_positions?)));
    let (boards, home_positions) = match read {
        Ok(read) => read,
        Err(e) => {
            // A bring-up that fails here may have addressed boards that had restarted.
            if let Some(place) = &place {
                place.forget()?;
            }
            return Err(e);
        }
    };
    let counts = [0, 1].map(|axis| boards.get(axis).map_or(0, |b| b.position_counts));
    let params = config.geometry.params();
    let judged = match &place {
        None => Ok(None),
        Some(place) => {
            let range = homing::range_counts(
                &config.run.encoders(),
                params.joint_min_rad,
                params.joint_max_rad,
            )
            .map_err(|e| anyhow::anyhow!("joint limits: {e}"))?;
            let seen = BusSeen {
                fresh,
                boards: recorded,
                counts,
                home_positions,
            };
            homing::check(place, &seen, range).map(|h| Some(h.record.homed_at_unix_s))
        }
    };
    let believed = judged.is_ok().then(|| believed(config, counts)).flatten();
    Ok(StatusResult {
        device: global.port.clone().unwrap_or_else(|| "simulated".into()),
        baud,
        boards,
        homed: judged.is_ok(),
        not_homed: judged.as_ref().err().map(NotHomed::refusal_line),
        homed_at_unix_s: judged.ok().flatten(),
        fresh,
        believed,
        link_latency_ms: latency.map(|l| l.worst.as_secs_f64() * 1e3),
        link_latency_warning: latency.and_then(|l| latency_warning(&l, config)),
    })
}

/// Read Status rounds timed for the link's latency (each reads every board).
const LATENCY_ROUNDS: u32 = 4;

/// The warning for a reply latency that would make the streamed mode's cycles late: a Load
/// Trajectory per motor and a Start Motion wait for it each cycle.
fn latency_warning(latency: &ReplyLatency, config: &Config) -> Option<String> {
    let exchanges = NetworkConfig::NURSE.axes as u32 + 1;
    let cycle = config.run.cycle;
    latency.too_high_for(exchanges, cycle).then(|| {
        format!(
            "the link answers {:.1} ms late (the boards take at most {:.1} ms): {exchanges} \
             exchanges per {:.0} ms cycle of the streamed mode would run late; set the USB \
             adapter's latency timer to 1 ms (docs/install.md, \"The adapter\")",
            latency.worst.as_secs_f64() * 1e3,
            ReplyLatency::BOARDS.as_secs_f64() * 1e3,
            cycle.as_secs_f64() * 1e3
        )
    })
}

/// Where `counts` put the arm.
fn believed(config: &Config, counts: [i32; 2]) -> Option<Believed> {
    let encoders = config.run.encoders();
    let angles = JointAngles::new(
        encoders[0].rad_from_counts(counts[0]),
        encoders[1].rad_from_counts(counts[1]),
    );
    let f = config.geometry.forward_f(angles).ok()?;
    Some(Believed {
        theta1_deg: angles.theta1_rad.to_degrees(),
        theta2_deg: angles.theta2_rad.to_degrees(),
        x_mm: f.x_mm,
        y_mm: f.y_mm,
    })
}

fn read_boards<T: nurse_picservo::driver::Transport>(
    network: &mut Network<T>,
) -> anyhow::Result<Vec<Board>> {
    let mut boards = Vec::new();
    for (axis, info) in network.boards().to_vec().into_iter().enumerate() {
        let reply = network.axis(axis)?.read_status(StatusItems::POSITION)?;
        boards.push(Board {
            address: info.address.get(),
            device_type: info.device.device_type.get(),
            version: info.device.version,
            status: reply.status.bits(),
            flags: FLAG_NAMES
                .iter()
                .filter(|(flag, _)| reply.status.contains(*flag))
                .map(|&(_, name)| name)
                .collect(),
            position_counts: reply.position.map_or(0, |p| p.get()),
        });
    }
    Ok(boards)
}
