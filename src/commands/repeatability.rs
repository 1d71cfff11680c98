//! `repeatability`: the ISO 9283 pose test of the design paper (section 6.3), carried out by
//! [`nurse_app::repeatability`]; this is its command line and its printout.

use clap::Args;
use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::output::emit;
use nurse_app::repeatability::{CYCLES, RepeatabilityRequest, measure};

use crate::cli::positive_number;

/// Options of `repeatability`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct RepeatabilityArgs {
    /// Visits of each position (ISO 9283 asks for 30).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(i64::from(*CYCLES.start())..=i64::from(*CYCLES.end())))]
    pub cycles: u32,
    /// Peak motor rate of the moves between positions, deg/s. The prototype's test used
    /// 396 deg/s; here the safety limit is 120, and A and B lie 1.4 mm inside the pantograph's
    /// full stretch, where an overshoot at 60 deg/s or more locks the linkage on the simulated
    /// device and trips the current limit.
    #[arg(long, default_value_t = 30.0, value_parser = positive_number)]
    pub speed: f64,
    /// Load carried on F, kg (the prototype's test: 0.529); simulated device only.
    #[arg(long, default_value_t = 0.529, value_parser = non_negative)]
    pub load_kg: f64,
    /// Gearhead backlash of both motors, degrees at the output; simulated device only.
    #[arg(long, default_value_t = 0.0, value_parser = non_negative)]
    pub backlash_deg: f64,
}

fn non_negative(s: &str) -> Result<f64, String> {
    let v = crate::cli::finite_number(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("{v} must not be negative"))
    }
}

impl RepeatabilityArgs {
    /// The test these options ask for.
    #[must_use]
    pub const fn request(&self) -> RepeatabilityRequest {
        RepeatabilityRequest {
            cycles: self.cycles,
            speed: self.speed,
            load_kg: self.load_kg,
            backlash_deg: self.backlash_deg,
        }
    }
}

/// Runs `repeatability`.
pub fn run(args: &RepeatabilityArgs, config: &Config, global: &Context) -> anyhow::Result<()> {
    let run = measure(&args.request(), config, global)?;
    emit(global.json, &run.result, |r| {
        let mut text = format!(
            "ISO 9283, {} cycles at {} deg/s, {} kg on F (measured by {}):",
            r.cycles, r.speed_deg_s, r.load_kg, r.measured_by
        );
        for p in &r.positions {
            text.push_str(&format!(
                "\n  {} ({:>6.1}, {:>5.1}) mm: accuracy {:.3} mm, repeatability {:.3} mm",
                p.name, p.x_mm, p.y_mm, p.accuracy_mm, p.repeatability_mm
            ));
        }
        text
    })?;
    run.stopped.into_result()
}
