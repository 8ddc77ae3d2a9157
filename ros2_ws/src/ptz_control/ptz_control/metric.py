"""Performance metric of Ilie & Welch 2012 (section 3.3, Algorithm 1, Eq. 29-32), vectorised.

For every plan k, ROI r and model point p a sequential Kalman filter is stepped over the horizon:
predict (Eq. 16) then, per camera s in order, the zero-innovation covariance update (Eq. 29) mixed
with the measurement success probability ms (Eq. 30-31), then the ROI's GPS measurement at its rate.
The per-tick score is SqrtMaxDiag of the position block; the metric is
m = sum_r u_r sum_t v_t sum_p w_p SqrtMaxDiag(P+_{t,p}) (Eq. 32), in metres, smaller is better.
The covariance steps are ptz_core.kalman's (shared with the tracker); the Jacobian is the shared
camera model's.  A straightforward per-plan filterpy loop (``metric_reference``) is kept as the
test oracle and benchmark baseline.
"""

from __future__ import annotations

import numpy as np

from ptz_control.context import PlanningContext
from ptz_core import kalman


def _measurement_terms(
    ctx: PlanningContext, roi_idx: np.ndarray, cam: int, settings: np.ndarray, capture: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians and success probabilities of one camera for K plans.

    settings (K, H, 3), capture (K, H) -> J (K, H, R', 2, 2, 3) (NaN-free: zero where ms = 0),
    ms (K, H, R', 2).  The Jacobian is evaluated once per distinct setting of the camera.
    """
    camera = ctx.cameras[cam]
    K, H = capture.shape
    pts = ctx.points[roi_idx][:, :, 1:, :]  # (R', 2, H, 3)
    Rr = pts.shape[0]
    flat = settings.reshape(-1, 3)
    uniq, inv = np.unique(flat, axis=0, return_inverse=True)
    inv = inv.reshape(K, H)
    J = camera.jacobian(pts.reshape(-1, 3), uniq[:, 0], uniq[:, 1], uniq[:, 2]).reshape(
        uniq.shape[0], Rr, 2, H, 2, 3
    )
    inf = camera.in_frustum(pts.reshape(-1, 3), uniq[:, 0], uniq[:, 1], uniq[:, 2]).reshape(
        uniq.shape[0], Rr, 2, H
    )
    t_idx = np.arange(H)[None, :]
    Jg = J[inv, :, :, t_idx]  # (K, H, R', 2, 2, 3)
    infg = inf[inv, :, :, t_idx]  # (K, H, R', 2)
    vis = np.moveaxis(ctx.visible[cam][roi_idx][:, :, 1:], -1, 0)  # (H, R', 2)
    ok = infg & vis[None] & capture[:, :, None, None]
    ms = ok * ctx.config.detection_probability
    Jg = np.where(ok[..., None, None], Jg, 0.0)
    return Jg, ms


def evaluate(
    ctx: PlanningContext,
    roi_idx,
    cam_idx,
    settings: np.ndarray,
    capture: np.ndarray,
    per_roi: bool = False,
) -> np.ndarray:
    """Metric (Eq. 32) of K plans of cameras ``cam_idx`` for ROIs ``roi_idx``.

    settings (K, C', H, 3) [pan rad, tilt rad, zoom] at ticks 1..H; capture (K, C', H) bool (False
    while transitioning).  Returns (K,) metres, or (K, R') per-ROI terms u_r * m_r with per_roi.
    """
    roi_idx = np.asarray(roi_idx, dtype=int).reshape(-1)
    cam_idx = np.asarray(cam_idx, dtype=int).reshape(-1)
    settings = np.asarray(settings, dtype=float)
    capture = np.asarray(capture, dtype=bool)
    K = settings.shape[0]
    H = ctx.H
    Rr = roi_idx.size
    if Rr == 0:
        return np.zeros((K, 0)) if per_roi else np.zeros(K)
    model = ctx.model
    n = model.state_dim
    pos_i = model.position_index
    terms = [_measurement_terms(ctx, roi_idx, c, settings[:, j], capture[:, j]) for j, c in enumerate(cam_idx)]
    Hfull = []
    for J, ms in terms:
        Hs = np.zeros((*J.shape[:-1], n))
        Hs[..., pos_i] = J
        Hfull.append((Hs, ms))
    P = np.broadcast_to(ctx.P0[roi_idx][None, :, None], (K, Rr, 2, n, n)).copy()
    x_dummy = np.zeros(n)
    gps_mask = ctx.gps_mask[roi_idx]  # (R', H)
    H_gps = model.H_from_position(np.eye(3))  # (3, n)
    R_gps = ctx.gps_sigma_m[roi_idx][:, None, None] ** 2 * np.eye(3)  # (R', 3, 3)
    acc = np.zeros((K, Rr))
    w = ctx.w
    for t in range(H):
        _, P = kalman.predict(x_dummy, P, ctx.F, ctx.Q)
        for Hs, ms in Hfull:
            mst = ms[:, t]  # (K, R', 2)
            if not mst.any():
                continue
            P = kalman.update_covariance(P, Hs[:, t], ctx.R_pix, success_prob=mst)
        g = gps_mask[:, t]
        if g.any():
            P[:, g] = kalman.update_covariance(P[:, g], H_gps, R_gps[g][None, :, None])
        diag = np.diagonal(P[..., pos_i, :][..., :, pos_i], axis1=-2, axis2=-1)  # (K, R', 2, 3)
        acc += ctx.v[t] * (np.sqrt(np.max(diag, axis=-1)) @ w)
    out = acc * ctx.u[roi_idx]
    return out if per_roi else out.sum(axis=1)


def metric_reference(
    ctx: PlanningContext, roi_idx, cam_idx, settings: np.ndarray, capture: np.ndarray
) -> np.ndarray:
    """The same metric as ``evaluate``, written as Algorithm 1's plain loops with filterpy (test oracle)."""
    from filterpy.kalman import KalmanFilter

    roi_idx = [int(r) for r in np.asarray(roi_idx).reshape(-1)]
    cam_idx = [int(c) for c in np.asarray(cam_idx).reshape(-1)]
    model = ctx.model
    n = model.state_dim
    pos_i = model.position_index
    cfg = ctx.config
    out = np.zeros(settings.shape[0])
    for k in range(settings.shape[0]):
        m = 0.0
        for r in roi_idx:
            m_r = 0.0
            kfs = []
            for _p in range(2):
                kf = KalmanFilter(dim_x=n, dim_z=2)
                kf.x = ctx.x0[r].reshape(n, 1).copy()
                kf.P = ctx.P0[r].copy()
                kf.F = ctx.F.copy()
                kf.Q = ctx.Q.copy()
                kfs.append(kf)
            for t in range(ctx.H):
                m_t = 0.0
                for p, kf in enumerate(kfs):
                    kf.predict()
                    point = ctx.points[r, p, t + 1]
                    for j, c in enumerate(cam_idx):
                        cam = ctx.cameras[c]
                        pan, tilt, zoom = settings[k, j, t]
                        if not capture[k, j, t] or not ctx.visible[c, r, p, t + 1]:
                            continue
                        if not cam.in_frustum(point[None], pan, tilt, zoom)[0]:
                            continue
                        ms = cfg.detection_probability
                        J = cam.jacobian(point[None], pan, tilt, zoom)[0]
                        H = np.zeros((2, n))
                        H[:, pos_i] = J
                        P_prior = kf.P.copy()
                        kf.update(H @ kf.x, R=ctx.R_pix, H=H)  # zero innovation (Eq. 29)
                        kf.P = ms * kf.P + (1.0 - ms) * P_prior  # Eq. 31
                    if ctx.gps_mask[r, t]:
                        Hg = np.zeros((3, n))
                        Hg[:, pos_i] = np.eye(3)
                        kf.dim_z = 3
                        kf.update(Hg @ kf.x, R=np.eye(3) * ctx.gps_sigma_m[r] ** 2, H=Hg)
                        kf.dim_z = 2
                    d = np.diag(kf.P)[pos_i]
                    m_t += np.sqrt(d.max()) * ctx.w[p]
                m_r += m_t * ctx.v[t]
            m += m_r * ctx.u[r]
        out[k] = m
    return out
