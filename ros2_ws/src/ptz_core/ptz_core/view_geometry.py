"""The geometry viewers draw, without ROS: track covariance ellipsoids, camera view pyramids, colours.

One implementation for every viewer: the RViz markers (ptz_common.markers) and the Foxglove scene
(ptz_view.scene) both take their shapes from here, so a track's ellipsoid and a camera's field of view
look the same in either.
"""

from __future__ import annotations

import colorsys
import hashlib
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ptz_core.camera import FloatArray, PtzCamera, quaternion_xyzw


def id_rgb(key: str, value: float = 0.9) -> tuple[float, float, float]:
    """A colour fixed by a key (a hue from its hash), the same in every message, viewer and run."""
    hue = int.from_bytes(hashlib.sha1(key.encode()).digest()[:2], "big") / 65536.0
    r, g, b = colorsys.hsv_to_rgb(hue, 0.75, value)
    return r, g, b


def covariance_ellipsoid(covariance: ArrayLike, sigma: float) -> tuple[tuple[float, float, float, float],
                                                                       tuple[float, float, float]]:
    """(orientation quaternion xyzw, diameters (3,) m) of the `sigma`-sigma ellipsoid of a position
    covariance (the top-left 3x3 block of a larger one is taken): its principal axes and their
    extents 2 * sigma * sqrt(eigenvalue)."""
    w, V = np.linalg.eigh(np.asarray(covariance, dtype=float)[:3, :3])
    if np.linalg.det(V) < 0:  # a proper rotation: flip one axis
        V[:, 0] = -V[:, 0]
    d = 2.0 * float(sigma) * np.sqrt(np.clip(w, 1e-8, None))
    return quaternion_xyzw(V), (float(d[0]), float(d[1]), float(d[2]))


def ground_corners_m(extent_m: Sequence[float] | FloatArray, ground_z_m: float = 0.0) -> FloatArray:
    """The four ground corners (4, 3) of a site extent (xmin, xmax, ymin, ymax), in outline order."""
    x0, x1, y0, y1 = (float(v) for v in extent_m)
    return np.array([[x0, y0, ground_z_m], [x1, y0, ground_z_m], [x1, y1, ground_z_m], [x0, y1, ground_z_m]])


def view_reach_m(cam: PtzCamera, corners_m: ArrayLike) -> float:
    """How far a camera's drawn view pyramid reaches: to the site's farthest ground corner."""
    return max(1.0, float(np.linalg.norm(np.asarray(corners_m, dtype=float) - cam.position_m, axis=1).max()))


def frustum_segments_m(cam: PtzCamera, pan_rad: float, tilt_rad: float, zoom: float,
                       depth_m: float) -> FloatArray:
    """A camera's view pyramid as line segments (16, 3) (pairs of points): the optical centre to each
    image corner at optical depth `depth_m`, and the rectangle of the corners."""
    corners = cam.frustum_corners_m(pan_rad, tilt_rad, zoom, depth_m)
    o = cam.position_m
    pts = []
    for k, c in enumerate(corners):
        pts += [o, c, c, corners[(k + 1) % 4]]
    return np.array(pts, dtype=float)
