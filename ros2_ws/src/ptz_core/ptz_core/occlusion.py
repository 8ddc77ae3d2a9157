"""Vectorised line-of-sight tests against axis-aligned boxes and convex prisms (slab method).

Static occluders (containers as boxes, buildings as polygon footprints extruded to a height, split
into convex prisms by ptz_core.footprint) and dynamic occluders (other people's surrogate cubes,
Ilie & Welch 2012 section 4.2, Algorithm 4) use the same segment test: the segment's parameter
interval inside every bounding plane pair (a box's axis slabs, a prism's edge half-planes and its
base/roof slab) must be non-empty within the open segment. ``StaticOccluders`` holds a site's static
solids and is the one static-occlusion test the simulator, the planner and the evaluation call. The
visibility of a person's cubes (section 6.1.1) replaces the paper's precomputed visibility maps.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ptz_core import footprint, surrogate

_EPS = 1e-9
# segments_blocked culls (segment, solid) pairs by bounding boxes first above this many solids
_CULL_MIN_SOLIDS = 6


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


def segment_prism_hits(
    origins: np.ndarray,
    points: np.ndarray,
    normals: np.ndarray,
    offsets: np.ndarray,
    z_m: np.ndarray,
    eps: float = 1e-6,
) -> np.ndarray:
    """Which convex prisms each open segment origin -> point crosses (segment_box_hits for prisms).

    A prism is K half-planes n . (x, y) <= c (normals (P, K, 2) outward and unit, offsets (P, K)) between
    z_m (P, 2) = (base, roof); leading dimensions broadcastable against the segment shape L as in
    segment_box_hits.  Returns bool L + (P,), with segment_box_hits' end-point semantics (a point on a
    face is not hidden by it).  An axis-aligned box as a 4-edge prism gives segment_box_hits' answer.
    """
    o = np.asarray(origins, dtype=float)[..., None, :]
    d = np.asarray(points, dtype=float)[..., None, :] - o  # (..., 1, 3)
    nx, ny = normals[..., 0], normals[..., 1]  # (..., P, K)
    f0 = nx * o[..., None, 0] + ny * o[..., None, 1] - offsets  # <= 0: the origin is inside the plane
    nd = nx * d[..., None, 0] + ny * d[..., None, 1]
    parallel = np.abs(nd) < _EPS
    t = -f0 / np.where(parallel, 1.0, nd)
    inside = f0 <= 0.0
    lo = np.where(parallel, np.where(inside, -np.inf, np.inf), np.where(nd < 0.0, t, -np.inf)).max(axis=-1)
    hi = np.where(parallel, np.where(inside, np.inf, -np.inf), np.where(nd > 0.0, t, np.inf)).min(axis=-1)
    oz, dz = o[..., 2], d[..., 2]  # (..., 1)
    z0, z1 = z_m[..., 0], z_m[..., 1]  # (..., P)
    flat = np.abs(dz) < _EPS
    safe = np.where(flat, 1.0, dz)
    t1, t2 = (z0 - oz) / safe, (z1 - oz) / safe
    in_slab = (oz >= z0) & (oz <= z1)
    lo_z = np.where(flat, np.where(in_slab, -np.inf, np.inf), np.minimum(t1, t2))
    hi_z = np.where(flat, np.where(in_slab, np.inf, -np.inf), np.maximum(t1, t2))
    t_near, t_far = np.maximum(lo, lo_z), np.minimum(hi, hi_z)
    return (t_near <= t_far) & (t_far > eps) & (t_near < 1.0 - eps)


def _no_prisms() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return np.zeros((0, 3, 2)), np.zeros((0, 3)), np.zeros((0, 2))


@dataclass
class StaticOccluders:
    """A site's static solids: axis-aligned boxes (B, 3) and convex prisms (the pieces of extruded
    polygon footprints), with the one segment test every user of static occlusion calls.

    Solid index s < B is box s, s >= B prism s - B (``bounds_m`` and ``pair_hits`` use it).
    """

    box_min_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    box_max_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    prism_normals: np.ndarray = field(default_factory=lambda: _no_prisms()[0])  # (P, K, 2)
    prism_offsets: np.ndarray = field(default_factory=lambda: _no_prisms()[1])  # (P, K)
    prism_z_m: np.ndarray = field(default_factory=lambda: _no_prisms()[2])  # (P, 2) base, roof
    prism_min_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (P, 3) bounding boxes
    prism_max_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    prism_footprints_m: list[np.ndarray] = field(default_factory=list)  # P convex (n_i, 2), for drawing

    def __post_init__(self) -> None:
        self.box_min_m = np.asarray(self.box_min_m, dtype=float).reshape(-1, 3)
        self.box_max_m = np.asarray(self.box_max_m, dtype=float).reshape(-1, 3)

    @classmethod
    def from_boxes(cls, items: Iterable[Any]) -> StaticOccluders:
        """From scenario occluders (objects with z_min_m, z_max_m and footprint_m: a polygon prism;
        or with min_m / max_m: a box) or (min, max) pairs."""
        mins, maxs, pieces, zs = [], [], [], []
        for it in items:
            if hasattr(it, "z_min_m"):
                for p in footprint.convex_pieces(it.footprint_m):
                    pieces.append(p)
                    zs.append((float(it.z_min_m), float(it.z_max_m)))
                continue
            lo, hi = (it.min_m, it.max_m) if hasattr(it, "min_m") else it
            mins.append(np.asarray(lo, float))
            maxs.append(np.asarray(hi, float))
        out = cls(np.array(mins).reshape(-1, 3), np.array(maxs).reshape(-1, 3))
        if pieces:
            out.prism_normals, out.prism_offsets = footprint.half_planes(pieces)
            out.prism_z_m = np.array(zs)
            out.prism_footprints_m = pieces
            out.prism_min_m = np.array([[*p.min(axis=0), z[0]] for p, z in zip(pieces, zs, strict=True)])
            out.prism_max_m = np.array([[*p.max(axis=0), z[1]] for p, z in zip(pieces, zs, strict=True)])
        return out

    @property
    def n_boxes(self) -> int:
        return int(self.box_min_m.shape[0])

    @property
    def n_solids(self) -> int:
        """Boxes plus convex prisms."""
        return self.n_boxes + int(self.prism_z_m.shape[0])

    @property
    def empty(self) -> bool:
        return self.n_solids == 0

    def bounds_m(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (N, 3) min and max of every solid, in solid-index order."""
        return (np.concatenate([self.box_min_m, self.prism_min_m]),
                np.concatenate([self.box_max_m, self.prism_max_m]))

    def solid_corners_m(self) -> list[np.ndarray]:
        """Every solid's corners (n, 3) in solid-index order (boxes 8, prisms their footprint's at base
        and roof): each solid is convex, so its silhouette is the hull of its projected corners."""
        unit = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=float)
        out = [lo + unit * (hi - lo) for lo, hi in zip(self.box_min_m, self.box_max_m, strict=True)]
        for fp, (z0, z1) in zip(self.prism_footprints_m, self.prism_z_m, strict=True):
            out.append(np.concatenate([np.column_stack([fp, np.full(len(fp), z)]) for z in (z0, z1)]))
        return out

    def contains(self, points_m: np.ndarray) -> np.ndarray:
        """Which points (..., 3) lie strictly inside a solid (a camera must not, nor a person's feet)."""
        p = np.asarray(points_m, dtype=float)[..., None, :]  # (..., 1, 3)
        inside = np.all((p > self.box_min_m) & (p < self.box_max_m), axis=-1).any(axis=-1)
        f = np.einsum("pkj,...j->...pk", self.prism_normals, p[..., 0, :2]) - self.prism_offsets
        z, pz = self.prism_z_m, p[..., 0, 2, None]
        return inside | (np.all(f < 0.0, axis=-1) & (pz > z[:, 0]) & (pz < z[:, 1])).any(axis=-1)

    def segments_blocked(self, origins: np.ndarray, points: np.ndarray, eps: float = 1e-6) -> np.ndarray:
        """True where the open segment origin -> point crosses a solid; origins, points (..., 3)
        broadcast to L -> bool L.  Many solids: (segment, solid) pairs whose bounding boxes are
        disjoint are culled before the exact test (the same answer)."""
        o = np.asarray(origins, dtype=float)
        p = np.asarray(points, dtype=float)
        shape = np.broadcast_shapes(o.shape, p.shape)[:-1]
        if self.empty:
            return np.zeros(shape, dtype=bool)
        if self.n_solids < _CULL_MIN_SOLIDS:
            out = np.zeros(shape, dtype=bool)
            if self.n_boxes:
                out |= segments_hit_boxes(o, p, self.box_min_m, self.box_max_m, eps)
            if self.n_solids > self.n_boxes:
                out |= segment_prism_hits(o, p, self.prism_normals, self.prism_offsets, self.prism_z_m,
                                          eps).any(axis=-1)
            return out
        o2 = np.broadcast_to(o, (*shape, 3)).reshape(-1, 3)
        p2 = np.broadcast_to(p, (*shape, 3)).reshape(-1, 3)
        smin, smax = np.minimum(o2, p2), np.maximum(o2, p2)
        bmin, bmax = self.bounds_m()
        near = np.ones((len(o2), len(bmin)), dtype=bool)
        for a in range(3):  # bounding boxes overlap on every axis
            near &= (smin[:, None, a] <= bmax[None, :, a]) & (smax[:, None, a] >= bmin[None, :, a])
        seg, solid = near.nonzero()
        hit = np.zeros(len(o2), dtype=bool)
        if len(seg):
            np.logical_or.at(hit, seg, self.pair_hits(o2[seg], p2[seg], solid, eps))
        return hit.reshape(shape)

    def pair_hits(self, origins: np.ndarray, points: np.ndarray, solid: np.ndarray,
                  eps: float = 1e-6) -> np.ndarray:
        """Segment test of pair-wise solids: points (Q, *S, 3), origins broadcastable to them, solid (Q,)
        solid indices -> bool (Q, *S): whether each pair's segments cross that pair's solid."""
        o = np.asarray(origins, dtype=float)
        p = np.asarray(points, dtype=float)
        solid = np.asarray(solid, dtype=int)
        extra = (1,) * (p.ndim - 2)
        out = np.zeros(p.shape[:-1], dtype=bool)
        is_box = solid < self.n_boxes
        for sel, box in ((np.flatnonzero(is_box), True), (np.flatnonzero(~is_box), False)):
            if not len(sel):
                continue
            ps = p[sel]
            os_ = o[sel] if o.ndim == p.ndim and o.shape[0] == p.shape[0] else o
            if box:
                b = solid[sel]
                hits = segment_box_hits(os_, ps, self.box_min_m[b].reshape(len(sel), *extra, 1, 3),
                                        self.box_max_m[b].reshape(len(sel), *extra, 1, 3), eps)
            else:
                q = solid[sel] - self.n_boxes
                K = self.prism_normals.shape[1]
                hits = segment_prism_hits(os_, ps, self.prism_normals[q].reshape(len(sel), *extra, 1, K, 2),
                                          self.prism_offsets[q].reshape(len(sel), *extra, 1, K),
                                          self.prism_z_m[q].reshape(len(sel), *extra, 1, 2), eps)
            out[sel] = hits[..., 0]
        return out


