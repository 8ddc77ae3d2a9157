"""The 2008 PSS metric (eigenstructure DARE, Fig. 1-3 behaviours on `hallway`)."""

from __future__ import annotations

import numpy as np
import pytest

from ptz_control.other_papers.pss import (
    PssConfig,
    PssMetric,
    dare_eigenstructure,
    dare_reference,
    person_points,
)
from ptz_core.camera import PtzCamera, rot_z
from ptz_core.motion import MotionModel
from ptz_core.scenario import load_scenario


def _random_system(rng: np.random.Generator):
    n = int(rng.integers(2, 8))
    m = int(rng.integers(1, 6))
    A = rng.normal(size=(n, n))
    A *= rng.uniform(0.3, 0.99) / np.max(np.abs(np.linalg.eigvals(A)))  # stable
    G = rng.normal(size=(n, n))
    Q = G @ G.T + 0.05 * np.eye(n)
    H = rng.normal(size=(m, n))
    L = rng.normal(size=(m, m))
    R = L @ L.T + 0.05 * np.eye(m)
    return A, Q, H, R


def test_eigenstructure_matches_solve_discrete_are_on_random_stable_systems():
    rng = np.random.default_rng(2008)
    for _ in range(100):
        A, Q, H, R = _random_system(rng)
        P = dare_eigenstructure(A, Q, H, R)
        P_ref = dare_reference(A, Q, H, R)
        assert np.linalg.norm(P - P_ref) / np.linalg.norm(P_ref) < 1e-8
        # and it is a fixed point of Eq. 4
        S = R + H @ P @ H.T
        rhs = A @ P @ A.T + Q - A @ P @ H.T @ np.linalg.solve(S, H @ P @ A.T)
        assert np.allclose(P, rhs, rtol=1e-8, atol=1e-10)


def test_eigenstructure_batched_and_information_form_agree():
    rng = np.random.default_rng(3)
    mm = MotionModel("PV", q=0.5)
    A, Q = mm.F(1 / 15), mm.Q(1 / 15)
    H = rng.normal(size=(5, 4, 6)) * 100.0
    R = np.broadcast_to(np.eye(4) * 2.0, (5, 4, 4))
    P = dare_eigenstructure(A, Q, H, R)
    M = np.swapaxes(H, -1, -2) @ np.linalg.solve(R, H)
    assert np.allclose(dare_eigenstructure(A, Q, M=M), P, rtol=1e-10, atol=1e-14)
    for k in range(5):
        P_ref = dare_reference(A, Q, H[k], R[k])
        assert np.linalg.norm(P[k] - P_ref) / np.linalg.norm(P_ref) < 1e-8


@pytest.fixture(scope="module")
def hallway():
    s = load_scenario("hallway")
    _, pos, _ = s.target_states(s.duration_s / 2)
    assert pos.shape[0] >= 1
    return s, [c.model for c in s.cameras], pos


def _aim(cams, point, zoom):
    return np.array([[*c.look_at(point), zoom] for c in cams])


def _rises_then_falls(y):
    y = np.asarray(y)
    k = int(np.argmax(y))
    return 0 < k < len(y) - 1 and y[0] < y[k] and y[-1] < y[k]


def test_hallway_pss_vs_zoom_rises_then_falls(hallway):
    s, cams, pos = hallway
    metric = PssMetric(cams, PssConfig(), s.static_occluders)
    zooms = [1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0]
    res = metric.evaluate(np.stack([_aim(cams, pos.mean(axis=0), z) for z in zooms]), pos)
    assert _rises_then_falls(res.score), res.score
    # the fall is the field of view clipping points (Fig. 1): fewer observable points at high zoom
    assert res.observable[-1].sum() < res.observable[0].sum()


def test_hallway_pss_vs_focus_rises_then_falls(hallway):
    s, cams, pos = hallway
    metric = PssMetric(cams, PssConfig(), s.static_occluders)
    focus = np.array([0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 12.0, 30.0])
    st = np.stack([_aim(cams, pos.mean(axis=0), 3.0)] * focus.size)
    score = metric(st, pos, focus_m=np.repeat(focus[:, None], len(cams), axis=1))
    assert _rises_then_falls(score), score
    # without the depth-of-field factor the score does not depend on the focus distance
    no_focus = metric(st[:1], pos)[0]
    assert score.max() <= no_focus + 1e-9


