"""Algorithm 1 / Eq. 29-32: the vectorised metric equals Algorithm 1's plain filterpy loop."""

import numpy as np
import pytest
from cases import camera, ring_cameras, roi

from ptz_control.ilie_welch import metric
from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.ilie_welch.settings import compute_settings
from ptz_control.model import Occluders, PlannerConfig


def _case(H=6, K=3, seed=0):
    cams = ring_cameras(3)
    rois = [roi("a", 0, 0, 1.0, 0, gps_period_steps=3), roi("b", 4, 2, 0, 0.6), roi("c", -9, 6, sigma_m=1.0)]
    occ = Occluders(np.array([[5.0, -6.0, 0.0]]), np.array([[7.0, -2.0, 4.0]]))
    ctx = PlanningContext(cams, rois, PlannerConfig(horizon_steps=H), occ)
    rng = np.random.default_rng(seed)
    S = np.zeros((K, len(cams), H, 3))
    for j, c in enumerate(cams):
        p, t, z, _ = compute_settings(c, ctx.enclose_points[:, 1:4].reshape(-1, 3))
        S[:, j] = [p, t, z]
    S[..., 0] += rng.normal(0, 0.15, size=(K, len(cams), 1))  # some plans lose some ROIs
    S[..., 2] = np.clip(S[..., 2] * rng.uniform(0.5, 2.0, size=(K, len(cams), 1)), 1, 20)
    cap = rng.uniform(size=(K, len(cams), H)) > 0.25  # transitions: no capture
    return ctx, S, cap


def test_vectorised_metric_equals_filterpy_loop():
    ctx, S, cap = _case()
    got = metric.evaluate(ctx, [0, 1, 2], [0, 1, 2], S, cap)
    ref = metric.metric_reference(ctx, [0, 1, 2], [0, 1, 2], S, cap)
    assert got.shape == (3,)
    assert np.all(np.abs(got - ref) <= 1e-9)
    assert np.ptp(got) > 1e-3  # the plans really differ


def test_frames_per_cycle_equals_the_loop_and_values_wide_views_more():
    """PlannerConfig.frames_per_cycle: n independent frames per cycle, ms_c = 1 - (1 - ms)^n and R
    over the expected detections; the vectorised metric still equals the filterpy loop, and counting
    15 frames lowers every plan's metric (more information), most where ms per frame is small."""
    ctx1, S, cap = _case()
    ctx15 = PlanningContext(ctx1.cameras, ctx1.rois, ctx1.config.with_(frames_per_cycle=15), ctx1.occluders)
    got = metric.evaluate(ctx15, [0, 1, 2], [0, 1, 2], S, cap)
    ref = metric.metric_reference(ctx15, [0, 1, 2], [0, 1, 2], S, cap)
    assert np.all(np.abs(got - ref) <= 1e-9)
    one = metric.evaluate(ctx1, [0, 1, 2], [0, 1, 2], S, cap)
    assert np.all(got < one - 1e-3)
    ms_c, kbar = metric.frames_success(np.array([0.0, 0.15, 0.95]), 15)
    assert ms_c[0] == 0 and abs(ms_c[1] - (1 - 0.85**15)) < 1e-12 and ms_c[2] > 0.999
    assert abs(kbar[1] - 15 * 0.15 / ms_c[1]) < 1e-12 and kbar[0] == 1.0
    with pytest.raises(ValueError, match="frames_per_cycle"):
        PlannerConfig(frames_per_cycle=0)


def test_subsets_of_rois_and_cameras_and_per_roi_terms():
    ctx, S, cap = _case(K=3, seed=1)
    got = metric.evaluate(ctx, [2, 0], [1, 2], S[:, 1:], cap[:, 1:], per_roi=True)
    ref = [metric.metric_reference(ctx, [r], [1, 2], S[:, 1:], cap[:, 1:]) for r in (2, 0)]
    assert np.allclose(got, np.stack(ref, axis=1), atol=1e-9)


def test_metric_units_and_monotonic_behaviour():
    ctx, S, cap = _case(K=1)
    none = metric.evaluate(ctx, [1], [0, 1, 2], S, np.zeros_like(cap))
    some = metric.evaluate(ctx, [1], [0, 1, 2], S, np.ones_like(cap))
    assert some[0] < none[0]  # measuring lowers the uncertainty
    # with no camera measuring, the metric is the predicted sqrt max position variance averaged over H
    P = ctx.P0[1].copy()
    vals = []
    for _ in range(ctx.H):
        P = ctx.F @ P @ ctx.F.T + ctx.Q
        vals.append(np.sqrt(np.max(np.diag(P)[:3])))
    assert np.isclose(none[0], np.mean(vals), atol=1e-12)


def test_importance_weights_scale_roi_terms():
    ctx, S, cap = _case(K=2)
    base = metric.evaluate(ctx, [0, 1], [0, 1, 2], S, cap, per_roi=True)
    ctx.u[1] = 5.0
    heavy = metric.evaluate(ctx, [0, 1], [0, 1, 2], S, cap, per_roi=True)
    assert np.allclose(heavy[:, 1], 5 * base[:, 1]) and np.allclose(heavy[:, 0], base[:, 0])


