"""Core level: occlusion, detection probability, noise statistics."""

import itertools

import numpy as np
import pytest

from ptz_core.camera import PtzCamera
from ptz_core.measurement import (
    DetectionModel,
    focus_blur_px,
    noise_covariance_px2,
    predicted_pixel_std,
    simulate_frame,
    target_visibility,
)
from ptz_core.occlusion import StaticOccluders

NO_FP = {"false_positives_per_frame": 0.0}


def cam_at_origin(**kw):
    return PtzCamera("c", position_m=[0.0, 0.0, 3.0], width_px=1280, height_px=720, **kw)


def test_cameras_do_not_see_through_the_walls_of_a_polygon_building():
    """A U-shaped building 10-20 m in front of the camera, open toward it: the person behind it is hidden
    (visibility 0, never detected), the one in its courtyard is seen through the open side and the one
    beside the building is seen; the same with simulate_frames."""
    from ptz_core.measurement import simulate_frames
    from ptz_core.scenario import PolygonOccluder

    cam = cam_at_origin()
    u = np.array([[10, -8], [20, -8], [20, 8], [10, 8], [10, 4], [17, 4], [17, -4], [10, -4]], dtype=float)
    occ = StaticOccluders.from_boxes([PolygonOccluder("hall", u, 0.0, 9.0)])
    model = DetectionModel(p_detect_max=1.0, **NO_FP)
    pos = np.array([[25.0, 6.0, 0.9], [14.0, 0.0, 0.9], [25.0, -30.0, 0.9]])  # behind, courtyard, beside
    for zoom, aim in ((1.0, [20.0, -5.0, 0.9]), (2.0, [20.0, 2.0, 0.9])):
        pan, tilt = cam.look_at(aim)
        vis = target_visibility(cam, pan, tilt, zoom, pos, occ, dynamic=False)
        inside = cam.in_frustum(pos, pan, tilt, zoom)
        assert vis[0] == 0.0 and (not inside[1] or vis[1] == 1.0) and (not inside[2] or vis[2] == 1.0)
        assert inside[0] and (inside[1] or inside[2])
        hits = 0
        for k in range(20):
            fr = simulate_frame(cam, model, pan, tilt, zoom, ["arm", "court", "beside"], pos, np.full(3, 1.8),
                                occ, np.random.default_rng(k))
            assert "arm" not in fr.ground_truth_ids
            hits += len(fr)
            batch = simulate_frames([cam], [model], [(pan, tilt, zoom)], ["arm", "court", "beside"], pos,
                                    np.full(3, 1.8), occ, [np.random.default_rng(k)])[0]
            assert batch.ground_truth_ids == fr.ground_truth_ids
        assert hits > 0


def test_target_behind_box_not_detected_and_detected_again_when_out():
    """A person walks along y at x = 20 behind a 4 m wide, 3 m tall box at x = 10."""
    cam = cam_at_origin()
    model = DetectionModel(p_detect_max=1.0, **NO_FP)
    occ = StaticOccluders(np.array([[9.0, -2.0, 0.0]]), np.array([[11.0, 2.0, 3.5]]))
    rng = np.random.default_rng(0)
    detected = {}
    for y in np.arange(-8.0, 8.01, 0.5):
        pos = np.array([[20.0, y, 0.9]])
        pan, tilt = cam.look_at([20.0, 0.0, 0.9])
        fr = simulate_frame(cam, model, pan, tilt, 1.5, ["p"], pos, [1.8], occ, rng)
        detected[float(y)] = len(fr) == 1
        if abs(y) <= 2.0:  # fully hidden (box spans y +-2 at half the distance: shadow +-4 m)
            assert fr.visibility[0] == 0.0
    assert not any(detected[y] for y in detected if abs(y) <= 3.0)
    assert all(detected[y] for y in detected if abs(y) >= 6.0)
    ys = sorted(detected)
    # detected, then hidden, then detected again as it walks out
    flips = sum(detected[a] != detected[b] for a, b in itertools.pairwise(ys))
    assert flips == 2


