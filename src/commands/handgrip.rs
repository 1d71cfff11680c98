//! `sim handgrip`: the emulated VARONE handgrip on a pseudo-terminal (`nurse_handgrip`).

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context as _;
use clap::{Args, ValueEnum};
use nurse_controller::varone::{LevelScale, PatientResistance, PrescribedMotion};
use nurse_sim::varone::{ImuNoise, WristRunConfig, simulate_wrist};
use serde::Serialize;
use serialport::SerialPort as _;

use super::varone::{MotionArg, refused};
use crate::cli::{finite_number, positive_number};
use nurse_app::Context;
use nurse_app::failure::Refusal;
use nurse_handgrip::emulator::{Injections, Served, serve};

/// How a pulled link shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PullArg {
    /// The port closes (the module loses power): the host's reads fail.
    Close,
    /// The stream stops with the port open (the radio link drops): the host hears nothing.
    Silent,
}

/// Arguments of `sim handgrip`.
#[derive(Debug, Args)]
pub struct HandgripArgs {
    /// Also make PATH a symbolic link to the port (replacing a stale link there).
    #[arg(long, value_name = "PATH")]
    pub link: Option<PathBuf>,
    /// The joint the simulated patient moves, p = 30 cos(2 t) deg.
    #[arg(long, value_enum, default_value_t = MotionArg::Flexion)]
    pub motion: MotionArg,
    /// Resistance level on every joint, 0 (coils off) to 10.
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=10))]
    pub level: u8,
    /// How long the exercise lasts, s; the port closes after the last sample.
    #[arg(long, default_value_t = 60.0, value_parser = positive_number)]
    pub duration: f64,
    /// IMU sample rate, Hz (a divisor of the 1 kHz physics step).
    #[arg(long, default_value_t = 100.0, value_parser = positive_number)]
    pub rate_hz: f64,
    /// Orientation noise of the IMU, deg (standard deviation per axis).
    #[arg(long, default_value_t = 0.0, value_parser = finite_number)]
    pub noise_deg: f64,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Send frame SEQ with one byte changed (repeatable, or SEQ,SEQ,...).
    #[arg(long, value_name = "SEQ", value_delimiter = ',')]
    pub bad_frame: Vec<u16>,
    /// Never send COUNT frames from SEQ on (repeatable).
    #[arg(long, value_name = "SEQ:COUNT", value_parser = parse_gap)]
    pub gap: Vec<(u16, u16)>,
    /// Send frame SEQ after frame SEQ+1 (repeatable, or SEQ,SEQ,...).
    #[arg(long, value_name = "SEQ", value_delimiter = ',')]
    pub reorder: Vec<u16>,
    /// Pull the link instead of sending frame SEQ.
    #[arg(long, value_name = "SEQ")]
    pub pull_at: Option<u16>,
    /// How the pulled link shows.
    #[arg(long, value_enum, default_value_t = PullArg::Close, requires = "pull_at")]
    pub pull: PullArg,
}

fn parse_gap(s: &str) -> Result<(u16, u16), String> {
    let (first, count) = s
        .split_once(':')
        .ok_or_else(|| format!("'{s}' must be SEQ:COUNT, e.g. 200:5"))?;
    let number = |v: &str| {
        v.parse::<u16>()
            .map_err(|_| format!("'{v}' in '{s}' is not a whole number 0..=65535"))
    };
    Ok((number(first)?, number(count)?))
}

#[derive(Serialize)]
struct Serving {
    port: String,
    link: Option<String>,
    samples: usize,
    rate_hz: f64,
}

/// Runs `sim handgrip`.
pub fn run(args: &HandgripArgs, global: &Context) -> anyhow::Result<()> {
    let joint = args.motion.joint();
    let patient = PatientResistance {
        scale: LevelScale::DEFAULT,
        levels: [args.level; 3],
    };
    let commands = patient.commands().map_err(|e| refused("--level", e))?;
    let mut config =
        WristRunConfig::prototype(PrescribedMotion::paper(joint), commands, args.duration);
    config.imu_rate_hz = args.rate_hz;
    config.noise = ImuNoise {
        orientation_deg: args.noise_deg,
        rate_deg_s: 0.0,
        seed: args.seed,
    };
    config
        .steps_per_sample()
        .map_err(|e| Refusal::new(e.to_string()))?;
    let samples = simulate_wrist(&config)
        .map_err(|e| Refusal::new(e.to_string()))?
        .imu();
    let injections = Injections {
        bad: args.bad_frame.clone(),
        gaps: args.gap.clone(),
        reorder: args.reorder.clone(),
        pull_at: args.pull_at,
        pull_closes: args.pull == PullArg::Close,
    };

    // The slave stays open here (unlocked), so that a client closing its end does not hang
    // up the master; the client takes the port's lock.
    let (mut master, slave) =
        serialport::TTYPort::pair().context("cannot open a pseudo-terminal")?;
    master
        .set_timeout(Duration::from_millis(20))
        .context("cannot set the pseudo-terminal's timeout")?;
    let port = slave.name().context("the pseudo-terminal has no name")?;
    if let Some(path) = &args.link {
        super::sim::claim_link(path, &port)?;
    }
    let serving = Serving {
        port: port.clone(),
        link: args.link.as_ref().map(|p| p.display().to_string()),
        samples: samples.len(),
        rate_hz: args.rate_hz,
    };
    if global.json {
        println!("{}", serde_json::to_string(&serving)?);
    } else {
        println!(
            "emulated handgrip on {port}{}: {} samples at {} Hz",
            args.link
                .as_ref()
                .map_or(String::new(), |l| format!(" ({})", l.display())),
            samples.len(),
            args.rate_hz
        );
        eprintln!("read it with: nurse-ctl varone live --imu-port {port}; stop with Ctrl-C");
    }
    let stop = nurse_app::stop::signal_flag();
    let period = Duration::from_secs_f64(1.0 / args.rate_hz);
    let served = serve(&mut master, &samples, period, &injections, stop);
    drop(master);
    drop(slave);
    if let Some(path) = &args.link {
        super::sim::release_link(path, &port);
    }
    let served = served.context("the emulated handgrip's port failed")?;
    if !global.json {
        eprintln!(
            "{}",
            match served {
                Served::AllSent => "every sample sent; port closed",
                Served::Closed => "link pulled: port closed",
                Served::Silent => "link pulled: stream silent until the stop",
                Served::Stopped => "stopped",
            }
        );
    }
    Ok(())
}
