//! `goto X Y`: Cartesian displacement mode, F in a straight line to a point.

use clap::Args;
use nurse_kinematics::Point;
use serde::Serialize;

use crate::cli::{finite_number, positive_number};
use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::output::emit;
use nurse_app::preflight::refuse_unreachable;
use nurse_app::run::DeviceRun;

/// Options of `goto`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct GotoArgs {
    /// X of F, mm.
    #[arg(value_parser = finite_number)]
    pub x_mm: f64,
    /// Y of F, mm.
    #[arg(value_parser = finite_number)]
    pub y_mm: f64,
    /// Peak speed of F along the line, mm/s.
    #[arg(long, default_value_t = 60.0, value_parser = positive_number)]
    pub speed: f64,
}

#[derive(Serialize)]
struct GotoResult {
    x_mm: f64,
    y_mm: f64,
    /// Distance from the target to where F ended up, mm.
    error_mm: f64,
    /// How F was measured: `simulated_plant` or `encoders`.
    measured_by: &'static str,
    stopped: &'static str,
    log: String,
}

/// The slowest peak speed accepted, mm/s: the longest line over the table then takes under
/// an hour. Slower (1e-300 typed for 1e3) would plan a move that never ends.
pub const MIN_SPEED_MM_S: f64 = 1.0;

/// The fastest peak speed accepted, mm/s: ten metres a second, far beyond what the rate limit
/// lets F do anywhere on the table. The pace check refuses what the motors cannot follow, but
/// a short move is stretched to its minimum time and would pass with 1e308 typed.
pub const MAX_SPEED_MM_S: f64 = 10_000.0;

/// Settling time after a move before F is measured, s.
const SETTLE_S: f64 = 0.3;

/// Runs `goto`.
pub fn run(args: &GotoArgs, config: &Config, global: &Context) -> anyhow::Result<()> {
    let target = Point::new(args.x_mm, args.y_mm);
    if !(MIN_SPEED_MM_S..=MAX_SPEED_MM_S).contains(&args.speed) {
        return Err(nurse_app::failure::Refusal::new(format!(
            "--speed {} mm/s is outside {MIN_SPEED_MM_S} to {MAX_SPEED_MM_S} mm/s",
            args.speed
        ))
        .into());
    }
    refuse_unreachable(config, target)?;
    let mut motion = DeviceRun::open(global, config, "goto")?;
    let mut stopped = motion.move_to(target, args.speed, |_| {})?;
    if stopped == nurse_app::run::Stopped::Completed {
        stopped = motion.hold(SETTLE_S)?;
    }
    let (reached, measured_by) = motion.true_f()?;
    let log = motion.close(&mut stopped);
    let result = GotoResult {
        x_mm: reached.x_mm,
        y_mm: reached.y_mm,
        error_mm: reached.distance(target),
        measured_by,
        stopped: stopped.word(),
        log: log.display().to_string(),
    };
    emit(global.json, &result, |r| {
        format!(
            "F at ({:.3}, {:.3}) mm, {:.3} mm from the target ({})",
            r.x_mm, r.y_mm, r.error_mm, r.stopped
        )
    })?;
    stopped.into_result()
}
