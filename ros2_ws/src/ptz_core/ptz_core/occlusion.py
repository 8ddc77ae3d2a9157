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


# The tests run per axis (or per prism edge) on arrays whose last, contiguous dimension is the long one
# (segments, or pairs): numpy broadcasting with a short inner dimension (3 axes, 2 boxes) is an order of
# magnitude slower for the same arithmetic.  Every value is computed as a plain elementwise expression,
# so the answers do not depend on the layout.


def _rows(x: np.ndarray, L: tuple[int, ...], S: int) -> list[np.ndarray]:
    """The 3 coordinate rows of x (..., 3) broadcast to the segment shape L, each (S,) (a single point's
    rows stay scalars)."""
    if x.ndim == 1:
        return [x[0], x[1], x[2]]
    xb = np.broadcast_to(x, (*L, 3)).reshape(S, 3)
    return [xb[:, 0], xb[:, 1], xb[:, 2]]


def _slab_interval(oa: Any, da: Any, lo_a: Any, hi_a: Any) -> tuple[np.ndarray, np.ndarray]:
    """Parameter interval (t_lo, t_hi) of o + t d inside lo_a <= x <= hi_a along one axis, elementwise
    (a segment parallel to the slab: everything or nothing)."""
    parallel = np.abs(da) < _EPS
    if np.any(parallel):
        safe = np.where(parallel, 1.0, da)
        t1, t2 = (lo_a - oa) / safe, (hi_a - oa) / safe
        inside = (oa >= lo_a) & (oa <= hi_a)
        return (np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2)),
                np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2)))
    t1, t2 = (lo_a - oa) / da, (hi_a - oa) / da
    return np.minimum(t1, t2), np.maximum(t1, t2)


def _box_test(o: list, d: list, lo: list, hi: list, eps: float) -> np.ndarray:
    """Slab test from coordinate rows: o, d (segments), lo, hi (boxes), each broadcastable."""
    t_near, t_far = _slab_interval(o[0], d[0], lo[0], hi[0])
    for a in (1, 2):
        t0, t1 = _slab_interval(o[a], d[a], lo[a], hi[a])
        t_near, t_far = np.maximum(t_near, t0), np.minimum(t_far, t1)
    return np.asarray((t_near <= t_far) & (t_far > eps) & (t_near < 1.0 - eps))


def _prism_test(o: list, d: list, normals: np.ndarray, offsets: np.ndarray, z_lo: Any, z_hi: Any,
                eps: float) -> np.ndarray:
    """Convex-prism test from coordinate rows; normals (..., K, 2) and offsets (..., K) with the prism on
    the leading axes, broadcast against the rows by a trailing axis."""
    t_near, t_far = _slab_interval(o[2], d[2], z_lo, z_hi)
    for k in range(normals.shape[-2]):
        nx, ny, c = normals[..., k, 0, None], normals[..., k, 1, None], offsets[..., k, None]
        f0 = nx * o[0] + ny * o[1] - c  # <= 0: the origin is inside this edge's half-plane
        nd = nx * d[0] + ny * d[1]
        parallel = np.abs(nd) < _EPS
        t = -f0 / np.where(parallel, 1.0, nd)
        inside = f0 <= 0.0
        t_near = np.maximum(t_near, np.where(parallel, np.where(inside, -np.inf, np.inf),
                                             np.where(nd < 0.0, t, -np.inf)))
        t_far = np.minimum(t_far, np.where(parallel, np.where(inside, np.inf, -np.inf),
                                           np.where(nd > 0.0, t, np.inf)))
    return np.asarray((t_near <= t_far) & (t_far > eps) & (t_near < 1.0 - eps))


def _segments(origins: np.ndarray, points: np.ndarray, lead: tuple[int, ...] = ()
              ) -> tuple[tuple[int, ...], int, list, list]:
    """(L, S, origin rows, direction rows) of the segments origins -> points (broadcast with lead)."""
    o = np.asarray(origins, dtype=float)
    p = np.asarray(points, dtype=float)
    L = np.broadcast_shapes(o.shape[:-1], p.shape[:-1], lead)
    S = int(np.prod(L, dtype=int))
    orow, prow = _rows(o, L, S), _rows(p, L, S)
    if o.ndim == 1 and p.ndim == 1:
        orow, prow = [np.full(S, v) for v in orow], [np.full(S, v) for v in prow]
    return L, S, orow, [pa - oa for pa, oa in zip(prow, orow, strict=True)]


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
    hits, L = _box_hits(origins, points, box_min, box_max, eps)
    return hits.T.reshape(*L, hits.shape[0])


