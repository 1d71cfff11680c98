//! `varone ik`: wrist angles from the handgrip's orientation.

use clap::Args;
use nurse_kinematics::varone::{VaroneGeometry, quaternion};
use serde::Serialize;

use crate::cli::{GlobalOptions, finite_number};
use crate::failure::Refusal;
use crate::output::emit;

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
    pub theta2_hint_deg: f64,
}

#[derive(Serialize)]
struct IkResult {
    theta2_deg: f64,
    theta3_deg: f64,
    theta4_deg: f64,
}

/// Runs `varone ik` on the prototype's estimated dimensions.
pub fn run(args: &IkArgs, global: &GlobalOptions) -> anyhow::Result<()> {
    let q = quaternion::from_wxyz(args.qw, args.qx, args.qy, args.qz)
        .map_err(|e| Refusal::new(e.to_string()))?;
    let angles = VaroneGeometry::PROTOTYPE
        .inverse_orientation(&q.to_rotation_matrix(), args.theta2_hint_deg.to_radians())
        .map_err(|e| Refusal::limit(e.to_string(), e.reason_name()))?;
    let result = IkResult {
        theta2_deg: angles.theta2_rad.to_degrees(),
        theta3_deg: angles.theta3_rad.to_degrees(),
        theta4_deg: angles.theta4_rad.to_degrees(),
    };
    emit(global.json, &result, |r| {
        format!(
            "pronosupination {:.4} deg, deviation {:.4} deg, flexion {:.4} deg",
            r.theta2_deg, r.theta3_deg, r.theta4_deg
        )
    })
}
