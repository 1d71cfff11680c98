//! `varone fk`: the handgrip frame for three anatomical wrist angles (deviation 0 at the
//! neutral posture, DH theta3 = 90 deg; `docs/device.md`).

use clap::Args;
use nurse_kinematics::varone::{AnatomicalAngles, VaroneGeometry, quaternion};
use serde::Serialize;

use crate::cli::finite_number;
use nurse_app::Context;
use nurse_app::output::emit;

/// Arguments of `varone fk`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct FkArgs {
    /// Forearm pronosupination, deg (0 neutral).
    #[arg(value_parser = finite_number)]
    pub pronosupination_deg: f64,
    /// Ulnar/radial deviation, deg (0 neutral, the hand in line with the forearm; the gimbal
    /// lock is at -90).
    #[arg(value_parser = finite_number)]
    pub deviation_deg: f64,
    /// Flexion/extension, deg (0 neutral).
    #[arg(value_parser = finite_number)]
    pub flexion_deg: f64,
}

#[derive(Serialize)]
struct FkResult {
    pronosupination_deg: f64,
    deviation_deg: f64,
    flexion_deg: f64,
    /// Handgrip origin in VARONE's base frame (origin at F, NURSE's axes), mm.
    x_mm: f64,
    y_mm: f64,
    z_mm: f64,
    /// Handgrip orientation, [w, x, y, z].
    quaternion: [f64; 4],
}

/// Runs `varone fk` on the prototype's estimated dimensions.
pub fn run(args: &FkArgs, global: &Context) -> anyhow::Result<()> {
    let g = VaroneGeometry::PROTOTYPE;
    let q = AnatomicalAngles::from_degrees(
        args.pronosupination_deg,
        args.deviation_deg,
        args.flexion_deg,
    );
    let pose = g.forward(q.to_dh());
    let t = pose.translation.vector;
    let result = FkResult {
        pronosupination_deg: args.pronosupination_deg,
        deviation_deg: args.deviation_deg,
        flexion_deg: args.flexion_deg,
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
