//! `status`: the boards on the bus, their status bits and positions, and whether the device
//! is homed (`nurse_app::status`). Finds the boards as they are (no reset, the counters kept)
//! and moves nothing.

use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::output::emit;
use nurse_app::status::read;

/// Runs `status`.
pub fn run(config: &Config, global: &Context) -> anyhow::Result<()> {
    let result = read(config, global)?;
    emit(global.json, &result, |r| {
        let mut text = format!(
            "{} at {} baud: {} board(s)",
            r.device,
            r.baud,
            r.boards.len()
        );
        match (&r.not_homed, &r.believed) {
            (Some(why), _) => text.push_str(&format!("\nnot homed: {why}")),
            (None, Some(b)) => text.push_str(&format!(
                "\nhomed: motors at {:.3}, {:.3} deg, F at ({:.3}, {:.3}) mm",
                b.theta1_deg, b.theta2_deg, b.x_mm, b.y_mm
            )),
            (None, None) => text.push_str("\nhomed"),
        }
        if let Some(ms) = r.link_latency_ms {
            text.push_str(&format!("\nlink: replies {ms:.1} ms beyond the wire"));
        }
        if let Some(warning) = &r.link_latency_warning {
            text.push_str(&format!("\nwarning: {warning}"));
        }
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
