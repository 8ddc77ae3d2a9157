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

_PROJ: dict[int, np.ndarray] = {}


def _projections(width: int) -> np.ndarray:
    """Fixed random projection vectors (width, 2) used to group identical filters."""
    if width not in _PROJ:
        _PROJ[width] = np.random.default_rng(12345).standard_normal((width, 2))
    return _PROJ[width]


def _setting_terms(ctx: PlanningContext, roi_idx: np.ndarray, cam: int, uniq: np.ndarray):
    """Per distinct setting (U, 3): Jacobians (U, R', 2, H, 2, 3), ms (U, R', 2, H) before frustum and
    capture, in-frustum flags (U, R', 2, H).  Cached per cycle by (camera, ROIs, setting)."""
    camera = ctx.cameras[cam]
    rkey = roi_idx.tobytes()
    cache = ctx._cache.setdefault(("terms", cam, rkey), {})
    keys = [u.tobytes() for u in uniq]
    missing = [i for i, k in enumerate(keys) if k not in cache]
    if missing:
        sub = uniq[missing]
        pts = ctx.points[roi_idx][:, :, 1:, :]  # (R', 2, H, 3)
        Rr, H = pts.shape[0], pts.shape[2]
        flat = pts.reshape(-1, 3)
        J = camera.jacobian(flat, sub[:, 0], sub[:, 1], sub[:, 2]).reshape(len(sub), Rr, 2, H, 2, 3)
        inf = camera.in_frustum(flat, sub[:, 0], sub[:, 1], sub[:, 2]).reshape(len(sub), Rr, 2, H)
        need = inf.any(axis=(0, 2, 3))  # occlusion only matters for ROIs some setting frames
        ms = ctx.success_probability(cam, camera.focal_px(sub[:, 2]), roi_idx, need) * inf
        J = np.where((ms > 0)[..., None, None], J, 0.0)
        for n_i, i in enumerate(missing):
            cache[keys[i]] = (J[n_i], ms[n_i])
    J = np.stack([cache[k][0] for k in keys])
    ms = np.stack([cache[k][1] for k in keys])
    return J, ms


