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

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ptz_control.ilie_welch.camera_terms import _camera_terms, _unique_rows, frames_success
from ptz_control.ilie_welch.context import PlanningContext
from ptz_core import kalman
from ptz_core.measurement import (
    DETECTOR_AND_DISTANCE,
    detection_probability,
    noise_variance_px2,
    person_incidence_cos,
)


@dataclass
class _Filters:
    """The distinct filters of one evaluate call and their measurement entries (section 3.3).

    One filter per (plan k, ROI r, model point p); filters with identical measurement sequences
    are run once (``inverse`` maps the K * R' * 2 filters to the F distinct ones).  An entry is one
    camera's zero-innovation update of one filter at one tick: e_f (E,) filter, e_t (E,) tick 0..H-1,
    e_rank (E,) the camera's order among the filter's cameras at that tick, e_jac (6, E) px/m (the
    2 x 3 Jacobian, row-major), e_r (E,) px^2, e_ms (E,) success probability (Eq. 30).
    """

    K: int
    roi_idx: np.ndarray
    f_roi: np.ndarray  # (F,) ROI (context index) of each distinct filter
    inverse: np.ndarray  # (K * R' * 2,)
    e_f: np.ndarray
    e_t: np.ndarray
    e_rank: np.ndarray
    e_jac: np.ndarray
    e_r: np.ndarray
    e_ms: np.ndarray


