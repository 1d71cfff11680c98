//! `joint THETA1 THETA2`: joint displacement mode, both motors to given angles.

use clap::Args;
use nurse_kinematics::JointAngles;
use serde::Serialize;

use crate::cli::{finite_number, positive_number};
use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::failure::Refusal;
use nurse_app::output::emit;
use nurse_app::run::DeviceRun;

/// Options of `joint`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct JointArgs {
    /// Motor M1, degrees.
    #[arg(value_parser = finite_number)]
    pub theta1_deg: f64,
    /// Motor M2, degrees.
    #[arg(value_parser = finite_number)]
    pub theta2_deg: f64,
    /// Peak rate of the motor with farther to go, deg/s.
    #[arg(long, default_value_t = 30.0, value_parser = positive_number)]
    pub speed: f64,
}

#[derive(Serialize)]
struct JointResult {
    /// Where M1 ended up, degrees.
    theta1_deg: f64,
    /// Where M2 ended up, degrees.
    theta2_deg: f64,
    stopped: &'static str,
    log: String,
}

use nurse_app::preflight::MIN_JOINT_SPEED_DEG_S as MIN_SPEED_DEG_S;

/// Refuses targets outside the joint limits less the safety margin, poses the linkage cannot
/// take, and speeds above the supervisor's rate limit.
fn check(args: &JointArgs, config: &Config) -> Result<JointAngles, Refusal> {
    let target = JointAngles::from_degrees(args.theta1_deg, args.theta2_deg);
    let limits = &config.run.limits;
    if args.speed < MIN_SPEED_DEG_S {
        return Err(Refusal::new(format!(
            "--speed {} deg/s is below the slowest move, {MIN_SPEED_DEG_S} deg/s",
            args.speed
        )));
    }
    if args.speed.to_radians() > limits.max_rate_rad_s {
        return Err(Refusal::limit(
            format!(
                "--speed {} deg/s is above the {:.1} deg/s rate limit",
                args.speed,
                limits.max_rate_rad_s.to_degrees()
            ),
            "rate",
        ));
    }
    let p = config.geometry.params();
    let (lo, hi) = (
        p.joint_min_rad + limits.joint_margin_rad,
        p.joint_max_rad - limits.joint_margin_rad,
    );
    for (name, angle) in [("theta1", target.theta1_rad), ("theta2", target.theta2_rad)] {
        if !(lo..=hi).contains(&angle) {
            return Err(Refusal::limit(
                format!(
                    "joint limit: {name} = {} deg is outside [{:.1}, {:.1}] deg (the collision limits less the {:.1} deg safety margin)",
                    angle.to_degrees(),
                    lo.to_degrees(),
                    hi.to_degrees(),
                    limits.joint_margin_rad.to_degrees()
                ),
                "joint_limit",
            ));
        }
    }
    config.geometry.forward(target).map_err(|why| {
        Refusal::limit(
            format!(
                "theta1 = {} deg, theta2 = {} deg is not a pose of the linkage: {why}",
                args.theta1_deg, args.theta2_deg
            ),
            why.limit_name(),
        )
    })?;
    Ok(target)
}

/// Runs `joint`.
pub fn run(args: &JointArgs, config: &Config, global: &Context) -> anyhow::Result<()> {
    let target = check(args, config)?;
    let config = &config.for_joint_moves(nurse_app::link::timing_exact(global));
    let mut motion = DeviceRun::open(global, config, "joint")?;
    let mut stopped = motion.move_joints(target, args.speed.to_radians(), |_| {})?;
    if stopped == nurse_app::run::Stopped::Completed {
        stopped = motion.hold(0.3)?;
    }
    let reached = motion.measured()?;
    let log = motion.close(&mut stopped);
    let result = JointResult {
        theta1_deg: reached.theta1_deg(),
        theta2_deg: reached.theta2_deg(),
        stopped: stopped.word(),
        log: log.display().to_string(),
    };
    emit(global.json, &result, |r| {
        format!(
            "theta1 = {:.3} deg, theta2 = {:.3} deg ({})",
            r.theta1_deg, r.theta2_deg, r.stopped
        )
    })?;
    stopped.into_result()
}
