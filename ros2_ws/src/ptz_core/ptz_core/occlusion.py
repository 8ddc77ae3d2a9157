"""Vectorised line-of-sight tests against axis-aligned boxes (slab method).

Static occluders (buildings, containers) and dynamic occluders (other people's surrogate cubes,
Ilie & Welch 2012 section 4.2, Algorithm 4) use the same segment-vs-box test. The visibility of a
person's cubes (section 6.1.1) replaces the paper's precomputed visibility maps.
"""

from __future__ import annotations

import numpy as np

from ptz_core import surrogate

_EPS = 1e-9


def segment_box_hits(
    origins: np.ndarray, points: np.ndarray, box_min: np.ndarray, box_max: np.ndarray, eps: float = 1e-6
) -> np.ndarray:
    """Which boxes each open segment origin -> point crosses.

    origins (..., 3) and points (..., 3) broadcast to a segment shape L; box_min, box_max (B, 3), or
    (..., B, 3) with leading dimensions broadcastable against L (per-segment-group boxes, e.g. the
    other people's cubes at each time step).  Returns bool L + (B,).  The segment's end points
    themselves (within eps of the segment parameter 0 or 1) do not count, so a point on a box face
    is not hidden by that box; a point strictly inside a box is hidden by it.
    """
    o = np.asarray(origins, dtype=float)[..., None, :]
    d = np.asarray(points, dtype=float)[..., None, :] - o
    bmin = np.asarray(box_min, dtype=float)
    bmax = np.asarray(box_max, dtype=float)
    if bmin.ndim < 2:
        bmin, bmax = bmin.reshape(-1, 3), bmax.reshape(-1, 3)
    parallel = np.abs(d) < _EPS
    if parallel.any():
        safe_d = np.where(parallel, 1.0, d)
        t1 = (bmin - o) / safe_d
        t2 = (bmax - o) / safe_d
        inside_slab = (o >= bmin) & (o <= bmax)
        lo = np.where(parallel, np.where(inside_slab, -np.inf, np.inf), np.minimum(t1, t2))
        hi = np.where(parallel, np.where(inside_slab, np.inf, -np.inf), np.maximum(t1, t2))
    else:  # the common case (hot path): no axis-parallel segment, no masking needed
        t1 = (bmin - o) / d
        t2 = (bmax - o) / d
        lo = np.minimum(t1, t2)
        hi = np.maximum(t1, t2)
    # max / min over the 3 axes as two elementwise ops (a reduce over a length-3 axis is slow)
    t_near = np.maximum(np.maximum(lo[..., 0], lo[..., 1]), lo[..., 2])
    t_far = np.minimum(np.minimum(hi[..., 0], hi[..., 1]), hi[..., 2])
    return (t_near <= t_far) & (t_far > eps) & (t_near < 1.0 - eps)


def segments_hit_boxes(
    origins: np.ndarray, points: np.ndarray, box_min: np.ndarray, box_max: np.ndarray, eps: float = 1e-6
) -> np.ndarray:
    """True where the segment origin -> point crosses any box. Shapes as segment_box_hits; -> bool L."""
    box_min = np.asarray(box_min, dtype=float)
    if box_min.ndim < 2:
        box_min = box_min.reshape(-1, 3)
    if box_min.shape[-2] == 0:
        return np.zeros(np.broadcast_shapes(np.shape(origins), np.shape(points))[:-1], dtype=bool)
    return np.asarray(segment_box_hits(origins, points, box_min, box_max, eps).any(axis=-1))


def cube_visibility(
    camera_positions_m: np.ndarray,
    target_positions_m: np.ndarray,
    static_min_m: np.ndarray | None = None,
    static_max_m: np.ndarray | None = None,
    dynamic: bool = True,
) -> np.ndarray:
    """Visibility in [0, 1] of every person's two cubes from every camera (section 6.1.1).

    camera_positions_m (C, 3); target_positions_m (M, 3) reference points (centres) of the people.
    Static boxes (B, 3) each; with dynamic=True the other people's cubes also occlude (a person's
    own cubes never hide its own sample points). Returns (C, M, 2): weighted fraction of the 7
    sample points of each cube whose line of sight is free. Compare with
    surrogate.DEFAULT_OCCLUSION_THRESHOLD to call a cube occluded.
    """
    cams = np.asarray(camera_positions_m, dtype=float).reshape(-1, 3)
    tgts = np.asarray(target_positions_m, dtype=float).reshape(-1, 3)
    C, M = cams.shape[0], tgts.shape[0]
    pts = surrogate.sample_points_m(tgts)  # (M, 2, 7, 3)
    origins = cams[:, None, None, None, :]  # (C, 1, 1, 1, 3)
    blocked = np.zeros((C, M, 2, 7), dtype=bool)
    if static_min_m is not None and static_max_m is not None and np.size(static_min_m) > 0:
        blocked |= segments_hit_boxes(origins, pts[None], static_min_m, static_max_m)
    if dynamic and M > 1:
        dmin, dmax = surrogate.cube_boxes_m(tgts)  # (M, 2, 3)
        hits = segment_box_hits(origins, pts[None], dmin.reshape(-1, 3), dmax.reshape(-1, 3))
        hits = np.asarray(hits.reshape(C, M, 2, 7, M, 2).any(axis=-1))  # (C, M, 2, 7, M_occluder)
        own = np.eye(M, dtype=bool)[None, :, None, None, :]
        blocked |= (hits & ~own).any(axis=-1)
    return surrogate.cube_visibility_from_samples(~blocked)
