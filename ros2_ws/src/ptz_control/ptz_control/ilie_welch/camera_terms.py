"""The metric's camera terms (Ilie & Welch 2012 section 3.3, Eq. 30; ilie_welch.metric runs the filters).

Per camera, setting and tick, once per cycle and only at the ticks plans use: the camera model's
Jacobian (Eq. 14), the frustum, and the measurement success probability ms (Eq. 30: detection by
apparent size, occlusion), kept in the planning context's TermStore.  Per distinct timeline of a
camera (its settings and captures over the horizon), the measurement lists of every ROI-point: the
entries the metric's filters apply.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ptz_control.ilie_welch.context import PlanningContext, TermStore

_PROJ: dict[int, np.ndarray] = {}


def _projection(width: int) -> np.ndarray:
    """Fixed random projection vector (width,) used to group identical rows."""
    if width not in _PROJ:
        _PROJ[width] = np.random.default_rng(12345).standard_normal(width)
    return _PROJ[width]


def _unique_rows(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """np.unique(a, axis=0, return_index=True, return_inverse=True)[1:] for a (N, W), faster: rows
    are grouped by one random projection (a 1-D unique), then checked equal to their group's first
    row (a collision falls back to the exact row-wise unique).  Returns (first (U,), inverse (N,))."""
    key = a @ _projection(a.shape[1])
    _, first, inv = np.unique(key, return_index=True, return_inverse=True)
    inv = inv.reshape(-1)
    if not np.array_equal(a[first][inv], a):
        _, first, inv = np.unique(a, axis=0, return_index=True, return_inverse=True)
        inv = inv.reshape(-1)
    return first, inv


def frames_success(ms: np.ndarray | float, n_frames: int) -> tuple[np.ndarray, np.ndarray]:
    """One planning cycle of n_frames independent frames with per-frame success ms
    (PlannerConfig.frames_per_cycle): (ms_c = 1 - (1 - ms)^n, the cycle's success probability;
    kbar = n ms / ms_c, the expected number of detections given one, which divides R)."""
    ms = np.asarray(ms, dtype=float)
    if n_frames <= 1:
        return ms, np.ones_like(ms)
    ms_c = 1.0 - (1.0 - ms) ** n_frames
    kbar = np.where(ms_c > 0, n_frames * ms / np.maximum(ms_c, 1e-300), 1.0)
    return ms_c, kbar


def _setting_rows(
    ctx: PlanningContext, roi_idx: np.ndarray, cam: int, uniq: np.ndarray, ticks: np.ndarray | None = None
) -> tuple[TermStore, np.ndarray]:
    """Store rows (U,) of the distinct settings uniq (U, 3) [pan, tilt, zoom] of camera ``cam`` for
    ROIs ``roi_idx``, with their terms at ``ticks`` (U, H) bool (default every tick): the camera model
    (Jacobian, frustum) and ms (Eq. 30, occlusion, apparent size) are evaluated once per setting and
    tick per cycle, not at the ticks no plan uses the setting (most of them).  Returns (store, rows).
    The Jacobians of points with ms = 0 are left as they come (the metric never reads them)."""
    camera = ctx.cameras[cam]
    store = ctx.term_store(cam, roi_idx)
    rows = store.rows([u.tobytes() for u in uniq])
    want = np.ones((len(uniq), ctx.H), dtype=bool) if ticks is None else ticks
    missing = want & ~store.done[rows]
    ii = np.flatnonzero(missing.any(axis=1))
    if ii.size:
        # one camera-model batch: the settings missing some tick, at every tick one of them misses
        # (each batch costs about as much in call overhead as in arithmetic)
        tk = np.flatnonzero(missing[ii].any(axis=0))
        sub = uniq[ii]
        pts = ctx.points[roi_idx][:, :, 1 + tk, :]  # (R', 2, T', 3)
        Rr, T = pts.shape[0], tk.size
        inf = camera.in_frustum(pts.reshape(-1, 3), sub[:, 0], sub[:, 1], sub[:, 2])
        inf = inf.reshape(ii.size, Rr, 2, T)
        # only ROIs some setting frames need occlusion, and only points some setting measures
        # (ms > 0) Jacobians
        need = np.asarray(inf.any(axis=(0, 2, 3)))
        fpc = ctx.config.frames_per_cycle
        ms = ctx.success_probability(cam, camera.focal_px(sub[:, 2]), roi_idx, need, 1 + tk) * inf
        ms, kbar = frames_success(ms, fpc)
        J = np.zeros((ii.size, Rr * 2 * T, 2, 3))
        use = np.flatnonzero((ms > 0).any(axis=0))  # of the R' * 2 * T points
        if use.size:
            J[:, use] = camera.jacobian(pts.reshape(-1, 3)[use], sub[:, 0], sub[:, 1], sub[:, 2])
        J = J.reshape(ii.size, Rr, 2, T, 2, 3)
        if fpc > 1:  # R / kbar, folded into J: (sqrt(k) J) P (sqrt(k) J)' + R
            J = J * np.sqrt(kbar)[..., None, None]
        store.write(rows[ii], tk, J, ms)
    return store, rows


def measurement_terms(
    ctx: PlanningContext, roi_idx: np.ndarray, cam: int, settings: np.ndarray, capture: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians and success probabilities of one camera for K plans.

    settings (K, H, 3), capture (K, H) -> J (K, H, R', 2, 2, 3) (zero where ms = 0),
    ms (K, H, R', 2).  The camera model is evaluated once per distinct setting.
    """
    K, H = capture.shape
    roi_idx = np.asarray(roi_idx, dtype=int)
    uniq, inv = np.unique(settings.reshape(-1, 3), axis=0, return_inverse=True)
    store, rows = _setting_rows(ctx, roi_idx, cam, uniq)
    row = rows[inv.reshape(K, H)]
    t_idx = np.arange(H)[None, :]
    ms = store.ms[row, :, :, t_idx] * capture[:, :, None, None]  # (K, H, R', 2)
    J = store.J.reshape(6, -1, roi_idx.size, 2, H)[:, row, :, :, t_idx]  # (K, H, 6, R', 2)
    J = np.moveaxis(J, 2, -1).reshape(*ms.shape, 2, 3)
    return np.where((ms > 0)[..., None, None], J, 0.0), ms


