"""The shared measurement model: each noise factor of Ilie, Welch & Macenko 2008 (section 4, Eq. 11-15) on
its own against a hand computation, the factor options, and the detection-probability ramp."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptz_core.measurement import (
    ALL_FACTORS,
    DETECTOR_AND_DISTANCE,
    NoiseConstants,
    NoiseFactors,
    camera_distance_m,
    circle_of_confusion_px,
    detection_probability,
    height_ramp,
    noise_variance_px2,
    person_incidence_cos,
    visibility_ramp,
)

ONLY = {
    "detector": NoiseFactors(detector=True, distance=False, sensor=False, focus=False),
    "distance": NoiseFactors(detector=False, distance=True, sensor=False, focus=False),
    "sensor": NoiseFactors(detector=False, distance=False, sensor=True, focus=False),
    "focus": NoiseFactors(detector=False, distance=False, sensor=False, focus=True),
}
CONSTANTS = NoiseConstants(base_noise_px=1.5, distance_coef_px2_per_m2=0.01, ccd_noise=1e-3, floor_px2=0.0)
SENSOR = {"cos_theta": np.array([0.9]), "image_size_px": (1280, 720)}


def test_detector_factor_r0_is_the_base_std_squared():
    r = noise_variance_px2(np.array([20.0]), np.array([0.8]), CONSTANTS, ONLY["detector"])
    np.testing.assert_allclose(r, [[1.5**2, 1.5**2]])


def test_distance_factor_r1_is_eq_11():
    # R1 = k_D D^2 cos(alpha): 0.01 px^2/m^2 * (20 m)^2 * 0.8 = 3.2 px^2 on both axes
    r = noise_variance_px2(np.array([20.0]), np.array([0.8]), CONSTANTS, ONLY["distance"])
    np.testing.assert_allclose(r, [[3.2, 3.2]])


def test_sensor_factor_r2_is_eq_12_13():
    # R2 = diag((n w cos th)^2, (n h cos th)^2) with n = 1e-3, 1280 x 720 px, cos th = 0.9
    r = noise_variance_px2(np.array([20.0]), np.array([0.8]), CONSTANTS, ONLY["sensor"], **SENSOR)
    np.testing.assert_allclose(r, [[(1e-3 * 1280 * 0.9) ** 2, (1e-3 * 720 * 0.9) ** 2]])


def test_focus_factor_r3_is_the_circle_of_confusion_of_eq_14_squared():
    # f = 10 mm, N = 2: a = 5 mm; ps = 5 um: a / ps = 1000; focused at d = 5 m, point at D = 10 m:
    # cc = 1000 * (0.01 / (5 - 0.01)) * |10 - 5| / 10
    cc_hand = 1000.0 * (0.01 / 4.99) * 0.5
    by_pitch = circle_of_confusion_px(10.0, 5.0, 0.01, 2.0, 1.0001, pixel_size_m=5e-6)
    by_focal_px = circle_of_confusion_px(10.0, 5.0, 0.01, 2.0, 2.0, focal_px=0.01 / 5e-6)
    assert by_pitch == pytest.approx(cc_hand, rel=1e-12)
    assert by_focal_px == pytest.approx(cc_hand, rel=1e-12)
    assert circle_of_confusion_px(5.0, 5.0, 0.01, 2.0, 2.0, focal_px=2000.0) == 0.0  # in focus
    r = noise_variance_px2(np.array([10.0]), np.array([0.8]), CONSTANTS, ONLY["focus"],
                           blur_px=np.array([cc_hand]))
    np.testing.assert_allclose(r, [[cc_hand**2, cc_hand**2]])


def test_focus_distance_is_held_beyond_min_focus_ratio_focal_lengths():
    f = 0.01
    near = circle_of_confusion_px(3.0, 0.001, f, 2.0, 2.0, focal_px=2000.0)  # focus closer than 2 f
    at_limit = circle_of_confusion_px(3.0, 2.0 * f, f, 2.0, 2.0, focal_px=2000.0)
    assert near == at_limit == pytest.approx(1000.0 * (f / f) * abs(3.0 - 2 * f) / 3.0)
    with pytest.raises(ValueError):
        circle_of_confusion_px(3.0, 1.0, f, 2.0, 2.0)  # neither focal_px nor pixel_size_m


def test_floor_is_added_to_every_element_and_factors_sum():
    c = NoiseConstants(base_noise_px=1.5, distance_coef_px2_per_m2=0.01, ccd_noise=1e-3, floor_px2=1e-4)
    D, ca, cc = np.array([20.0]), np.array([0.8]), np.array([0.7])
    total = noise_variance_px2(D, ca, c, ALL_FACTORS, **SENSOR, blur_px=cc)
    parts = sum(noise_variance_px2(D, ca, c, f, **SENSOR, blur_px=cc) - c.floor_px2 for f in ONLY.values())
    np.testing.assert_allclose(total, parts + c.floor_px2, rtol=1e-14)
    none = NoiseFactors(detector=False, distance=False, sensor=False, focus=False)
    np.testing.assert_array_equal(noise_variance_px2(D, ca, c, none), [[1e-4, 1e-4]])


def test_factor_options_leave_out_exactly_their_factor():
    D, ca, cc = np.array([20.0, 35.0]), np.array([0.8, 0.3]), np.array([0.7, 2.0])
    full = noise_variance_px2(D, ca, CONSTANTS, ALL_FACTORS, cos_theta=np.array([0.9, 0.5]),
                              image_size_px=(1280, 720), blur_px=cc)
    no_focus = noise_variance_px2(D, ca, CONSTANTS, NoiseFactors(focus=False), cos_theta=np.array([0.9, 0.5]),
                                  image_size_px=(1280, 720), blur_px=cc)
    np.testing.assert_allclose(full - no_focus, np.stack([cc**2, cc**2], -1), rtol=1e-12)
    # a missing blur means in focus: the same as leaving the factor out
    np.testing.assert_array_equal(
        noise_variance_px2(D, ca, CONSTANTS, ALL_FACTORS, cos_theta=np.array([0.9, 0.5]),
                           image_size_px=(1280, 720)),
        no_focus,
    )
    # the planner's factors: R0 + R1, isotropic, no sensor inputs needed and a blur ignored
    planner = noise_variance_px2(D, ca, CONSTANTS, DETECTOR_AND_DISTANCE, blur_px=cc)
    np.testing.assert_allclose(planner[:, 0], 1.5**2 + 0.01 * D**2 * ca, rtol=1e-14)
    np.testing.assert_array_equal(planner[:, 0], planner[:, 1])
    with pytest.raises(ValueError, match="sensor"):
        noise_variance_px2(D, ca, CONSTANTS, ALL_FACTORS)


def test_broadcasting_over_settings_and_points():
    """PSS's shapes: distance (N,), off-axis angle and blur (S, N) -> (S, N, 2)."""
    D, ca = np.array([10.0, 20.0, 30.0]), np.array([1.0, 0.5, 0.0])
    cos_t = np.array([[1.0, 0.5, 0.0], [0.2, 0.2, 0.2]])
    r = noise_variance_px2(D, ca, CONSTANTS, NoiseFactors(detector=False), cos_theta=cos_t,
                           image_size_px=(100, 50), blur_px=np.ones((2, 3)))
    assert r.shape == (2, 3, 2)
    assert r[1, 2, 1] == pytest.approx(0.0 + (1e-3 * 50 * 0.2) ** 2 + 1.0)
    assert r[0, 0, 0] == pytest.approx(0.01 * 100 * 1.0 + (1e-3 * 100) ** 2 + 1.0)