def _filters(
    ctx: PlanningContext, roi_idx: np.ndarray, cam_idx: np.ndarray, settings: np.ndarray, capture: np.ndarray
) -> _Filters:
    """Distinct filters and measurement entries of K plans (see ``evaluate`` for the shapes).

    Each camera's plans are reduced to its distinct timelines first (most plans of a batch share
    most cameras' plans), so the camera terms and the measurement lists are built once per
    timeline; a filter (plan, ROI-point) is then identified by the timeline of each camera that
    measures it, and its entries are those cameras' lists, ranked in camera order per tick.
    """
    K, H, Rr = settings.shape[0], ctx.H, roi_idx.size
    RP = Rr * 2
    # a camera that captures in no plan measures nothing: leave it out (same order for the others)
    live_cam = capture.any(axis=(0, 2)) if capture.size else np.zeros(cam_idx.size, dtype=bool)
    cam_idx = cam_idx[live_cam]
    Cn = cam_idx.size
    terms = [
        _camera_terms(ctx, roi_idx, int(c), settings[:, j], capture[:, j])
        for j, c in zip(np.flatnonzero(live_cam), cam_idx, strict=True)
    ]
    # per (plan, ROI-point) and camera: its timeline if it measures that point at all, else -1
    seen = np.full((K, RP, Cn), -1, dtype=np.intp)
    for j, ct in enumerate(terms):
        u = ct.row_tl
        ok = u >= 0
        measured = ct.seg_len.reshape(-1, RP)[u[ok]] > 0  # (K', RP)
        seen[ok, :, j] = np.where(measured, u[ok, None], -1)
    keys = np.concatenate([np.broadcast_to(np.arange(RP)[None, :, None], (K, RP, 1)), seen], axis=2)
    first, inverse = _unique_rows(keys.reshape(K * RP, Cn + 1).astype(float))
    f_rp = first % RP
    f_tl = seen.reshape(K * RP, Cn)[first]  # (F, Cn)
    F = first.size
    e_f, e_t, e_rank, e_jac, e_r, e_ms = [], [], [], [], [], []
    count = np.zeros((F, H), dtype=np.intp)  # cameras applied so far per filter and tick
    for j, ct in enumerate(terms):
        fs = np.flatnonzero(f_tl[:, j] >= 0)
        if fs.size == 0:
            continue
        seg = f_tl[fs, j] * RP + f_rp[fs]
        lens = ct.seg_len[seg]
        f_e = np.repeat(fs, lens)
        m = np.repeat(ct.seg_start[seg] - (np.cumsum(lens) - lens), lens) + np.arange(f_e.size)
        t_e = ct.m_t[m]
        rank = count[f_e, t_e]
        count[f_e, t_e] += 1
        e_f.append(f_e)
        e_t.append(t_e)
        e_rank.append(rank)
        e_jac.append(np.take(ct.store.J.reshape(6, -1), ct.m_lin[m], axis=1))
        e_r.append(ctx.r_px2[cam_idx[j], roi_idx[f_rp[f_e] // 2], f_rp[f_e] % 2, t_e + 1])
        e_ms.append(ct.m_ms[m])
    if not e_f:
        z = np.zeros(0, dtype=np.intp)
        return _Filters(K, roi_idx, roi_idx[f_rp // 2], inverse.reshape(-1), z, z, z, np.zeros((6, 0)),
                        np.zeros(0), np.zeros(0))
    return _Filters(
        K,
        roi_idx,
        roi_idx[f_rp // 2],
        inverse.reshape(-1),
        np.concatenate(e_f),
        np.concatenate(e_t),
        np.concatenate(e_rank),
        np.concatenate(e_jac, axis=1),
        np.concatenate(e_r),
        np.concatenate(e_ms),
    )


#: filters stepped together: a block's covariances (n x n x FILTER_BLOCK doubles, 0.3 MB for a 6-state
#: filter) and the update's temporaries stay in the L2 cache; a run over all filters at once spills it
#: and costs about three times as much per update once it passes a few thousand filters
FILTER_BLOCK = 1024


def _run_filters(ctx: PlanningContext, parts: list[_Filters]) -> np.ndarray:
    """Step all distinct filters of all parts over the horizon (Algorithm 1): (F_total,)
    sum_t v_t SqrtMaxDiag(P+_t) per filter, in metres.

    The filters are independent, so they run in blocks of FILTER_BLOCK, each in one in-place
    covariance batch (ptz_core.kalman.CovarianceBatch).  Each tick predicts all of them (Eq. 16),
    then applies the camera updates in rounds (round q: every filter's q-th camera, Eq. 29-31, so
    each filter sees its cameras in order; the block's other filters get ms = 0, which leaves them
    unchanged bit for bit, cheaper than gathering and scattering the covariances a round updates),
    then the GPS updates due at that tick.  Every filter's arithmetic is the same whatever the
    blocks, lanes and rounds: its values do not depend on what else is evaluated with it.
    """
    model = ctx.model
    H = ctx.H
    n = model.state_dim
    pos_i = model.position_index
    pos_sl = slice(int(pos_i[0]), int(pos_i[-1]) + 1) if np.all(np.diff(pos_i) == 1) else pos_i
    offs = np.cumsum([0] + [p.f_roi.size for p in parts])
    f_roi = np.concatenate([p.f_roi for p in parts])
    Ft = f_roi.size
    e_f = np.concatenate([p.e_f + o for p, o in zip(parts, offs[:-1], strict=True)])
    e_t = np.concatenate([p.e_t for p in parts])
    e_rank = np.concatenate([p.e_rank for p in parts])
    B = FILTER_BLOCK
    n_q = int(e_rank.max()) + 1 if e_rank.size else 1
    # by block, tick and round (a radix sort when the keys fit 16 bits)
    key = ((e_f // B) * H + e_t) * n_q + e_rank
    small = key.size > 0 and int(key.max()) < 65536
    order = np.argsort(key.astype(np.uint16) if small else key, kind="stable")
    key = key[order]
    e_f = e_f[order]
    e_jac = np.take(np.concatenate([p.e_jac for p in parts], axis=1), order, axis=1).reshape(2, 3, -1)
    e_r = np.concatenate([p.e_r for p in parts])[order]
    e_ms = np.concatenate([p.e_ms for p in parts])[order]
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]]) if key.size else np.zeros(0, dtype=int)
    ends = np.r_[starts[1:], key.size].astype(int) if key.size else starts
    g_bt = (key[starts] // n_q).tolist()  # block * H + tick of each group
    groups = list(zip(g_bt, starts.tolist(), ends.tolist(), strict=True))
    F_kron = kalman.transition_operator(ctx.F)
    diag_rows = np.asarray(pos_i) * (n + 1)  # rows of P_xx, P_yy, P_zz in the (n^2, F) view
    out = np.empty(Ft)
    gi = 0
    for b0 in range(0, Ft, B):
        b1 = min(b0 + B, Ft)
        nb = b1 - b0
        fr = f_roi[b0:b1]
        # lanes padded to a multiple of kalman.LANE_ALIGN with inert filters (no camera, no GPS), so
        # the batch needs no padding of its own and every array of the block is contiguous
        npad = -(-nb // kalman.LANE_ALIGN) * kalman.LANE_ALIGN
        P0 = np.empty((n, n, npad))
        P0[..., :nb] = ctx.P0[fr].transpose(1, 2, 0)
        P0[..., nb:] = np.eye(n)[..., None]
        batch = kalman.CovarianceBatch(P0, ctx.F, ctx.Q, F_kron, pos_sl)
        gps_mask = np.zeros((npad, H), dtype=bool)
        gps_mask[:nb] = ctx.gps_mask[fr]
        var_gps = np.full((3, npad), np.inf)  # m^2
        var_gps[:, :nb] = (ctx.gps_sigma3_m[fr] ** 2).T
        gps_any = np.any(gps_mask, axis=0).tolist()
        # every filter of the block is updated at a tick with a fix, those without one with an
        # infinite variance (v = 0, P unchanged bit for bit), cheaper than gathering the others
        var_t = np.where(gps_mask.T[:, None, :], var_gps[None], np.inf)  # (H, 3, npad)
        J = np.zeros((2, 3, npad))
        r = np.ones(npad)
        ms = np.zeros(npad)
        diag_max = np.empty((H, npad))
        bt0 = (b0 // B) * H
        for t in range(H):
            batch.predict()
            while gi < len(groups) and groups[gi][0] == bt0 + t:
                _, s, e = groups[gi]
                gi += 1
                f = e_f[s:e] - b0
                J[...] = 0.0
                r[...] = 1.0
                ms[...] = 0.0
                J[..., f] = e_jac[..., s:e]
                r[f] = e_r[s:e]
                ms[f] = e_ms[s:e]
                batch.update_position(J, r, ms)
            if gps_any[t]:
                batch.update_direct(var_t[t])
            diag_max[t] = batch.P.reshape(n * n, npad)[diag_rows].max(axis=0)
        diag_max = diag_max[:, :nb]
        out[b0:b1] = (np.sqrt(diag_max) * ctx.v[:, None]).sum(axis=0)
    return out


def evaluate_many(
    ctx: PlanningContext,
    calls: list[tuple],
    per_roi: bool = False,
) -> list[np.ndarray]:
    """``evaluate`` for several (roi_idx, cam_idx, settings, capture) calls in one filter run.

    Equal to calling ``evaluate`` on each (the filters are independent); one pass over the horizon
    serves all calls, so many small candidate batches (agencies, rounds of local planning) cost
    about one call's per-tick overhead instead of one each.
    """
    outs: list = [None] * len(calls)
    parts: list[_Filters] = []
    where: list[int] = []
    for i, (roi_idx, cam_idx, settings, capture) in enumerate(calls):
        roi_idx = np.asarray(roi_idx, dtype=int).reshape(-1)
        cam_idx = np.asarray(cam_idx, dtype=int).reshape(-1)
        settings = np.asarray(settings, dtype=float)
        capture = np.asarray(capture, dtype=bool)
        K = settings.shape[0]
        if roi_idx.size == 0 or K == 0:
            outs[i] = np.zeros((K, roi_idx.size)) if per_roi else np.zeros(K)
            continue
        parts.append(_filters(ctx, roi_idx, cam_idx, settings, capture))
        where.append(i)
    if parts:
        acc = _run_filters(ctx, parts)
        off = 0
        for i, p in zip(where, parts, strict=True):
            Rr = p.roi_idx.size
            per = acc[off + p.inverse].reshape(p.K, Rr, 2) @ ctx.w  # (K, R')
            off += p.f_roi.size
            out = per * ctx.u[p.roi_idx]
            outs[i] = out if per_roi else out.sum(axis=1)
    return outs


def evaluate(
    ctx: PlanningContext,
    roi_idx: ArrayLike,
    cam_idx: ArrayLike,
    settings: np.ndarray,
    capture: np.ndarray,
    per_roi: bool = False,
) -> np.ndarray:
    """Metric (Eq. 32) of K plans of cameras ``cam_idx`` for ROIs ``roi_idx``.

    settings (K, C', H, 3) [pan rad, tilt rad, zoom] at ticks 1..H; capture (K, C', H) bool (False
    while transitioning).  Returns (K,) metres, or (K, R') per-ROI terms u_r * m_r with per_roi.

    Sequential filter (Eq. 20-28), cameras in cam_idx order: at each tick the updates run in
    "rounds"; round q applies, to every filter at once, the q-th camera that measures it, so each
    filter sees its cameras in order while one kalman update call serves all cameras.  The
    covariance steps are ptz_core.kalman's batch-last predict and position-only update.
    """
    return evaluate_many(ctx, [(roi_idx, cam_idx, settings, capture)], per_roi=per_roi)[0]


def metric_reference(
    ctx: PlanningContext, roi_idx: ArrayLike, cam_idx: ArrayLike, settings: np.ndarray, capture: np.ndarray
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
                        ms = float(detection_probability(h_px, det.p_detect_max, det.min_height_px,
                                                         det.full_height_px))
                        if ms <= 0:
                            continue
                        ms_c, kbar = frames_success(ms, cfg.frames_per_cycle)
                        ms = float(ms_c)
                        cos_a = float(person_incidence_cos(point - cam.position_m, rng))
                        r_px2 = float(noise_variance_px2(rng, cos_a, det.noise_constants(),
                                                         DETECTOR_AND_DISTANCE)[0])
                        r_px2 /= float(kbar)  # the mean of kbar frames' detections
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