def test_dynamic_occlusion_by_another_person():
    cam = cam_at_origin()
    near, far = np.array([8.0, 0.0, 0.9]), np.array([16.0, 0.0, 0.9])
    pan, tilt = cam.look_at(far)
    vis = target_visibility(cam, pan, tilt, 1.0, np.array([near, far]), dynamic=True)
    assert vis[0] == pytest.approx(1.0) and vis[1] < 0.5
    vis_static = target_visibility(cam, pan, tilt, 1.0, np.array([near, far]), dynamic=False)
    assert vis_static[1] == pytest.approx(1.0)


def test_frustum_clipping_reduces_visibility_and_centre_outside_is_not_detected():
    cam = cam_at_origin()
    p = np.array([[10.0, 0.0, 0.9]])
    pan, tilt = cam.look_at(p[0])
    assert target_visibility(cam, pan, tilt, 1.0, p)[0] == pytest.approx(1.0)
    # at high zoom the 2 m tall surrogate overflows the image: only part of it is visible
    assert 0.0 < target_visibility(cam, pan, tilt, 12.0, p)[0] < 1.0
    # looking away: not visible at all and never detected
    model = DetectionModel(p_detect_max=1.0, **NO_FP)
    fr = simulate_frame(
        cam, model, pan + np.pi, tilt, 1.0, ["p"], p, [1.8], None, np.random.default_rng(1)
    )
    assert len(fr) == 0 and fr.visibility[0] == 0


def test_detection_probability_falls_with_size_and_visibility():
    m = DetectionModel(p_detect_max=0.9, min_height_px=10, full_height_px=30, min_visibility=0.2)
    p = m.detection_probability(np.array([5.0, 10.0, 20.0, 30.0, 100.0]), np.ones(5))
    np.testing.assert_allclose(p, [0, 0, 0.45, 0.9, 0.9])
    p = m.detection_probability(np.full(4, 100.0), np.array([0.1, 0.2, 0.6, 1.0]))
    np.testing.assert_allclose(p, [0, 0, 0.45, 0.9])
    # a far (small) person is detected less often than a near one
    cam = cam_at_origin()
    rng = np.random.default_rng(2)
    counts = []
    for x in (15.0, 120.0):
        pos = np.array([[x, 0.0, 0.9]])
        pan, tilt = cam.look_at(pos[0])
        counts.append(
            sum(
                len(
                    simulate_frame(
                        cam, DetectionModel(**NO_FP), pan, tilt, 1.0, ["p"], pos, [1.8], None, rng
                    )
                )
                for _ in range(300)
            )
        )
    assert counts[0] > 250 and counts[1] < 150


def test_pixel_error_std_matches_model_prediction_over_10000_detections():
    """Over 10,000 detections the pixel error std is within 10% of the prediction."""
    cam = cam_at_origin()
    model = DetectionModel(p_detect_max=1.0, base_noise_px=0.5, dynamic_occlusion=False, **NO_FP)
    rng = np.random.default_rng(3)
    errors, stds = [], []
    # many people at 8-60 m, various off-axis angles, an out-of-focus lens (focus at 20 m)
    pos = np.column_stack([rng.uniform(8, 60, 50), rng.uniform(-3, 3, 50), np.full(50, 0.9)])
    pos[:, 1] *= pos[:, 0] / 10
    pan, tilt = cam.look_at([30.0, 0.0, 0.9])
    ids = [f"p{i}" for i in range(50)]
    while sum(len(e) for e in errors) < 10_000:
        fr = simulate_frame(
            cam, model, pan, tilt, 1.0, ids, pos, np.full(50, 1.8), None, rng, focus_distance_m=20.0
        )
        k = fr.target_index
        errors.append(fr.uv_px - fr.truth_uv_px[k])
        stds.append(predicted_pixel_std(cam, model, pan, tilt, 1.0, pos[k], focus_distance_m=20.0))
        np.testing.assert_allclose(fr.covariance_px2[:, 0, 0], stds[-1][:, 0] ** 2)
    e, s = np.concatenate(errors), np.concatenate(stds)
    assert len(e) >= 10_000
    assert s.min() < 0.6 * s.max()  # the prediction really varies across detections
    measured = e.std(axis=0)
    predicted = np.sqrt((s**2).mean(axis=0))
    assert np.all(np.abs(measured / predicted - 1) < 0.10), (measured, predicted)
    z = e / s  # normalised errors: unit std on each axis
    assert np.all(np.abs(z.std(axis=0) - 1) < 0.10)


