"""Segment-vs-box and segment-vs-building occlusion (slab test), footprints and cube visibility."""

import numpy as np
import pytest

from ptz_core import footprint, occlusion

BOX_MIN = np.array([[4.0, -1.0, -1.0]])
BOX_MAX = np.array([[5.0, 1.0, 1.0]])


def _brute_force(o, p, bmin, bmax, n=4001):
    t = np.linspace(1e-4, 1 - 1e-4, n)[:, None]
    pts = o + t * (p - o)
    return bool(np.any(np.all((pts > bmin) & (pts < bmax), axis=1)))


def test_simple_cases():
    o = np.zeros(3)
    pts = np.array([[10, 0, 0], [10, 5, 0], [1, 0, 0], [4.5, 0, 0], [4.0, 0.0, 0.0], [10, 0, 3.0]])
    got = occlusion.segments_hit_boxes(o, pts, BOX_MIN, BOX_MAX)
    # through; beside; short of it; ends inside; ends on the face; passes above
    assert got.tolist() == [True, False, False, True, False, False]


def test_axis_parallel_segments():
    o = np.array([4.5, -5.0, 0.0])
    assert occlusion.segments_hit_boxes(o, np.array([4.5, 5.0, 0.0]), BOX_MIN, BOX_MAX)
    o2 = np.array([6.0, -5.0, 0.0])
    assert not occlusion.segments_hit_boxes(o2, np.array([6.0, 5.0, 0.0]), BOX_MIN, BOX_MAX)


def test_matches_brute_force_on_random_segments():
    rng = np.random.default_rng(3)
    o = rng.uniform(-3, 8, size=(300, 3))
    p = rng.uniform(-3, 8, size=(300, 3))
    bmin = np.array([[0.0, 0.0, 0.0], [3.0, 2.0, -1.0]])
    bmax = np.array([[2.0, 1.0, 4.0], [5.0, 6.0, 1.0]])
    got = occlusion.segment_box_hits(o, p, bmin, bmax)
    assert got.shape == (300, 2)
    exp = np.array([[_brute_force(o[i], p[i], bmin[b], bmax[b]) for b in range(2)] for i in range(300)])
    # brute force samples the segment; grazing cases can differ, allow a handful
    assert (got != exp).sum() <= 3
    assert got.sum() > 20  # the case mix contains real hits


def test_empty_box_list():
    got = occlusion.segments_hit_boxes(np.zeros((4, 3)), np.ones((4, 3)), np.zeros((0, 3)), np.zeros((0, 3)))
    assert got.shape == (4,) and not got.any()


def test_cube_visibility_static_and_dynamic():
    cam = np.array([[0.0, 0.0, 1.0]])
    # target 0 in the open, target 1 behind a wall, target 2 directly behind target 0 (dynamic)
    tgts = np.array([[5.0, 5.0, 1.0], [10.0, 0.0, 1.0], [10.0, 10.0, 1.0]])
    wall_min = np.array([[7.0, -1.0, 0.0]])
    wall_max = np.array([[8.0, 1.0, 5.0]])
    wall = occlusion.StaticOccluders(wall_min, wall_max)
    vis = occlusion.cube_visibility(cam, tgts, wall, dynamic=True)
    assert vis.shape == (1, 3, 2)
    assert np.allclose(vis[0, 0], 1.0)
    assert np.allclose(vis[0, 1], 0.0)
    assert (vis[0, 2] < 0.75).all()  # hidden by target 0's cubes
    vis_static = occlusion.cube_visibility(cam, tgts, wall, dynamic=False)
    assert np.allclose(vis_static[0, 2], 1.0)


# ---------------------------------------------------------------- polygon footprints (buildings)
L_SHAPE = np.array([[0, 0], [10, 0], [10, 4], [4, 4], [4, 10], [0, 10]], dtype=float)
U_SHAPE = np.array([[0, 0], [12, 0], [12, 9], [8, 9], [8, 3], [4, 3], [4, 9], [0, 9]], dtype=float)


def _point_in_polygon(xy, poly):
    """Crossing-number test (the brute-force reference)."""
    x, y = xy[..., 0, None], xy[..., 1, None]
    a, b = poly, np.roll(poly, -1, axis=0)
    cond = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return (cond & (x < xc)).sum(axis=-1) % 2 == 1


@pytest.mark.parametrize("poly", [L_SHAPE, U_SHAPE, U_SHAPE[::-1]])
def test_convex_pieces_tile_the_footprint(poly):
    pieces = footprint.convex_pieces(poly)
    assert len(pieces) == (2 if len(poly) == 6 else 3)
    for p in pieces:  # each convex and counter-clockwise: every turn is to the left
        d = np.roll(p, -1, axis=0) - p
        e = np.roll(d, -1, axis=0)
        assert np.all(d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0] >= -1e-9)
    total = sum(footprint.signed_area_m2(p) for p in pieces)
    assert total == pytest.approx(abs(footprint.signed_area_m2(poly)))
    # random points: inside the footprint exactly when inside one piece (the pieces do not overlap)
    rng = np.random.default_rng(1)
    q = rng.uniform(-1, 13, (2000, 2))
    normals, offsets = footprint.half_planes(pieces)
    in_piece = np.all(np.einsum("pkj,nj->npk", normals, q) - offsets < 0, axis=-1)  # (N, P) strict
    assert np.array_equal(in_piece.any(axis=1), _point_in_polygon(q, poly))
    assert in_piece.sum(axis=1).max() == 1