def cube_visibility(
    camera_positions_m: np.ndarray,
    target_positions_m: np.ndarray,
    static: StaticOccluders | None = None,
    dynamic: bool = True,
) -> np.ndarray:
    """Visibility in [0, 1] of every person's two cubes from every camera (section 6.1.1), all pairs
    (no culling, no frustum: the reference the culled simulator paths are tested against).

    camera_positions_m (C, 3); target_positions_m (M, 3) reference points (centres) of the people.
    With dynamic=True the other people's cubes also occlude (a person's own cubes never hide its own
    sample points). Returns (C, M, 2): weighted fraction of the 7 sample points of each cube whose
    line of sight is free. Compare with surrogate.DEFAULT_OCCLUSION_THRESHOLD to call a cube occluded.
    """
    cams = np.asarray(camera_positions_m, dtype=float).reshape(-1, 3)
    tgts = np.asarray(target_positions_m, dtype=float).reshape(-1, 3)
    C, M = cams.shape[0], tgts.shape[0]
    pts = surrogate.sample_points_m(tgts)  # (M, 2, 7, 3)
    origins = cams[:, None, None, None, :]  # (C, 1, 1, 1, 3)
    blocked = np.zeros((C, M, 2, 7), dtype=bool)
    if static is not None and not static.empty:
        blocked |= static.segments_blocked(origins, pts[None])
    if dynamic and M > 1:
        dmin, dmax = surrogate.cube_boxes_m(tgts)  # (M, 2, 3)
        hits = segment_box_hits(origins, pts[None], dmin.reshape(-1, 3), dmax.reshape(-1, 3))
        hits = np.asarray(hits.reshape(C, M, 2, 7, M, 2).any(axis=-1))  # (C, M, 2, 7, M_occluder)
        own = np.eye(M, dtype=bool)[None, :, None, None, :]
        blocked |= (hits & ~own).any(axis=-1)
    return surrogate.cube_visibility_from_samples(~blocked)
