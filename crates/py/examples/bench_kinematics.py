"""Times the vectorised kinematics of the bindings (for BENCHMARKS.md):

    python crates/py/examples/bench_kinematics.py

Build the module with ``maturin develop --release -m crates/py/Cargo.toml`` first: the debug
build ``scripts/test`` makes is several times slower. Prints the fastest and the median of
the repetitions, per point for the batch calls.
"""

import statistics
import time

import numpy as np

import nurse


def timed(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def main() -> None:
    g = nurse.Geometry.prototype()
    n = 1_000_000
    rng = np.random.default_rng(1)
    # Points of the exercise area, all reachable: a 600 x 400 mm box about (0, 424).
    points = np.column_stack([rng.uniform(-300, 300, n), rng.uniform(224, 624, n)])
    angles = g.inverse(points)
    rows = [
        ("inverse kinematics, 1 M points", lambda: g.inverse(points), n),
        ("inverse kinematics + TI, 1 M points", lambda: g.inverse_with_ti(points), n),
        ("forward kinematics, every joint point, 1 M poses", lambda: g.forward(angles), n),
        ("Jacobian, 1 M poses", lambda: g.jacobian(angles), n),
        ("inverse kinematics, one point (a (2,) array)", lambda: g.inverse(points[0]), 1),
        ("workspace + TI map at 1 mm (2.08 M grid points)", lambda: g.workspace(1.0), None),
    ]
    print("| call | fastest | median |")
    print("|---|---|---|")
    for name, f, per in rows:
        fastest, median = timed(f, 5 if per != 1 else 20000)
        if per:
            print(f"| {name} | {fastest / per * 1e9:.1f} ns/point | {median / per * 1e9:.1f} ns/point |")
        else:
            print(f"| {name} | {fastest * 1e3:.1f} ms | {median * 1e3:.1f} ms |")


if __name__ == "__main__":
    main()
