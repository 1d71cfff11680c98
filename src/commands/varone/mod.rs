//! `varone ...`: the VARONE wrist on its own. Simulate an exercise into an MCAP log (and a
//! CSV), assess a recorded IMU stream, and the wrist's forward and inverse kinematics.
//! Nothing here drives NURSE's motors.

pub mod assess;
pub mod fk;
pub mod ik;
pub mod live;
pub mod simulate;

use clap::{Subcommand, ValueEnum};
use nurse_controller::varone::WristJoint;

use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::failure::Refusal;

/// `varone` subcommands.
#[derive(Debug, Subcommand)]
pub enum VaroneCommand {
    /// Simulates a patient following the prescribed motion p = 30 cos(2 t) deg on one joint at
    /// a resistance level; writes an MCAP log (/varone/imu, /varone/joints) and optionally a CSV.
    /// With --patient, at the patient's stored levels, recorded in their session history.
    Simulate(simulate::SimulateArgs),
    /// Assesses a recorded IMU stream (CSV or MCAP): range of motion per joint, RMS tracking
    /// error against the prescribed motion, lag and SPARC smoothness.
    Assess(assess::AssessArgs),
    /// Forward kinematics: the handgrip frame for the anatomical wrist angles PRONOSUPINATION
    /// DEVIATION FLEXION (deg, all 0 at the neutral posture).
    Fk(fk::FkArgs),
    /// Reads the handgrip's IMU stream from its serial port in real time: assesses it as it
    /// comes (RMS against the prescribed motion, range of motion so far, printed each second),
    /// logs /varone/imu, and reports the stream's health (bad frames, gaps, reordering, a
    /// silent sensor). Frame format: docs/handgrip.md.
    Live(live::LiveArgs),
    /// Inverse kinematics from the handgrip's orientation (a unit quaternion, as the IMU
    /// gives it) to the anatomical wrist angles; refuses the gimbal lock at -90 deg deviation.
    Ik(ik::IkArgs),
}

/// The joint a prescribed motion exercises, as typed on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MotionArg {
    /// Forearm pronosupination (magnetic brake).
    Pronosupination,
    /// Ulnar/radial deviation (friction brake).
    Deviation,
    /// Wrist flexion/extension (friction brake); the joint the paper assessed.
    Flexion,
}

impl MotionArg {
    /// The controller's joint.
    #[must_use]
    pub const fn joint(self) -> WristJoint {
        match self {
            MotionArg::Pronosupination => WristJoint::Pronosupination,
            MotionArg::Deviation => WristJoint::Deviation,
            MotionArg::Flexion => WristJoint::Flexion,
        }
    }
}

/// Runs a `varone` subcommand.
pub fn run(cmd: &VaroneCommand, config: &Config, global: &Context) -> anyhow::Result<()> {
    match cmd {
        VaroneCommand::Simulate(args) => simulate::run(args, config, global),
        VaroneCommand::Assess(args) => assess::run(args, config, global),
        VaroneCommand::Fk(args) => fk::run(args, global),
        VaroneCommand::Ik(args) => ik::run(args, global),
        VaroneCommand::Live(args) => live::run(args, global),
    }
}

/// Three resistance levels 0..=10 separated by commas, pronosupination,deviation,flexion (the
/// spelling of `--levels` and `patient prescribe --varone-levels`).
///
/// # Errors
/// The text, and which part is not a level.
pub fn parse_levels(s: &str) -> Result<[u8; 3], String> {
    parse_level_triple(s)
        .and_then(|l| nurse_app::run::ride_request::check_levels(l).map_err(|e| e.to_string()))
}

/// Three numbers 0..=255 separated by commas, not yet checked against the scale: `exercise
/// run --varone-levels`, whose levels are checked where the interface's are
/// ([`nurse_app::run::ride_request::RideRequest::ride`]), with the same line.
///
/// # Errors
/// The text, and which part is not a number.
pub fn parse_level_triple(s: &str) -> Result<[u8; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let [p, d, f] = parts.as_slice() else {
        return Err(format!(
            "'{s}' must be three levels, pronosupination,deviation,flexion"
        ));
    };
    let level = |v: &str| -> Result<u8, String> {
        v.parse()
            .map_err(|_| format!("'{v}' is not a level 0..=10"))
    };
    Ok([level(p)?, level(d)?, level(f)?])
}

/// A refusal from a VARONE model error, with what was being done.
pub(crate) fn refused(what: &str, e: impl std::fmt::Display) -> Refusal {
    Refusal::new(format!("{what}: {e}"))
}
