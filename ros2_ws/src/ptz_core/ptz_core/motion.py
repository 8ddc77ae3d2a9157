"""Stochastic motion models P, PV and PVA (Ilie & Welch 2012, section 3.1.1, Table I).

The state is derivative-major over the spatial axes: for PV in 3D it is [x, y, z, vx, vy, vz]
(CONTRACTS.md), for PVA [x, y, z, vx, vy, vz, ax, ay, az], for P [x, y, z].  Each axis is driven
by white noise of spectral density q on its highest derivative (Eq. 4); the discrete Q is the
integral of Eq. 5, whose closed form for every order is

    Q[i, j] = q dt^(2k - i - j + 1) / ((k - i)! (k - j)! (2k - i - j + 1)),   k = order - 1,

which reproduces Table I (PV: q dt^3/3, q dt^2/2, q dt; PVA: q dt^5/20, ...).

Ground-plane option: with ``ground_plane_z`` set, z is a known constant height; the z axis then has
no dynamics and no process noise (its derivatives stay zero), and ``initial_covariance`` gives z a
small fixed variance, so cameras constrain only x, y (and the planner sees the same model).
"""

from __future__ import annotations

from math import factorial

import numpy as np
from numpy.typing import ArrayLike

ORDERS = {"P": 1, "PV": 2, "PVA": 3}


