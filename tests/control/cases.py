"""Hand-made planning cases shared by the planner tests (cameras, ROIs, occluders)."""

from __future__ import annotations

import numpy as np

from ptz_control.model import ROIEstimate
from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel

MODEL = MotionModel("PV", q=1.0)


def camera(cid: str, x: float, y: float, z: float = 6.0, yaw_deg: float = 0.0, **kw) -> PtzCamera:
    """A camera whose mount looks along yaw_deg (pan 0), with default 1280x720, 90 deg, x1-x20."""
    c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return PtzCamera(cid, np.array([x, y, z]), R_map_mount=R, **kw)


def roi(
    rid: str,
    x: float,
    y: float,
    vx: float = 0.0,
    vy: float = 0.0,
    sigma_m: float = 0.5,
    importance: float = 1.0,
    gps_period_steps: int = 0,
) -> ROIEstimate:
    """A person at (x, y) (centre 0.9 m above ground) moving at (vx, vy) m/s."""
    xs = MODEL.initial_state(np.array([x, y, 0.9]), np.array([vx, vy, 0.0]))
    P = MODEL.initial_covariance(np.eye(3) * sigma_m**2, velocity_sigma_m_s=0.5)
    return ROIEstimate(rid, xs, P, importance=importance, gps_period_steps=gps_period_steps)


def ring_cameras(n: int = 4, radius_m: float = 25.0) -> list[PtzCamera]:
    """n cameras on a ring around the origin, each mount facing the centre."""
    out = []
    for i in range(n):
        a = 2 * np.pi * i / n
        out.append(camera(f"cam{i}", radius_m * np.cos(a), radius_m * np.sin(a), yaw_deg=np.degrees(a) + 180))
    return out
