"""Surrogate model of a person: two stacked 1 m cubes (Ilie & Welch 2012, section 6.1.1).

The metric is evaluated at the centre of each cube (the model points p of Eq. 32); the visibility of
a cube from a camera is the weighted fraction of its 7 sample points (centre weight 1/2, the six
face centres at +-0.5 m along x, y, z weight 1/12 each) whose line of sight is free.
The target's reference point (its track position) is its centre, half its height above ground, so
the lower cube is centred 0.5 m below it and the upper cube 0.5 m above it.
"""

from __future__ import annotations

import numpy as np

CUBE_SIZE_M: float = 1.0
"""Side of each cube of the surrogate model (m)."""

N_CUBES: int = 2
"""Cubes per person, stacked on the vertical axis."""

CUBE_CENTER_OFFSETS_M: np.ndarray = np.array([[0.0, 0.0, -0.5], [0.0, 0.0, 0.5]])
"""(2, 3) offsets of the cube centres from the target's reference point (lower, upper)."""

SAMPLE_OFFSETS_M: np.ndarray = np.array(
    [
        [0.0, 0.0, 0.0],
        [0.5, 0.0, 0.0],
        [-0.5, 0.0, 0.0],
        [0.0, 0.5, 0.0],
        [0.0, -0.5, 0.0],
        [0.0, 0.0, 0.5],
        [0.0, 0.0, -0.5],
    ]
)
"""(7, 3) offsets of the visibility sample points from a cube centre (centre first, then faces)."""

SAMPLE_WEIGHTS: np.ndarray = np.array([0.5] + [1.0 / 12.0] * 6)
"""(7,) weights of the sample points; they sum to 1."""

DEFAULT_OCCLUSION_THRESHOLD: float = 0.75
"""A cube whose visibility is below this is treated as occluded (section 6.1.1)."""


def cube_centers_m(positions_m: np.ndarray) -> np.ndarray:
    """Cube centres, the metric's model points. positions_m (..., 3) -> (..., 2, 3) m."""
    return np.asarray(positions_m, dtype=float)[..., None, :] + CUBE_CENTER_OFFSETS_M


def sample_points_m(positions_m: np.ndarray) -> np.ndarray:
    """Visibility sample points of both cubes. positions_m (..., 3) -> (..., 2, 7, 3) m."""
    return cube_centers_m(positions_m)[..., None, :] + SAMPLE_OFFSETS_M


def cube_boxes_m(positions_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned boxes of both cubes, e.g. as dynamic occluders: (min (..., 2, 3), max (..., 2, 3))."""
    c = cube_centers_m(positions_m)
    half = 0.5 * CUBE_SIZE_M
    return c - half, c + half


def body_boxes_m(positions_m: np.ndarray, width_m: float | np.ndarray = CUBE_SIZE_M
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Both cubes' boxes narrowed to a body width_m across (x and y; broadcast against positions_m's
    leading shape), e.g. a person as a dynamic occluder: (min (..., 2, 3), max (..., 2, 3)).  width_m =
    CUBE_SIZE_M gives cube_boxes_m; a person's shoulders are about 0.5 m across, and 1 m cubes make
    people a metre apart hide each other from every oblique view."""
    c = cube_centers_m(positions_m)
    w = np.asarray(width_m, dtype=float)[..., None, None]
    half = np.concatenate([np.broadcast_to(0.5 * w, (*w.shape[:-1], 2)),
                           np.full((*w.shape[:-1], 1), 0.5 * CUBE_SIZE_M)], axis=-1)
    return c - half, c + half


def top_bottom_points_m(positions_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Top of the upper cube and bottom of the lower cube (Algorithm 8). (..., 3) -> two (..., 3)."""
    p = np.asarray(positions_m, dtype=float)
    up = np.array([0.0, 0.0, CUBE_SIZE_M])
    return p + up, p - up


def cube_visibility_from_samples(sample_visible: np.ndarray) -> np.ndarray:
    """Weighted visibility of a cube from its sample points' line-of-sight flags.

    sample_visible (..., 7) bool/float -> (...,) in [0, 1].
    """
    return np.asarray(sample_visible, dtype=float) @ SAMPLE_WEIGHTS
