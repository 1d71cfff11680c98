//! `varone fk`: the handgrip frame for three wrist angles.

use clap::Args;
use nurse_kinematics::varone::{VaroneGeometry, WristAngles, quaternion};
use serde::Serialize;

use crate::cli::{GlobalOptions, finite_number};
use crate::output::emit;

/// Arguments of `varone fk`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct FkArgs {
    /// Pronosupination theta2, deg.
    #[arg(value_parser = finite_number)]
    pub theta2_deg: f64,
    /// Ulnar/radial deviation theta3, deg.
    #[arg(value_parser = finite_number)]
    pub theta3_deg: f64,
    /// Flexion/extension theta4, deg.
    #[arg(value_parser = finite_number)]
    pub theta4_deg: f64,
}

#[derive(Serialize)]
struct FkResult {
    theta2_deg: f64,
    theta3_deg: f64,
    theta4_deg: f64,
    /// Handgrip origin in VARONE's base frame (origin at F, NURSE's axes), mm.
    x_mm: f64,
    y_mm: f64,
    z_mm: f64,
    /// Handgrip orientation, [w, x, y, z].
    quaternion: [f64; 4],
}

/// Runs `varone fk` on the prototype's estimated dimensions.
pub fn run(args: &FkArgs, global: &GlobalOptions) -> anyhow::Result<()> {
    let g = VaroneGeometry::PROTOTYPE;
    let q = WristAngles::from_degrees(args.theta2_deg, args.theta3_deg, args.theta4_deg);
    let pose = g.forward(q);
    let t = pose.translation.vector;
    let result = FkResult {
        theta2_deg: args.theta2_deg,
        theta3_deg: args.theta3_deg,
        theta4_deg: args.theta4_deg,
        x_mm: t.x,
        y_mm: t.y,
        z_mm: t.z,
        quaternion: quaternion::wxyz(&quaternion::from_rotation(&pose.rotation)),
    };
    emit(global.json, &result, |r| {
        let [w, x, y, z] = r.quaternion;
        format!(
            "handgrip at ({:.3}, {:.3}, {:.3}) mm from F\norientation w {w:.6} x {x:.6} y {y:.6} z {z:.6}",
            r.x_mm, r.y_mm, r.z_mm
        )
    })
}
