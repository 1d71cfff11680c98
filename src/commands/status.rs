//! `status`: the boards on the bus, their status bits and positions. Brings the bus up (which
//! resets the boards, as every run does) but moves nothing.

use nurse_picservo::codec::{StatusFlags, StatusItems};
use nurse_picservo::driver::{Network, NetworkConfig, Timing};
use nurse_sim::PlantConfig;
use serde::Serialize;

use crate::cli::GlobalOptions;
use crate::config::Config;
use crate::output::emit;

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

/// Runs `status`.
pub fn run(config: &Config, global: &GlobalOptions) -> anyhow::Result<()> {
    let result = read(config, global)?;
    emit(global.json, &result, |r| {
        let mut text = format!(
            "{} at {} baud: {} board(s)",
            r.device,
            r.baud,
            r.boards.len()
        );
        for b in &r.boards {
            text.push_str(&format!(
                "\n  address {}: type {} version {}, status {:#04x} [{}], position {} counts",
                b.address,
                b.device_type,
                b.version,
                b.status,
                b.flags.join(", "),
                b.position_counts
            ));
        }
        text
    })
}

/// Brings the bus up, reads every board's status and closes the bus again (moves nothing):
/// `status` and the interface's device panel.
///
/// # Errors
/// The device does not come up or does not answer.
pub fn read(config: &Config, global: &GlobalOptions) -> anyhow::Result<StatusResult> {
    let plant = PlantConfig {
        geometry: config.geometry,
        ..PlantConfig::default()
    };
    let link = crate::link::open_link(global, config, plant)?;
    let net_config = NetworkConfig {
        bits_per_second: global.baud,
        ..NetworkConfig::NURSE
    };
    let mut network = Network::init(link, &net_config, Timing::default())
        .map_err(|e| anyhow::anyhow!("the device did not come up: {e}"))?;
    // Whatever the reading gives, the bus is closed (boards back at their power-up speed).
    let read = read_boards(&mut network);
    let baud = network.bits_per_second();
    let _ = network.close();
    let boards = read?;
    Ok(StatusResult {
        device: global.port.clone().unwrap_or_else(|| "simulated".into()),
        baud,
        boards,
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
