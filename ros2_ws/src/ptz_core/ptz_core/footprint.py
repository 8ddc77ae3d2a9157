"""Polygon footprints of buildings: validation and the convex pieces the occlusion test clips against.

A building is its ground footprint (a simple polygon, any shape) extruded from a base height to a roof
height. The segment test (ptz_core.occlusion) is the slab method generalised to convex prisms, so a
footprint is split once, at load time, into convex pieces (ear-clipping triangulation, then
Hertel-Mehlhorn merging of triangles across diagonals while the union stays convex: at most 4x the
minimal number of pieces, usually one or two for real buildings).
"""

from __future__ import annotations

import numpy as np

from ptz_core.camera import FloatArray

_TOL = 1e-9


def _cross(o: FloatArray, a: FloatArray, b: FloatArray) -> float:
    """z of (a - o) x (b - o): > 0 when o -> a -> b turns left."""
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def signed_area_m2(xy: FloatArray) -> float:
    """Shoelace area of a polygon (N, 2), > 0 when counter-clockwise."""
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _segments_cross(p1: FloatArray, p2: FloatArray, q1: FloatArray, q2: FloatArray) -> bool:
    """Closed segments p1p2 and q1q2 share a point."""
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    if ((d1 > _TOL and d2 < -_TOL) or (d1 < -_TOL and d2 > _TOL)) and (
        (d3 > _TOL and d4 < -_TOL) or (d3 < -_TOL and d4 > _TOL)
    ):
        return True

    def on(a: FloatArray, b: FloatArray, p: FloatArray, d: float) -> bool:
        return abs(d) <= _TOL and min(a[0], b[0]) - _TOL <= p[0] <= max(a[0], b[0]) + _TOL and (
            min(a[1], b[1]) - _TOL <= p[1] <= max(a[1], b[1]) + _TOL
        )

    return on(q1, q2, p1, d1) or on(q1, q2, p2, d2) or on(p1, p2, q1, d3) or on(p1, p2, q2, d4)


def normalise_footprint(points_m: FloatArray) -> FloatArray:
    """A footprint (N, 2) as a counter-clockwise simple polygon without repeated or collinear vertices
    (a closing vertex equal to the first is dropped). ValueError naming the problem otherwise."""
    xy = np.asarray(points_m, dtype=float).reshape(-1, 2)
    if len(xy) > 1 and np.allclose(xy[0], xy[-1], atol=1e-9, rtol=0.0):
        xy = xy[:-1]
    keep = [p for i, p in enumerate(xy) if i == 0 or not np.allclose(p, xy[i - 1], atol=1e-9, rtol=0.0)]
    xy = np.array(keep).reshape(-1, 2)
    changed = True
    while changed and len(xy) >= 3:  # drop collinear (180 deg) vertices
        changed = False
        for i in range(len(xy)):
            a, b, c = xy[i - 1], xy[i], xy[(i + 1) % len(xy)]
            scale = max(np.hypot(*(b - a)) * np.hypot(*(c - b)), 1e-12)
            if abs(_cross(a, b, c)) <= 1e-12 * scale:
                xy = np.delete(xy, i, axis=0)
                changed = True
                break
    if len(xy) < 3:
        raise ValueError("a footprint needs at least 3 distinct, non-collinear points [x_m, y_m]")
    n = len(xy)
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue  # neighbouring edges share a vertex
            if _segments_cross(xy[i], xy[(i + 1) % n], xy[j], xy[(j + 1) % n]):
                raise ValueError(f"footprint edges {i} and {j} cross or touch: not a simple polygon")
    area = signed_area_m2(xy)
    if abs(area) < 1e-6:
        raise ValueError("footprint has no area")
    return xy if area > 0 else xy[::-1].copy()


def _in_triangle(p: FloatArray, a: FloatArray, b: FloatArray, c: FloatArray) -> bool:
    """p inside or on the counter-clockwise triangle abc."""
    return _cross(a, b, p) >= -_TOL and _cross(b, c, p) >= -_TOL and _cross(c, a, p) >= -_TOL


