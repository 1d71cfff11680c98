//! `varone ...`: the VARONE wrist on its own. Simulate an exercise into an MCAP log (and a
//! CSV), assess a recorded IMU stream, and the wrist's forward and inverse kinematics.
//! Nothing here drives NURSE's motors.

pub mod assess;
pub mod fk;
pub mod ik;
pub mod live;
pub mod simulate;
pub mod stream;

use clap::{Subcommand, ValueEnum};
use nurse_controller::varone::WristJoint;

use crate::cli::GlobalOptions;
use crate::failure::Refusal;

/// `varone` subcommands.
#[derive(Debug, Subcommand)]
pub enum VaroneCommand {
    /// Simulates a patient following the prescribed motion p = 30 cos(2 t) deg on one joint at
    /// a resistance level; writes an MCAP log (/varone/imu, /varone/joints) and optionally a CSV.
    Simulate(simulate::SimulateArgs),
    /// Assesses a recorded IMU stream (CSV or MCAP): range of motion per joint, RMS tracking
    /// error against the prescribed motion, lag and SPARC smoothness.
    Assess(assess::AssessArgs),
    /// Forward kinematics: the handgrip frame for wrist angles THETA2 THETA3 THETA4 (deg).
    Fk(fk::FkArgs),
    /// Reads the handgrip's IMU stream from its serial port in real time: assesses it as it
    /// comes (RMS against the prescribed motion, range of motion so far, printed each second),
    /// logs /varone/imu, and reports the stream's health (bad frames, gaps, reordering, a
    /// silent sensor). Frame format: docs/handgrip.md.
    Live(live::LiveArgs),
    /// Inverse kinematics from the handgrip's orientation (a unit quaternion, as the IMU
    /// gives it) to the wrist angles; refuses the gimbal lock at theta3 = 0.
    Ik(ik::IkArgs),
}

/// The joint a prescribed motion exercises, as typed on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MotionArg {
    /// theta2, forearm pronosupination (magnetic brake).
    Pronosupination,
    /// theta3, ulnar/radial deviation (friction brake).
    Deviation,
    /// theta4, wrist flexion/extension (friction brake); the joint the paper assessed.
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
pub fn run(cmd: &VaroneCommand, global: &GlobalOptions) -> anyhow::Result<()> {
    match cmd {
        VaroneCommand::Simulate(args) => simulate::run(args, global),
        VaroneCommand::Assess(args) => assess::run(args, global),
        VaroneCommand::Fk(args) => fk::run(args, global),
        VaroneCommand::Ik(args) => ik::run(args, global),
        VaroneCommand::Live(args) => live::run(args, global),
    }
}

/// A refusal from a VARONE model error, with what was being done.
pub(crate) fn refused(what: &str, e: impl std::fmt::Display) -> Refusal {
    Refusal::new(format!("{what}: {e}"))
}
