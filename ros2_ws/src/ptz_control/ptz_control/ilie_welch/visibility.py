"""Occlusion of the ROIs' surrogate sample points along the horizon (the paper's precomputed
``c.Visib.``, Algorithm 5, and the dynamic occlusions of Algorithm 4; section 6.1.1's 7 sample points).

Both tests cull first (only the (tick, target, occluder) triples whose occluder can meet the lines of
sight reach the exact slab test, ptz_core.occlusion: bounding boxes grown by the samples' reach for
static solids, bounding spheres for people), so they equal the all-pairs test at a fraction of its cost.
"""

from __future__ import annotations

import numpy as np

from ptz_control.model import Occluders
from ptz_core import occlusion


def static_blocked(o: np.ndarray, occluders: Occluders, pos_t: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Sample points (T, M, 2, 7) hidden by a static solid (box or building prism), testing only the
    (tick, target, solid) triples whose solid's bounding box, grown by the samples' reach, the line of
    sight to the target's centre crosses (every sight line to a sample lies within that reach of it):
    exactly Occluders.segments_blocked at a fraction of the cost.  pos_t (T, M, 3) centres."""
    bmin, bmax = occluders.bounds_m()
    rad = float(np.sqrt(0.5**2 + 0.5**2 + 1.0**2)) + 1e-6  # the samples lie within this of the centre
    near = occlusion.segment_box_hits(o, pos_t, bmin - rad, bmax + rad, eps=-1e-9)  # (T, M, B), closed
    t_i, i_i, b_i = np.nonzero(near)
    blocked = np.zeros(pts.shape[:-1], dtype=bool)
    if t_i.size:
        hits = occluders.pair_hits(o, pts[t_i, i_i], b_i)  # (P, 2, 7)
        np.logical_or.at(blocked, (t_i, i_i), hits)
    return blocked


def dynamic_blocked(
    o: np.ndarray,
    pos_t: np.ndarray,
    pts: np.ndarray,
    dmin: np.ndarray,
    dmax: np.ndarray,
    targets: np.ndarray | None = None,
) -> np.ndarray:
    """Sample points (T, M, 2, 7) of the ``targets`` (M,) ROIs (default all) hidden by another ROI's
    cubes, testing only the (tick, target, occluder) triples whose bounding spheres (radius 1.22 m
    around the centre) can overlap the line of sight: an exact result at a fraction of the
    all-pairs cost.  pts (T, M, 2, 7, 3) are the targets' sample points.
    """
    T, R = pos_t.shape[:2]
    if targets is None:
        targets = np.arange(R)
    M = len(targets)
    rad = float(np.sqrt(0.5**2 + 0.5**2 + 1.0**2))
    ray = pos_t - o  # (T, R, 3)
    d = np.maximum(np.linalg.norm(ray, axis=-1), 1e-9)  # (T, R)
    u = ray / d[..., None]
    cosang = np.clip(u[:, targets] @ np.swapaxes(u, 1, 2), -1.0, 1.0)  # (T, M, R)
    half = np.arcsin(np.clip(rad / d, 0.0, 1.0))  # (T, R)
    near = np.arccos(cosang) <= half[:, targets, None] + half[:, None, :] + 1e-6
    in_front = d[:, None, :] - rad < d[:, targets, None] + rad
    not_self = targets[:, None] != np.arange(R)[None, :]
    cand = near & in_front & not_self[None]
    blocked = np.zeros((T, M, 2, 7), dtype=bool)
    t_i, i_i, j_i = np.nonzero(cand)
    if t_i.size:
        hits = occlusion.paired_box_hits(o, pts[t_i, i_i].reshape(-1, 14, 3), dmin[t_i, j_i], dmax[t_i, j_i])
        hits = hits.reshape(-1, 2, 7)  # (P, 2, 7)
        np.logical_or.at(blocked, (t_i, i_i), hits)
    return blocked