class MotionModel:
    """P / PV / PVA motion model over ``n_axes`` spatial axes (default 3: x, y, z).

    q: noise spectral density of the highest derivative per axis, scalar or (n_axes,);
    units m^2/s (P), m^2/s^3 (PV), m^2/s^5 (PVA).
    """

    def __init__(
        self,
        order: str = "PV",
        q: float | ArrayLike = 1.0,
        ground_plane_z: float | None = None,
        n_axes: int = 3,
        ground_plane_sigma_m: float = 0.05,
        vertical_random_walk_sigma_v_m_s: float | None = None,
    ) -> None:
        """vertical_random_walk_sigma_v_m_s: when set (PV only), z follows the P model of Table I (a
        random walk with density q[2], m^2/s) while the state keeps its PV layout: vz is held at 0 with
        this constant sigma (m/s) and does not move z.  People keep their height; a PV z axis with a tiny
        q keeps any vertical velocity one poor update gave it (a static person's track climbed metres).
        """
        if order not in ORDERS:
            raise ValueError(f"order must be one of {sorted(ORDERS)}, got {order!r}")
        self.order = order
        self.n_derivs = ORDERS[order]
        self.n_axes = int(n_axes)
        q_axes = np.broadcast_to(np.asarray(q, dtype=float), (self.n_axes,)).copy()
        if np.any(~np.isfinite(q_axes)) or np.any(q_axes < 0):
            raise ValueError("q must be finite and >= 0")
        self.ground_plane_z = None if ground_plane_z is None else float(ground_plane_z)
        self.ground_plane_sigma_m = float(ground_plane_sigma_m)
        if self.ground_plane_z is not None:
            if self.n_axes < 3:
                raise ValueError("ground plane needs a z axis (n_axes >= 3)")
            q_axes[2] = 0.0
        self.q = q_axes
        self.state_dim = self.n_derivs * self.n_axes
        #: indices of the position entries in the state vector
        self.position_index = np.arange(self.n_axes)
        #: indices of the velocity entries (empty for P)
        self.velocity_index = (
            np.arange(self.n_axes, 2 * self.n_axes) if self.n_derivs >= 2 else np.arange(0)
        )
        k = self.n_derivs - 1
        # Q coefficient and exponent per derivative pair (i, j): Q_ij = q * c_ij * dt^e_ij
        i, j = np.meshgrid(np.arange(self.n_derivs), np.arange(self.n_derivs), indexing="ij")
        e = 2 * k - i - j + 1
        fact = np.array([factorial(m) for m in range(self.n_derivs)], dtype=float)
        self._q_exp = e.astype(float)
        self._q_coef = 1.0 / (fact[k - i] * fact[k - j] * e)
        # F per axis: F_ij = dt^(j-i)/(j-i)! for j >= i
        self._f_exp = np.where(j >= i, j - i, 0).astype(float)
        self._f_coef = np.where(j >= i, 1.0 / fact[np.clip(j - i, 0, None)], 0.0)
        # axes whose dynamics are frozen (ground plane z)
        self._frozen = np.zeros(self.n_axes, dtype=bool)
        if self.ground_plane_z is not None:
            self._frozen[2] = True
        self.vertical_random_walk_sigma_v_m_s: float | None = None
        sigma_v = vertical_random_walk_sigma_v_m_s if self.ground_plane_z is None else None
        if sigma_v is not None:
            if self.n_derivs != 2 or self.n_axes < 3:
                raise ValueError("a vertical random walk needs the PV model with a z axis")
            if not np.isfinite(sigma_v) or sigma_v <= 0:
                raise ValueError("vertical_random_walk_sigma_v_m_s must be finite and > 0")
            sigma_v = self.vertical_random_walk_sigma_v_m_s = float(sigma_v)
        # full-state coefficient / exponent tables: M(dt) = coef * dt**exp (one vectorised expression)
        ones = np.ones((self.n_axes, 1, 1))
        f_blocks = ones * self._f_coef
        if self._frozen.any():
            frozen = np.zeros((self.n_derivs, self.n_derivs))
            frozen[0, 0] = 1.0
            f_blocks[self._frozen] = frozen
        q_blocks = self._q_coef * self.q[:, None, None]
        q_exp = ones * self._q_exp
        if sigma_v is not None:  # z: P model (Q = q dt); vz: held at 0, constant variance (Q = sigma^2 dt^0)
            f_blocks[2] = np.array([[1.0, 0.0], [0.0, 0.0]])
            q_blocks = q_blocks.copy()
            q_blocks[2] = np.array([[self.q[2], 0.0], [0.0, sigma_v**2]])
            q_exp = q_exp.copy()
            q_exp[2] = np.array([[1.0, 0.0], [0.0, 0.0]])
        self._F_coef = self._expand(f_blocks)
        self._F_exp = self._expand(ones * self._f_exp)
        self._Q_coef = self._expand(q_blocks)
        self._Q_exp = self._expand(q_exp)

    # ------------------------------------------------------------------ matrices
    def _expand(self, blocks: np.ndarray) -> np.ndarray:
        """Per-axis derivative blocks S+(A, d, d) -> full state matrix S+(n, n) (derivative-major)."""
        S = blocks.shape[:-3]
        d, A = self.n_derivs, self.n_axes
        out = np.zeros((*S, d, A, d, A))
        for a in range(A):
            out[..., :, a, :, a] = blocks[..., a, :, :]
        return out.reshape(*S, d * A, d * A)

    def F(self, dt_s: float | ArrayLike) -> np.ndarray:
        """State transition over dt_s (scalar or shape S) -> S+(n, n) (Eq. 3, e^{A_c dt})."""
        dt = np.asarray(dt_s, dtype=float)
        return self._F_coef * dt[..., None, None] ** self._F_exp

    def Q(self, dt_s: float | ArrayLike) -> np.ndarray:
        """Discrete process noise over dt_s (scalar or shape S) -> S+(n, n) (Eq. 5, Table I)."""
        dt = np.abs(np.asarray(dt_s, dtype=float))
        return self._Q_coef * dt[..., None, None] ** self._Q_exp

    # ------------------------------------------------------------------ helpers
    def H_from_position(self, J_pos: ArrayLike) -> np.ndarray:
        """Measurement Jacobian w.r.t. position (..., m, n_axes) -> w.r.t. the full state (..., m, n).

        For the ground-plane model the z column is zeroed: z is known, not estimated.
        """
        J = np.asarray(J_pos, dtype=float)
        H = np.zeros((*J.shape[:-1], self.state_dim))
        H[..., : self.n_axes] = J
        if self.ground_plane_z is not None:
            H[..., 2] = 0.0
        return H

    def initial_state(self, position_m: ArrayLike, velocity_m_s: ArrayLike | None = None) -> np.ndarray:
        """State (..., n) from position (..., n_axes) and optional velocity; higher derivatives zero."""
        p = np.asarray(position_m, dtype=float)
        x = np.zeros((*p.shape[:-1], self.state_dim))
        x[..., : self.n_axes] = p
        if self.ground_plane_z is not None:
            x[..., 2] = self.ground_plane_z
        if velocity_m_s is not None and self.n_derivs >= 2:
            x[..., self.n_axes : 2 * self.n_axes] = velocity_m_s
            if self.ground_plane_z is not None or self.vertical_random_walk_sigma_v_m_s is not None:
                x[..., self.n_axes + 2] = 0.0
        return x

    def initial_covariance(
        self,
        position_cov_m2: ArrayLike,
        velocity_sigma_m_s: float = 1.5,
        accel_sigma_m_s2: float = 2.0,
    ) -> np.ndarray:
        """Covariance (..., n, n) from a position covariance (..., A, A) and derivative sigmas."""
        Pp = np.asarray(position_cov_m2, dtype=float)
        P = np.zeros((*Pp.shape[:-2], self.state_dim, self.state_dim))
        A = self.n_axes
        P[..., :A, :A] = Pp
        if self.n_derivs >= 2:
            P[..., A : 2 * A, A : 2 * A] = np.eye(A) * velocity_sigma_m_s**2
        if self.n_derivs >= 3:
            P[..., 2 * A :, 2 * A :] = np.eye(A) * accel_sigma_m_s2**2
        if self.ground_plane_z is not None:
            for d in range(self.n_derivs):
                z = d * A + 2
                P[..., z, :] = 0.0
                P[..., :, z] = 0.0
            P[..., 2, 2] = self.ground_plane_sigma_m**2
        if self.vertical_random_walk_sigma_v_m_s is not None:
            vz = A + 2
            P[..., vz, :] = 0.0
            P[..., :, vz] = 0.0
            P[..., vz, vz] = self.vertical_random_walk_sigma_v_m_s**2
        return P

    def __repr__(self) -> str:
        return f"MotionModel(order={self.order!r}, q={self.q.tolist()}, ground_plane_z={self.ground_plane_z})"
