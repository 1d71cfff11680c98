"""Workspace and TI maps as numpy grids, against the operation-safety paper's figures as the
Rust tests check them."""

import numpy as np
import pytest

import nurse


def test_ti_figures_of_the_operation_safety_paper(geometry, nurse_ctl):
    m = geometry.workspace(2.0)
    assert m.reachable.shape == m.ti.shape == (len(m.y_mm), len(m.x_mm))
    assert 0.75 < m.ti_ge_0_8_fraction < 0.77
    assert m.bounds_mm[0] == -720.0 and m.bounds_mm[1] == 720.0 and m.bounds_mm[3] == 900.0
    assert m.points == int(m.reachable.sum())
    ti = m.ti[m.reachable]
    assert np.isfinite(ti).all() and np.isnan(m.ti[~m.reachable]).all()
    assert np.mean(ti >= 0.8) == pytest.approx(m.ti_ge_0_8_fraction)
    status, doc = nurse_ctl("workspace", "--step", 2)
    assert status == 0
    flat = {k: v for k, v in doc.items() if isinstance(v, (int, float))}
    for key, value in flat.items():
        if hasattr(m, key):
            assert getattr(m, key) == pytest.approx(value), key


def test_map_points_agree_with_inverse(geometry):
    m = geometry.workspace(10.0, window=(-300.0, 300.0, 100.0, 700.0))
    xx, yy = np.meshgrid(m.x_mm, m.y_mm)
    q = geometry.inverse(np.stack([xx, yy], axis=-1), strict=False)
    np.testing.assert_array_equal(np.isfinite(q[..., 0]), m.reachable)
    np.testing.assert_allclose(q[..., 0][m.reachable], m.theta1_rad[m.reachable])
    names = np.asarray(m.limit_names)
    assert set(names[m.limit[~m.reachable]]) <= set(nurse.LIMIT_NAMES)
    assert (m.limit[m.reachable] == -1).all()


def test_bad_step_is_a_value_error(geometry):
    with pytest.raises(ValueError):
        geometry.workspace(0.0)