def _box_hits(origins: np.ndarray, points: np.ndarray, box_min: np.ndarray, box_max: np.ndarray,
              eps: float) -> tuple[np.ndarray, tuple[int, ...]]:
    """segment_box_hits as (B, S) with the segment shape L."""
    bmin = np.asarray(box_min, dtype=float)
    bmax = np.asarray(box_max, dtype=float)
    if bmin.ndim < 2:
        bmin, bmax = bmin.reshape(-1, 3), bmax.reshape(-1, 3)
    B = bmin.shape[-2]
    L, S, o, d = _segments(origins, points, bmin.shape[:-2])
    if bmin.ndim == 2:  # one set of boxes for every segment
        lo, hi = [bmin[:, a, None] for a in range(3)], [bmax[:, a, None] for a in range(3)]
    else:  # per segment group: (B, S) rows
        lo = [np.broadcast_to(bmin[..., a], (*L, B)).reshape(S, B).T for a in range(3)]
        hi = [np.broadcast_to(bmax[..., a], (*L, B)).reshape(S, B).T for a in range(3)]
    return _box_test(o, d, lo, hi, eps), L


def paired_box_hits(
    origins: np.ndarray, points: np.ndarray, box_min: np.ndarray, box_max: np.ndarray, eps: float = 1e-6
) -> np.ndarray:
    """Segments origin -> points (P, K, 3) against each pair's own boxes (P, Q, 3): whether any of its Q
    boxes is crossed, (P, K).  origins (3,) or (P, 3).  segment_box_hits' test, laid out (K, P)."""
    p = np.asarray(points, dtype=float)
    o = np.asarray(origins, dtype=float)
    prow = [p[:, :, a].T for a in range(3)]  # (K, P)
    orow = [o[a] for a in range(3)] if o.ndim == 1 else [o.reshape(-1, 3)[:, a] for a in range(3)]
    drow = [pa - oa for pa, oa in zip(prow, orow, strict=True)]
    hit = np.zeros(prow[0].shape, dtype=bool)
    for q in range(box_min.shape[1]):
        lo, hi = [box_min[:, q, a] for a in range(3)], [box_max[:, q, a] for a in range(3)]
        hit |= _box_test(orow, drow, lo, hi, eps)
    return np.asarray(hit.T)


