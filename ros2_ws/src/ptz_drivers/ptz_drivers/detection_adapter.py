"""ROS-free detection adapter: a detector's boxes (vision_msgs/Detection2DArray, as plain ``Box`` values)
and the camera's state history -> the project's detections (ptz_msgs/DetectionArray values).

Per box: kept when its class is a person class (``person_class_ids``; empty = every class) and its score
is at least ``min_score``; the reference point is the box centre (the centre of the person's visible
body, what ptz_msgs/Detection's u_px, v_px mean); the pixel covariance is diagonal with standard
deviations ``base_noise_px + box_noise_fraction * size / sqrt(score)`` per axis (a larger or less
certain box locates its centre less well); height_px / width_px are the box's.  Per frame: the PTZ at
the image's exposure stamp comes from the state history (ptz_drivers.core.history, interpolated); a
frame exposed while the head moved, or with no state around its stamp, is dropped and counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ptz_core.camera import FloatArray
from ptz_drivers.core.history import StateHistory


@dataclass(frozen=True)
class Box:
    """One detector box: centre and size (px), score, class id."""

    cx_px: float
    cy_px: float
    w_px: float
    h_px: float
    score: float
    class_id: str = ""


@dataclass(frozen=True)
class AdapterConfig:
    person_class_ids: tuple[str, ...] = ("person", "0")
    min_score: float = 0.3
    base_noise_px: float = 1.0
    box_noise_fraction: float = 0.05


@dataclass(frozen=True)
class PixelDetection:
    """A detection as ptz_msgs/Detection carries it."""

    u_px: float
    v_px: float
    covariance_px2: tuple[float, float, float, float]
    height_px: float
    width_px: float
    confidence: float


@dataclass
class AdaptedFrame:
    """The frame's PTZ at exposure (None: dropped, ``dropped`` says why) and its detections; ``counts``
    of boxes left out by reason."""

    ptz: FloatArray | None
    detections: list[PixelDetection] = field(default_factory=list)
    dropped: str = ""
    counts: dict[str, int] = field(default_factory=dict)


def box_detection(box: Box, cfg: AdapterConfig) -> PixelDetection:
    """The detection of one kept box (module doc)."""
    s = math.sqrt(max(box.score, 1e-3))
    su = cfg.base_noise_px + cfg.box_noise_fraction * box.w_px / s
    sv = cfg.base_noise_px + cfg.box_noise_fraction * box.h_px / s
    return PixelDetection(box.cx_px, box.cy_px, (su * su, 0.0, 0.0, sv * sv), box.h_px, box.w_px,
                          float(min(max(box.score, 0.0), 1.0)))


def adapt_frame(boxes: list[Box], t_s: float, history: StateHistory, cfg: AdapterConfig,
                width_px: int, height_px: int) -> AdaptedFrame:
    """One image's boxes at exposure stamp ``t_s`` -> the frame to publish (module doc)."""
    at = history.at(t_s)
    if at is None:
        return AdaptedFrame(None, dropped="no_state")
    if at.moving:
        return AdaptedFrame(None, dropped="moving")
    out = AdaptedFrame(at.ptz)
    for b in boxes:
        vals = [b.cx_px, b.cy_px, b.w_px, b.h_px, b.score]
        if not all(math.isfinite(v) for v in vals) or b.w_px <= 0 or b.h_px <= 0:
            kind = "bad_box"
        elif cfg.person_class_ids and b.class_id not in cfg.person_class_ids:
            kind = "not_person"
        elif b.score < cfg.min_score:
            kind = "low_score"
        elif not (0.0 <= b.cx_px <= width_px and 0.0 <= b.cy_px <= height_px):
            kind = "outside_image"
        else:
            out.detections.append(box_detection(b, cfg))
            continue
        out.counts[kind] = out.counts.get(kind, 0) + 1
    return out


def finite_ptz(ptz: FloatArray) -> bool:
    return bool(np.all(np.isfinite(ptz)))