@pytest.mark.parametrize(
    ("pts", "match"),
    [
        ([[0, 0], [1, 1]], "at least 3"),
        ([[0, 0], [1, 0], [2, 0]], "at least 3"),
        ([[0, 0], [2, 2], [2, 0], [0, 2]], "cross"),  # a bow tie
        ([[0, 0], [4, 0], [4, 4], [2, 0.0], [0, 4]], "cross"),  # touches itself
    ],
)
def test_bad_footprints_are_refused(pts, match):
    with pytest.raises(ValueError, match=match):
        footprint.normalise_footprint(np.array(pts, dtype=float))


def test_footprint_is_made_counter_clockwise_without_closing_or_collinear_vertices():
    cw = np.array([[0, 0], [0, 4], [2, 4], [4, 4], [4, 0], [0, 0]], dtype=float)
    out = footprint.normalise_footprint(cw)
    assert len(out) == 4 and footprint.signed_area_m2(out) == pytest.approx(16.0)


def test_box_as_a_prism_gives_the_box_test_exactly():
    """The prism test generalises the slab method: an axis-aligned box as a 4-edge prism answers the same
    on random segments, grazing ones and axis-parallel ones included."""
    rng = np.random.default_rng(5)
    bmin, bmax = np.array([[0.0, 0.0, 0.0], [3.0, 2.0, -1.0]]), np.array([[2.0, 1.0, 4.0], [5.0, 6.0, 1.0]])
    o = rng.uniform(-3, 8, (4000, 3))
    p = rng.uniform(-3, 8, (4000, 3))
    p[:500, 0] = o[:500, 0]  # parallel to the x slabs
    p[500:800, 2] = o[500:800, 2]
    o[800:900] = np.round(o[800:900])  # on box faces and edges
    p[800:900] = np.round(p[800:900])
    pieces = [np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
              for lo, hi in zip(bmin, bmax, strict=True)]
    normals, offsets = footprint.half_planes(pieces)
    z = np.column_stack([bmin[:, 2], bmax[:, 2]])
    want = occlusion.segment_box_hits(o, p, bmin, bmax)
    got = occlusion.segment_prism_hits(o, p, normals, offsets, z)
    assert np.array_equal(got, want) and want.sum() > 200


def test_polygon_prism_matches_brute_force_on_random_segments():
    """Segments against an extruded U-shaped building: the convex-piece test against dense sampling of
    the segment with a point-in-polygon test (grazing cases may differ)."""
    occ = occlusion.StaticOccluders.from_boxes([_Prism(U_SHAPE, 0.0, 6.0)])
    rng = np.random.default_rng(9)
    o = rng.uniform([-4, -4, -1], [16, 13, 9], (600, 3))
    p = rng.uniform([-4, -4, -1], [16, 13, 9], (600, 3))
    got = occ.segments_blocked(o, p)
    t = np.linspace(1e-4, 1 - 1e-4, 3001)[:, None, None]
    pts = o + t * (p - o)  # (T, N, 3)
    inside = _point_in_polygon(pts[..., :2], U_SHAPE) & (pts[..., 2] > 0.0) & (pts[..., 2] < 6.0)
    want = inside.any(axis=0)
    assert (got != want).sum() <= 3 and want.sum() > 100
    # a segment through the courtyard of the U (between its arms) is free, one through an arm is not
    assert not occ.segments_blocked(np.array([6.0, 12.0, 1.0]), np.array([6.0, 4.0, 1.0]))
    assert occ.segments_blocked(np.array([2.0, 12.0, 1.0]), np.array([2.0, -2.0, 1.0]))
    assert not occ.segments_blocked(np.array([2.0, 12.0, 7.0]), np.array([2.0, -2.0, 7.0]))  # over the roof


class _Prism:
    def __init__(self, fp, z0, z1):
        self.footprint_m, self.z_min_m, self.z_max_m = fp, z0, z1


def test_many_solids_cull_gives_the_direct_answer():
    """Above _CULL_MIN_SOLIDS solids, segments_blocked culls (segment, solid) pairs by bounding boxes
    before the exact test: the same answer as testing every solid."""
    rng = np.random.default_rng(2)
    lo = rng.uniform(-20, 20, (12, 3))
    lo[:, 2] = 0.0
    hi = lo + rng.uniform(0.5, 6, (12, 3))
    items = [*zip(lo, hi, strict=True), _Prism(L_SHAPE - 5, 0.0, 8.0), _Prism(U_SHAPE, 1.0, 3.0)]
    occ = occlusion.StaticOccluders.from_boxes(items)
    assert occ.n_solids == 12 + 2 + 3 > occlusion._CULL_MIN_SOLIDS
    o = rng.uniform(-25, 25, (3000, 3))
    p = rng.uniform(-25, 25, (3000, 3))
    got = occ.segments_blocked(o, p)
    direct = occlusion.segments_hit_boxes(o, p, occ.box_min_m, occ.box_max_m)
    direct |= occlusion.segment_prism_hits(o, p, occ.prism_normals, occ.prism_offsets, occ.prism_z_m).any(-1)
    assert np.array_equal(got, direct) and 200 < got.sum() < 2900
    # contains: strictly inside a box or a building (the U's courtyard and the air above it are outside)
    q = rng.uniform(-25, 25, (3000, 3))
    q[:1000] = rng.uniform([-1, -1, 0], [13, 10, 4], (1000, 3))  # round the U
    want = (np.all((q[:, None] > lo) & (q[:, None] < hi), axis=-1).any(axis=1)
            | (_point_in_polygon(q[:, :2], L_SHAPE - 5) & (q[:, 2] > 0) & (q[:, 2] < 8))
            | (_point_in_polygon(q[:, :2], U_SHAPE) & (q[:, 2] > 1) & (q[:, 2] < 3)))
    assert np.array_equal(occ.contains(q), want) and want.sum() > 100
    assert occ.contains(np.array([[2.0, 6.0, 2.0], [6.0, 6.0, 2.0], [2.0, 6.0, 3.5]])).tolist() == [
        True, False, False]
