"""The detection probability of a person in a frame (Ilie & Welch 2012 sections 3.1.2 and 6.1.1): the one
implementation used by the simulator and by the planner's success probability ms (Eq. 30-31).

p = p_detect_max * ramp(size) * visibility factor: the ramp falls linearly from 1 at full_height_px
of apparent size (``apparent_size_px``: the projected height, plus for steep views the top-down extent)
to 0 at min_height_px. The simulator's visibility factor is ``visibility_ramp`` of
the surrogate's visible fraction; the planner's is its occlusion test (0 or 1).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ptz_core.camera import FloatArray


def height_ramp(height_px: ArrayLike, min_height_px: float, full_height_px: float) -> FloatArray:
    """0 below min_height_px, 1 above full_height_px, linear between (apparent height of a person, px)."""
    h = np.asarray(height_px, dtype=float)
    return np.clip((h - min_height_px) / (full_height_px - min_height_px), 0.0, 1.0)


def apparent_size_px(height_px: ArrayLike, focal_px: ArrayLike, range_m: ArrayLike, drop_m: ArrayLike,
                     top_width_m: float) -> FloatArray:
    """The size a person detector sees, px: the projected height (height_px, which shrinks as the view
    steepens: H cos(depression) f / D) plus the top-down extent of head and shoulders (top_width_m)
    foreshortened the other way (W sin(depression) f / D, sin = drop_m / range_m: the camera's height
    above the person's centre over the distance).  A camera looking straight down sees a person as a
    top_width_m blob, as overhead person detectors are trained to find; top_width_m = 0: height only."""
    h = np.asarray(height_px, dtype=float)
    if top_width_m <= 0:
        return h
    d = np.maximum(np.asarray(range_m, dtype=float), 1e-9)
    drop = np.abs(np.asarray(drop_m, dtype=float))
    return h + top_width_m * np.asarray(focal_px, dtype=float) * drop / (d * d)


def visibility_ramp(visibility: ArrayLike, min_visibility: float) -> FloatArray:
    """0 below min_visibility, 1 at full visibility, linear between (visible fraction in [0, 1])."""
    vis = np.asarray(visibility, dtype=float)
    return np.clip((vis - min_visibility) / (1.0 - min_visibility), 0.0, 1.0)


def detection_probability(
    height_px: ArrayLike,
    p_detect_max: float,
    min_height_px: float,
    full_height_px: float,
    visibility_factor: ArrayLike | None = None,
) -> FloatArray:
    """p = p_detect_max * height_ramp(height_px) [* visibility_factor], broadcast over the inputs."""
    p = p_detect_max * height_ramp(height_px, min_height_px, full_height_px)
    return p if visibility_factor is None else p * np.asarray(visibility_factor, dtype=float)
