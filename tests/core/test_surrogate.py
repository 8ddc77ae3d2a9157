"""Surrogate model: two stacked 1 m cubes, 7 weighted sample points each (Ilie-Welch 2012 6.1.1)."""

import numpy as np

from ptz_core import surrogate


def test_weights_sum_to_one_and_centre_is_half():
    assert surrogate.SAMPLE_WEIGHTS.shape == (7,)
    assert np.isclose(surrogate.SAMPLE_WEIGHTS.sum(), 1.0)
    assert surrogate.SAMPLE_WEIGHTS[0] == 0.5
    assert np.allclose(surrogate.SAMPLE_WEIGHTS[1:], 1 / 12)


def test_cubes_stack_around_reference_point():
    p = np.array([[1.0, 2.0, 0.9], [0.0, 0.0, 1.0]])
    c = surrogate.cube_centers_m(p)
    assert c.shape == (2, 2, 3)
    assert np.allclose(c[0, 0], [1, 2, 0.4]) and np.allclose(c[0, 1], [1, 2, 1.4])
    s = surrogate.sample_points_m(p)
    assert s.shape == (2, 2, 7, 3)
    # face points are at the cube's face centres: +-0.5 m on each axis
    d = s[0, 1] - c[0, 1]
    assert np.allclose(np.sort(np.abs(d).sum(axis=1)), [0] + [0.5] * 6)
    lo, hi = surrogate.cube_boxes_m(p)
    assert np.allclose(hi - lo, 1.0)
    assert np.allclose(lo[1, 0, 2], 0.0) and np.allclose(hi[1, 1, 2], 2.0)
    top, bottom = surrogate.top_bottom_points_m(p[1])
    assert np.allclose(top, [0, 0, 2]) and np.allclose(bottom, [0, 0, 0])


def test_visibility_from_samples_weights():
    flags = np.array([[1, 1, 1, 1, 1, 1, 1], [0, 1, 1, 1, 1, 1, 1], [1, 0, 0, 0, 0, 0, 0]], dtype=bool)
    v = surrogate.cube_visibility_from_samples(flags)
    assert np.allclose(v, [1.0, 0.5, 0.5])
    assert (v < surrogate.DEFAULT_OCCLUSION_THRESHOLD).tolist() == [False, True, True]
