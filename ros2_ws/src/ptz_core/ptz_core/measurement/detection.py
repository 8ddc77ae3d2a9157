"""The detection probability of a person in a frame (Ilie & Welch 2012 sections 3.1.2 and 6.1.1): the one
implementation used by the simulator and by the planner's success probability ms (Eq. 30-31).

p = p_detect_max * ramp(height) * visibility factor: the ramp falls linearly from 1 at full_height_px
of apparent height to 0 at min_height_px. The simulator's visibility factor is ``visibility_ramp`` of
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
