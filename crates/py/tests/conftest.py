"""Shared fixtures: the Agg backend, nurse-ctl for reference values, and simulated runs
made once per test session (the simulated device runs faster than real time, but not free)."""

import json
import os
import shutil
import subprocess
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest

import nurse


def _nurse_ctl():
    """The nurse-ctl binary: $NURSE_CTL (scripts/test sets it), else one on PATH."""
    path = os.environ.get("NURSE_CTL") or shutil.which("nurse-ctl")
    return path if path and Path(path).exists() else None


@pytest.fixture(scope="session")
def nurse_ctl():
    """Runs `nurse-ctl --json ARGS...` and returns (exit status, parsed stdout)."""
    path = _nurse_ctl()
    if path is None:
        pytest.skip("nurse-ctl not built: set NURSE_CTL (scripts/test does)")

    def run(*args):
        out = subprocess.run([path, "--json", *map(str, args)], capture_output=True, text=True, check=False)
        return out.returncode, json.loads(out.stdout) if out.stdout.strip() else None

    return run


@pytest.fixture(scope="session")
def geometry():
    return nurse.Geometry.prototype()


@pytest.fixture(scope="session")
def figure_eight_run(tmp_path_factory):
    """One figure eight on the simulated device."""
    return nurse.simulate_exercise("figure-eight", data_dir=tmp_path_factory.mktemp("fig8"))


@pytest.fixture(scope="session")
def repeatability_run(tmp_path_factory):
    """A short ISO 9283 test: 3 visits of each critical position."""
    return nurse.simulate_repeatability(data_dir=tmp_path_factory.mktemp("iso"), cycles=3)


#: The settings of the Rust golden VARONE run (crates/sim/tests/varone_golden.rs): flexion at
#: level 6 for two periods, a seeded noisy IMU.
VARONE_GOLDEN = dict(motion="flexion", level=6, duration_s=6.3, noise_deg=0.2, gyro_noise_deg_s=1.0, seed=2024)


@pytest.fixture(scope="session")
def varone_run():
    """The golden VARONE run, simulated in process."""
    return nurse.varone.simulate(**VARONE_GOLDEN)


@pytest.fixture(scope="session")
def varone_assessment(varone_run):
    """The assessment of the golden run's IMU stream."""
    r = varone_run
    return nurse.varone.assess(r["t_s"], r["imu_quaternion"], r["imu_rate_rad_s"], motion=r["motion"])