def test_noise_factors_follow_the_2008_paper():
    cam = cam_at_origin()
    m = DetectionModel(base_noise_px=0.0, distance_noise_px2_per_m2=1e-2, ccd_noise=1e-3)
    pan, tilt = 0.0, 0.0
    pts = np.array([[10.0, 0.0, 3.0], [20.0, 0.0, 3.0]])
    R = noise_covariance_px2(cam, m, pan, tilt, 1.0, pts)
    # on the optical axis: R_uu = k D^2 cos(alpha) + (ccd w)^2 with alpha = 0 (horizontal ray)
    np.testing.assert_allclose(R[:, 0, 0], 1e-2 * np.array([100, 400]) + (1e-3 * 1280) ** 2)
    np.testing.assert_allclose(R[:, 1, 1], 1e-2 * np.array([100, 400]) + (1e-3 * 720) ** 2)
    # focus: no blur at the focus distance, more blur the further away from it, more at high zoom
    cc = focus_blur_px(cam, m, 1.0, np.array([10.0, 20.0, 40.0]), 20.0)
    assert cc[1] == 0 and cc[0] > 0 and cc[2] > 0
    assert focus_blur_px(cam, m, 10.0, np.array([10.0]), 20.0)[0] > 10 * cc[0]


def test_false_positives_have_no_ground_truth_and_rate_is_poisson():
    cam = cam_at_origin()
    m = DetectionModel(false_positives_per_frame=0.5)
    rng = np.random.default_rng(4)
    n = 0
    for _ in range(2000):
        fr = simulate_frame(cam, m, 0.0, 0.0, 1.0, [], np.zeros((0, 3)), np.zeros(0), None, rng)
        assert all(g == "" for g in fr.ground_truth_ids) and np.all(fr.target_index == -1)
        assert np.all((fr.uv_px >= 0) & (fr.uv_px <= [1280, 720]))
        n += len(fr)
    assert 900 < n < 1100


def test_culled_dynamic_occlusion_equals_the_shared_all_pairs_test():
    """The pair culling must not change the answer of ptz_core.occlusion.cube_visibility."""
    from ptz_core import occlusion, surrogate

    rng = np.random.default_rng(6)
    cam = PtzCamera("c", position_m=[0.0, 0.0, 4.0], max_hfov_deg=120)
    for _ in range(10):
        pos = np.column_stack([rng.uniform(3, 20, 25), rng.uniform(-6, 6, 25), np.full(25, 0.9)])
        bmin, bmax = np.array([[8.0, -1.0, 0.0]]), np.array([[9.0, 1.0, 2.0]])
        pan, tilt = cam.look_at([10.0, 0.0, 0.9])
        ours = target_visibility(cam, pan, tilt, 1.0, pos, StaticOccluders(bmin, bmax), dynamic=True)
        ref = occlusion.cube_visibility(cam.position_m[None], pos, StaticOccluders(bmin, bmax))[0].mean(-1)
        in_view = cam.in_frustum(surrogate.sample_points_m(pos).reshape(-1, 3), pan, tilt, 1.0)
        in_view = in_view.reshape(25, 14).all(-1)
        np.testing.assert_allclose(ours[in_view], ref[in_view])
        assert np.any(ref[in_view] < 1)  # some people really hide others


def _brute_force_visibility(cams, settings, pos, occ):
    """Every sample against every solid and every other person's cubes, no culling: (C, M)."""
    from ptz_core import occlusion, surrogate

    M = len(pos)
    pts = surrogate.sample_points_m(pos)  # (M, 2, 7, 3)
    dmin, dmax = surrogate.cube_boxes_m(pos)
    out = np.zeros((len(cams), M))
    for k, (cam, (pan, tilt, zoom)) in enumerate(zip(cams, settings, strict=True)):
        seen = cam.in_frustum(pts.reshape(-1, 3), pan, tilt, zoom).reshape(M, 2, 7)
        hidden = occ.segments_blocked(cam.position_m, pts)
        hits = occlusion.segment_box_hits(cam.position_m, pts, dmin.reshape(-1, 3), dmax.reshape(-1, 3))
        hits = hits.reshape(M, 2, 7, M, 2).any(axis=-1)  # (M, 2, 7, occluder)
        hits[np.arange(M), :, :, np.arange(M)] = False  # own cubes
        free = seen & ~hidden & ~hits.any(axis=-1)
        out[k] = surrogate.cube_visibility_from_samples(free).mean(axis=-1)
    return out


