"""Shared Kalman steps: agree with filterpy, batch correctly, and zero-innovation update == update."""

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter, KalmanFilter

from ptz_core import kalman
from ptz_core.motion import MotionModel


def _spd(rng, n, batch=()):
    A = rng.normal(size=(*batch, n, n))
    return A @ np.swapaxes(A, -1, -2) + n * np.eye(n)


def test_predict_update_match_filterpy():
    rng = np.random.default_rng(1)
    m = MotionModel("PV", q=0.5)
    x0 = rng.normal(size=6)
    P0 = _spd(rng, 6)
    kf = KalmanFilter(dim_x=6, dim_z=3)
    kf.x = x0.copy()
    kf.P = P0.copy()
    kf.F = m.F(0.1)
    kf.Q = m.Q(0.1)
    kf.predict()
    x, P = kalman.predict(x0, P0, m.F(0.1), m.Q(0.1))
    np.testing.assert_allclose(x, kf.x, rtol=1e-12)
    np.testing.assert_allclose(P, kf.P, rtol=1e-12)
    H = rng.normal(size=(2, 6))
    R = _spd(rng, 2)
    z = rng.normal(size=2)
    ekf = ExtendedKalmanFilter(dim_x=6, dim_z=2)
    ekf.x = x.copy()
    ekf.P = P.copy()
    ekf.update(z, HJacobian=lambda _x: H, Hx=lambda xx: H @ xx, R=R)
    x1, P1, _y, S = kalman.update(x, P, z, H @ x, H, R)
    np.testing.assert_allclose(x1, ekf.x, rtol=1e-9)
    np.testing.assert_allclose(P1, ekf.P, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(S, H @ P @ H.T + R, rtol=1e-12)


def test_batched_equals_loop_and_zero_innovation():
    rng = np.random.default_rng(2)
    B = (4, 5)
    P = _spd(rng, 6, B)
    H = rng.normal(size=(*B, 2, 6))
    R = _spd(rng, 2, B)
    x = rng.normal(size=(*B, 6))
    z = rng.normal(size=(*B, 2))
    x1, P1, _, _ = kalman.update(x, P, z, np.zeros((*B, 2)), H, R)
    Pc = kalman.update_covariance(P, H, R)
    np.testing.assert_allclose(Pc, P1, rtol=1e-8, atol=1e-10)
    for i in range(B[0]):
        for j in range(B[1]):
            xi, Pi, _, _ = kalman.update(x[i, j], P[i, j], z[i, j], np.zeros(2), H[i, j], R[i, j])
            np.testing.assert_allclose(x1[i, j], xi, rtol=1e-10)
            np.testing.assert_allclose(P1[i, j], Pi, rtol=1e-10)
    # a covariance update always shrinks (or keeps) uncertainty
    assert np.all(np.trace(Pc, axis1=-2, axis2=-1) < np.trace(P, axis1=-2, axis2=-1))


def test_success_probability_mixture_eq31():
    rng = np.random.default_rng(3)
    P = _spd(rng, 6, (3,))
    H = rng.normal(size=(3, 2, 6))
    R = _spd(rng, 2, (3,))
    ms = np.array([0.0, 0.4, 1.0])
    Pm = kalman.update_covariance(P, H, R, success_prob=ms)
    Pplus = kalman.update_covariance(P, H, R)
    np.testing.assert_allclose(Pm[0], P[0], rtol=1e-12)
    np.testing.assert_allclose(Pm[1], 0.4 * Pplus[1] + 0.6 * P[1], rtol=1e-10)
    np.testing.assert_allclose(Pm[2], Pplus[2], rtol=1e-12)


def test_sequential_updates_equal_stacked_update():
    """Eq. 20-28: sequential per-sensor updates equal one stacked update for independent sensors."""
    rng = np.random.default_rng(4)
    P = _spd(rng, 6)
    x = rng.normal(size=6)
    H1, H2 = rng.normal(size=(2, 6)), rng.normal(size=(3, 6))
    R1, R2 = _spd(rng, 2), _spd(rng, 3)
    z1, z2 = rng.normal(size=2), rng.normal(size=3)
    xa, Pa, _, _ = kalman.update(x, P, z1, H1 @ x, H1, R1)
    xa, Pa, _, _ = kalman.update(xa, Pa, z2, H2 @ xa, H2, R2)
    H = np.vstack([H1, H2])
    R = np.zeros((5, 5))
    R[:2, :2], R[2:, 2:] = R1, R2
    xb, Pb, _, _ = kalman.update(x, P, np.concatenate([z1, z2]), H @ x, H, R)
    np.testing.assert_allclose(xa, xb, rtol=1e-9)
    np.testing.assert_allclose(Pa, Pb, rtol=1e-9, atol=1e-12)


def test_mahalanobis_and_nees():
    S = np.diag([4.0, 9.0])
    assert kalman.mahalanobis_sq(np.array([2.0, 3.0]), S) == 2.0
    assert kalman.nees(np.zeros(2), np.array([2.0, 0.0]), S) == 1.0


def test_batch_last_covariance_steps_equal_general_ones():
    """The metric's specialised batch-last predict / position-only update equal predict /
    update_covariance with the padded H = [J 0] and R = r I (also with ms = 0 and ms = None)."""
    rng = np.random.default_rng(7)
    m = MotionModel("PV", q=0.7)
    E = 9
    P = _spd(rng, 6, (E,))
    J = rng.normal(scale=200.0, size=(E, 2, 3))
    r = rng.uniform(0.5, 20.0, size=E)
    ms = rng.uniform(0.0, 1.0, size=E)
    ms[0] = 0.0
    H = np.zeros((E, 2, 6))
    H[..., m.position_index] = J
    R = r[:, None, None] * np.eye(2)
    P_bl = np.ascontiguousarray(np.moveaxis(P, 0, -1))
    J_bl = np.moveaxis(J, 0, -1)
    for prob in (ms, None):
        want = kalman.update_covariance(P, H, R, success_prob=prob)
        got = np.moveaxis(kalman.update_covariance_position_batch_last(P_bl, J_bl, r, prob), -1, 0)
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10)
        assert np.all(got == np.swapaxes(got, -1, -2))  # exactly symmetric
    got0 = kalman.update_covariance_position_batch_last(P_bl, J_bl, r, ms)[..., 0]
    np.testing.assert_allclose(got0, P[0], rtol=1e-13)  # ms = 0: no change
    # position given as an index array (MotionModel.position_index) works the same as the slice
    a = kalman.update_covariance_position_batch_last(P_bl, J_bl, r, ms, m.position_index)
    np.testing.assert_allclose(a, kalman.update_covariance_position_batch_last(P_bl, J_bl, r, ms))
    F, Q = m.F(1.0), m.Q(1.0)
    _, want_p = kalman.predict(np.zeros(6), P, F, Q)
    got_p = np.moveaxis(kalman.predict_covariance_batch_last(P_bl, F, Q), -1, 0)
    np.testing.assert_allclose(got_p, want_p, rtol=1e-12, atol=1e-12)