def test_second_camera_scores_higher_as_view_angle_grows(hallway):
    """Fig. 3: camera 1 fixed; the partner sits at the same range, rotated about the person by phi.

    One person (the other would occlude it at some angles, a separate effect the paper notes too)."""
    _s, cams, pos = hallway
    pos = pos[:1]
    c1 = cams[0]
    centre = pos.mean(axis=0)
    scores = []
    for phi_deg in (10, 20, 30, 45, 60, 75, 90):
        p2 = centre + rot_z(np.radians(phi_deg)) @ (c1.position_m - centre)
        c2 = PtzCamera("partner", p2)
        metric = PssMetric([c1, c2], PssConfig(points="centres"))
        scores.append(metric(_aim([c1, c2], centre, 1.0), pos)[0])
    assert np.all(np.diff(scores) > 0), scores


def test_observability_needs_two_cameras(hallway):
    _, cams, pos = hallway
    one = PssMetric(cams[:1], PssConfig(min_cameras=2))
    res = one.evaluate(_aim(cams[:1], pos.mean(axis=0), 1.0), pos)
    assert res.score[0] == 0.0 and not res.observable.any() and np.isinf(res.sigma_m).all()
    two = PssMetric(cams[:2], PssConfig())
    assert two(_aim(cams[:2], pos.mean(axis=0), 1.0), pos)[0] > 0.0


def test_self_occlusion_and_points():
    pts, nrm, owner = person_points(np.array([[0.0, 0.0, 0.9], [5.0, 0.0, 0.9]]))
    assert pts.shape == (24, 3) and nrm.shape == (24, 3) and list(np.bincount(owner)) == [12, 12]
    cams = [PtzCamera("a", np.array([-8.0, 0.0, 1.0])), PtzCamera("b", np.array([-8.0, 3.0, 1.0]))]
    m = PssMetric(cams, PssConfig())
    st = _aim(cams, np.array([0.0, 0.0, 0.9]), 1.0)
    res = m.evaluate(st, np.array([[0.0, 0.0, 0.9]]))
    faces_back = nrm[:12, 0] > 0.5  # faces pointing away from both cameras (+x)
    assert not res.observable[0, faces_back[:12]].any()
    assert res.observable[0, ~faces_back[:12]].any()


def test_pss_noise_is_the_shared_model_with_surface_normals():
    """PSS's R_k (Eq. 11-15) is the shared noise model without the detector factor, with PSS's constants,
    the incidence from the surface normals and the lens given by its pixel pitch."""
    import math

    from ptz_core.measurement import NoiseConstants, NoiseFactors, circle_of_confusion_px, noise_variance_px2

    cam = PtzCamera("c", position_m=[0.0, 0.0, 0.0])
    cfg = PssConfig()
    metric = PssMetric([cam], cfg)
    pts = np.array([[10.0, 0.0, 0.0], [10.0, 10.0, 0.0], [5.0, 0.0, 5.0]])
    nrm = np.array([[-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # head-on, 45 deg, a cube centre
    st = np.array([[0.0, 0.0, 1.0], [0.3, 0.1, 3.0]])
    focus = np.array([4.0, 20.0])
    r = metric.measurement_noise(cam, pts, nrm, st, focus)
    D = np.linalg.norm(pts, axis=-1)
    cos_a = np.array([1.0, math.sqrt(0.5), 1.0])
    cos_t = np.clip(cam.optical_axis_map(st[:, 0], st[:, 1]) @ (pts / D[:, None]).T, 0.0, 1.0)
    f_m = cam.focal_px(st[:, 2])[:, None] * cfg.pixel_size_m
    cc = circle_of_confusion_px(D[None], focus[:, None], f_m, cfg.f_number, 1.0001,
                                pixel_size_m=cfg.pixel_size_m)
    consts = NoiseConstants(distance_coef_px2_per_m2=cfg.distance_coef_px2_per_m2, ccd_noise=cfg.ccd_noise,
                            floor_px2=cfg.noise_floor_px2)
    expect = noise_variance_px2(D, cos_a, consts, NoiseFactors(detector=False), cos_theta=cos_t,
                                image_size_px=(cam.width_px, cam.height_px), blur_px=cc)
    np.testing.assert_allclose(r, expect, rtol=1e-12)
    # by hand, the head-on point on the optical axis at zoom 1: k_D D^2 + (n w|h)^2 + floor + cc^2
    f = float(f_m[0, 0])
    cc0 = (f / cfg.f_number / cfg.pixel_size_m) * (f / (4.0 - f)) * (10.0 - 4.0) / 10.0
    base = cfg.distance_coef_px2_per_m2 * 100.0 + cfg.noise_floor_px2 + cc0**2
    hand = [base + (cfg.ccd_noise * 1280) ** 2, base + (cfg.ccd_noise * 720) ** 2]
    np.testing.assert_allclose(r[0, 0], hand, rtol=1e-12)