@pytest.mark.parametrize("seed", range(6))
def test_culled_visibility_equals_brute_force_on_random_crowds(seed):
    """The simulator's culled occlusion (azimuth-binned person pairs, bounding-box culled buildings;
    batched and per camera) equals the all-pairs test on random crowds of up to 200 people, dense
    clusters, people right under a ceiling camera, low near-horizontal views, boxes and buildings."""
    from ptz_core.measurement import centre_in_view_and_visibility_many
    from ptz_core.scenario import PolygonOccluder

    rng = np.random.default_rng(50 + seed)
    M = [12, 40, 200, 90, 150, 60][seed]
    pos = np.column_stack([rng.uniform(-30, 30, (M, 2)), np.full(M, 0.9)])
    pos[: M // 4, :2] = rng.normal(0, 2.0, (M // 4, 2))  # a dense crowd at the centre
    pos[M // 4 : M // 4 + 3, :2] = rng.normal([0.0, 0.0], 0.5, (3, 2))  # right under the ceiling camera
    ring = zip(rng.uniform(0, 2 * np.pi, 5), [2.2, 3.0, 6.0, 8.0, 12.0], strict=True)
    cams = [PtzCamera(f"r{i}", position_m=[32 * np.cos(a), 32 * np.sin(a), z], max_hfov_deg=100)
            for i, (a, z) in enumerate(ring)]
    cams.append(PtzCamera("ceiling", position_m=[0.0, 0.0, 6.0], tilt_limits_rad=(-np.pi / 2, 0.0)))
    settings = []
    for c in cams:
        pan, tilt = c.look_at(pos[rng.integers(M)])
        settings.append((float(pan), float(tilt), float(rng.uniform(1.0, 2.5))))
    settings[-1] = (0.0, -np.pi / 2 + 0.01, 1.0)  # the ceiling camera looks straight down
    occ = StaticOccluders.from_boxes([
        (np.array([8.0, -1.0, 0.0]), np.array([9.0, 3.0, 2.0])),
        PolygonOccluder("u", np.array([[-20, 10], [-8, 10], [-8, 20], [-11, 20], [-11, 13], [-17, 13],
                                       [-17, 20], [-20, 20]], dtype=float), 0.0, 7.0),
    ])
    ref = _brute_force_visibility(cams, settings, pos, occ)
    _, got = centre_in_view_and_visibility_many(cams, settings, pos, occ)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
    for k, cam in enumerate(cams[::2]):
        np.testing.assert_allclose(target_visibility(cam, *settings[2 * k], pos, occ), ref[2 * k], atol=1e-12)
    partly = (ref > 0) & (ref < 1)
    assert partly.sum() >= 3  # some people really hide others or stand behind walls


def test_one_pass_visibility_equals_separate_calls():
    from ptz_core.measurement import centre_in_view_and_visibility

    rng = np.random.default_rng(7)
    cam = cam_at_origin(distortion=[-0.1, 0.01, 0, 0, 0])
    pos = np.column_stack([rng.uniform(3, 30, 20), rng.uniform(-15, 15, 20), np.full(20, 0.9)])
    bmin, bmax = np.array([[8.0, -1.0, 0.0]]), np.array([[9.0, 1.0, 2.0]])
    pan, tilt = cam.look_at([15.0, 0.0, 0.9])
    c_in, vis = centre_in_view_and_visibility(cam, pan, tilt, 1.2, pos, StaticOccluders(bmin, bmax))
    np.testing.assert_array_equal(c_in, cam.in_frustum(pos, pan, tilt, 1.2))
    np.testing.assert_allclose(vis, target_visibility(cam, pan, tilt, 1.2, pos, StaticOccluders(bmin, bmax)))
    assert c_in.any() and not c_in.all()


def _random_network(rng):
    """Cameras around a 40 m square (one with distortion, one off-centre principal point), their
    detection models (dynamic occlusion on and off, many false positives) and random settings."""
    cams, models, settings = [], [], []
    for k in range(6):
        a = 2 * np.pi * k / 6 + rng.uniform(-0.3, 0.3)
        kw = {}
        if k == 1:
            kw["distortion"] = [-0.2, 0.05, 0.001, -0.001, 0.0]
        if k == 2:
            kw["principal_point_px"] = [600.0, 380.0]
            kw["pixel_aspect"] = 1.02
        cam = PtzCamera(f"c{k}", position_m=[25 * np.cos(a), 25 * np.sin(a), rng.uniform(2.0, 8.0)], **kw)
        cams.append(cam)
        models.append(DetectionModel(false_positives_per_frame=[0.02, 1.5][k % 2],
                                     dynamic_occlusion=k != 3, p_detect_max=rng.uniform(0.6, 1.0)))
        aim = rng.uniform(-10, 10, 3) * [1, 1, 0] + [0, 0, 0.9]
        pan, tilt = cam.look_at(aim)
        if k == 4:
            pan += np.pi  # looking away: nothing in the frustum
        settings.append((float(pan + rng.normal(0, 0.2)), float(tilt), float(rng.uniform(1.0, 6.0))))
    return cams, models, settings


@pytest.mark.parametrize("seed", range(40))
def test_simulate_frames_equals_simulate_frame_per_camera(seed):
    """The batched frames (the in-process runner's path) are exactly the driver's per-camera frames:
    same values and the same draws from each camera's generator, over crowds with static and dynamic
    occlusion, false positives, people out of the frustum and undetected ones."""
    from ptz_core.measurement import frame_rng, simulate_frames

    rng = np.random.default_rng(seed)
    cams, models, settings = _random_network(rng)
    M = [0, 1, 2, 6, 15][seed % 5]
    pos = np.column_stack([rng.uniform(-15, 15, (M, 2)), np.full(M, 0.9)])
    pos[: M // 3, :2] *= 0.2  # a dense group: people hide each other
    heights = rng.uniform(1.5, 1.95, M)
    ids = [f"t{i}" for i in range(M)]
    occ: StaticOccluders | None = StaticOccluders(np.array([[-3.0, -3.0, 0.0], [6.0, -12.0, 0.0]]),
                                                  np.array([[1.0, 2.0, 3.0], [8.0, -4.0, 6.0]]))
    if seed % 7 == 6:
        occ = None
    batch = simulate_frames(cams, models, settings, ids, pos, heights, occ,
                            [frame_rng(seed, c.camera_id, 7) for c in cams])
    n_det = 0
    for k, cam in enumerate(cams):
        one = simulate_frame(cam, models[k], *settings[k], ids, pos, heights, occ,
                             frame_rng(seed, cam.camera_id, 7))
        got = batch[k]
        assert got.ground_truth_ids == one.ground_truth_ids
        for name in ("uv_px", "covariance_px2", "height_px", "width_px", "confidence", "target_index",
                     "truth_uv_px", "visibility", "p_detect"):
            assert np.array_equal(getattr(got, name), getattr(one, name), equal_nan=True), (k, name)
        n_det += len(one)
    if M >= 6:
        assert n_det > 0


@pytest.mark.parametrize("seed", range(10))
def test_centre_in_view_and_visibility_many_equals_per_camera(seed):
    from ptz_core.measurement import centre_in_view_and_visibility, centre_in_view_and_visibility_many

    rng = np.random.default_rng(100 + seed)
    cams, _, settings = _random_network(rng)
    pos = np.column_stack([rng.uniform(-6, 6, (12, 2)), np.full(12, 0.9)])
    occ = StaticOccluders(np.array([[-3.0, -3.0, 0.0]]), np.array([[1.0, 2.0, 3.0]]))
    inside, vis = centre_in_view_and_visibility_many(cams, settings, pos, occ)
    for k, cam in enumerate(cams):
        i1, v1 = centre_in_view_and_visibility(cam, *settings[k], pos, occ)
        assert np.array_equal(inside[k], i1) and np.array_equal(vis[k], v1)
    assert 0 < np.count_nonzero(vis) < vis.size


def test_world_visible_from_equals_the_per_camera_test():
    """World.visible_from (all cameras in one pass) lists, per target and in camera order, the cameras
    whose per-camera centre_in_view_and_visibility says centre in view and visibility >= threshold."""
    from ptz_core.measurement import centre_in_view_and_visibility
    from ptz_core.scenario import load_scenario
    from ptz_core.world import World

    sc = load_scenario("exercise")
    world = World(sc, 0)
    rng = np.random.default_rng(3)
    n_seen = 0
    for t in np.linspace(5.0, 60.0, 12):
        truth = world.ground_truth(float(t))
        assert world.ground_truth(float(t)) is truth  # the last sample is kept
        settings = {}
        for spec in sc.cameras:
            aim = truth.positions_m[rng.integers(len(truth.ids))]
            pan, tilt = spec.model.look_at(aim)
            settings[spec.id] = (float(pan), float(tilt), float(rng.uniform(1.0, 4.0)))
        got = world.visible_from(truth, {**settings, "no_such_camera": (0.0, 0.0, 1.0)}, 0.75)
        want: list[list[str]] = [[] for _ in truth.ids]
        for cid, (pan, tilt, zoom) in settings.items():
            cam = sc.camera(cid).model
            inside, vis = centre_in_view_and_visibility(cam, pan, tilt, zoom, truth.positions_m,
                                                        sc.static_occluders)
            for i in np.flatnonzero(inside & (vis >= 0.75)):
                want[i].append(cid)
        assert got == want
        n_seen += sum(map(len, got))
    assert n_seen > 0


def test_simulator_noise_and_detection_come_from_the_shared_model():
    """The simulated detector's R and p are the shared model's (ptz_core.measurement.noise / detection)
    with its own constants, every factor, and a person as a vertical surface facing the camera."""
    from ptz_core.measurement import (
        camera_distance_m,
        detection_probability,
        noise_variance_px2,
        person_incidence_cos,
        visibility_ramp,
    )

    cam = cam_at_origin()
    m = DetectionModel(base_noise_px=0.7, distance_noise_px2_per_m2=4e-3, ccd_noise=5e-4, f_number=2.8)
    pan, tilt, zoom = 0.3, -0.1, 2.0
    pts = np.array([[10.0, 3.0, 0.9], [25.0, -4.0, 1.7], [40.0, 12.0, 0.2]])
    ray = pts - cam.position_m
    D = camera_distance_m(ray, 1e-9)
    cos_theta = np.minimum(np.maximum(ray @ cam.optical_axis_map(pan, tilt) / D, 0.0), 1.0)
    for focus in (None, 18.0):
        R = noise_covariance_px2(cam, m, pan, tilt, zoom, pts, focus)
        blur = None if focus is None else focus_blur_px(cam, m, zoom, D, focus)
        expect = noise_variance_px2(D, person_incidence_cos(ray, D), m.noise_constants(), cos_theta=cos_theta,
                                    image_size_px=(cam.width_px, cam.height_px), blur_px=blur)
        np.testing.assert_array_equal(R[:, [0, 1], [0, 1]], expect)
        assert np.all(R[:, 0, 1] == 0) and np.all(R[:, 1, 0] == 0)
    # a frame's detection probabilities are the shared ramp of the detected people's apparent heights
    pos = np.array([[12.0, 1.0, 0.9], [30.0, -2.0, 0.9], [60.0, 0.0, 0.9]])
    fr = simulate_frame(cam, DetectionModel(p_detect_max=1.0, **NO_FP), 0.0, -0.05, 1.0, ["a", "b", "c"], pos,
                        np.full(3, 1.8), None, np.random.default_rng(1))
    k = fr.target_index
    assert len(k) > 0
    expect_p = detection_probability(fr.height_px, 1.0, 12.0, 40.0, visibility_ramp(fr.visibility[k], 0.25))
    np.testing.assert_array_equal(fr.p_detect[k], expect_p)
