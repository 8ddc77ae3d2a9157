"""A rough rendered view of what a simulated camera sees (for people to look at, not for measuring):
static occluders (boxes, building prisms) as filled silhouettes and people as boxes around their
surrogate cubes, painted far to near. ROS-free (OpenCV drawing)."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from ptz_core import surrogate
from ptz_core.calibration import scaled_size_px
from ptz_core.camera import FloatArray, PtzCamera
from ptz_core.occlusion import StaticOccluders

_CORNERS = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)


def _box_corners(bmin: FloatArray, bmax: FloatArray) -> FloatArray:
    return bmin + _CORNERS * (bmax - bmin)


def render_view(
    cam: PtzCamera,
    pan: float,
    tilt: float,
    zoom: float,
    positions_m: FloatArray,
    heights_m: FloatArray,
    ids: list[str],
    occluders: StaticOccluders,
    scale: float = 0.5,
    transitioning: bool = False,
) -> np.ndarray:
    """BGR image (height, width, 3) uint8 of calibration.scaled_size_px(cam, scale)."""
    w, h = scaled_size_px(cam, scale)
    to_img = np.array([w / cam.width_px, h / cam.height_px])  # full-size px -> this image's px
    img = np.full((h, w, 3), (90, 110, 90), dtype=np.uint8)
    # sky above the horizon: points far away at the camera's height
    ax = cam.optical_axis_map(pan, tilt)
    horiz = np.array([ax[0], ax[1], 0.0])
    if np.linalg.norm(horiz) > 1e-6:
        horiz /= np.linalg.norm(horiz)
        side = np.cross([0.0, 0.0, 1.0], horiz)
        far = cam.position_m + 1e4 * horiz + np.outer([-2e4, 2e4], side)
        uv, depth = cam.project(far, pan, tilt, zoom)
        if np.all(depth > 0) and np.all(np.isfinite(uv)):
            p1, p2 = uv * to_img
            poly = np.array([p1, p2, [p2[0], -1e5], [p1[0], -1e5]])
            cv2.fillPoly(img, [np.clip(poly, -1e5, 1e5).astype(np.int32)], (200, 170, 120))
    items: list[tuple[float, str, Any]] = []  # (depth, kind, data: uv, or (uv, label) for a person)
    for corners in occluders.solid_corners_m():
        uv, depth = cam.project(corners, pan, tilt, zoom)
        ok = depth > 0.1
        if ok.sum() >= 3:
            items.append((float(depth[ok].mean()), "box", uv[ok] * to_img))
    for i in range(len(positions_m)):
        bmin, bmax = surrogate.cube_boxes_m(positions_m[i])
        corners = _box_corners(bmin.min(axis=0), bmax.max(axis=0))
        uv, depth = cam.project(corners, pan, tilt, zoom)
        if np.all(depth > 0.1):
            items.append((float(depth.mean()), "person", (uv * to_img, ids[i] if i < len(ids) else "")))
    for _, kind, data in sorted(items, key=lambda it: -it[0]):
        if kind == "box":
            hull = cv2.convexHull(np.clip(data, -1e5, 1e5).astype(np.int32))
            cv2.fillConvexPoly(img, hull, (60, 70, 130))
            cv2.polylines(img, [hull], True, (30, 30, 60), 1)
        else:
            uv, label = data
            lo, hi = np.clip(uv.min(axis=0), -1e5, 1e5), np.clip(uv.max(axis=0), -1e5, 1e5)
            cv2.rectangle(img, tuple(lo.astype(int)), tuple(hi.astype(int)), (40, 220, 40), 2)
            cv2.putText(
                img, label, (int(lo[0]), int(lo[1]) - 3), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1
            )
    text = f"{cam.camera_id} pan {np.degrees(pan):.1f} tilt {np.degrees(tilt):.1f} x{zoom:.1f}"
    cv2.putText(img, text, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1)
    if transitioning:
        cv2.putText(img, "TRANSITIONING", (4, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 255), 1)
    return img
