//! `kin ik` and `kin fk`: the kinematics of the linkage, nothing moves.

use std::collections::BTreeMap;

use nurse_kinematics::{Encoder, JointAngles, Point};
use serde::Serialize;

use crate::cli::KinCommand;
use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::failure::Refusal;
use nurse_app::output::emit;
use nurse_app::preflight::unreachable_point;

#[derive(Serialize)]
struct IkResult {
    x_mm: f64,
    y_mm: f64,
    theta1_deg: f64,
    theta2_deg: f64,
    theta1_counts: i32,
    theta2_counts: i32,
    ti: f64,
    singularity_distance_mm: f64,
}

#[derive(Serialize)]
struct FkResult {
    theta1_deg: f64,
    theta2_deg: f64,
    x_mm: f64,
    y_mm: f64,
    ti: f64,
    singularity_distance_mm: f64,
    /// Every joint point, name -> [x_mm, y_mm].
    points: BTreeMap<&'static str, [f64; 2]>,
}

/// Runs `kin ik` or `kin fk` and prints the result.
pub fn run(cmd: &KinCommand, config: &Config, global: &Context) -> anyhow::Result<()> {
    let g = &config.geometry;
    match *cmd {
        KinCommand::Ik { x_mm, y_mm } => {
            let f = Point::new(x_mm, y_mm);
            let q = g.inverse(f).map_err(|why| unreachable_point(f, why))?;
            let encoder = Encoder::PROTOTYPE;
            let counts = |rad| {
                encoder
                    .counts_from_rad(rad)
                    .map_err(|e| Refusal::new(e.to_string()))
            };
            let result = IkResult {
                x_mm,
                y_mm,
                theta1_deg: q.theta1_deg(),
                theta2_deg: q.theta2_deg(),
                theta1_counts: counts(q.theta1_rad)?,
                theta2_counts: counts(q.theta2_rad)?,
                ti: g.transmission_index(q),
                singularity_distance_mm: g.singularity_distance_mm(q),
            };
            emit(global.json, &result, |r| {
                format!(
                    "theta1 = {:.4} deg ({} counts)\ntheta2 = {:.4} deg ({} counts)\nTI = {:.4}, {:.1} mm from the nearest singularity",
                    r.theta1_deg,
                    r.theta1_counts,
                    r.theta2_deg,
                    r.theta2_counts,
                    r.ti,
                    r.singularity_distance_mm
                )
            })
        }
        KinCommand::Fk {
            theta1_deg,
            theta2_deg,
        } => {
            let q = JointAngles::from_degrees(theta1_deg, theta2_deg);
            let pose = g.forward(q).map_err(|why| {
                Refusal::limit(
                    format!("theta1 = {theta1_deg} deg, theta2 = {theta2_deg} deg is not a pose of the linkage: {why}"),
                    why.limit_name(),
                )
            })?;
            let result = FkResult {
                theta1_deg,
                theta2_deg,
                x_mm: pose.f.x_mm,
                y_mm: pose.f.y_mm,
                ti: g.transmission_index(q),
                singularity_distance_mm: g.singularity_distance_mm(q),
                points: pose
                    .points()
                    .into_iter()
                    .map(|(name, p)| (name, [p.x_mm, p.y_mm]))
                    .collect(),
            };
            emit(global.json, &result, |r| {
                let mut text = format!(
                    "F = ({:.3}, {:.3}) mm, TI = {:.4}, {:.1} mm from the nearest singularity",
                    r.x_mm, r.y_mm, r.ti, r.singularity_distance_mm
                );
                for (name, p) in pose.points() {
                    text.push_str(&format!(
                        "\n  {name:<2} ({:9.3}, {:9.3}) mm",
                        p.x_mm, p.y_mm
                    ));
                }
                text
            })
        }
    }
}
