"""ComputeSettings (Ilie & Welch 2012, section 4.4, Algorithm 8) and the widest-FoV capture time.

Pan and tilt come from the 2.5D angular extent of the agency's predicted top and bottom surrogate
points over the dwell, seen from the camera (alpha = azimuth, beta = elevation in the mount frame,
Algorithm 8).  The zoom then encloses every point exactly: with the head at (pan, tilt) each point's
normalised image coordinates |X/Z|, |Y/Z| must fit inside tan(hfov/2) and tan(vfov/2), which also
respects the aspect ratio (the paper's HFoV / VFoV test).  A fractional margin is added; the result
is clipped to the camera's limits.
"""

from __future__ import annotations

import numpy as np

from ptz_core.camera import PtzCamera


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def angles_mount(cam: PtzCamera, points_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Azimuth alpha and elevation beta (rad) of points (..., 3) in the camera's mount frame."""
    d = (np.asarray(points_m, float) - cam.position_m) @ cam.R_map_mount
    return np.arctan2(d[..., 1], d[..., 0]), np.arctan2(d[..., 2], np.hypot(d[..., 0], d[..., 1]))


def compute_settings(
    cam: PtzCamera, points_m: np.ndarray, margin: float = 0.1
) -> tuple[float, float, float, bool]:
    """Algorithm 8: (pan_rad, tilt_rad, zoom, fits) enclosing points (N, 3) in the frustum.

    fits is False when even the widest FoV (or the pan/tilt limits) cannot enclose them all.
    """
    pts = np.asarray(points_m, float).reshape(-1, 3)
    alpha, beta = angles_mount(cam, pts)
    ref = np.arctan2(np.sin(alpha).mean(), np.cos(alpha).mean())
    rel = _wrap(alpha - ref)
    pan = float(_wrap(ref + 0.5 * (rel.min() + rel.max())))
    tilt = float(0.5 * (beta.min() + beta.max()))
    pan_c, tilt_c, _ = cam.clip_setting(pan, tilt, 1.0)
    fits = bool(abs(pan_c - pan) < 1e-9 and abs(tilt_c - tilt) < 1e-9)
    Pc = cam.to_camera(pts, pan_c, tilt_c)  # (N, 3) optical frame
    Z = Pc[:, 2]
    if np.any(Z <= 1e-3):
        return float(pan_c), float(tilt_c), float(cam.zoom_limits[0]), False
    tx = np.max(np.abs(Pc[:, 0] / Z))
    ty = np.max(np.abs(Pc[:, 1] / Z)) * cam.width_px * cam.pixel_aspect / cam.height_px
    tan_half = max(tx, ty, 1e-6) * (1.0 + margin)
    zoom = float(cam.zoom_for_hfov(2.0 * np.arctan(tan_half), clip=False))
    fits = fits and zoom >= cam.zoom_limits[0] - 1e-12
    zoom = float(np.clip(zoom, *cam.zoom_limits))
    return float(pan_c), float(tilt_c), zoom, fits


def compute_settings_table(
    cam: PtzCamera, points_m: np.ndarray, max_len: int, margin: float = 0.1
) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 8 for every dwell window of up to max_len ticks, in one batch.

    points_m (T, N, 3).  Returns settings (T, L, 3) and fits (T, L): entry [d, l] is the window of
    ticks d .. d + l (length l + 1); windows past the last tick have fits False.  Equal to
    compute_settings on each window's points.
    """
    pts = np.asarray(points_m, float)
    T, N = pts.shape[:2]
    L = int(max_len)
    alpha, beta = angles_mount(cam, pts)  # (T, N)
    ref = np.arctan2(np.sin(alpha).mean(), np.cos(alpha).mean())
    rel = _wrap(alpha - ref)
    pad = lambda a, v: np.concatenate([a, np.full(L, v)])  # noqa: E731
    idx = np.arange(T)[:, None] + np.arange(L)[None, :]  # (T, L) tick of the l-th point group
    valid = idx < T
    a_lo = np.minimum.accumulate(pad(rel.min(axis=1), np.inf)[idx], axis=1)
    a_hi = np.maximum.accumulate(pad(rel.max(axis=1), -np.inf)[idx], axis=1)
    b_lo = np.minimum.accumulate(pad(beta.min(axis=1), np.inf)[idx], axis=1)
    b_hi = np.maximum.accumulate(pad(beta.max(axis=1), -np.inf)[idx], axis=1)
    with np.errstate(invalid="ignore"):
        pan = np.where(valid, _wrap(ref + 0.5 * (a_lo + a_hi)), 0.0)
        tilt = np.where(valid, 0.5 * (b_lo + b_hi), 0.0)
    pan_c, tilt_c, _ = cam.clip_setting(pan, tilt, 1.0)
    fits = valid & (np.abs(pan_c - pan) < 1e-9) & (np.abs(tilt_c - tilt) < 1e-9)
    R = cam.R_cam_map(pan_c, tilt_c)  # (T, L, 3, 3)
    rel_pts = np.concatenate([pts, np.repeat(pts[-1:], L, axis=0)])[idx] - cam.position_m  # (T, L, N, 3)
    rel_pts = rel_pts.reshape(T, L * N, 3)
    Pc = np.matmul(rel_pts[:, None], np.swapaxes(R, -1, -2)).reshape(T, L, L, N, 3)  # [d, l, m, n]
    use = (np.arange(L)[None, None, :] <= np.arange(L)[None, :, None]) & valid[:, None, :]  # (T, l, m)
    use = use[..., None]
    Z = Pc[..., 2]
    behind = np.any((Z <= 1e-3) & use, axis=(2, 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        nx = np.where(use, np.abs(Pc[..., 0] / Z), 0.0).max(axis=(2, 3))
        ny = np.where(use, np.abs(Pc[..., 1] / Z), 0.0).max(axis=(2, 3))
    ty = ny * cam.width_px * cam.pixel_aspect / cam.height_px
    tan_half = np.maximum(np.maximum(nx, ty), 1e-6) * (1.0 + margin)
    zoom = cam.zoom_for_hfov(2.0 * np.arctan(tan_half), clip=False)
    fits &= (zoom >= cam.zoom_limits[0] - 1e-12) & ~behind
    zoom = np.where(behind, cam.zoom_limits[0], np.clip(zoom, *cam.zoom_limits))
    return np.stack([pan_c, tilt_c, zoom], axis=-1), fits
