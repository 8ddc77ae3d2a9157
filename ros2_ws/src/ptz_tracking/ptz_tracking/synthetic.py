"""A small self-contained synthetic world for tests and benchmarks of the tracker core.

Targets follow the PV model exactly (discrete process noise drawn from Q, Table I), so filter
consistency (NEES) can be checked against known noise; static cameras on a ring look at the centre;
detections are exact projections plus Gaussian pixel noise; GPS fixes are ENU positions plus Gaussian
noise converted to WGS-84 about a datum.  No occlusion, no clutter unless asked.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ptz_core import geodesy
from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel
from ptz_tracking.measurements import COVARIANCE_TYPE_DIAGONAL_KNOWN, CameraFrame, GpsFix

DATUM = (35.9049, -79.0469, 80.0)


def ring_cameras(n: int, radius_m: float = 25.0, height_m: float = 6.0, width_px: int = 1280,
                 height_px: int = 720, max_hfov_deg: float = 90.0) -> list[PtzCamera]:
    """n static cameras on a circle around the origin, each looking at (0, 0, 0.85) at zoom 1."""
    cams = []
    for k in range(n):
        a = 2 * np.pi * k / n
        cam = PtzCamera(f"cam{k + 1}", np.array([radius_m * np.cos(a), radius_m * np.sin(a), height_m]),
                        width_px=width_px, height_px=height_px, max_hfov_deg=max_hfov_deg)
        cams.append(cam)
    return cams


def camera_pose_at_center(
    cam: PtzCamera, target: Sequence[float] = (0.0, 0.0, 0.85)
) -> tuple[float, float, float]:
    pan, tilt = cam.look_at(np.asarray(target, dtype=float))
    return float(pan), float(tilt), 1.0


@dataclass
class SyntheticWorld:
    """PV targets in a box, ring cameras; generates time-ordered measurement streams."""

    cameras: list[PtzCamera]
    n_targets: int = 1
    seed: int = 0
    q_m2_s3: tuple[float, float, float] = (0.3, 0.3, 0.0)
    pixel_sigma_px: float = 1.5
    gps_sigma_m: float = 2.0
    extent_m: float = 12.0
    center_height_m: float = 0.85
    speed_m_s: float = 1.2
    velocity_sigma_m_s: float | None = None  # Gaussian initial velocity (consistency tests) instead of speed
    height_sigma_m: float = 0.0  # spread of the centre height about center_height_m
    steer: bool = False  # gently steer targets back into the box (a manoeuvre the PV model does not know)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.model = MotionModel("PV", q=list(self.q_m2_s3))
        self.poses = {c.camera_id: camera_pose_at_center(c) for c in self.cameras}
        ang = self.rng.uniform(0, 2 * np.pi, self.n_targets)
        p = self.rng.uniform(-0.6 * self.extent_m, 0.6 * self.extent_m, (self.n_targets, 2))
        self.x = np.zeros((self.n_targets, 6))
        self.x[:, :2] = p
        self.x[:, 2] = self.center_height_m + self.height_sigma_m * self.rng.standard_normal(self.n_targets)
        if self.velocity_sigma_m_s is None:
            self.x[:, 3] = self.speed_m_s * np.cos(ang)
            self.x[:, 4] = self.speed_m_s * np.sin(ang)
        else:
            self.x[:, 3:5] = self.velocity_sigma_m_s * self.rng.standard_normal((self.n_targets, 2))
        self.t = 0.0
        self.ids = [f"person{i + 1}" for i in range(self.n_targets)]

    def step(self, dt: float) -> None:
        """Advance truth by dt with process noise drawn from Q(dt) (Table I)."""
        Q = self.model.Q(dt)
        L = np.linalg.cholesky(Q + 1e-15 * np.eye(6))
        self.x = self.x @ self.model.F(dt).T + self.rng.standard_normal((self.n_targets, 6)) @ L.T
        if self.steer:
            out = np.linalg.norm(self.x[:, :2], axis=1) > self.extent_m
            self.x[out, 3:5] -= 0.5 * dt * self.x[out, :2] / np.linalg.norm(self.x[out, :2], axis=1)[:, None]
        self.t += dt

    def frame(self, cam: PtzCamera, frame_index: int = 0) -> CameraFrame:
        """Detections of all visible targets by cam at the current truth time (1 px-level noise)."""
        pan, tilt, zoom = self.poses[cam.camera_id]
        uv, _ = cam.project(self.x[:, :3], pan, tilt, zoom)
        vis = cam.in_frustum(self.x[:, :3], pan, tilt, zoom)
        uvn = uv[vis] + self.rng.normal(0.0, self.pixel_sigma_px, (int(vis.sum()), 2))
        cov = np.broadcast_to(np.eye(2) * self.pixel_sigma_px**2, (uvn.shape[0], 2, 2)).copy()
        gts = [g for g, v in zip(self.ids, vis, strict=True) if v]
        return CameraFrame(cam.camera_id, self.t, pan, tilt, zoom, uvn, cov, gts, frame_index)

    def gps(self, i: int, unit_id: str | None = None) -> GpsFix:
        """A GPS fix of target i with known diagonal covariance."""
        enu = self.x[i, :3] + self.rng.normal(0.0, self.gps_sigma_m, 3)
        lat, lon, alt = geodesy.enu_to_wgs84(enu, DATUM)
        return GpsFix(unit_id or f"gps{i + 1}", self.t, float(lat), float(lon), float(alt),
                      np.eye(3) * self.gps_sigma_m**2, COVARIANCE_TYPE_DIAGONAL_KNOWN, 0, self.ids[i])
