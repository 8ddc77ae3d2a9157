"""Camera views shared by the baselines and the other papers' policies: aim at a point, frame a
person, scan patterns over the ground, reachability.

Each returns settings (pan_rad, tilt_rad, zoom) clipped to the camera's limits.
"""

from __future__ import annotations

import numpy as np

from ptz_control.ilie_welch.settings import compute_settings
from ptz_core import surrogate
from ptz_core.camera import PtzCamera


def default_setting(cam: PtzCamera, point_m: np.ndarray) -> np.ndarray:
    """Zoomed out, aimed at a point (clipped to the limits)."""
    pan, tilt = cam.look_at(point_m)
    p, t, z = cam.clip_setting(pan, tilt, cam.zoom_limits[0])
    return np.array([float(p), float(t), float(z)])


def zoom_onto_person(cam: PtzCamera, position_m: np.ndarray, margin: float = 0.3) -> np.ndarray:
    """(3,) setting that frames a person (both surrogate cubes, Algorithm 8 of the planner) with a margin."""
    top, bottom = surrogate.top_bottom_points_m(np.asarray(position_m, float))
    p, t, z, _ = compute_settings(cam, np.stack([top, bottom]), margin=margin)
    return np.array([p, t, z])


def ground_grid(extent_m: np.ndarray, cell_m: float, z_m: float) -> np.ndarray:
    """Centres (G, 3) of square ground cells of side cell_m over the extent, at height z_m."""
    xs = np.arange(extent_m[0] + cell_m / 2, extent_m[1], cell_m)
    ys = np.arange(extent_m[2] + cell_m / 2, extent_m[3], cell_m)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    return np.stack([X.ravel(), Y.ravel(), np.full(X.size, z_m)], axis=-1)


def scan_setpoints(
    cam: PtzCamera, extent_m: np.ndarray, zoom: float, ground_z_m: float = 0.0, max_range_m: float = 80.0
) -> np.ndarray:
    """Scan pattern (K, 3) of one camera at a fixed zoom: look-at points on a ground grid whose spacing is
    the view's ground footprint, reachable and in range, ordered by pan then tilt (boustrophedon)."""
    hfov = float(cam.hfov_rad(zoom))
    # footprint at a typical range: the extent's centre distance
    centre = np.array([(extent_m[0] + extent_m[1]) / 2, (extent_m[2] + extent_m[3]) / 2, ground_z_m])
    rng_m = max(float(np.linalg.norm(centre - cam.position_m)), 3.0)
    spacing = max(2.0 * rng_m * np.tan(hfov / 2.0) * 0.8, 1.0)
    pts = ground_grid(extent_m, spacing, ground_z_m + 0.9)
    d = np.linalg.norm(pts - cam.position_m, axis=-1)
    pts = pts[(d <= max_range_m) & (d > 1.0)]
    if pts.shape[0] == 0:
        return np.array([[0.0, 0.0, zoom]])
    pan, tilt = cam.look_at(pts)
    ok = cam.within_limits(pan, tilt, zoom)
    if not ok.any():
        ok[:] = True
    pan, tilt = pan[ok], tilt[ok]
    # boustrophedon over pan bins
    bins = np.round(pan / max(hfov * 0.8, 1e-3)).astype(int)
    order = np.lexsort((np.where(bins % 2 == 0, tilt, -tilt), bins))
    sp = np.stack([pan[order], tilt[order], np.full(order.size, zoom)], axis=-1)
    # drop near-duplicates
    keep = [0]
    for i in range(1, sp.shape[0]):
        if np.max(np.abs(sp[i, :2] - sp[keep[-1], :2])) > 0.05:
            keep.append(i)
    return np.array([cam.clip_setting(*s) for s in sp[keep]], dtype=float)


def reachable(cam: PtzCamera, positions_m: np.ndarray, max_range_m: float) -> np.ndarray:
    """(M,) bool: the camera can point at the position (pan/tilt limits) and it is within range."""
    pos = np.asarray(positions_m, float).reshape(-1, 3)
    if pos.shape[0] == 0:
        return np.zeros(0, bool)
    pan, tilt = cam.look_at(pos)
    d = np.linalg.norm(pos - cam.position_m, axis=-1)
    return cam.within_limits(pan, tilt, cam.zoom_limits[0]) & (d <= max_range_m)