def test_evaluate_many_equals_separate_calls_and_the_filterpy_loop():
    """One filter run over several calls (different ROI / camera subsets, K) equals each call alone."""
    ctx, S, cap = _case(K=4, seed=2)
    calls = [
        ([0, 1, 2], [0, 1, 2], S, cap),
        ([1], [2, 0], S[:2, [2, 0]], cap[:2, [2, 0]]),
        ([2, 0], [1], S[1:, 1:2], cap[1:, 1:2]),
        ([], [0], S[:, :1], cap[:, :1]),
    ]
    many = metric.evaluate_many(ctx, calls, per_roi=True)
    for (r, c, s, k), got in zip(calls, many, strict=True):
        assert got.shape == (s.shape[0], len(r))
        if r:
            # bit for bit: a filter's value does not depend on what else is evaluated with it
            fresh = PlanningContext(ctx.cameras, ctx.rois, ctx.config, ctx.occluders)
            assert np.array_equal(got, metric.evaluate(fresh, r, c, s, k, per_roi=True))
            ref = metric.metric_reference(ctx, r, c, s, k)
            assert np.all(np.abs(got.sum(axis=1) - ref) <= 1e-9)


def test_unique_rows_matches_numpy_unique():
    rng = np.random.default_rng(3)
    a = rng.integers(0, 4, size=(300, 5)).astype(float)
    first, inv = metric._unique_rows(a)
    u_np = np.unique(a, axis=0)
    assert len(first) == len(u_np)
    np.testing.assert_array_equal(a[first][inv], a)  # every row maps to an equal representative
    assert len({a[i].tobytes() for i in first}) == len(first)  # representatives are distinct


def test_planner_noise_and_success_probability_come_from_the_shared_model():
    """The context's per-point R (px^2) is the shared 2008 model with the planner's factors (detector and
    distance), and ms of Eq. 30-31 the shared detection ramp times the occlusion test."""
    from ptz_core.measurement import (
        DETECTOR_AND_DISTANCE,
        DetectionModel,
        camera_distance_m,
        detection_probability,
        noise_variance_px2,
        person_incidence_cos,
    )

    det = DetectionModel(base_noise_px=0.6, distance_noise_px2_per_m2=0.01, ccd_noise=0.01, p_detect_max=0.8)
    rois = [roi("a", 0, 0, 1.0, 0), roi("b", 4, 2, 0, 0.6), roi("c", -9, 6, sigma_m=1.0)]
    ctx = PlanningContext(ring_cameras(3), rois, PlannerConfig(horizon_steps=4, detection=det))
    cam_pos = np.array([c.position_m for c in ctx.cameras])
    ray = ctx.points[None] - cam_pos[:, None, None, None, :]
    D = camera_distance_m(ray, 1e-6)
    np.testing.assert_array_equal(ctx.range_m, D)
    cos_alpha = person_incidence_cos(ray, D)
    expect = noise_variance_px2(D, cos_alpha, det.noise_constants(), DETECTOR_AND_DISTANCE)
    np.testing.assert_array_equal(ctx.r_px2, expect[..., 0])
    np.testing.assert_allclose(ctx.r_px2, 0.6**2 + 0.01 * D**2 * cos_alpha, rtol=1e-14)  # no sensor term
    f = np.array([800.0, 3000.0])
    idx = np.arange(len(rois))
    h_px = f[:, None, None, None] * ctx.config.person_height_m / ctx.range_m[1][None, ..., 1:]
    vis = ctx.visible_rows(1, idx)[None, ..., 1:]
    expect_ms = detection_probability(h_px, 0.8, det.min_height_px, det.full_height_px, vis)
    np.testing.assert_array_equal(ctx.success_probability(1, f, idx), expect_ms)


class _Building:
    def __init__(self, fp, height_m):
        self.footprint_m, self.z_min_m, self.z_max_m = np.asarray(fp, float), 0.0, float(height_m)


def test_planner_static_occlusion_culls_to_the_exact_answer_with_buildings():
    """The planner's horizon occlusion (ilie_welch.visibility.static_blocked, bounding-sphere culling)
    equals Occluders.segments_blocked on every sample point, with boxes and polygon buildings; a building
    between a camera and an ROI hides it from the planner's visibility."""
    from ptz_control.ilie_welch import visibility
    from ptz_core import surrogate

    occ = Occluders.from_boxes([([5.0, -6.0, 0.0], [7.0, -2.0, 4.0]),
                                _Building([[-4, 3], [4, 3], [4, 5], [-2, 5], [-2, 9], [-4, 9]], 8.0)])
    rng = np.random.default_rng(4)
    o = np.array([0.0, -20.0, 6.0])
    pos_t = np.column_stack([rng.uniform(-12, 12, (6 * 40, 2)), np.full(240, 0.9)]).reshape(6, 40, 3)
    pts = surrogate.sample_points_m(pos_t)  # (T, M, 2, 7, 3)
    got = visibility.static_blocked(o, occ, pos_t, pts)
    want = occ.segments_blocked(o, pts)
    assert np.array_equal(got, want) and 50 < want.sum() < want.size - 50
    cam = camera("c", 20.0, 0.0, 6.0, yaw_deg=180.0)
    rois = [roi("hidden", 0.0, 12.0), roi("open", 10.0, -10.0)]
    wall = np.array([10.0, 6.0]) + np.array([[-3, -2], [3, -2], [3, 2], [-3, 2]])
    ctx = PlanningContext([cam], rois, PlannerConfig(horizon_steps=2),
                          Occluders.from_boxes([_Building(wall, 30.0)]))
    vis = ctx.visibility_rows(0, [0, 1])  # (R, 2, T)
    assert np.all(vis[0] == 0.0) and np.all(vis[1] == 1.0)