def segments_hit_boxes(
    origins: np.ndarray, points: np.ndarray, box_min: np.ndarray, box_max: np.ndarray, eps: float = 1e-6
) -> np.ndarray:
    """True where the segment origin -> point crosses any box. Shapes as segment_box_hits; -> bool L."""
    box_min = np.asarray(box_min, dtype=float)
    if box_min.ndim < 2:
        box_min = box_min.reshape(-1, 3)
    if box_min.shape[-2] == 0:
        return np.zeros(np.broadcast_shapes(np.shape(origins), np.shape(points))[:-1], dtype=bool)
    hits, L = _box_hits(origins, points, box_min, box_max, eps)
    return np.asarray(hits.any(axis=0).reshape(L))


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
    z_m (P, 2) = (base, roof).  Returns bool L + (P,), with segment_box_hits' end-point semantics (a
    point on a face is not hidden by it).  An axis-aligned box as a 4-edge prism gives
    segment_box_hits' answer.
    """
    L, _, o, d = _segments(origins, points)
    hits = _prism_test(o, d, normals, offsets, z_m[:, 0, None], z_m[:, 1, None], eps)  # (P, S)
    return hits.T.reshape(*L, len(z_m))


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
    prism_n_edges: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))  # (P,) real edges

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
            out.prism_n_edges = np.array([len(p) for p in pieces])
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
        broadcast to L -> bool L.  Many solids: a segment meets the exact test of a solid only while no
        other has blocked it and when it can cross it (``_blocked_one_by_one``; the same answer)."""
        o = np.asarray(origins, dtype=float)
        p = np.asarray(points, dtype=float)
        shape = np.broadcast_shapes(o.shape, p.shape)[:-1]
        if self.empty:
            return np.zeros(shape, dtype=bool)
        if self.n_solids < _CULL_MIN_SOLIDS:
            L, S, orow, drow = _segments(o, p)
            out = np.zeros(S, dtype=bool)
            if self.n_boxes:
                bmin, bmax = self.box_min_m, self.box_max_m
                out |= _box_test(orow, drow, [bmin[:, a, None] for a in range(3)],
                                 [bmax[:, a, None] for a in range(3)], eps).any(axis=0)
            if self.n_solids > self.n_boxes:
                z = self.prism_z_m
                out |= _prism_test(orow, drow, self.prism_normals, self.prism_offsets, z[:, 0, None],
                                   z[:, 1, None], eps).any(axis=0)
            return out.reshape(L)
        o2 = np.broadcast_to(o, (*shape, 3)).reshape(-1, 3)
        p2 = np.broadcast_to(p, (*shape, 3)).reshape(-1, 3)
        return self._blocked_one_by_one(o2, p2, eps).reshape(shape)

    def _blocked_one_by_one(self, o: np.ndarray, p: np.ndarray, eps: float) -> np.ndarray:
        """segments_blocked of segments o -> p (S, 3), one solid after the other (largest first), each on
        the segments no solid has blocked yet that can cross it: their bounding boxes overlap and the
        segment's line passes the solid's box in the ground plane (the separating axis normal to the
        segment; conservative by a hair of round-off)."""
        bmin, bmax = self.bounds_m()
        c, half = 0.5 * (bmin + bmax), 0.5 * (bmax - bmin)
        smin, smax = np.minimum(o, p), np.maximum(o, p)
        d = p - o
        hit = np.zeros(len(o), dtype=bool)
        alive = np.arange(len(o))
        for s in np.argsort(-np.prod(bmax - bmin, axis=1), kind="stable"):
            a = alive
            near = np.ones(len(a), dtype=bool)
            for ax in range(3):
                near &= (smin[a, ax] <= bmax[s, ax]) & (smax[a, ax] >= bmin[s, ax])
            a = a[near]
            dx, dy = d[a, 0], d[a, 1]
            off = np.abs(dx * (c[s, 1] - o[a, 1]) - dy * (c[s, 0] - o[a, 0]))
            reach = np.abs(dy) * half[s, 0] + np.abs(dx) * half[s, 1]
            a = a[off <= reach * (1.0 + 1e-9) + 1e-9 * (np.abs(dx) + np.abs(dy))]
            if len(a):
                hit[a[self.pair_hits(o[a], p[a], np.full(len(a), s), eps)]] = True
                alive = alive[~hit[alive]]
        return hit

    def _prism_elements(self, o: list, d: list, q: np.ndarray, eps: float) -> np.ndarray:
        """Segments (coordinate rows o, d, each (E,)) against prisms q (E,) -> (E,): the base/roof slab
        first, then each edge half-plane only for the segments still crossing, prisms with more edges
        first (so edge k runs on a prefix of them; a prism's padding edges are never tested)."""
        z = self.prism_z_m[q]
        t_near, t_far = _slab_interval(o[2], d[2], z[:, 0], z[:, 1])
        alive = np.flatnonzero((t_near <= t_far) & (t_far > eps) & (t_near < 1.0 - eps))
        hit = np.zeros(len(q), dtype=bool)
        if not len(alive):
            return hit
        ne = self.prism_n_edges[q[alive]]
        alive = alive[np.argsort(-ne, kind="stable")]
        counts = np.bincount(self.prism_n_edges[q[alive]], minlength=self.prism_normals.shape[1] + 1)
        left = len(alive) - np.cumsum(counts)  # left[k]: how many have more than k edges
        qa = q[alive]
        nrm, off = self.prism_normals[qa], self.prism_offsets[qa]
        ox, oy = (v[alive] if np.ndim(v) else v for v in (o[0], o[1]))
        dx, dy = d[0][alive], d[1][alive]
        near, far = t_near[alive], t_far[alive]
        for k in range(nrm.shape[1]):
            m = int(left[k])
            if m == 0:
                break
            nx, ny = nrm[:m, k, 0], nrm[:m, k, 1]
            f0 = nx * ox[:m] + ny * oy[:m] - off[:m, k] if np.ndim(ox) else nx * ox + ny * oy - off[:m, k]
            nd = nx * dx[:m] + ny * dy[:m]
            parallel = np.abs(nd) < _EPS
            t = -f0 / np.where(parallel, 1.0, nd)
            inside = f0 <= 0.0
            near[:m] = np.maximum(near[:m], np.where(parallel, np.where(inside, -np.inf, np.inf),
                                                     np.where(nd < 0.0, t, -np.inf)))
            far[:m] = np.minimum(far[:m], np.where(parallel, np.where(inside, np.inf, -np.inf),
                                                   np.where(nd > 0.0, t, np.inf)))
        hit[alive] = (near <= far) & (far > eps) & (near < 1.0 - eps)
        return hit

    def pair_hits(self, origins: np.ndarray, points: np.ndarray, solid: np.ndarray,
                  eps: float = 1e-6) -> np.ndarray:
        """Segment test of pair-wise solids: points (Q, *S, 3), origins broadcastable to them, solid (Q,)
        solid indices -> bool (Q, *S): whether each pair's segments cross that pair's solid."""
        p = np.asarray(points, dtype=float)
        o = np.asarray(origins, dtype=float)
        solid = np.asarray(solid, dtype=int)
        Q = p.shape[0]
        p = p.reshape(Q, -1, 3)
        one = o.ndim == 1  # one origin for every pair (the planner's camera)
        if not one:
            o = (o if o.shape == np.shape(points) else np.broadcast_to(o, np.shape(points))).reshape(Q, -1, 3)
        out = np.zeros(p.shape[:2], dtype=bool)
        is_box = solid < self.n_boxes
        for sel, box in ((np.flatnonzero(is_box), True), (np.flatnonzero(~is_box), False)):
            if not len(sel):
                continue
            # rows (N, pairs): the pairs innermost
            orow = [o[a] if one else o[sel, :, a].T for a in range(3)]
            drow = [p[sel, :, a].T - orow[a] for a in range(3)]
            if box:
                b = solid[sel]
                out[sel] = _box_test(orow, drow, [self.box_min_m[b, a] for a in range(3)],
                                     [self.box_max_m[b, a] for a in range(3)], eps).T
            else:
                N = p.shape[1]
                q = np.tile(solid[sel] - self.n_boxes, N)  # one element per (sample, pair)
                flat = ([r if one else r.reshape(-1) for r in orow], [r.reshape(-1) for r in drow])
                out[sel] = self._prism_elements(*flat, q, eps).reshape(N, len(sel)).T
        return out.reshape(np.shape(points)[:-1])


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
