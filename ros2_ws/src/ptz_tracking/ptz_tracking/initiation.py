"""Track initiation: births from GPS fixes and from the detections no track explains.

An unexplained detection starts a track by two-camera triangulation (with a detection of another
camera still pending within ``birth_window_s``), or from one camera plus the ground-plane
assumption when that places the person within ``birth_ground_plane_max_sigma_m``; otherwise it
waits for a partner.  Camera births are conditioned once on the centre-height prior.  An
unassociated GPS fix starts a track at its ENU position, its altitude fused with the centre-height
prior (Ilie & Welch 2012 section 3.1.2: H selects the position).  The initial state and covariance
come from the shared motion model (ptz_core.motion, Table I).
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel
from ptz_tracking.geometry import intersect_plane_z, numeric_point_jacobian, pixel_rays, triangulate_two_rays
from ptz_tracking.measurements import CameraFrame, GpsFix
from ptz_tracking.track_store import PendingDetection, TrackIds, TrackMeta, TrackState
from ptz_tracking.tracker_config import STATUS_CONFIRMED, STATUS_TENTATIVE, TrackerConfig


class Initiator:
    """Starts tracks (appended to the state after the existing ones) with ids from TrackIds."""

    def __init__(self, config: TrackerConfig, model: MotionModel, cameras: dict[str, PtzCamera],
                 ids: TrackIds, stats: Counter) -> None:
        self.config = config
        self.model = model
        self.cameras = cameras  # the tracker's camera registry (kept up to date by Tracker.add_camera)
        self.ids = ids
        self.stats = stats

    def birth(self, state: TrackState, key: tuple, t_s: float, pos_m: np.ndarray, pos_cov: np.ndarray,
              status: int, sensor: str, gt_id: str) -> TrackMeta:
        """Append a track at pos_m (3,) with position covariance pos_cov (3, 3) [m^2], first hit by sensor."""
        x = self.model.initial_state(pos_m)
        P = self.model.initial_covariance(pos_cov, velocity_sigma_m_s=self.config.initial_velocity_sigma_m_s)
        if (self.model.n_derivs >= 2 and self.model.ground_plane_z is None
                and self.model.vertical_random_walk_sigma_v_m_s is None):
            # people walk on the ground: their centre hardly moves vertically.  A loose vertical velocity
            # lets a far camera's depth error leak into z (the ray's slope couples them) and drift the track
            vz = self.model.n_axes + 2
            P[vz, vz] = self.config.initial_vertical_velocity_sigma_m_s**2
        m = TrackMeta(self.ids.issue(key, t_s), t_s, status, [True], 1, t_s, {sensor: t_s})
        if sensor in self.cameras:
            m.camera_update_s = t_s
        if gt_id:
            m.gt_counts[gt_id] += 1
        state.append(x, P, m)
        self.stats["births"] += 1
        state.merge_pending = True
        return m

    def from_gps(self, state: TrackState, fix: GpsFix, enu_m: np.ndarray, cov_m2: np.ndarray,
                 has_alt: bool) -> TrackMeta:
        """A track from an unassociated fix at enu_m (3,) with covariance cov_m2 (3, 3)."""
        cfg = self.config
        pos = enu_m.copy()
        cov = cov_m2.copy()
        # people stand on the ground: fuse the (poor) GPS altitude with the centre-height prior
        h, vh = cfg.target_center_height_m, cfg.center_height_sigma_m**2
        vg = cov[2, 2] if has_alt else np.inf
        pos[2] = h if not np.isfinite(vg) else (pos[2] * vh + h * vg) / (vh + vg)
        cov[2, :] = cov[:, 2] = 0.0
        cov[2, 2] = vh if not np.isfinite(vg) else vh * vg / (vh + vg)
        confirmed = cfg.gps_birth_confirmed and cfg.gps_birth_confirm_hits <= 1
        status = STATUS_CONFIRMED if confirmed else STATUS_TENTATIVE
        key = ("gps", fix.unit_id, fix.t_s)
        m = self.birth(state, key, fix.t_s, pos, cov, status, fix.unit_id, fix.gt_id)
        m.gps_born = cfg.gps_birth_confirmed and not confirmed
        self.stats["births_gps"] += 1
        return m

    def from_detections(self, state: TrackState, fr: CameraFrame, cam: PtzCamera, idx: np.ndarray,
                        Z: np.ndarray, R: np.ndarray) -> None:
        """Births from the unexplained detections idx of frame fr (Z (M, 2) px, R (M, 2, 2) px^2)."""
        cfg = self.config
        state.pending = [p for p in state.pending if fr.t_s - p.t_s <= cfg.birth_window_s]
        dirs = pixel_rays(cam, Z[idx], fr.pan_rad, fr.tilt_rad, fr.zoom)
        origin = cam.position_m
        for k, j in enumerate(idx):
            key = (fr.camera_id, fr.t_s, int(j))
            gt = fr.gt_ids[j] if fr.gt_ids is not None else ""
            if cfg.birth_triangulation and self._triangulate(state, fr, cam, key, dirs[k], Z[j], R[j], gt):
                continue
            if cfg.birth_ground_plane and self._on_ground_plane(state, fr, cam, key, dirs[k], Z[j], R[j], gt):
                continue
            if cfg.birth_triangulation:
                state.pending.append(PendingDetection(fr.t_s, fr.camera_id, origin, dirs[k], key, gt, Z[j],
                                                      R[j], fr.pan_rad, fr.tilt_rad, fr.zoom))

    def _triangulate(self, state: TrackState, fr: CameraFrame, cam: PtzCamera, key: tuple, d: np.ndarray,
                     z: np.ndarray, Rz: np.ndarray, gt: str) -> bool:
        """A track where the ray d (3,) of detection z (2,) [px] nearly meets another camera's pending ray."""
        cfg = self.config
        cands = [p for p in state.pending if p.camera_id != fr.camera_id]
        if not cands:
            return False
        o1 = np.stack([p.origin_m for p in cands])
        d1 = np.stack([p.dir_m for p in cands])
        mid, gap, s1, s2 = triangulate_two_rays(o1, d1, cam.position_m[None], d[None])
        lo, hi = cfg.birth_min_depth_m, cfg.birth_max_depth_m
        zlo, zhi = cfg.birth_z_range_m
        # a plausible person: both rays forward, they nearly meet, and at a body-centre height (ghost
        # intersections of two different people's rays mostly land under ground or in the air)
        okm = ((gap < cfg.birth_max_ray_gap_m) & (s1 > lo) & (s2 > lo) & (s1 < hi) & (s2 < hi)
               & (mid[:, 2] >= zlo) & (mid[:, 2] <= zhi))
        if not okm.any():
            return False
        b = int(np.argmin(np.where(okm, gap, np.inf)))
        p = cands[b]
        cam1 = self.cameras[p.camera_id]
        # covariance: propagate both pixel covariances through the triangulation numerically
        def tri_a(uv: np.ndarray) -> np.ndarray:
            da = pixel_rays(cam1, uv, p.pan, p.tilt, p.zoom)
            return triangulate_two_rays(cam1.position_m[None], da, cam.position_m[None], d[None])[0]

        def tri_b(uv: np.ndarray) -> np.ndarray:
            db = pixel_rays(cam, uv, fr.pan_rad, fr.tilt_rad, fr.zoom)
            return triangulate_two_rays(cam1.position_m[None], p.dir_m[None], cam.position_m[None], db)[0]

        Ja = numeric_point_jacobian(tri_a, p.uv_px[None])[0]
        Jb = numeric_point_jacobian(tri_b, z[None])[0]
        motion = (cfg.initial_velocity_sigma_m_s * (fr.t_s - p.t_s)) ** 2 + gap[b] ** 2 + 0.05**2
        cov = Ja @ p.cov_px2 @ Ja.T + Jb @ Rz @ Jb.T + np.eye(3) * motion
        pos, cov = self._with_height_prior(mid[b], cov)
        state.pending.remove(p)
        m = self.birth(state, ("tri", p.key, key), fr.t_s, pos, cov, STATUS_TENTATIVE, fr.camera_id, gt)
        if p.gt_id:
            m.gt_counts[p.gt_id] += 1
        m.updated_by[p.camera_id] = p.t_s
        self.stats["births_triangulation"] += 1
        return True

    def _with_height_prior(self, pos_m: np.ndarray, cov_m2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Condition a birth estimate on the centre-height prior z ~ N(target_center_height_m,
        center_height_sigma_m^2): a scalar Kalman update on z (Eq. 17-19 with H = e_z).  Far cameras'
        depth errors are strongly correlated with z along their rays, so the prior also tightens depth.
        Applied once per track (a prior, not a repeated measurement), so the filter stays consistent."""
        cfg = self.config
        if self.model.ground_plane_z is not None:
            return pos_m, cov_m2
        s = cov_m2[2, 2] + cfg.center_height_sigma_m**2
        k = cov_m2[:, 2] / s
        pos = pos_m + k * (cfg.target_center_height_m - pos_m[2])
        cov = cov_m2 - np.outer(k, cov_m2[2, :])
        return pos, 0.5 * (cov + cov.T)

    def _on_ground_plane(self, state: TrackState, fr: CameraFrame, cam: PtzCamera, key: tuple, d: np.ndarray,
                         z: np.ndarray, Rz: np.ndarray, gt: str) -> bool:
        """A track where the ray d (3,) of detection z (2,) [px] meets the centre-height plane."""
        cfg = self.config
        h = cfg.target_center_height_m
        pt, s = intersect_plane_z(cam.position_m, d[None], h)
        if not (cfg.birth_min_depth_m < s[0] < cfg.birth_max_depth_m):
            return False

        def on_plane(uv: np.ndarray, hh: float = h) -> np.ndarray:
            rays = pixel_rays(cam, uv, fr.pan_rad, fr.tilt_rad, fr.zoom)
            return intersect_plane_z(cam.position_m, rays, hh)[0]

        Ju = numeric_point_jacobian(on_plane, z[None])[0]
        dh = 0.05
        Jh = (on_plane(z[None], h + dh) - on_plane(z[None], h - dh))[0] / (2 * dh)
        cov = Ju @ Rz @ Ju.T + np.outer(Jh, Jh) * cfg.center_height_sigma_m**2 + np.eye(3) * 0.05**2
        if np.linalg.eigvalsh(cov[:2, :2])[-1] > cfg.birth_ground_plane_max_sigma_m**2:
            # a far, grazing view: the height prior fixes the depth too loosely (the ray meets the plane at a
            # shallow angle); such a track would gobble its neighbours' detections.  Wait for a second camera
            # (triangulation) or a GPS fix instead.
            self.stats["births_ground_plane_declined"] += 1
            return False
        self.birth(state, ("gp", key), fr.t_s, pt[0], cov, STATUS_TENTATIVE, fr.camera_id, gt)
        self.stats["births_ground_plane"] += 1
        return True
