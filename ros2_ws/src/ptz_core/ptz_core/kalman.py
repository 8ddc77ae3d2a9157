"""Batched Kalman filter steps shared by the tracker and the planner's metric.

Ilie & Welch 2012, section 3.2: predict (Eq. 15-16), EKF correct (Eq. 17-19), the sequential
per-sensor form (Eq. 20-28: call ``update`` once per sensor, feeding each output into the next), and
the zero-innovation covariance update of the metric (Eq. 29, with the success-probability mixture of
Eq. 31).  Every function broadcasts over leading batch dimensions ``...`` with plain ``np.matmul``
and ``np.linalg.solve`` on stacked arrays: no per-item Python loops, so the planner can evaluate
thousands of (plan, step, point) covariances in one call.

Shapes: x (..., n), P (..., n, n), z / z_pred (..., m), H (..., m, n), R (..., m, m).
The ``*_batch_last`` variants are the metric's hot path: the same covariance steps with the batch on
the last axis (P (n, n, E)), specialised to the planner's measurements (see their docstrings).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def _sym(P: np.ndarray) -> np.ndarray:
    return 0.5 * (P + np.swapaxes(P, -1, -2))


def predict(x: ArrayLike, P: ArrayLike, F: ArrayLike, Q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Time update: x- = F x (Eq. 15), P- = F P F^T + Q (Eq. 16).  Returns (x (..., n), P (..., n, n))."""
    x = np.asarray(x, dtype=float)
    P = np.asarray(P, dtype=float)
    F = np.asarray(F, dtype=float)
    x_new = np.matmul(F, x[..., None])[..., 0]
    P_new = np.matmul(np.matmul(F, P), np.swapaxes(F, -1, -2)) + Q
    return x_new, _sym(P_new)


def innovation_covariance(P: ArrayLike, H: ArrayLike, R: ArrayLike) -> np.ndarray:
    """S = H P H^T + R (the bracket of Eq. 17), (..., m, m)."""
    H = np.asarray(H, dtype=float)
    return _sym(np.matmul(np.matmul(H, P), np.swapaxes(H, -1, -2)) + R)


def gain(P: ArrayLike, H: ArrayLike, S: ArrayLike) -> np.ndarray:
    """Kalman gain K = P H^T S^-1 (Eq. 17), (..., n, m)."""
    P = np.asarray(P, dtype=float)
    H = np.asarray(H, dtype=float)
    PHt = np.matmul(P, np.swapaxes(H, -1, -2))  # (..., n, m)
    return np.matmul(PHt, inv_spd(S))


def inv_spd(S: ArrayLike) -> np.ndarray:
    """Inverse of symmetric positive-definite (..., m, m) matrices; closed form for m <= 2 (fast path)."""
    S = np.asarray(S, dtype=float)
    m = S.shape[-1]
    if m == 1:
        return 1.0 / S
    if m == 2:
        a, b, c, d = S[..., 0, 0], S[..., 0, 1], S[..., 1, 0], S[..., 1, 1]
        det = a * d - b * c
        out = np.empty_like(S)
        out[..., 0, 0] = d / det
        out[..., 0, 1] = -b / det
        out[..., 1, 0] = -c / det
        out[..., 1, 1] = a / det
        return out
    return np.linalg.inv(S)


