"""Reproduces the NURSE and VARONE papers' figures from the simulated devices, in one command:

    python crates/py/examples/papers_figures.py [OUT_DIR] [--cycles N]

(with the bindings installed: ``scripts/test`` builds them into ``target/py-venv``). Writes
into OUT_DIR (default ``nurse-figures``):

- ``fig04_11_workspace_ti.png``: the workspace over the arm's reach, coloured by TI;
- ``fig05_figure_eight.png``: a figure eight played on the simulated device, commanded vs
  measured path and the joint angle, velocity, acceleration and torque series;
- ``fig13_repeatability.png``: the ISO 9283 test at the five critical positions;
- ``progress.png``: a patient's tracking error over a few sessions of growing size;
- ``varone_fig17_18_flexion.png``: VARONE's flexion following p = 30 cos(2 t) deg at
  resistance level ``--varone-level`` with a noisy IMU: prescribed vs simulated and
  IMU-assessed angle, and the brake's and the hand's torque, per joint (VARONE paper
  figures 17 and 18);

and prints the figures' numbers. The simulated runs' logs and database stay in
OUT_DIR/data.
"""

import argparse
import sqlite3
from pathlib import Path

import nurse
from nurse import plot


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out_dir", nargs="?", default="nurse-figures", type=Path)
    parser.add_argument("--cycles", type=int, default=30, help="ISO 9283 visits per position (30)")
    parser.add_argument("--step-mm", type=float, default=2.0, help="workspace grid step (2 mm)")
    parser.add_argument("--varone-level", type=int, default=6, help="VARONE resistance level 0..10 (6)")
    args = parser.parse_args()
    out, data = args.out_dir, args.out_dir / "data"
    out.mkdir(parents=True, exist_ok=True)

    geometry = nurse.Geometry.prototype()
    m = geometry.workspace(args.step_mm)
    plot.workspace(geometry, workspace_map=m, path=out / "fig04_11_workspace_ti.png")
    print(f"workspace: {m.area_mm2 / 1e6:.3f} m^2, TI >= 0.8 over {100 * m.ti_ge_0_8_fraction:.1f} %")

    run = nurse.simulate_exercise("figure-eight", data_dir=data)
    plot.exercise_tracking(run, path=out / "fig05_figure_eight.png")
    r = run.result
    print(f"figure eight: {r['stopped']}, RMS error {r['rms_error_mm']:.2f} mm, max {r['max_error_mm']:.2f} mm")

    rep = nurse.simulate_repeatability(data_dir=data, cycles=args.cycles)
    plot.repeatability(rep, path=out / "fig13_repeatability.png")
    for p in rep["result"]["positions"]:
        print(f"ISO 9283 {p['name']}: AP {1000 * p['accuracy_mm']:.1f} um, RP {1000 * p['repeatability_mm']:.1f} um")

    # A patient, stored as `nurse-ctl patient add DEMO` would, and three sessions.
    with sqlite3.connect(data / plot.DATABASE_FILE) as conn:
        conn.execute(
            "INSERT OR IGNORE INTO patients (id, arm, upper_arm_mm, forearm_mm) VALUES ('DEMO', 'right', 320, 347.5)"
        )
    for scale in (0.6, 0.8, 1.0):
        nurse.simulate_exercise("circle", data_dir=data, scale=scale, patient="DEMO")
    plot.progress(data, "DEMO", path=out / "progress.png")

    # VARONE: two periods of flexion, an IMU with about an MPU-9250's noise, assessed as
    # `nurse-ctl varone assess` does.
    wrist = nurse.varone.simulate(
        "flexion", args.varone_level, duration_s=6.3, noise_deg=0.2, gyro_noise_deg_s=1.0, seed=2024
    )
    a = nurse.varone.assess(wrist["t_s"], wrist["imu_quaternion"], wrist["imu_rate_rad_s"], motion="flexion")
    plot.varone_tracking(wrist, a, path=out / "varone_fig17_18_flexion.png")
    flexion = nurse.varone.JOINTS.index("flexion")
    print(
        f"VARONE flexion at level {args.varone_level}: RMS {wrist['rms_error_deg']:.2f} deg "
        f"(IMU-assessed {a['rms_error_deg']:.2f}), lag {a['lag_s']:.3f} s, ROM {a['rom_deg'][flexion]:.1f} deg, "
        f"SPARC {a['sparc']:.2f}, brake peak {wrist['peak_resistance_nmm'][flexion]:.0f} N mm"
    )
    print(f"figures written to {out}/")


if __name__ == "__main__":
    main()