@dataclass
class _CameraTerms:
    """One camera's measurements in one evaluate call, per distinct timeline u of it among the plans:
    ``row_tl`` (K,) the plans' timeline (-1: the camera captures nothing in that plan), and the
    measurement list of every (u, ROI-point rp) in ``seg_start`` / ``seg_len`` (U * RP,), slices of
    m_t (tick), m_lin (row of the store's J), m_ms (ms > 0 only), sorted by tick."""

    store: TermStore
    row_tl: np.ndarray
    seg_start: np.ndarray
    seg_len: np.ndarray
    m_t: np.ndarray
    m_lin: np.ndarray
    m_ms: np.ndarray


def _timeline_terms(
    ctx: PlanningContext, roi_idx: np.ndarray, cam: int, settings: np.ndarray, capture: np.ndarray
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Measurement lists of U distinct timelines of camera ``cam`` (settings (U, H, 3), capture
    (U, H)): per timeline (seg_len (RP,), m_t, m_lin, m_ms), the lists of its ROI-points one after
    the other, each by tick."""
    U, H = capture.shape
    RP = roi_idx.size * 2
    uu, tt = np.nonzero(capture)  # captured (timeline, tick), by timeline then tick
    flat = settings[uu, tt]  # (M, 3)
    f2, inv2 = _unique_rows(flat)
    ticks = np.zeros((f2.size, H), dtype=bool)
    ticks[inv2, tt] = True
    store, rows = _setting_rows(ctx, roi_idx, cam, flat[f2], ticks)
    sid = rows[inv2]  # (M,) store row of each captured (timeline, tick)
    ms = np.zeros((U, RP, H))
    ms[uu, :, tt] = store.ms[sid, :, :, tt].reshape(-1, RP)
    sid_t = np.zeros((U, H), dtype=np.intp)
    sid_t[uu, tt] = sid
    mu, mrp, mt = np.nonzero(ms)  # by timeline, ROI-point, tick
    seg_len = np.bincount(mu * RP + mrp, minlength=U * RP).reshape(U, RP)
    m_lin = (sid_t[mu, mt] * RP + mrp) * H + mt  # row of J (6, N * R' * 2 * H)
    m_ms = ms[mu, mrp, mt]
    ends = np.cumsum(seg_len.sum(axis=1))
    return [
        (seg_len[u], mt[lo:hi], m_lin[lo:hi], m_ms[lo:hi])
        for u, (lo, hi) in enumerate(zip(np.r_[0, ends[:-1]].tolist(), ends.tolist(), strict=True))
    ]


def _camera_terms(
    ctx: PlanningContext, roi_idx: np.ndarray, cam: int, settings: np.ndarray, capture: np.ndarray
) -> _CameraTerms:
    """The measurements of camera ``cam`` in K plans: settings (K, H, 3), capture (K, H).  Each
    distinct timeline's measurement list is built once per cycle (PlanningContext.timeline_terms):
    greedy assignment's rounds and local planning's descent ask most of them again."""
    K = capture.shape[0]
    row_tl = np.full(K, -1, dtype=np.intp)
    ks = np.flatnonzero(capture.any(axis=1))
    cap = capture[ks]
    # plans whose camera captures at the same ticks with the same settings there share a timeline
    tl = np.concatenate([np.where(cap[..., None], settings[ks], 0.0).reshape(ks.size, -1), cap], axis=1)
    first, inv = _unique_rows(tl)
    row_tl[ks] = inv
    memo = ctx.timeline_terms(cam, roi_idx)
    keys = [tl[i].tobytes() for i in first.tolist()]
    todo = [u for u, k in enumerate(keys) if k not in memo]
    if todo:
        rows = ks[first[todo]]
        new = _timeline_terms(ctx, roi_idx, cam, settings[rows], capture[rows])
        for u, terms in zip(todo, new, strict=True):
            memo[keys[u]] = terms
    parts = [memo[k] for k in keys]
    seg_len = np.concatenate([p[0] for p in parts]) if parts else np.zeros(0, dtype=np.intp)
    seg_start = np.cumsum(seg_len) - seg_len
    m_t, m_lin, m_ms = (np.concatenate([p[i] for p in parts]) if parts else np.zeros(0) for i in (1, 2, 3))
    store = ctx.term_store(cam, roi_idx)
    return _CameraTerms(store, row_tl, seg_start, seg_len, m_t.astype(np.intp), m_lin.astype(np.intp), m_ms)
