//! `workspace`: which points of the table F can reach, and how well force gets there.

use std::io::BufWriter;
use std::path::Path;

use anyhow::Context as _;
use nurse_kinematics::{WorkspaceGrid, WorkspaceStats};
use serde::Serialize;

use crate::cli::WorkspaceArgs;
use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::failure::Refusal;
use nurse_app::output::emit;

#[derive(Serialize)]
struct WorkspaceResult {
    step_mm: f64,
    /// Reachable grid points.
    points: usize,
    grid_points: usize,
    area_mm2: f64,
    ti_min: f64,
    ti_mean: f64,
    ti_ge_0_8_fraction: f64,
    x_min_mm: f64,
    x_max_mm: f64,
    y_min_mm: f64,
    y_max_mm: f64,
}

/// The finest grid step, mm: at 0.5 mm the window holds a few million points, a minute's
/// work; a step typed as 1e-9 would never finish.
pub const MIN_STEP_MM: f64 = 0.5;

/// Maps the workspace over the pantograph's reach window and prints its figures.
pub fn run(args: &WorkspaceArgs, config: &Config, global: &Context) -> anyhow::Result<()> {
    if args.step < MIN_STEP_MM {
        return Err(Refusal::new(format!(
            "--step {} mm is finer than the {MIN_STEP_MM} mm the map is computed at (the points grow as 1 / step^2)",
            args.step
        ))
        .into());
    }
    let g = &config.geometry;
    let grid = || {
        WorkspaceGrid::new(g, g.reach_window(), args.step)
            .map_err(|e| Refusal::new(format!("--step {}: {e}", args.step)))
    };
    let stats = WorkspaceStats::from_grid(grid()?);
    if let Some(path) = &args.csv {
        write_csv(path, grid()?)?;
    }
    let result = WorkspaceResult {
        step_mm: stats.step_mm,
        points: stats.points,
        grid_points: stats.grid_points,
        area_mm2: stats.area_mm2(),
        ti_min: stats.ti_min,
        ti_mean: stats.ti_mean,
        ti_ge_0_8_fraction: stats.ti_ge_0_8_fraction,
        x_min_mm: stats.bounds.x_min_mm,
        x_max_mm: stats.bounds.x_max_mm,
        y_min_mm: stats.bounds.y_min_mm,
        y_max_mm: stats.bounds.y_max_mm,
    };
    emit(global.json, &result, |r| {
        format!(
            "{} of {} grid points reachable at {} mm: {:.0} cm^2, x {} .. {} mm, y {} .. {} mm\nTI min {:.4}, mean {:.4}; TI >= 0.8 on {:.1} % of the reachable points",
            r.points,
            r.grid_points,
            r.step_mm,
            r.area_mm2 / 100.0,
            r.x_min_mm,
            r.x_max_mm,
            r.y_min_mm,
            r.y_max_mm,
            r.ti_min,
            r.ti_mean,
            100.0 * r.ti_ge_0_8_fraction
        )
    })
}

/// One row per grid point: coordinates, whether reachable, the limit if not, angles and TI if so.
fn write_csv(path: &Path, grid: WorkspaceGrid<'_>) -> anyhow::Result<()> {
    // A path that cannot be created is the user's to fix: refused, like any other input.
    let file = nurse_app::output::create_new_file(path, "--csv")?;
    let cannot = || format!("cannot write {}", path.display());
    let mut out = csv::Writer::from_writer(BufWriter::new(file));
    out.write_record([
        "x_mm",
        "y_mm",
        "reachable",
        "limit",
        "theta1_deg",
        "theta2_deg",
        "ti",
    ])
    .with_context(cannot)?;
    for s in grid {
        let (x, y) = (s.f.x_mm.to_string(), s.f.y_mm.to_string());
        let row = match s.reach {
            Ok(r) => [
                x,
                y,
                "true".into(),
                String::new(),
                format!("{:.6}", r.angles.theta1_deg()),
                format!("{:.6}", r.angles.theta2_deg()),
                format!("{:.6}", r.ti),
            ],
            Err(why) => [
                x,
                y,
                "false".into(),
                why.limit_name().into(),
                String::new(),
                String::new(),
                String::new(),
            ],
        };
        out.write_record(&row).with_context(cannot)?;
    }
    out.flush().with_context(cannot)
}