def _triangulate(xy: FloatArray) -> list[list[int]]:
    """Ear clipping of a counter-clockwise simple polygon: triangles as vertex index lists."""
    idx = list(range(len(xy)))
    tris: list[list[int]] = []
    while len(idx) > 3:
        for k in range(len(idx)):
            i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            a, b, c = xy[i0], xy[i1], xy[i2]
            if _cross(a, b, c) <= _TOL:
                continue  # reflex or flat: not an ear
            if any(_in_triangle(xy[j], a, b, c) for j in idx if j not in (i0, i1, i2)):
                continue
            tris.append([i0, i1, i2])
            del idx[k]
            break
        else:  # numerically degenerate remainder: a simple polygon always has an ear
            raise ValueError("footprint could not be triangulated (nearly degenerate)")
    tris.append(idx)
    return tris


def _convex(xy: FloatArray, poly: list[int]) -> bool:
    n = len(poly)
    return all(_cross(xy[poly[i - 1]], xy[poly[i]], xy[poly[(i + 1) % n]]) >= -_TOL for i in range(n))


def _merge(a: list[int], b: list[int]) -> list[int] | None:
    """The union of two pieces that share an edge (u, v) in a and (v, u) in b, or None."""
    for i in range(len(a)):
        u, v = a[i], a[(i + 1) % len(a)]
        if u in b and b[(b.index(u) - 1) % len(b)] == v:
            ra = a[i + 1:] + a[: i + 1]  # v ... u
            j = b.index(u)
            rb = b[j:] + b[:j]  # u ... v
            return ra + rb[1:-1]
    return None


def convex_pieces(footprint_m: FloatArray) -> list[FloatArray]:
    """Convex counter-clockwise pieces (each (n_i, 2)) whose union is the footprint (module doc)."""
    xy = normalise_footprint(footprint_m)
    pieces = [list(range(len(xy)))] if _convex(xy, list(range(len(xy)))) else _triangulate(xy)
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                m = _merge(pieces[i], pieces[j])
                if m is not None and _convex(xy, m):
                    pieces[i] = m
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
    return [xy[p] for p in pieces]


def half_planes(pieces: list[FloatArray], n_edges: int | None = None) -> tuple[FloatArray, FloatArray]:
    """Each convex piece as n_edges half-planes n . x <= c (outward unit normals): normals (P, K, 2),
    offsets (P, K); pieces with fewer edges repeat their last one (a repeated constraint changes
    nothing)."""
    K = n_edges if n_edges is not None else max((len(p) for p in pieces), default=3)
    normals = np.zeros((len(pieces), K, 2))
    offsets = np.zeros((len(pieces), K))
    for i, p in enumerate(pieces):
        d = np.roll(p, -1, axis=0) - p  # edge vectors
        n = np.column_stack([d[:, 1], -d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]
        c = np.einsum("ij,ij->i", n, p)
        pad = K - len(p)
        normals[i] = np.concatenate([n, np.repeat(n[-1:], pad, axis=0)])
        offsets[i] = np.concatenate([c, np.repeat(c[-1:], pad)])
    return normals, offsets


def prism_triangles_m(footprint_m: FloatArray, z_min_m: float, z_max_m: float) -> FloatArray:
    """The surface of an extruded footprint as triangles (T, 3, 3), for drawing: the roof (a fan over
    each convex piece) and two triangles per wall."""
    xy = normalise_footprint(footprint_m)
    tris = []
    for piece in convex_pieces(xy):
        for i in range(1, len(piece) - 1):
            tris.append([[*piece[0], z_max_m], [*piece[i], z_max_m], [*piece[i + 1], z_max_m]])
    for a, b in zip(xy, np.roll(xy, -1, axis=0), strict=True):
        lo_a, lo_b, hi_a, hi_b = [*a, z_min_m], [*b, z_min_m], [*a, z_max_m], [*b, z_max_m]
        tris += [[lo_a, lo_b, hi_b], [lo_a, hi_b, hi_a]]
    return np.array(tris, dtype=float)