def update(
    x: ArrayLike, P: ArrayLike, z: ArrayLike, z_pred: ArrayLike, H: ArrayLike, R: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """EKF correct step (Eq. 17-19) about the linearisation z ~ z_pred + H (x' - x).

    Returns (x+ (..., n), P+ (..., n, n), innovation y = z - z_pred (..., m), S (..., m, m)).
    The covariance is Eq. 19 in its symmetric form P - K S K^T (= (I - KH) P for the optimal gain),
    symmetrised; ``update_covariance`` is the same expression, so tracker and planner agree.
    """
    x = np.asarray(x, dtype=float)
    P = np.asarray(P, dtype=float)
    H = np.asarray(H, dtype=float)
    y = np.asarray(z, dtype=float) - np.asarray(z_pred, dtype=float)
    # one product P H^T serves S, K and the covariance (K S K^T = K (P H^T)^T for K = P H^T S^-1)
    PHt = np.matmul(P, np.swapaxes(H, -1, -2))  # (..., n, m)
    S = _sym(np.matmul(H, PHt) + R)
    K = np.matmul(PHt, inv_spd(S))
    x_new = x + np.matmul(K, y[..., None])[..., 0]
    P_new = P - np.matmul(K, np.swapaxes(PHt, -1, -2))
    return x_new, _sym(P_new), y, S


def update_covariance(
    P: ArrayLike, H: ArrayLike, R: ArrayLike, success_prob: ArrayLike | None = None
) -> np.ndarray:
    """Zero-innovation covariance update of the metric (Eq. 29 keeps x; Eq. 19 / Eq. 31 for P).

    P (..., n, n), H (..., m, n), R (..., m, m) -> P+ (..., n, n) = P - ms K H P, with ms the
    measurement success probability (..., ) (None: 1, i.e. plain Eq. 19).  Uses the same gain as
    ``update``; for ms = 1 the result equals ``update``'s covariance up to round-off.
    """
    P = np.asarray(P, dtype=float)
    H = np.asarray(H, dtype=float)
    S = innovation_covariance(P, H, R)
    K = gain(P, H, S)
    KHP = np.matmul(K, np.matmul(H, P))
    if success_prob is not None:
        KHP = np.asarray(success_prob, dtype=float)[..., None, None] * KHP
    return _sym(P - KHP)


def transition_operator(F: ArrayLike) -> np.ndarray:
    """F (x) F (n^2, n^2): vec(F P F^T) = (F (x) F) vec(P) for row-major vec (the batch-last predict)."""
    F = np.asarray(F, dtype=float)
    return np.kron(F, F)


def _transpose_rows(n: int) -> np.ndarray:
    """Row of (j, i) for row (i, j) of a row-major (n^2, E) covariance view (cached per n)."""
    perm = _TRANSPOSE_ROWS.get(n)
    if perm is None:
        perm = _TRANSPOSE_ROWS[n] = np.arange(n * n).reshape(n, n).T.reshape(-1)
    return perm


_TRANSPOSE_ROWS: dict[int, np.ndarray] = {}

#: columns per BLAS product of the batch-last predict: OpenBLAS runs a GEMM single-threaded while
#: M N K <= 4 * 65536, i.e. up to 202 columns for a 6-state filter's (36, 36) operator
PREDICT_CHUNK = 192
#: CovarianceBatch pads its lanes to a multiple of this: a GEMM computes its last columns (past a
#: multiple of its kernel's width, 4 to 16) with an edge kernel that rounds differently
LANE_ALIGN = 16


def predict_covariance_batch_last(
    P: ArrayLike, F: ArrayLike, Q: ArrayLike, F_kron: np.ndarray | None = None
) -> np.ndarray:
    """Time update of the covariance alone, P- = F P F^T + Q (Eq. 16), in the batch-last layout.

    P (n, n, E) -> (n, n, E), exactly symmetric; F, Q (n, n) shared by the batch; F_kron the
    precomputed ``transition_operator(F)`` (optional).  The same result as ``predict``'s P up to
    round-off.  Why batch-last: the planner's metric steps a few tens to thousands of filters per
    tick, and with the batch on the last axis the whole predict is one BLAS product of the
    (n^2, n^2) operator with the (n^2, E) covariances, and the updates below run on lanes.
    (CovarianceBatch.predict, on a copy of P.)
    """
    batch = CovarianceBatch(P, F, Q, F_kron)
    batch.predict()
    return np.ascontiguousarray(batch.P)


def update_covariance_position_batch_last(
    P: ArrayLike,
    J: ArrayLike,
    r_var: ArrayLike,
    success_prob: ArrayLike | None = None,
    position_index: slice | np.ndarray = slice(0, 3),
) -> np.ndarray:
    """``update_covariance`` (Eq. 29, Eq. 31) specialised to a 2-D measurement of the position only.

    H = [J 0] with the (2, 3) image Jacobian J in the position columns and R = r_var * I_2 (px^2),
    in the batch-last layout: P (n, n, E), J (2, 3, E), r_var (E,), success_prob (E,) or None
    -> P+ (n, n, E) = P - ms P H^T S^-1 H P, exactly symmetric (CovarianceBatch.update_position, on
    a copy of P).  Equal to ``update_covariance`` with the padded H to round-off
    (tests/core/test_kalman.py).
    """
    batch = CovarianceBatch(P, position_index=position_index)
    batch.update_position(J, r_var, success_prob)
    return np.ascontiguousarray(batch.P)


def update_covariance_direct_batch_last(
    P: ArrayLike, var: ArrayLike, position_index: slice | np.ndarray = slice(0, 3)
) -> np.ndarray:
    """``update_covariance`` for a direct measurement of the position (GPS: H = [I 0]) with a
    diagonal R = diag(var), batch-last: P (n, n, E), var (m, E) per-axis variances -> P+ (n, n, E)
    (CovarianceBatch.update_direct, on a copy of P)."""
    batch = CovarianceBatch(P, position_index=position_index)
    batch.update_direct(var)
    return np.ascontiguousarray(batch.P)


class CovarianceBatch:
    """The covariances of E independent filters, batch-last P (n, n, E), stepped in place: the
    metric's inner loop (the ``*_batch_last`` functions above run one step on a copy).

    Why in place: the steps are a few passes of arithmetic over P, and a fresh temporary of a few
    hundred kB per pass (its allocation and first-touch page faults) cost as much again; the work
    arrays here are allocated once per batch.  Every step is exactly symmetric and each lane's
    arithmetic does not depend on the others.
    """

    def __init__(
        self,
        P: ArrayLike,
        F: ArrayLike | None = None,
        Q: ArrayLike | None = None,
        F_kron: np.ndarray | None = None,
        position_index: slice | np.ndarray = slice(0, 3),
    ) -> None:
        P = np.asarray(P, dtype=float)
        n, _, E = P.shape
        self.n, self.E = n, E
        # lanes padded to a multiple of LANE_ALIGN (identity covariances, never read): BLAS computes
        # every lane with the same kernel, so a lane's predict does not depend on where it sits
        Ep = -(-E // LANE_ALIGN) * LANE_ALIGN
        self._P = np.empty((n, n, Ep))
        self._P[..., E:] = np.eye(n)[..., None]
        self._P[..., :E] = P
        self.Q = None if Q is None else np.asarray(Q, dtype=float).reshape(n * n, 1)
        self.F_kron = F_kron if F_kron is not None or F is None else transition_operator(F)
        self.pos = position_index
        self._X = np.empty((n, n, Ep))
        self._X2 = np.empty((n, n, Ep))
        self._U = np.empty((n, 2, E))
        self._S = np.empty((2, 2, E))
        self._v = np.empty((n, E))

    @property
    def P(self) -> np.ndarray:
        """The covariances (n, n, E) (a view)."""
        return self._P[..., : self.E]

    def predict(self) -> None:
        """P- = F P F^T + Q (Eq. 16): one BLAS product of the (n^2, n^2) operator per at most
        PREDICT_CHUNK lanes (OpenBLAS multi-threads larger ones, which on a busy machine costs
        milliseconds per call instead of tens of microseconds), then (P^T + P) / 2 + Q."""
        assert self.F_kron is not None and self.Q is not None, "predict needs F and Q"
        n, E = self.n, self._P.shape[2]
        P2 = self._P.reshape(n * n, E)
        prod = self._X.reshape(n * n, E)
        if E <= PREDICT_CHUNK:
            np.matmul(self.F_kron, P2, out=prod)
        else:
            for s in range(0, E, PREDICT_CHUNK):
                np.matmul(self.F_kron, P2[:, s : s + PREDICT_CHUNK], out=prod[:, s : s + PREDICT_CHUNK])
        np.take(prod, _transpose_rows(n), axis=0, out=P2)
        P2 += prod
        P2 *= 0.5
        P2 += self.Q

    def update_position(self, J: ArrayLike, r_var: ArrayLike, success_prob: ArrayLike | None = None) -> None:
        """The zero-innovation update of a 2-D image measurement of the position (Eq. 29, Eq. 31),
        H = [J 0], R = r_var I_2: J (2, 3, E) px/m, r_var (E,) px^2, success_prob (E,) or None.

        U = P H^T = P[:, pos] J^T, S = J P_pp J^T + R is 2x2, and with its Cholesky factor S = C C^T,
        K S K^T = U S^-1 U^T = v0 v0^T + v1 v1^T for V = U C^-T (the two image coordinates as
        sequential scalar updates), so P - ms (v0 v0^T + v1 v1^T) needs no inverse and no
        symmetrisation.  A lane with ms = 0, J = 0 and r_var > 0 is left unchanged bit for bit.
        """
        P, U = self.P, self._U
        J = np.asarray(J, dtype=float)
        r = np.asarray(r_var, dtype=float)
        pos = self.pos
        np.einsum("ije,kje->ike", P[:, pos], J, out=U)  # (n, 2, E): P H^T
        S = np.einsum("kie,ile->kle", J, U[pos], out=self._S)  # (2, 2, E): J P_pp J^T
        ia = 1.0 / (S[0, 0] + r)  # 1 / S_00
        b = S[0, 1]  # = S_10 (J P_pp J^T is symmetric)
        l2 = S[1, 1] + r - b * b * ia  # Schur complement: S_11 - S_01^2 / S_00
        w0, w1 = ia, 1.0 / l2
        if success_prob is not None:
            ms = np.asarray(success_prob, dtype=float)
            w0, w1 = ms * w0, ms * w1
        v0, v1 = U[:, 0], U[:, 1]
        tmp = np.multiply(b * ia, v0, out=self._v)
        v1 -= tmp
        v1 *= np.sqrt(w1)  # (U_1 - (b / S_00) U_0) sqrt(w1)
        v0 *= np.sqrt(w0)
        X, X2 = self._X[..., : self.E], self._X2[..., : self.E]
        np.multiply(v0[:, None], v0[None], out=X)
        np.multiply(v1[:, None], v1[None], out=X2)
        X += X2
        P -= X

    def update_direct(self, var: ArrayLike) -> None:
        """A direct measurement of the position (GPS: H = [I 0]) with a diagonal R = diag(var),
        var (m, E) per-axis variances: m sequential scalar updates (Eq. 20-28), each
        P -= v v^T with v = P[:, i] / sqrt(P_ii + var_i): no inverse, exactly symmetric.  An infinite
        variance (no fix for that filter) gives v = 0: its P is left unchanged bit for bit."""
        P, X = self.P, self._X[..., : self.E]
        var = np.asarray(var, dtype=float)
        axes = range(self.n)[self.pos] if isinstance(self.pos, slice) else self.pos
        for a, i in enumerate(axes):
            v = np.divide(P[:, i], np.sqrt(P[i, i] + var[a]), out=self._v)  # (n, E)
            np.multiply(v[:, None], v[None], out=X)
            P -= X


def mahalanobis_sq(y: ArrayLike, S: ArrayLike) -> np.ndarray:
    """Squared Mahalanobis distance y^T S^-1 y, y (..., m), S (..., m, m) -> (...)."""
    y = np.asarray(y, dtype=float)
    return np.einsum("...i,...i->...", y, np.matmul(inv_spd(S), y[..., None])[..., 0])


def nees(x_true: ArrayLike, x_est: ArrayLike, P: ArrayLike) -> np.ndarray:
    """Normalised estimation error squared (x - x^)^T P^-1 (x - x^), used for consistency checks."""
    return mahalanobis_sq(np.asarray(x_true, dtype=float) - np.asarray(x_est, dtype=float), P)
