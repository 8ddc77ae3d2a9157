"""Segment-vs-box occlusion (slab test) and cube visibility."""

import numpy as np

from ptz_core import occlusion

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
