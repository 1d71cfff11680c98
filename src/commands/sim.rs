//! `sim serve`: the simulated device in real time behind a pseudo-terminal, so that any serial
//! client (this program with `--port`, Kerr's library, a terminal) can drive it.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Subcommand;
use nurse_picservo::emulator::serve_pty;
use nurse_sim::{PlantConfig, simulated_bus};
use serde::Serialize;
use serialport::SerialPort as _;

use crate::cli::GlobalOptions;
use crate::config::Config;
use crate::failure::Refusal;

/// `sim` subcommands.
#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Runs the simulated device (two emulated PIC-SERVO SC boards on one bus, paced to the
    /// wall clock) behind a pseudo-terminal until Ctrl-C; prints the port's path.
    Serve {
        /// Also make PATH a symbolic link to the port (replacing an old link there).
        #[arg(long, value_name = "PATH")]
        link: Option<PathBuf>,
    },
    /// Runs an emulated VARONE handgrip behind a pseudo-terminal: a simulated patient follows
    /// the prescribed motion, the simulated IMU's samples go out in real time as the
    /// handgrip's frames (docs/handgrip.md) once a host sends the start byte, with faults to
    /// inject by sequence number. Prints the port's path; ends when every sample is sent, the
    /// link is pulled with --pull close, or on Ctrl-C.
    Handgrip(super::handgrip::HandgripArgs),
}

#[derive(Serialize)]
struct Serving {
    port: String,
    link: Option<String>,
}

/// Runs a `sim` subcommand.
pub fn run(cmd: &SimCommand, config: &Config, global: &GlobalOptions) -> anyhow::Result<()> {
    let link = match cmd {
        SimCommand::Serve { link } => link,
        SimCommand::Handgrip(args) => return super::handgrip::run(args, global),
    };
    let plant = PlantConfig {
        geometry: config.geometry,
        ..PlantConfig::default()
    };
    let mut bus =
        simulated_bus(plant, config.run.home).context("cannot build the simulated device")?;
    let (mut master, slave) =
        serialport::TTYPort::pair().context("cannot open a pseudo-terminal")?;
    let port = slave.name().context("the pseudo-terminal has no name")?;
    if let Some(path) = link {
        claim_link(path, &port)?;
    }
    let serving = Serving {
        port: port.clone(),
        link: link.as_ref().map(|p| p.display().to_string()),
    };
    if global.json {
        println!("{}", serde_json::to_string(&serving)?);
    } else {
        println!(
            "simulated NURSE on {port}{}",
            link.as_ref()
                .map_or(String::new(), |l| format!(" ({})", l.display()))
        );
        eprintln!("drive it with: nurse-ctl --port {port} ...; stop with Ctrl-C");
    }
    // Ctrl-C, SIGTERM and SIGHUP end the serving (see `crate::stop`).
    let stop = crate::stop::signal_flag();
    // The slave stays open here, so a client closing its end does not hang up the master.
    let result = serve_pty(&mut bus, &mut master, stop);
    drop(slave);
    if let Some(path) = link {
        release_link(path, &port);
    }
    result.context("the simulated device's port failed")?;
    Ok(())
}

/// Makes `link` a symbolic link to `port`, before anything is served: a stale link (to a port
/// that no longer exists) is replaced, but the link of a simulated device still served by
/// another `sim serve` is refused, and anything else at that path is left alone.
pub(crate) fn claim_link(link: &Path, port: &str) -> Result<(), Refusal> {
    let refuse = |why: String| Refusal::new(format!("--link {}: {why}", link.display()));
    if let Ok(meta) = std::fs::symlink_metadata(link)
        && meta.file_type().is_symlink()
    {
        let target = std::fs::read_link(link).unwrap_or_default();
        if std::fs::metadata(link).is_ok() {
            return Err(refuse(format!(
                "is the link to {}, which is still there: another `sim serve` serves it; stop that one or choose another --link",
                target.display()
            )));
        }
        std::fs::remove_file(link)
            .map_err(|e| refuse(format!("cannot replace the stale link: {e}")))?;
    }
    std::os::unix::fs::symlink(port, link)
        .map_err(|e| refuse(format!("cannot make it a link to {port}: {e}")))
}

/// Removes `link` if it is still the link to `port` (another server may have taken it over).
pub(crate) fn release_link(link: &Path, port: &str) {
    if std::fs::read_link(link).is_ok_and(|target| target == Path::new(port)) {
        let _ = std::fs::remove_file(link);
    }
}
