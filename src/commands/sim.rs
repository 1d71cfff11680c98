//! `sim serve`: the simulated device in real time behind a pseudo-terminal, so that any serial
//! client (this program with `--port`, Kerr's library, a terminal) can drive it.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context as _;
use clap::Subcommand;
use nurse_picservo::emulator::serve_pty;
use nurse_sim::{PlantConfig, simulated_bus};
use serde::Serialize;
use serialport::SerialPort as _;

use crate::cli::GlobalOptions;
use crate::config::Config;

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
}

#[derive(Serialize)]
struct Serving {
    port: String,
    link: Option<String>,
}

/// Runs a `sim` subcommand.
pub fn run(cmd: &SimCommand, config: &Config, global: &GlobalOptions) -> anyhow::Result<()> {
    let SimCommand::Serve { link } = cmd;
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
        if std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
            std::fs::remove_file(path)
                .with_context(|| format!("cannot replace {}", path.display()))?;
        }
        // Before anything is served: a --link that cannot be made is the user's to fix.
        std::os::unix::fs::symlink(&port, path).map_err(|e| {
            crate::failure::Refusal::new(format!(
                "--link {}: cannot make it a link to {port}: {e}",
                path.display()
            ))
        })?;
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
    let stop = Arc::new(AtomicBool::new(false));
    let handler_stop = Arc::clone(&stop);
    ctrlc::set_handler(move || handler_stop.store(true, Ordering::SeqCst))
        .context("cannot catch Ctrl-C")?;
    // The slave stays open here, so a client closing its end does not hang up the master.
    let result = serve_pty(&mut bus, &mut master, &stop);
    drop(slave);
    if let Some(path) = link {
        let _ = std::fs::remove_file(path);
    }
    result.context("the simulated device's port failed")?;
    Ok(())
}