def _measurement_terms(
    ctx: PlanningContext, roi_idx: np.ndarray, cam: int, settings: np.ndarray, capture: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians and success probabilities of one camera for K plans.

    settings (K, H, 3), capture (K, H) -> J (K, H, R', 2, 2, 3) (zero where ms = 0),
    ms (K, H, R', 2).  The camera model is evaluated once per distinct setting.
    """
    K, H = capture.shape
    roi_idx = np.asarray(roi_idx, dtype=int)
    uniq, inv = np.unique(settings.reshape(-1, 3), axis=0, return_inverse=True)
    inv = inv.reshape(K, H)
    J, ms_u = _setting_terms(ctx, roi_idx, cam, uniq)
    t_idx = np.arange(H)[None, :]
    Jg = J[inv, :, :, t_idx]  # (K, H, R', 2, 2, 3)
    ms = ms_u[inv, :, :, t_idx] * capture[:, :, None, None]  # (K, H, R', 2)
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

    Sequential filter (Eq. 20-28), cameras in cam_idx order: at each tick the updates run in
    "rounds"; round q applies, to every filter at once, the q-th camera that measures it, so each
    filter sees its cameras in order while one kalman.update_covariance call serves all cameras.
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
    # a camera that captures in no plan measures nothing: leave it out (same order for the others)
    live_cam = capture.any(axis=(0, 2)) if capture.size else np.zeros(cam_idx.size, dtype=bool)
    if not live_cam.all():
        cam_idx, settings, capture = cam_idx[live_cam], settings[:, live_cam], capture[:, live_cam]
    model = ctx.model
    n = model.state_dim
    pos_i = model.position_index
    Cn = cam_idx.size
    J_all = np.zeros((Cn, K, H, Rr, 2, 2, 3))
    ms_all = np.zeros((Cn, K, H, Rr, 2))
    for j, c in enumerate(cam_idx):
        J_all[j], ms_all[j] = _measurement_terms(ctx, roi_idx, c, settings[:, j], capture[:, j])
    # One filter per (plan, ROI, model point).  Filters whose measurement sequences are identical
    # (e.g. a ROI that the camera being varied never sees) give identical results: run them once.
    ms_f = ms_all.transpose(1, 3, 4, 0, 2).reshape(K * Rr * 2, Cn * H)
    J_f = J_all.transpose(1, 3, 4, 0, 2, 5, 6).reshape(K * Rr * 2, Cn * H * 6)
    rp = np.broadcast_to(np.arange(Rr * 2, dtype=float)[None, :], (K, Rr * 2)).reshape(-1, 1)
    keys = np.concatenate([rp, ms_f, J_f], axis=1)
    # rows are grouped by two random projections of their full content (equal rows always collide;
    # distinct float rows colliding in both is vanishingly unlikely), a cheap 2-column unique
    proj = keys @ _projections(keys.shape[1])  # (K R' 2, 2)
    _, first, inverse = np.unique(proj, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    Fn = first.size
    f_k, f_rp = np.divmod(first, Rr * 2)
    f_r, f_p = np.divmod(f_rp, 2)
    ms_u = ms_all[:, f_k, :, f_r, f_p]  # (F, C', H) (advanced indices first)
    J_u = J_all[:, f_k, :, f_r, f_p]  # (F, C', H, 2, 3)
    ms_u = np.moveaxis(ms_u, 0, 1)  # (C', F, H)
    J_u = np.moveaxis(J_u, 0, 1)  # (C', F, H, 2, 3)
    r_u = ctx.r_px2[cam_idx][:, roi_idx[f_r], f_p][..., 1:]  # (C', F, H) px^2
    live_all = ms_u > 0
    rank_all = np.cumsum(live_all, axis=0) - 1  # order of each camera among a filter's cameras
    P = ctx.P0[roi_idx[f_r]].copy()  # (F, n, n)
    x_dummy = np.zeros(n)
    gps_mask = ctx.gps_mask[roi_idx[f_r]]  # (F, H)
    H_gps = model.H_from_position(np.eye(3))  # (3, n)
    R_gps = ctx.gps_sigma3_m[roi_idx[f_r]][:, :, None] ** 2 * np.eye(3)  # (F, 3, 3)
    eye2 = np.eye(2)
    acc = np.zeros(Fn)
    for t in range(H):
        _, P = kalman.predict(x_dummy, P, ctx.F, ctx.Q)
        live = live_all[:, :, t]  # (C', F)
        if live.any():
            rank = rank_all[:, :, t]
            for q in range(int(rank[live].max()) + 1):
                c_i, f_i = np.nonzero(live & (rank == q))
                Hs = np.zeros((c_i.size, 2, n))
                Hs[..., pos_i] = J_u[c_i, f_i, t]
                Rm = r_u[c_i, f_i, t][:, None, None] * eye2
                P[f_i] = kalman.update_covariance(P[f_i], Hs, Rm, success_prob=ms_u[c_i, f_i, t])
        g = gps_mask[:, t]
        if g.any():
            P[g] = kalman.update_covariance(P[g], H_gps, R_gps[g])
        diag = np.diagonal(P[:, pos_i][:, :, pos_i], axis1=-2, axis2=-1)  # (F, 3)
        acc += ctx.v[t] * np.sqrt(diag.max(axis=-1))
    per = acc[inverse].reshape(K, Rr, 2) @ ctx.w  # (K, R')
    out = per * ctx.u[roi_idx]
    return out if per_roi else out.sum(axis=1)


def evaluate_with(ctx: PlanningContext, roi_idx, cam_idx, settings, capture, per_roi: bool = False):
    """Evaluate with the context's objective (``ctx.objective``, policies.Objective) or Eq. 32."""
    obj = getattr(ctx, "objective", None)
    if obj is None:
        return evaluate(ctx, roi_idx, cam_idx, settings, capture, per_roi=per_roi)
    return obj.evaluate(ctx, roi_idx, cam_idx, settings, capture, per_roi=per_roi)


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
                        det = cfg.detection
                        rng = float(np.linalg.norm(point - cam.position_m))
                        h_px = float(cam.focal_px(zoom)) * cfg.person_height_m / rng
                        ramp = min(
                            max((h_px - det.min_height_px) / (det.full_height_px - det.min_height_px), 0), 1
                        )
                        ms = det.p_detect_max * ramp
                        if ms <= 0:
                            continue
                        cos_a = float(np.hypot(*(point - cam.position_m)[:2])) / rng
                        r_px2 = det.base_noise_px**2 + det.distance_noise_px2_per_m2 * rng**2 * cos_a
                        J = cam.jacobian(point[None], pan, tilt, zoom)[0]
                        H = np.zeros((2, n))
                        H[:, pos_i] = J
                        P_prior = kf.P.copy()
                        kf.update(H @ kf.x, R=np.eye(2) * r_px2, H=H)  # zero innovation (Eq. 29)
                        kf.P = ms * kf.P + (1.0 - ms) * P_prior  # Eq. 31
                    if ctx.gps_mask[r, t]:
                        Hg = np.zeros((3, n))
                        Hg[:, pos_i] = np.eye(3)
                        kf.dim_z = 3
                        kf.update(Hg @ kf.x, R=np.diag(ctx.gps_sigma3_m[r] ** 2), H=Hg)
                        kf.dim_z = 2
                    d = np.diag(kf.P)[pos_i]
                    m_t += np.sqrt(d.max()) * ctx.w[p]
                m_r += m_t * ctx.v[t]
            m += m_r * ctx.u[r]
        out[k] = m
    return out
