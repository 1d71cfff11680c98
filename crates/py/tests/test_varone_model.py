"""nurse.varone's model functions against the Rust results they wrap and against numpy: the
Jacobian against finite differences of fk, the dynamics terms against the identities of a
Lagrangian model, and the 5-DoF chain against NURSE's F plus VARONE's own chain. Angles are
anatomical ([pronosupination, deviation, flexion], 0 at neutral)."""

import math

import numpy as np
import pytest

import nurse

#: Postures over the wrist's range (deg): deviation -30 (ulnar) to +20 (radial).
POSTURES_DEG = [(0.0, 0.0, 0.0), (20.0, -15.0, 36.8), (-40.0, 20.0, -20.0), (80.0, -30.0, 60.0)]


def test_jacobian_is_the_derivative_of_fk():
    q = np.radians(POSTURES_DEG)
    j = nurse.varone.jacobian(q)
    assert j["linear"].shape == (len(q), 3, 3) and j["angular"].shape == (len(q), 3, 3)
    h = 1e-6
    for k in range(3):
        step = np.zeros(3)
        step[k] = h
        fd = (nurse.varone.fk(q + step)["position_mm"] - nurse.varone.fk(q - step)["position_mm"]) / (2 * h)
        np.testing.assert_allclose(j["linear"][:, :, k], fd, atol=1e-6)
    # The angular columns are the unit joint axes; at neutral they are orthogonal (the
    # deviation zero's decision), so J_w is a rotation there.
    np.testing.assert_allclose(np.linalg.norm(j["angular"], axis=1), 1.0, atol=1e-14)
    w0 = j["angular"][0]
    np.testing.assert_allclose(w0.T @ w0, np.eye(3), atol=1e-14)
    # Over the wrist's range the axes stay far from the lock: condition <= sqrt(3).
    assert (np.linalg.cond(j["angular"]) <= math.sqrt(3.0) + 1e-9).all()


def test_dynamics_terms_obey_the_lagrangian_identities():
    q = np.radians(POSTURES_DEG)
    rng = np.random.default_rng(5)
    w = rng.uniform(-1.5, 1.5, q.shape)
    d = nurse.varone.dynamics(q, w)
    m = d["mass_kg_mm2"]
    assert m.shape == (len(q), 3, 3) and d["velocity_nmm"].shape == (len(q), 3)
    np.testing.assert_allclose(m, np.swapaxes(m, 1, 2), rtol=1e-12, atol=1e-9)
    assert (np.linalg.eigvalsh(m) > 0.0).all()
    # At rest there is no velocity coupling, and it is quadratic in the rates.
    still = nurse.varone.dynamics(q)
    np.testing.assert_array_equal(still["velocity_nmm"], 0.0)
    np.testing.assert_allclose(still["mass_kg_mm2"], m, rtol=1e-15)
    twice = nurse.varone.dynamics(q, 2.0 * w)["velocity_nmm"]
    np.testing.assert_allclose(twice, 4.0 * d["velocity_nmm"], rtol=1e-9, atol=1e-12)
    # Power of the coupling: q'^T V = 1/2 q'^T dM/dt q' (N mm: M q'' is 1e-3 N mm per kg mm^2/s^2),
    # dM/dt by central differences along q'.
    h = 1e-6
    dm = (nurse.varone.dynamics(q + h * w)["mass_kg_mm2"] - nurse.varone.dynamics(q - h * w)["mass_kg_mm2"]) / (2 * h)
    power = np.einsum("ni,ni->n", w, d["velocity_nmm"])
    expected = 0.5 * np.einsum("ni,nij,nj->n", w, dm, w) * 1e-3
    np.testing.assert_allclose(power, expected, rtol=1e-5, atol=1e-9)
    # The grip on the pronosupination axis: gravity has little lever about it at neutral.
    p = np.radians(np.stack([np.linspace(-90.0, 90.0, 19), np.zeros(19), np.zeros(19)], axis=-1))
    g = nurse.varone.dynamics(p)["gravity_nmm"]
    assert np.abs(g[:, 0]).max() < 50.0


def test_the_5_dof_chain_is_f_plus_the_wrist():
    nurse_geometry = nurse.Geometry.prototype()
    motors = nurse_geometry.inverse([[0.0, 424.0], [100.0, 500.0], [-150.0, 380.0], [50.0, 300.0]])
    wrist = np.radians(POSTURES_DEG)
    q = np.concatenate([motors, wrist], axis=-1)
    chain = nurse.varone.on_nurse(q)
    f = nurse_geometry.forward_f(motors)
    alone = nurse.varone.fk(wrist)
    np.testing.assert_allclose(chain["position_mm"][:, :2], f + alone["position_mm"][:, :2], atol=1e-9)
    np.testing.assert_allclose(chain["position_mm"][:, 2], alone["position_mm"][:, 2], atol=1e-12)
    np.testing.assert_allclose(chain["rotation"], alone["rotation"], atol=1e-15)
    assert chain["linear"].shape == (4, 3, 5) and chain["angular"].shape == (4, 3, 5)
    # The wrist's columns are its own Jacobian; the motors only translate F in the table plane.
    j = nurse.varone.jacobian(wrist)
    np.testing.assert_allclose(chain["linear"][:, :, 2:], j["linear"], atol=1e-12)
    np.testing.assert_allclose(chain["angular"][:, :, 2:], j["angular"], atol=1e-15)
    np.testing.assert_array_equal(chain["angular"][:, :, :2], 0.0)
    np.testing.assert_array_equal(chain["linear"][:, 2, :2], 0.0)
    # And the whole linear Jacobian is the derivative of the position.
    h = 1e-6
    for k in range(5):
        step = np.zeros(5)
        step[k] = h
        fd = (nurse.varone.on_nurse(q + step)["position_mm"] - nurse.varone.on_nurse(q - step)["position_mm"]) / (2 * h)
        np.testing.assert_allclose(chain["linear"][:, :, k], fd, atol=1e-5)


def test_the_5_dof_chain_refuses_what_nurse_refuses():
    bad = np.radians([[40.0, 120.0, 0.0, 0.0, 0.0]])
    with pytest.raises(nurse.UnreachableError) as e:
        nurse.varone.on_nurse(bad)
    assert e.value.index == (0,)
    loose = nurse.varone.on_nurse(bad, strict=False)
    assert np.isnan(loose["position_mm"]).all()
    with pytest.raises(ValueError):
        nurse.varone.on_nurse(np.zeros((2, 3)))
