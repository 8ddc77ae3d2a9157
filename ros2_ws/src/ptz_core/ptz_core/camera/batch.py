"""Many cameras at once: cached rotations and constants, and one projection of the same points seen by
several cameras (the in-process runner's and the world's hot paths), bit-identical to the per-camera
scalar path of PtzCamera."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ptz_core.camera.distortion import distort, on_monotonic_branch
from ptz_core.camera.model import MIN_DEPTH_M, PtzCamera, normalised_coordinates
from ptz_core.camera.rotation import FloatArray


def rotation_cached(cam: PtzCamera, pan: float, tilt: float) -> FloatArray:
    """cam.R_cam_map(pan, tilt) (3, 3), reused while the setting is unchanged (static or dwelling heads).

    The cache lives on the camera object and is keyed by the exact setting and mount matrix; callers
    must not modify the returned array.
    """
    cached = cam.__dict__.get("_rotation_cache")
    key = (float(pan), float(tilt), id(cam.R_map_mount))
    if cached is not None and cached[0] == key:
        return cached[1]
    R = cam.R_cam_map(pan, tilt)
    cam.__dict__["_rotation_cache"] = (key, R)
    return R


_CONSTANTS_CACHE: dict[tuple[int, ...], tuple[list[PtzCamera], tuple[FloatArray, ...]]] = {}


def _camera_constants(cams: list[PtzCamera]) -> tuple[FloatArray, ...]:
    """(origins (C, 3), cx, cy, pixel_aspect, width_px, height_px (C, 1) each) of a camera list, kept
    for the list's cameras (a few lists per run: the cameras exposing together)."""
    key = tuple(id(c) for c in cams)
    hit = _CONSTANTS_CACHE.get(key)
    if hit is not None and all(a is b for a, b in zip(hit[0], cams, strict=True)):
        return hit[1]
    col = np.array([[c.cx, c.cy, c.pixel_aspect, float(c.width_px), float(c.height_px)] for c in cams]).T
    consts = (np.array([c.position_m for c in cams]), *(col[i][:, None].copy() for i in range(5)))
    if len(_CONSTANTS_CACHE) > 64:
        _CONSTANTS_CACHE.clear()
    _CONSTANTS_CACHE[key] = (list(cams), consts)
    return consts


def camera_origins(cams: list[PtzCamera]) -> FloatArray:
    """Optical centres (C, 3) of a camera list, m (cached with the list's constants)."""
    return _camera_constants(cams)[0]


def project_in_frustum_many(
    cams: list[PtzCamera], settings: list[tuple[float, float, float]], points_m: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_]]:
    """The same points (N, 3) seen by C cameras at their (pan, tilt, zoom) settings: u, v (C, N) px,
    optical depth Z (C, N) m and the in-frustum flag (C, N) (margin 0), each bit-identical to
    ``cams[k].project_in_frustum(points_m, *settings[k])`` (the scalar path).

    Only elementwise operations run batched (their results do not depend on the batch); the matrix
    products run per camera as in the scalar path. Points behind a camera get NaN u, v.
    """
    _, cx, cy, aspect, width, height = _camera_constants(cams)
    Pc = np.stack([(points_m - c.position_m) @ rotation_cached(c, s[0], s[1]).T
                   for c, s in zip(cams, settings, strict=True)])
    Z = Pc[..., 2]  # (C, N)
    _, x, y = normalised_coordinates(Pc)
    r2s: dict[int, FloatArray] = {}
    for k, c in enumerate(cams):
        if c.has_distortion:
            r2s[k] = x[k] * x[k] + y[k] * y[k]
            x[k], y[k] = distort(c.distortion, x[k], y[k])
    fx = np.array([c.focal_px_scalar(s[2]) for c, s in zip(cams, settings, strict=True)])[:, None]
    u = fx * x + cx
    v = fx * aspect * y + cy
    with np.errstate(invalid="ignore"):
        inside = (Z > MIN_DEPTH_M) & (u >= 0.0) & (u <= width) & (v >= 0.0) & (v <= height)
        for k, r2 in r2s.items():
            inside[k] &= on_monotonic_branch(cams[k].distortion, r2)
    return u, v, Z, inside