def test_batch_last_direct_position_update_equals_stacked_gps_update():
    """GPS (H = [I 0], diagonal R): the sequential scalar form equals the stacked 3-D update."""
    rng = np.random.default_rng(8)
    m = MotionModel("PV", q=0.3)
    E = 5
    P = _spd(rng, 6, (E,))
    var = rng.uniform(0.5, 9.0, size=(E, 3))
    Hg = m.H_from_position(np.eye(3))
    want = kalman.update_covariance(P, Hg, var[:, :, None] * np.eye(3))
    P_bl = np.ascontiguousarray(np.moveaxis(P, 0, -1))
    got = np.moveaxis(kalman.update_covariance_direct_batch_last(P_bl, var.T), -1, 0)
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)
    assert np.all(np.diagonal(got, axis1=-2, axis2=-1)[:, :3] < np.diagonal(P, axis1=-2, axis2=-1)[:, :3])


def test_covariance_batch_lanes_do_not_depend_on_their_neighbours():
    """CovarianceBatch (the metric's in-place steps) equals the *_batch_last functions bit for bit, and a
    lane's result is the same whatever the batch's size and order (its lanes are padded so BLAS runs
    every lane of the predict with one kernel): the planner's metric values do not depend on what
    else is evaluated with them."""
    rng = np.random.default_rng(9)
    m = MotionModel("PV", q=0.7)
    F, Q = m.F(1.0), m.Q(1.0)
    E = 203  # not a multiple of the lane alignment
    P = np.ascontiguousarray(np.moveaxis(_spd(rng, 6, (E,)), 0, -1))
    J = rng.normal(scale=200.0, size=(2, 3, E))
    r = rng.uniform(0.5, 20.0, size=E)
    ms = rng.uniform(0.0, 1.0, size=E)
    var = rng.uniform(0.5, 4.0, size=(3, E))

    def steps(idx):
        b = kalman.CovarianceBatch(P[..., idx], F, Q)
        for _ in range(3):
            b.predict()
            b.update_position(J[..., idx], r[idx], ms[idx])
            b.update_direct(var[:, idx])
        return b.P.copy()

    full = steps(np.arange(E))
    perm = rng.permutation(E)
    assert np.array_equal(steps(perm), full[..., perm])
    assert np.array_equal(steps(perm[:37]), full[..., perm[:37]])
    b = kalman.CovarianceBatch(P, F, Q)
    b.predict()
    assert np.array_equal(b.P, kalman.predict_covariance_batch_last(P, F, Q))
    b.update_position(J, r, ms)
    predicted = kalman.predict_covariance_batch_last(P, F, Q)
    want = kalman.update_covariance_position_batch_last(predicted, J, r, ms)
    assert np.array_equal(b.P, want)
    # a lane with ms = 0, J = 0 (the metric's idle lanes) or an infinite GPS variance is left as it is
    before = b.P.copy()
    b.update_position(np.zeros_like(J), np.ones(E), np.zeros(E))
    b.update_direct(np.full((3, E), np.inf))
    assert np.array_equal(b.P, before)
