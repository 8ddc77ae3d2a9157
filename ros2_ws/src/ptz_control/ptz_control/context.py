"""Per-cycle planning context: predicted ROI trajectories, model points and visibilities.

Everything here is independent of the cameras' plans and so computed once per planning cycle:
the predicted means (zero innovation, Eq. 29: the mean follows the process model alone), the
surrogate model points of every ROI at every tick, and the static + dynamic visibility of every
model point from every camera (the paper's precomputed ``c.Visib.``, Algorithm 5, and the dynamic
occlusions of Algorithm 4).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ptz_control.model import PlannerConfig, ROIEstimate
from ptz_core import occlusion, surrogate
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


@dataclass
class Occluders:
    """Static axis-aligned box occluders: box_min_m, box_max_m (B, 3)."""

    box_min_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    box_max_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @classmethod
    def from_boxes(cls, boxes) -> Occluders:
        """From objects with min_m / max_m (ptz_core.scenario.BoxOccluder) or (min, max) pairs."""
        mins, maxs = [], []
        for b in boxes:
            lo, hi = (b.min_m, b.max_m) if hasattr(b, "min_m") else b
            mins.append(np.asarray(lo, float))
            maxs.append(np.asarray(hi, float))
        if not mins:
            return cls()
        return cls(np.array(mins).reshape(-1, 3), np.array(maxs).reshape(-1, 3))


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
        self._cache: dict = {}

    def success_probability(
        self, cam: int, focal_px: np.ndarray, roi_idx, need: np.ndarray | None = None
    ) -> np.ndarray:
        """ms of Eq. 30-31 for in-frustum, dwelling points: detection probability by apparent height
        (person_height * focal / range, the simulator's ramp) times the occlusion test.
        focal_px (U,) -> (U, R', 2, H) for ticks 1..H.  ``need`` (R',) bool: only those ROIs' visibility
        is computed (the others, e.g. outside every frustum, get ms = 0).
        """
        det = self.config.detection
        roi_idx = np.asarray(roi_idx, dtype=int).reshape(-1)
        h_px = (
            focal_px[:, None, None, None]
            * self.config.person_height_m
            / self.range_m[cam][roi_idx][None, ..., 1:]
        )
        if need is None:
            vis = self.visible_rows(cam, roi_idx)
        else:
            vis = np.zeros((roi_idx.size, 2, self.H + 1), dtype=bool)
            if need.any():
                vis[need] = self.visible_rows(cam, roi_idx[need])
        return detection_probability(h_px, det.p_detect_max, det.min_height_px, det.full_height_px,
                                     vis[None, ..., 1:])

    def _occlusion_inputs(self):
        """Sample points (T, R, 2, 7, 3), cube boxes (T, R, 2, 3) x2 and centres (T, R, 3), once per cycle."""
        if "occ_in" not in self._cache:
            pos_t = np.swapaxes(self.pos, 0, 1)  # (T, R, 3)
            dmin, dmax = surrogate.cube_boxes_m(pos_t)
            self._cache["occ_in"] = (pos_t, surrogate.sample_points_m(pos_t), dmin, dmax)
        return self._cache["occ_in"]

    def _ensure_visibility(self, cam: int, roi_idx: np.ndarray) -> None:
        """Compute (lazily, per camera-ROI pair) the visibility of the given ROIs from camera ``cam``.

        Lazy because most pairs are never needed: a ROI outside every frustum a camera is tried with
        has ms = 0 whatever its occlusion, and IsClose tries only the nearest agencies.
        """
        C, R, T = len(self.cameras), len(self.rois), self.H + 1
        if "vis_arr" not in self._cache:
            self._cache["vis_arr"] = np.ones((C, R, 2, T))
            self._cache["vis_done"] = np.zeros((C, R), dtype=bool)
        done = self._cache["vis_done"]
        rois = np.unique(np.asarray(roi_idx, dtype=int).reshape(-1))
        rois = rois[~done[cam, rois]]
        if rois.size == 0:
            return
        if R <= EAGER_VISIBILITY_MAX_ROIS:  # few ROIs: all of this camera's pairs in one batch
            rois = np.flatnonzero(~done[cam])
        pos_t, pts_all, dmin, dmax = self._occlusion_inputs()
        o = self.cameras[cam].position_m
        pts = pts_all[:, rois]  # (T, M, 2, 7, 3)
        blocked = np.zeros(pts.shape[:-1], dtype=bool)
        if self.occluders.box_min_m.size:
            blocked |= self._static_blocked(o, pos_t[:, rois], pts)
        if self.dynamic_occlusion and R > 1:
            blocked |= self._dynamic_blocked(o, pos_t, pts, dmin, dmax, rois)
        vis = surrogate.cube_visibility_from_samples(~blocked)  # (T, M, 2)
        self._cache["vis_arr"][cam, rois] = np.moveaxis(vis, 0, -1)
        done[cam, rois] = True

    def visibility_rows(self, cam: int, roi_idx) -> np.ndarray:
        """Visibility in [0, 1] of the model points of ROIs ``roi_idx`` from camera ``cam``: (R', 2, T)."""
        roi_idx = np.asarray(roi_idx, dtype=int).reshape(-1)
        if roi_idx.size == 0:
            return np.ones((0, 2, self.H + 1))
        self._ensure_visibility(cam, roi_idx)
        return self._cache["vis_arr"][cam, roi_idx]

    def visible_rows(self, cam: int, roi_idx) -> np.ndarray:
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
        for c in range(C):
            self._ensure_visibility(c, np.arange(R))
        return self._cache["vis_arr"]

    def _static_blocked(self, o: np.ndarray, pos_t: np.ndarray, pts: np.ndarray) -> np.ndarray:
        """Sample points (T, M, 2, 7) hidden by a static box, testing only the (tick, target, box)
        triples whose bounding spheres can overlap the line of sight (as ``_dynamic_blocked``):
        exactly occlusion.segments_hit_boxes at a fraction of the cost.  pos_t (T, M, 3) centres."""
        bmin, bmax = self.occluders.box_min_m, self.occluders.box_max_m
        rad = float(np.sqrt(0.5**2 + 0.5**2 + 1.0**2))  # target sample points lie within this of the centre
        b_c = 0.5 * (bmin + bmax)  # (B, 3)
        b_r = 0.5 * np.linalg.norm(bmax - bmin, axis=-1)  # (B,)
        ray = pos_t - o  # (T, M, 3)
        d = np.maximum(np.linalg.norm(ray, axis=-1), 1e-9)  # (T, M)
        u = ray / d[..., None]
        bray = b_c - o  # (B, 3)
        bd = np.maximum(np.linalg.norm(bray, axis=-1), 1e-9)
        bu = bray / bd[:, None]
        cosang = np.clip(u @ bu.T, -1.0, 1.0)  # (T, M, B)
        half_t = np.arcsin(np.clip(rad / d, 0.0, 1.0))
        half_b = np.where(bd <= b_r, np.pi, np.arcsin(np.clip(b_r / bd, 0.0, 1.0)))  # camera inside: all
        near = np.arccos(cosang) <= half_t[..., None] + half_b + 1e-6
        in_front = bd - b_r < d[..., None] + rad + 1e-6
        t_i, i_i, b_i = np.nonzero(near & in_front)
        blocked = np.zeros(pts.shape[:-1], dtype=bool)
        if t_i.size:
            hits = occlusion.segment_box_hits(
                o, pts[t_i, i_i], bmin[b_i][:, None, None, None], bmax[b_i][:, None, None, None]
            ).any(axis=-1)  # (P, 2, 7)
            np.logical_or.at(blocked, (t_i, i_i), hits)
        return blocked

    @staticmethod
    def _dynamic_blocked(o, pos_t, pts, dmin, dmax, targets=None) -> np.ndarray:
        """Sample points (T, M, 2, 7) of the ``targets`` (M,) ROIs (default all) hidden by another ROI's
        cubes, testing only the (tick, target, occluder) triples whose bounding spheres (radius 1.22 m
        around the centre) can overlap the line of sight: an exact result at a fraction of the
        all-pairs cost.  pts (T, M, 2, 7, 3) are the targets' sample points.
        """
        T, R = pos_t.shape[:2]
        if targets is None:
            targets = np.arange(R)
        M = len(targets)
        rad = float(np.sqrt(0.5**2 + 0.5**2 + 1.0**2))
        ray = pos_t - o  # (T, R, 3)
        d = np.maximum(np.linalg.norm(ray, axis=-1), 1e-9)  # (T, R)
        u = ray / d[..., None]
        cosang = np.clip(u[:, targets] @ np.swapaxes(u, 1, 2), -1.0, 1.0)  # (T, M, R)
        half = np.arcsin(np.clip(rad / d, 0.0, 1.0))  # (T, R)
        near = np.arccos(cosang) <= half[:, targets, None] + half[:, None, :] + 1e-6
        in_front = d[:, None, :] - rad < d[:, targets, None] + rad
        not_self = targets[:, None] != np.arange(R)[None, :]
        cand = near & in_front & not_self[None]
        blocked = np.zeros((T, M, 2, 7), dtype=bool)
        t_i, i_i, j_i = np.nonzero(cand)
        if t_i.size:
            hits = occlusion.segment_box_hits(
                o,
                pts[t_i, i_i][:, :, :, None, :].reshape(-1, 2, 7, 3),
                dmin[t_i, j_i][:, None, None],
                dmax[t_i, j_i][:, None, None],
            ).any(axis=-1)  # (P, 2, 7)
            np.logical_or.at(blocked, (t_i, i_i), hits)
        return blocked

    @property
    def visible(self) -> np.ndarray:
        """Model point not occluded: (C, R, 2, T) bool (visibility >= threshold)."""
        if "visible_all" not in self._cache:
            self._cache["visible_all"] = self.visibility >= self.config.occlusion_threshold
        return self._cache["visible_all"]

    def agency_visible(self, cam: int, roi_idx: tuple[int, ...]) -> np.ndarray:
        """(T,) bool: at least one model point of the agency's ROIs is unoccluded for the camera."""
        key = ("vis", cam, roi_idx)
        if key not in self._cache:
            self._cache[key] = self.visible_rows(cam, list(roi_idx)).any(axis=(0, 1))
        return self._cache[key]
