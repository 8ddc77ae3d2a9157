"""Per-cycle planning context: predicted ROI trajectories, model points, visibilities, and the
cycle's memo tables.

Everything here is independent of the cameras' plans and so computed once per planning cycle:
the predicted means (zero innovation, Eq. 29: the mean follows the process model alone), the
surrogate model points of every ROI at every tick, and the static + dynamic visibility of every
model point from every camera (the paper's precomputed ``c.Visib.``, Algorithm 5, and the dynamic
occlusions of Algorithm 4).  What the search asks many times per cycle (transition times, Algorithm
8's settings, the metric's camera terms, agencies' metrics) is memoised behind named methods.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ptz_control.ilie_welch import visibility
from ptz_control.ilie_welch.settings import compute_settings, compute_settings_table
from ptz_control.model import SETTING_TOL, Occluders, PlannerConfig, ROIEstimate
from ptz_core import surrogate
from ptz_core.camera import PtzCamera
from ptz_core.measurement import (
    DETECTOR_AND_DISTANCE,
    camera_distance_m,
    detection_probability,
    noise_variance_px2,
    person_incidence_cos,
)

#: with at most this many ROIs, a camera's first visibility request computes all its ROIs at once
#: (one vectorised batch costs about what three single-ROI ones do); above it, only those asked
EAGER_VISIBILITY_MAX_ROIS = 12


class TermStore:
    """Camera terms of the settings seen this cycle for one (camera, ROI subset), a row per setting
    (``index``: setting bytes -> row), filled per tick on demand (``done`` (N, H)): a setting is
    mostly used at the few ticks of its dwell.  ms (N, R', 2, H) and the Jacobians batch-last,
    J (6, N, R' * 2 * H) px/m (row-major 2 x 3 per point and tick), so the metric gathers a filter's
    entries with one ``np.take``."""

    def __init__(self, n_points: int, horizon: int) -> None:
        self.index: dict[bytes, int] = {}
        self.n = 0
        self.shape = (n_points, horizon)  # (R' * 2, H)
        self.J = np.empty((6, 0, n_points * horizon))
        self.ms = np.empty((0, n_points // 2, 2, horizon))
        self.done = np.zeros((0, horizon), dtype=bool)

    def rows(self, keys: list[bytes]) -> np.ndarray:
        """The rows of these settings (new ones appended, nothing computed yet)."""
        for k in keys:
            if k not in self.index:
                self.index[k] = self.n
                self.n += 1
        if self.n > len(self.done):  # grow by doubling
            cap = max(2 * self.n, 16)
            J = np.empty((6, cap, self.J.shape[2]))
            ms = np.zeros((cap, *self.ms.shape[1:]))
            done = np.zeros((cap, self.shape[1]), dtype=bool)
            m = len(self.done)
            J[:, :m], ms[:m], done[:m] = self.J, self.ms, self.done
            self.J, self.ms, self.done = J, ms, done
        return np.array([self.index[k] for k in keys], dtype=np.intp)

    def write(self, rows: np.ndarray, ticks: np.ndarray, J: np.ndarray, ms: np.ndarray) -> None:
        """Store the terms of settings ``rows`` (m,) at ticks ``ticks`` (T',) (0-based, metric ticks
        1..H), J (m, R', 2, T', 2, 3), ms (m, R', 2, T'), where not stored yet: a value once used
        is never replaced (a recomputation in another batch may differ in the last bit)."""
        m, RP, T, H = rows.size, self.shape[0], ticks.size, self.shape[1]
        pr, pt = np.nonzero(~self.done[rows[:, None], ticks[None, :]])
        r, t = rows[pr], ticks[pt]
        self.J.reshape(6, -1, RP, H)[:, r, :, t] = J.reshape(m, RP, T, 6)[pr, :, pt].transpose(0, 2, 1)
        self.ms.reshape(-1, RP, H)[r, :, t] = ms.reshape(m, RP, T)[pr, :, pt]
        self.done[r, t] = True


class PlanningContext:
    """Predictions for one cycle. Shapes: C cameras, R ROIs, T = H + 1 ticks (0..H), 2 model points."""

    def __init__(
        self,
        cameras: list[PtzCamera],
        rois: list[ROIEstimate],
        config: PlannerConfig,
        occluders: Occluders | None = None,
        dynamic_occlusion: bool = True,
    ) -> None:
        self.cameras = list(cameras)
        self.camera_ids = [c.camera_id for c in self.cameras]
        self.cam_index = {cid: i for i, cid in enumerate(self.camera_ids)}
        self.rois = list(rois)
        self.roi_ids = [r.id for r in self.rois]
        self.roi_index = {rid: i for i, rid in enumerate(self.roi_ids)}
        self.config = config
        self.occluders = occluders or Occluders()
        model = config.motion
        self.model = model
        H = config.horizon_steps
        self.H = H
        n = model.state_dim
        self.F = model.F(config.dt_s)
        self.Q = model.Q(config.dt_s)
        R = len(self.rois)
        self.x0 = np.array([r.x for r in self.rois], dtype=float).reshape(R, n)
        self.P0 = np.array([r.P for r in self.rois], dtype=float).reshape(R, n, n)
        static = np.array([r.static for r in self.rois], dtype=bool)
        # predicted means x_t = F^t x_0 (Eq. 29), ticks 0..H: (R, T, n)
        traj = np.empty((R, H + 1, n))
        x = self.x0.copy()
        traj[:, 0] = x
        for t in range(1, H + 1):
            x = x @ self.F.T
            x[static] = self.x0[static]
            traj[:, t] = x
        self.traj = traj
        self.pos = traj[..., model.position_index]  # (R, T, 3)
        self.points = np.moveaxis(surrogate.cube_centers_m(self.pos), 2, 1)  # (R, 2, T, 3)
        top, bottom = surrogate.top_bottom_points_m(self.pos)  # (R, T, 3) each
        self.enclose_points = np.stack([top, bottom], axis=2)  # (R, T, 2, 3) for Algorithm 8
        self.u = np.array([r.importance for r in self.rois], dtype=float)  # (R,)
        self.v = np.full(H, 1.0 / H)  # equal time weights (section 3.3)
        self.w = np.full(surrogate.N_CUBES, 1.0 / surrogate.N_CUBES)
        gps_period = np.array([r.gps_period_steps for r in self.rois], dtype=int)
        ticks = np.arange(1, H + 1)
        self.gps_mask = (gps_period[:, None] > 0) & (ticks[None, :] % np.maximum(gps_period, 1)[:, None] == 0)
        self.gps_sigma_m = np.array([r.gps_sigma_m for r in self.rois], dtype=float)
        gv = [
            r.gps_vertical_sigma_m if r.gps_vertical_sigma_m is not None else r.gps_sigma_m for r in self.rois
        ]
        self.gps_sigma3_m = (
            np.stack([self.gps_sigma_m, self.gps_sigma_m, np.asarray(gv, float)], axis=-1)
            if R
            else np.zeros((0, 3))
        )  # (R, 3) per-axis GPS noise sigma
        cam_pos = np.array([c.position_m for c in self.cameras]).reshape(-1, 3)
        ray = self.points[None] - cam_pos[:, None, None, None, :]  # (C, R, 2, T, 3)
        self.range_m = camera_distance_m(ray, 1e-6)  # (C, R, 2, T)
        # per-point pixel noise variance (px^2): the 2008 model's detector and distance factors
        r = noise_variance_px2(self.range_m, person_incidence_cos(ray, self.range_m),
                               config.detection.noise_constants(), DETECTOR_AND_DISTANCE)
        self.r_px2 = np.ascontiguousarray(r[..., 0])  # isotropic: R_uu = R_vv
        self.dynamic_occlusion = dynamic_occlusion
        # what the search minimises: an ilie_welch.objective.Objective (None: Eq. 32 itself)
        self.objective: Any = None
        # per-cycle memo tables, each behind a named method below
        self._occlusion: tuple[np.ndarray, ...] | None = None
        self._vis: np.ndarray | None = None  # (C, R, 2, T) visibility, filled per camera-ROI pair
        self._vis_done: np.ndarray | None = None  # (C, R) which pairs are filled
        self._visible_all: np.ndarray | None = None
        self._agency_visible: dict[tuple[int, tuple[int, ...]], np.ndarray] = {}
        self._transition_ticks: dict[tuple[int, bytes, bytes], int] = {}
        self._settings_tables: dict[tuple[int, tuple[int, ...]], tuple[np.ndarray, np.ndarray]] = {}
        self._settings: dict[tuple[int, tuple[int, ...], int, int], np.ndarray] = {}
        self._term_stores: dict[tuple[int, bytes], TermStore] = {}
        self._timeline_terms: dict[tuple[int, bytes], dict[bytes, tuple]] = {}
        self._agency_rows: dict[int, dict[Any, float]] = {}

    def success_probability(
        self,
        cam: int,
        focal_px: np.ndarray,
        roi_idx: ArrayLike,
        need: np.ndarray | None = None,
        ticks: np.ndarray | None = None,
    ) -> np.ndarray:
        """ms of Eq. 30-31 for in-frustum, dwelling points: detection probability by apparent height
        (person_height * focal / range, the simulator's ramp) times the occlusion test.
        focal_px (U,) -> (U, R', 2, T') at ``ticks`` (T',) (default 1..H).  ``need`` (R',) bool: only
        those ROIs' visibility is computed (the others, e.g. outside every frustum, get ms = 0).
        """
        det = self.config.detection
        roi_idx = np.asarray(roi_idx, dtype=int).reshape(-1)
        tk = slice(1, None) if ticks is None else ticks
        range_m = self.range_m[cam][roi_idx][..., tk]
        h_px = focal_px[:, None, None, None] * self.config.person_height_m / range_m
        if need is None:
            vis = self.visible_rows(cam, roi_idx)
        else:
            vis = np.zeros((roi_idx.size, 2, self.H + 1), dtype=bool)
            if need.any():
                vis[need] = self.visible_rows(cam, roi_idx[need])
        return detection_probability(h_px, det.p_detect_max, det.min_height_px, det.full_height_px,
                                     vis[None, ..., tk])

    # ------------------------------------------------------------------ visibility
    def _occlusion_inputs(self) -> tuple[np.ndarray, ...]:
        """Centres (T, R, 3), sample points (T, R, 2, 7, 3) and cube boxes (T, R, 2, 3) x2, once per cycle."""
        if self._occlusion is None:
            pos_t = np.swapaxes(self.pos, 0, 1)  # (T, R, 3)
            dmin, dmax = surrogate.cube_boxes_m(pos_t)
            self._occlusion = (pos_t, surrogate.sample_points_m(pos_t), dmin, dmax)
        return self._occlusion

    def _ensure_visibility(self, cam: int, roi_idx: np.ndarray) -> np.ndarray:
        """Compute (lazily, per camera-ROI pair) the visibility of the given ROIs from camera ``cam``;
        returns the (C, R, 2, T) table.

        Lazy because most pairs are never needed: a ROI outside every frustum a camera is tried with
        has ms = 0 whatever its occlusion, and IsClose tries only the nearest agencies.
        """
        C, R, T = len(self.cameras), len(self.rois), self.H + 1
        if self._vis is None or self._vis_done is None:
            self._vis = np.ones((C, R, 2, T))
            self._vis_done = np.zeros((C, R), dtype=bool)
        done = self._vis_done
        rois = np.unique(np.asarray(roi_idx, dtype=int).reshape(-1))
        rois = rois[~done[cam, rois]]
        if rois.size == 0:
            return self._vis
        if R <= EAGER_VISIBILITY_MAX_ROIS:  # few ROIs: all of this camera's pairs in one batch
            rois = np.flatnonzero(~done[cam])
        pos_t, pts_all, dmin, dmax = self._occlusion_inputs()
        o = self.cameras[cam].position_m
        pts = pts_all[:, rois]  # (T, M, 2, 7, 3)
        blocked = np.zeros(pts.shape[:-1], dtype=bool)
        if not self.occluders.empty:
            blocked |= visibility.static_blocked(o, self.occluders, pos_t[:, rois], pts)
        if self.dynamic_occlusion and R > 1:
            blocked |= visibility.dynamic_blocked(o, pos_t, pts, dmin, dmax, rois)
        vis = surrogate.cube_visibility_from_samples(~blocked)  # (T, M, 2)
        self._vis[cam, rois] = np.moveaxis(vis, 0, -1)
        done[cam, rois] = True
        return self._vis

    def visibility_rows(self, cam: int, roi_idx: ArrayLike) -> np.ndarray:
        """Visibility in [0, 1] of the model points of ROIs ``roi_idx`` from camera ``cam``: (R', 2, T)."""
        roi_idx = np.asarray(roi_idx, dtype=int).reshape(-1)
        if roi_idx.size == 0:
            return np.ones((0, 2, self.H + 1))
        return self._ensure_visibility(cam, roi_idx)[cam, roi_idx]

    def visible_rows(self, cam: int, roi_idx: ArrayLike) -> np.ndarray:
        """Model points of ROIs ``roi_idx`` not occluded from camera ``cam``: (R', 2, T) bool."""
        return self.visibility_rows(cam, roi_idx) >= self.config.occlusion_threshold

    @property
    def visibility(self) -> np.ndarray:
        """Visibility in [0, 1] of each model point: (C, R, 2, T) (section 6.1.1, 7 sample points).

        Static boxes and (dynamic_occlusion) the other ROIs' predicted cubes at the same tick occlude;
        computed for all ticks at once, per camera-ROI pair on demand (all pairs here).
        """
        C, R, T = len(self.cameras), len(self.rois), self.H + 1
        if C == 0 or R == 0:
            return np.ones((C, R, 2, T))
        table = self._vis
        for c in range(C):
            table = self._ensure_visibility(c, np.arange(R))
        assert table is not None  # C > 0: the loop ran
        return table

    @property
    def visible(self) -> np.ndarray:
        """Model point not occluded: (C, R, 2, T) bool (visibility >= threshold)."""
        if self._visible_all is None:
            self._visible_all = self.visibility >= self.config.occlusion_threshold
        return self._visible_all

    def agency_visible(self, cam: int, roi_idx: tuple[int, ...]) -> np.ndarray:
        """(T,) bool: at least one model point of the agency's ROIs is unoccluded for the camera."""
        key = (cam, roi_idx)
        out = self._agency_visible.get(key)
        if out is None:
            seen = self.visible_rows(cam, list(roi_idx)).any(axis=(0, 1))
            out = self._agency_visible[key] = np.asarray(seen)
        return out

    # ------------------------------------------------------------------ memo tables of the search
    def transition_ticks(self, cam: int, from_ptz: np.ndarray, to_ptz: np.ndarray) -> int:
        """Whole cycles a move takes (camera slew speeds, PtzCamera.transition_time_s); 0 if no move.

        BuildPlan asks the same moves many times per cycle."""
        a, b = np.asarray(from_ptz, dtype=float), np.asarray(to_ptz, dtype=float)
        key = (cam, a.tobytes(), b.tobytes())
        out = self._transition_ticks.get(key)
        if out is None:
            if np.all(np.abs(b - a) <= SETTING_TOL):
                out = 0
            else:
                t_s = float(self.cameras[cam].transition_time_s(a, b))
                out = max(1, math.ceil(t_s / self.config.dt_s - 1e-9))
            self._transition_ticks[key] = out
        return out

    def settings_table(self, cam: int, roi_idx: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """ComputeSettings (Algorithm 8) for every dwell (d, d + 1 .. d + max_dwell) of the agency:
        settings (T, L, 3) and fits (T, L) ([d, l] ends at d + l + 1); one batch per (camera, agency)."""
        key = (cam, roi_idx)
        out = self._settings_tables.get(key)
        if out is None:
            T = self.H + 1
            pts = self.enclose_points[list(roi_idx)].transpose(1, 0, 2, 3).reshape(T, -1, 3)
            out = self._settings_tables[key] = compute_settings_table(
                self.cameras[cam], pts, self.config.max_dwell_steps, self.config.fov_margin
            )
        return out

    def settings_for(self, cam: int, roi_idx: tuple[int, ...], d: int, e: int) -> np.ndarray:
        """ComputeSettings(c, a, d, e) (Algorithm 8) for ticks d..e-1 (clamped to the horizon)."""
        T = self.H + 1
        d = min(max(d, 0), T - 1)
        e = min(max(e, d + 1), T)
        if e - d <= self.config.max_dwell_steps:
            return self.settings_table(cam, roi_idx)[0][d, e - d - 1]
        key = (cam, roi_idx, d, e)
        out = self._settings.get(key)
        if out is None:
            pts = self.enclose_points[list(roi_idx), d:e].reshape(-1, 3)
            p, t, z, _ = compute_settings(self.cameras[cam], pts, self.config.fov_margin)
            out = self._settings[key] = np.array([p, t, z])
        return out

    def term_store(self, cam: int, roi_idx: np.ndarray) -> TermStore:
        """The metric's camera terms of camera ``cam`` for ROIs ``roi_idx`` (ilie_welch.metric fills it)."""
        key = (cam, np.asarray(roi_idx).tobytes())
        store = self._term_stores.get(key)
        if store is None:
            store = self._term_stores[key] = TermStore(2 * np.asarray(roi_idx).size, self.H)
        return store

    def timeline_terms(self, cam: int, roi_idx: np.ndarray) -> dict[bytes, tuple]:
        """The metric's measurement lists of camera ``cam``'s timelines for ROIs ``roi_idx``, by timeline
        (ilie_welch.metric fills it)."""
        return self._timeline_terms.setdefault((cam, np.asarray(roi_idx).tobytes()), {})

    def agency_row_metrics(self) -> dict[Any, float]:
        """Metric({a}, P_a) of every agency row evaluated so far this cycle under the current objective,
        by ilie_welch.aggregation's row key (greedy assignment and local planning ask many again)."""
        return self._agency_rows.setdefault(id(self.objective), {})
