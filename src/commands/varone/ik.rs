//! `varone ik`: anatomical wrist angles from the handgrip's orientation.

use clap::Args;
use nurse_kinematics::varone::{VaroneGeometry, quaternion};
use serde::Serialize;

use crate::cli::finite_number;
use nurse_app::Context;
use nurse_app::failure::Refusal;
use nurse_app::output::emit;

/// Arguments of `varone ik`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct IkArgs {
    /// Quaternion w.
    #[arg(value_parser = finite_number)]
    pub qw: f64,
    /// Quaternion x.
    #[arg(value_parser = finite_number)]
    pub qx: f64,
    /// Quaternion y.
    #[arg(value_parser = finite_number)]
    pub qy: f64,
    /// Quaternion z.
    #[arg(value_parser = finite_number)]
    pub qz: f64,
    /// Of the two postures with this orientation, the one whose pronosupination is nearer
    /// to this, deg.
    #[arg(long, default_value_t = 0.0, value_parser = finite_number)]
    pub pronosupination_hint_deg: f64,
}

#[derive(Serialize)]
struct IkResult {
    pronosupination_deg: f64,
    deviation_deg: f64,
    flexion_deg: f64,
}

/// Runs `varone ik` on the prototype's estimated dimensions.
pub fn run(args: &IkArgs, global: &Context) -> anyhow::Result<()> {
    let q = quaternion::from_wxyz(args.qw, args.qx, args.qy, args.qz)
        .map_err(|e| Refusal::new(e.to_string()))?;
    let angles = VaroneGeometry::PROTOTYPE
        .inverse_orientation(
            &q.to_rotation_matrix(),
            args.pronosupination_hint_deg.to_radians(),
        )
        .map_err(|e| Refusal::limit(e.to_string(), e.reason_name()))?;
    let [pronosupination_deg, deviation_deg, flexion_deg] = angles.anatomical().to_degrees();
    let result = IkResult {
        pronosupination_deg,
        deviation_deg,
        flexion_deg,
    };
    emit(global.json, &result, |r| {
        format!(
            "pronosupination {:.4} deg, deviation {:.4} deg, flexion {:.4} deg",
            r.pronosupination_deg, r.deviation_deg, r.flexion_deg
        )
    })
}
