"""Visibility of people from a camera (Ilie & Welch 2012 section 6.1.1): the weighted fraction of each
person's surrogate sample points (two stacked 1 m cubes, 7 points each) that lie in the frustum and are
hidden neither by static solids nor (optionally) by other people's cubes."""

from __future__ import annotations

import numpy as np

from ptz_core import surrogate
from ptz_core.camera import FloatArray, PtzCamera
from ptz_core.occlusion import StaticOccluders


def target_visibility(
    cam: PtzCamera, pan: float, tilt: float, zoom: float, positions_m: FloatArray,
    occluders: StaticOccluders | None = None, dynamic: bool = True,
) -> FloatArray:
    """Visible fraction in [0, 1] of each person's surrogate (M,) from one camera setting.

    Both cubes' 7 sample points count with the section 6.1.1 weights (each cube's weights sum to 1;
    the two cubes are averaged); a sample is visible when it is inside the frustum, not behind a
    static solid (occluders: boxes, buildings) and (dynamic=True) not behind another person's cubes.
    """
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    M = len(pos)
    if M == 0:
        return np.zeros(0)
    pts = surrogate.sample_points_m(pos)  # (M, 2, 7, 3)
    seen = cam.in_frustum(pts.reshape(-1, 3), pan, tilt, zoom).reshape(M, 2, 7)
    return visibility_from_samples(cam, pos, pts, seen, occluders, dynamic)


def centre_in_view_and_visibility(cam: PtzCamera, pan: float, tilt: float, zoom: float,
                                  positions_m: FloatArray, occluders: StaticOccluders | None = None,
                                  dynamic: bool = True) -> tuple[np.ndarray, FloatArray]:
    """(centre in frustum (M,) bool, target_visibility (M,)) with one projection (world's visible_from)."""
    pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
    M = len(pos)
    if M == 0:
        return np.zeros(0, dtype=bool), np.zeros(0)
    pts = surrogate.sample_points_m(pos)
    _, _, inside = cam.project_in_frustum(np.concatenate([pos, pts.reshape(-1, 3)]), pan, tilt, zoom)
    seen = inside[M:].reshape(M, 2, 7)
    vis = visibility_from_samples(cam, pos, pts, seen, occluders, dynamic)
    return inside[:M], vis


def visibility_from_samples(
    cam: PtzCamera,
    pos: FloatArray,
    pts: FloatArray,
    seen: np.ndarray,
    occluders: StaticOccluders | None,
    dynamic: bool,
) -> FloatArray:
    """Visibility (M,) from the sample points pts (M, 2, 7, 3) and their in-frustum flags seen (M, 2, 7)."""
    M = len(pos)
    seen = seen.copy()
    active = seen.any(axis=(1, 2))
    if np.any(active):
        idx = np.flatnonzero(active)
        sub = pts[idx]  # (A, 2, 7, 3)
        blocked = np.zeros(sub.shape[:-1], dtype=bool)
        if occluders is not None and not occluders.empty:
            blocked |= occluders.segments_blocked(cam.position_m, sub)
        if dynamic and M > 1:
            blocked |= _dynamic_occlusion(cam.position_m, pos, idx, sub)
        seen[idx] &= ~blocked
    return surrogate.cube_visibility_from_samples(seen).mean(axis=-1)


# Bounds used to cull person pairs before the exact slab test: sample points lie within this distance
# of a person's reference point, and a person's cubes within _BOX_REACH_M of it.
_SAMPLE_REACH_M = float(np.sqrt(0.5**2 + 1.0**2))
_BOX_REACH_M = float(np.sqrt(0.5**2 + 0.5**2 + 1.0**2))
_PAIR_REACH_M = _SAMPLE_REACH_M + _BOX_REACH_M


def _dynamic_occlusion(origin_m: FloatArray, pos: FloatArray, idx: np.ndarray, sub: FloatArray) -> np.ndarray:
    """Which sample points (A, 2, 7) of the people ``idx`` are hidden by other people's cubes.

    Pairs (hidden i, occluder j) whose occluder cannot touch the cone of i's lines of sight (it lies
    behind i or too far from the line to i's centre) are culled first; the rest get the exact slab test
    (the same semantics as occlusion.segment_box_hits: end points do not count).
    """
    A = len(idx)
    pi, pj = dynamic_pairs(origin_m, pos, idx)
    blocked = np.zeros((A, 14), dtype=bool)
    if len(pi):
        dmin, dmax = surrogate.cube_boxes_m(pos[pj])  # (P, 2, 3)
        pts = sub[pi].reshape(len(pi), 14, 3)
        hits = paired_segment_box_hits(origin_m, pts, dmin, dmax)  # (P, 14)
        np.logical_or.at(blocked, pi, hits)
    return blocked.reshape(A, 2, 7)


def dynamic_pairs(origin_m: FloatArray, pos: FloatArray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Candidate pairs of _dynamic_occlusion: (row into idx (P,), occluder index into pos (P,))."""
    A = len(idx)
    rel = pos - origin_m  # (M, 3)
    rel2 = np.add.reduce(rel * rel, axis=-1)  # (M,) squared distances
    dist = np.maximum(np.sqrt(rel2), 1e-9)  # np.linalg.norm's own formula
    u = rel[idx] / dist[idx, None]  # (A, 3)
    along = u @ rel.T  # (A, M)
    perp2 = np.maximum(rel2[None, :] - along * along, 0.0)
    cand = (along > 0.0) & (along < dist[idx, None] + _PAIR_REACH_M) & (perp2 < _PAIR_REACH_M**2)
    cand[np.arange(A), idx] = False  # a person's own cubes never hide it
    return cand.nonzero()


def paired_segment_box_hits(
    origin: FloatArray, points: FloatArray, box_min: FloatArray, box_max: FloatArray, eps: float = 1e-6
) -> np.ndarray:
    """Slab test of segments origin -> points (P, K, 3) against each pair's own boxes (P, Q, 3) -> (P, K)."""
    o = np.asarray(origin, dtype=float)
    d = points[:, :, None, :] - o  # (P, K, 1, 3)
    parallel = np.abs(d) < 1e-9
    safe_d = np.where(parallel, 1.0, d)
    bmin, bmax = box_min[:, None, :, :], box_max[:, None, :, :]  # (P, 1, Q, 3)
    t1 = (bmin - o) / safe_d
    t2 = (bmax - o) / safe_d
    inside_slab = (o >= bmin) & (o <= bmax)
    lo = np.where(parallel, np.where(inside_slab, -np.inf, np.inf), np.minimum(t1, t2))
    hi = np.where(parallel, np.where(inside_slab, np.inf, -np.inf), np.maximum(t1, t2))
    t_near, t_far = lo.max(axis=-1), hi.min(axis=-1)
    return ((t_near <= t_far) & (t_far > eps) & (t_near < 1.0 - eps)).any(axis=-1)
