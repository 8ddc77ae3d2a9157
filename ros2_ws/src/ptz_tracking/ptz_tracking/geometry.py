"""Back-projection, two-ray triangulation and ground-plane intersection for track birth.

These invert the shared camera model (ptz_core.camera.PtzCamera, Eq. 9-13 with plumb_bob
distortion) to start tracks from detections that no track explains.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ptz_core.camera import PtzCamera


def pixel_rays(cam: PtzCamera, uv_px: np.ndarray, pan: float, tilt: float, zoom: float) -> np.ndarray:
    """Unit ray directions in the map frame (M, 3) through pixels uv_px (M, 2) at this PTZ setting.

    Undistortion by fixed-point iteration (as OpenCV's undistortPoints), exact for no distortion.
    """
    uv = np.asarray(uv_px, dtype=float).reshape(-1, 2)
    fx = float(cam.focal_px(zoom))
    fy = fx * cam.pixel_aspect
    xd = (uv[:, 0] - cam.cx) / fx
    yd = (uv[:, 1] - cam.cy) / fy
    x, y = xd.copy(), yd.copy()
    if cam.has_distortion:
        k1, k2, p1, p2, k3 = cam.distortion
        for _ in range(8):
            r2 = x * x + y * y
            radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
            dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
            dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
            x = (xd - dx) / radial
            y = (yd - dy) / radial
    d_cam = np.stack([x, y, np.ones_like(x)], axis=-1)
    R = cam.R_cam_map(pan, tilt)  # map -> optical
    d_map = d_cam @ R  # (R^T d)^T
    return d_map / np.linalg.norm(d_map, axis=-1, keepdims=True)


def intersect_plane_z(origin_m: np.ndarray, dirs: np.ndarray, z_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Points where rays origin + s dir meet the plane z = z_m: (M, 3) and the ray parameter s (M,).

    Rays parallel to or pointing away from the plane get s <= 0 (the caller rejects them).
    """
    dz = dirs[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(np.abs(dz) > 1e-9, (z_m - origin_m[2]) / dz, -1.0)
    return origin_m + s[:, None] * dirs, s


def triangulate_two_rays(
    o1: np.ndarray, d1: np.ndarray, o2: np.ndarray, d2: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closest-approach midpoints of ray pairs (batched over leading dims).

    o (..., 3), d (..., 3) unit -> (midpoint (..., 3), gap_m (...), s1 (...), s2 (...)); s are ray
    depths (negative: behind a camera).  Near-parallel pairs get gap = inf.
    """
    w0 = o1 - o2
    a = np.sum(d1 * d1, -1)
    b = np.sum(d1 * d2, -1)
    c = np.sum(d2 * d2, -1)
    d = np.sum(d1 * w0, -1)
    e = np.sum(d2 * w0, -1)
    den = a * c - b * b
    ok = den > 1e-6
    with np.errstate(divide="ignore", invalid="ignore"):
        s1 = np.where(ok, (b * e - c * d) / den, np.nan)
        s2 = np.where(ok, (a * e - b * d) / den, np.nan)
    p1 = o1 + s1[..., None] * d1
    p2 = o2 + s2[..., None] * d2
    gap = np.where(ok, np.linalg.norm(p1 - p2, axis=-1), np.inf)
    return 0.5 * (p1 + p2), gap, s1, s2


def numeric_point_jacobian(
    fun: Callable[[np.ndarray], np.ndarray], uv: np.ndarray, eps_px: float = 0.5
) -> np.ndarray:
    """Central-difference d point / d (u, v) of a pixel -> point map, (M, 3, 2)."""
    cols = []
    for k in range(2):
        du = np.zeros_like(uv)
        du[:, k] = eps_px
        cols.append((fun(uv + du) - fun(uv - du)) / (2 * eps_px))
    return np.stack(cols, axis=-1)
