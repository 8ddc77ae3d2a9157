"""Motion models: Table I of Ilie & Welch 2012 and Q as the integral of the continuous model (Eq. 5)."""

import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.linalg import expm

from ptz_core.motion import MotionModel


def _q_numeric(model: MotionModel, dt: float) -> np.ndarray:
    """Eq. 5 by quadrature: Q = int_0^dt e^{Ac t} Qc e^{Ac^T t} dt."""
    n = model.state_dim
    A = model.n_axes
    Ac = np.zeros((n, n))
    for d in range(model.n_derivs - 1):
        Ac[d * A : (d + 1) * A, (d + 1) * A : (d + 2) * A] = np.eye(A)
    Qc = np.zeros((n, n))
    k = model.n_derivs - 1
    Qc[k * A : (k + 1) * A, k * A : (k + 1) * A] = np.diag(model.q)
    val, _ = quad_vec(lambda t: expm(Ac * t) @ Qc @ expm(Ac * t).T, 0.0, dt)
    return val, expm(Ac * dt)


@pytest.mark.parametrize("order", ["P", "PV", "PVA"])
def test_q_and_f_match_continuous_model(order):
    m = MotionModel(order, q=[0.7, 1.3, 0.2])
    Qn, Fn = _q_numeric(m, 0.37)
    np.testing.assert_allclose(m.Q(0.37), Qn, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(m.F(0.37), Fn, rtol=1e-12, atol=1e-14)


def test_table1_pv_entries_and_layout():
    m = MotionModel("PV", q=2.0)
    dt = 0.5
    Q = m.Q(dt)
    assert m.state_dim == 6
    assert Q[0, 0] == pytest.approx(2.0 * dt**3 / 3)
    assert Q[0, 3] == pytest.approx(2.0 * dt**2 / 2)
    assert Q[3, 3] == pytest.approx(2.0 * dt)
    assert Q[0, 1] == 0.0  # axes independent
    F = m.F(dt)
    x = np.array([1.0, 2.0, 3.0, 0.1, -0.2, 0.0])
    np.testing.assert_allclose(F @ x, [1.05, 1.9, 3.0, 0.1, -0.2, 0.0])


def test_table1_pva_entries():
    m = MotionModel("PVA", q=1.0, n_axes=1)
    dt = 0.8
    np.testing.assert_allclose(
        m.Q(dt),
        [[dt**5 / 20, dt**4 / 8, dt**3 / 6], [dt**4 / 8, dt**3 / 3, dt**2 / 2], [dt**3 / 6, dt**2 / 2, dt]],
    )


def test_batched_dt():
    m = MotionModel("PV", q=1.0)
    dts = np.array([[0.1, 0.2], [0.3, 0.4]])
    Fb, Qb = m.F(dts), m.Q(dts)
    assert Fb.shape == (2, 2, 6, 6) and Qb.shape == (2, 2, 6, 6)
    np.testing.assert_allclose(Qb[1, 0], m.Q(0.3))
    np.testing.assert_allclose(Fb[0, 1], m.F(0.2))


def test_ground_plane_keeps_z_fixed():
    m = MotionModel("PV", q=1.0, ground_plane_z=0.9)
    x = m.initial_state([1.0, 2.0, 5.0], [1.0, 0.0, 3.0])
    assert x[2] == 0.9 and x[5] == 0.0
    F, Q = m.F(1.0), m.Q(1.0)
    x1 = F @ x
    assert x1[2] == pytest.approx(0.9) and x1[0] == pytest.approx(2.0)
    assert Q[2, 2] == 0.0 and Q[5, 5] == 0.0
    H = m.H_from_position(np.ones((2, 3)))
    assert H.shape == (2, 6) and np.all(H[:, 2] == 0)
    P = m.initial_covariance(np.eye(3))
    assert P[2, 2] == pytest.approx(0.05**2) and P[5, 5] == 0.0


def test_bad_order_and_q():
    with pytest.raises(ValueError):
        MotionModel("CV")
    with pytest.raises(ValueError):
        MotionModel("PV", q=-1.0)


def test_vertical_random_walk_keeps_the_pv_layout_but_z_has_no_velocity():
    """z follows the P model (Q = q dt) inside the PV state; vz stays 0 with a constant sigma and never
    moves z, so a wrong vertical velocity cannot carry a track up or down."""
    m = MotionModel("PV", q=[1.0, 1.0, 0.01], vertical_random_walk_sigma_v_m_s=0.05)
    F, Q = m.F(0.5), m.Q(0.5)
    assert F.shape == Q.shape == (6, 6)
    assert F[2, 5] == 0.0 and F[5, 5] == 0.0 and F[2, 2] == 1.0
    assert F[0, 3] == 0.5  # x, y unchanged: PV
    assert np.isclose(Q[2, 2], 0.01 * 0.5) and np.isclose(Q[5, 5], 0.05**2) and Q[2, 5] == 0.0
    x = m.initial_state([1.0, 2.0, 0.9], [0.5, 0.0, 1.0])
    assert x[5] == 0.0
    P = m.initial_covariance(np.eye(3) * 0.1)
    for _ in range(20):
        x, P = F @ x, F @ P @ F.T + Q
    assert np.isclose(x[2], 0.9) and np.isclose(P[5, 5], 0.05**2)
    assert np.all(np.linalg.eigvalsh(P) > 0)
    with pytest.raises(ValueError):
        MotionModel("PVA", vertical_random_walk_sigma_v_m_s=0.05)