def test_distance_and_person_incidence():
    ray = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, -2.0], [1.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
    D = camera_distance_m(ray, 1e-6)
    np.testing.assert_allclose(D, [5.0, 2.0, math.sqrt(2.0), 1e-6])
    # a person is a vertical surface facing the camera: head-on for a level ray, grazing from above
    np.testing.assert_allclose(person_incidence_cos(ray, D)[:3], [1.0, 0.0, math.sqrt(0.5)])


def test_detection_probability_ramp():
    h = np.array([5.0, 10.0, 20.0, 30.0, 100.0])
    np.testing.assert_allclose(height_ramp(h, 10.0, 30.0), [0.0, 0.0, 0.5, 1.0, 1.0])
    np.testing.assert_allclose(detection_probability(h, 0.9, 10.0, 30.0), [0.0, 0.0, 0.45, 0.9, 0.9])
    vis = np.array([1.0, 1.0, 0.5, 0.0, 0.25])
    np.testing.assert_allclose(detection_probability(h, 0.9, 10.0, 30.0, vis), [0.0, 0.0, 0.225, 0.0, 0.225])
    # a boolean occlusion test as the factor (the planner's)
    visible = np.array([True, True, True, False, True])
    np.testing.assert_allclose(detection_probability(h, 0.9, 10.0, 30.0, visible), [0.0, 0.0, 0.45, 0.0, 0.9])
    np.testing.assert_allclose(visibility_ramp(np.array([0.1, 0.2, 0.6, 1.0]), 0.2), [0.0, 0.0, 0.5, 1.0])
