"""Tests of ptz_core.camera.PtzCamera: OpenCV agreement, Jacobian, conventions, broadcasting."""

import cv2
import numpy as np
import pytest

from ptz_core.camera import (
    PtzCamera,
    project_in_frustum_many,
    quaternion_xyzw,
    rot_z,
    rotation_from_quaternion,
    rotation_from_rpy,
)


def random_camera(rng: np.random.Generator, distortion: bool = True) -> PtzCamera:
    dist = (
        np.array(
            [
                rng.uniform(-0.3, 0.1),
                rng.uniform(-0.05, 0.05),
                rng.uniform(-0.002, 0.002),
                rng.uniform(-0.002, 0.002),
                rng.uniform(-0.01, 0.01),
            ]
        )
        if distortion
        else np.zeros(5)
    )
    return PtzCamera(
        camera_id="c",
        position_m=rng.uniform(-20, 20, 3),
        R_map_mount=rotation_from_rpy(*rng.uniform(-0.3, 0.3, 2), rng.uniform(-np.pi, np.pi)),
        width_px=int(rng.integers(320, 1920)),
        height_px=int(rng.integers(240, 1080)),
        max_hfov_deg=rng.uniform(40, 100),
        distortion=dist,
        principal_point_px=None if rng.random() < 0.5 else rng.uniform(200, 300, 2),
        pixel_aspect=1.0 if rng.random() < 0.5 else rng.uniform(0.95, 1.05),
    )


def points_in_view(cam: PtzCamera, pan: float, tilt: float, rng: np.random.Generator, n: int) -> np.ndarray:
    """Map points within a cone of ~25 deg about the optical axis, 2-60 m away."""
    R = cam.R_cam_map(pan, tilt)
    d = np.column_stack([rng.uniform(-0.45, 0.45, n), rng.uniform(-0.3, 0.3, n), np.ones(n)])
    p_cam = d * rng.uniform(2.0, 60.0, (n, 1))
    return p_cam @ R + cam.position_m  # optical -> map: R^T p, written as row vectors


def test_projection_matches_opencv_random_poses_and_distortion():
    rng = np.random.default_rng(1)
    worst = 0.0
    for trial in range(50):
        cam = random_camera(rng, distortion=trial % 5 != 0)
        pan, tilt = rng.uniform(-np.pi, np.pi), rng.uniform(-1.2, 0.4)
        zoom = rng.uniform(1.0, 15.0)
        pts = points_in_view(cam, pan, tilt, rng, 200)
        uv, depth = cam.project(pts, pan, tilt, zoom)
        rvec, tvec = cam.opencv_extrinsics(pan, tilt)
        uv_cv, _ = cv2.projectPoints(pts, rvec, tvec, cam.K(zoom), cam.distortion)
        worst = max(worst, float(np.max(np.abs(uv - uv_cv.reshape(-1, 2)))))
        assert np.all(depth > 0)
    assert worst < 1e-6, worst


def test_jacobian_matches_finite_differences_with_distortion():
    rng = np.random.default_rng(2)
    for _ in range(20):
        cam = random_camera(rng)
        pan, tilt, zoom = rng.uniform(-3, 3), rng.uniform(-1.0, 0.3), rng.uniform(1, 10)
        pts = points_in_view(cam, pan, tilt, rng, 30)
        J = cam.jacobian(pts, pan, tilt, zoom)
        assert J.shape == (30, 2, 3)
        h = 1e-6
        J_fd = np.empty_like(J)
        for k in range(3):
            dp = np.zeros(3)
            dp[k] = h
            up, _ = cam.project(pts + dp, pan, tilt, zoom)
            um, _ = cam.project(pts - dp, pan, tilt, zoom)
            J_fd[:, :, k] = (up - um) / (2 * h)
        np.testing.assert_allclose(J, J_fd, rtol=1e-5, atol=1e-4 * np.abs(J).max())


def test_conventions_pan_ccw_tilt_up_and_image_axes():
    cam = PtzCamera("c", position_m=[0, 0, 0], width_px=640, height_px=480)
    # pan = tilt = 0 looks along +x; a point ahead lands on the principal point
    uv, depth = cam.project([[10, 0, 0]], 0, 0, 1)
    np.testing.assert_allclose(uv[0], [320, 240], atol=1e-9)
    assert depth[0] == pytest.approx(10)
    # a point to the left (+y) appears on the left of the image (u < cx), a point above has v < cy
    uv, _ = cam.project([[10, 1, 0], [10, 0, 1]], 0, 0, 1)
    assert uv[0, 0] < 320 and uv[1, 1] < 240
    # pan +90 deg (CCW from above) looks along +y; tilt +30 deg looks up
    np.testing.assert_allclose(cam.optical_axis_map(np.pi / 2, 0), [0, 1, 0], atol=1e-12)
    ax = cam.optical_axis_map(0, np.radians(30))
    np.testing.assert_allclose(ax, [np.cos(np.radians(30)), 0, 0.5], atol=1e-12)


def test_mount_rotation_applies_before_pan_and_tilt():
    # mount yawed by +90 deg: pan 0 looks along map +y; pan +90 looks along map -x
    cam = PtzCamera("c", position_m=[1, 2, 3], R_map_mount=rotation_from_rpy(0, 0, np.pi / 2))
    np.testing.assert_allclose(cam.optical_axis_map(0, 0), [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(cam.optical_axis_map(np.pi / 2, 0), [-1, 0, 0], atol=1e-12)


def test_look_at_centres_the_point_for_any_mount():
    rng = np.random.default_rng(3)
    for _ in range(20):
        cam = random_camera(rng, distortion=False)
        target = cam.position_m + rng.uniform(-30, 30, 3)
        pan, tilt = cam.look_at(target)
        uv, depth = cam.project(target[None], pan, tilt, 3.0)
        np.testing.assert_allclose(uv[0], cam.principal_point_px, atol=1e-7)
        assert depth[0] > 0


def test_points_behind_never_project_and_are_not_in_frustum():
    cam = PtzCamera("c", position_m=[0, 0, 0], distortion=[-0.2, 0.05, 0, 0, 0])
    pts = np.array([[-10, 0, 0], [-10, 0.5, 0.2], [0, 0, 0], [10, 0, 0]])
    uv, depth = cam.project(pts, 0, 0, 1)
    assert np.all(np.isnan(uv[:3])) and np.all(np.isfinite(uv[3]))
    assert depth[0] < 0
    assert cam.in_frustum(pts, 0, 0, 1).tolist() == [False, False, False, True]
    assert np.all(np.isnan(cam.jacobian(pts, 0, 0, 1)[:3]))


def test_in_frustum_respects_fov_zoom_and_margin():
    cam = PtzCamera("c", position_m=[0, 0, 0], width_px=800, height_px=600, max_hfov_deg=90)
    # at zoom 1 hfov = 90 deg: a point 40 deg left is inside, 50 deg is outside
    a40, a50 = np.radians(40), np.radians(50)
    pts = np.array([[np.cos(a40), np.sin(a40), 0], [np.cos(a50), np.sin(a50), 0]]) * 10
    assert cam.in_frustum(pts, 0, 0, 1).tolist() == [True, False]
    # zoom 2: hfov = 45 deg, so 40 deg is outside
    assert cam.hfov_rad(2) == pytest.approx(np.radians(45))
    assert cam.in_frustum(pts, 0, 0, 2).tolist() == [False, False]
    # margin: a point 5 px from the left edge is out with a 10 px margin
    fx = cam.focal_px(1)
    x = (5 - 400) / fx
    p = np.array([[10, -10 * x, 0]])
    assert cam.in_frustum(p, 0, 0, 1)[0] and not cam.in_frustum(p, 0, 0, 1, margin_px=10)[0]


def test_distorted_far_off_axis_points_do_not_fold_into_image():
    cam = PtzCamera("c", position_m=[0, 0, 0], distortion=[-0.4, 0, 0, 0, 0], max_hfov_deg=60)
    # 80 deg off axis: far outside the image, but radial polynomial folds it back towards the centre
    a = np.radians(80)
    p = np.array([[np.cos(a), -np.sin(a), 0.0]]) * 5
    assert not cam.in_frustum(p, 0, 0, 1)[0]


def test_intrinsics_follow_zoom():
    cam = PtzCamera("c", position_m=[0, 0, 0], width_px=1000, height_px=500, max_hfov_deg=90)
    assert cam.focal_px(1) == pytest.approx(500)
    assert cam.focal_px(2) == pytest.approx(500 / np.tan(np.radians(22.5)))
    assert cam.vfov_rad(1) == pytest.approx(2 * np.arctan(0.5))
    K = cam.K([1, 2])
    assert K.shape == (2, 3, 3) and K[1, 0, 0] == pytest.approx(cam.focal_px(2))
    assert cam.zoom_for_hfov(np.radians(45)) == pytest.approx(2)
    assert cam.zoom_for_hfov(np.radians(1)) == pytest.approx(cam.zoom_limits[1])  # clipped
    assert cam.zoom_for_hfov(np.radians(1), clip=False) == pytest.approx(90)


def test_broadcasting_over_settings():
    rng = np.random.default_rng(4)
    cam = random_camera(rng)
    pan = rng.uniform(-1, 1, (4, 3))
    tilt = rng.uniform(-0.5, 0.2, (4, 1))
    zoom = 2.0
    pts = points_in_view(cam, 0.0, 0.0, rng, 7)
    uv, depth = cam.project(pts, pan, tilt, zoom)
    J = cam.jacobian(pts, pan, tilt, zoom)
    inside = cam.in_frustum(pts, pan, tilt, zoom)
    assert uv.shape == (4, 3, 7, 2) and depth.shape == (4, 3, 7) and J.shape == (4, 3, 7, 2, 3)
    assert inside.shape == (4, 3, 7) and cam.R_cam_map(pan, tilt).shape == (4, 3, 3, 3)
    i, j = 2, 1
    uv1, _ = cam.project(pts, pan[i, j], tilt[i, 0], zoom)
    np.testing.assert_allclose(uv[i, j], uv1, equal_nan=True)
    np.testing.assert_allclose(J[i, j], cam.jacobian(pts, pan[i, j], tilt[i, 0], zoom), equal_nan=True)


def test_transition_time_is_slowest_axis_and_clip():
    cam = PtzCamera(
        "c", position_m=[0, 0, 0], max_pan_speed_rad_s=1.0, max_tilt_speed_rad_s=0.5, zoom_speed_per_s=2.0
    )
    t = cam.transition_time_s([[0, 0, 1], [0, 0, 1]], [[0.5, 0.5, 1], [0.1, 0.1, 9]])
    np.testing.assert_allclose(t, [1.0, 4.0])
    p, tl, z = cam.clip_setting(10.0, -5.0, 0.5)
    assert p == pytest.approx(np.pi) and tl == pytest.approx(cam.tilt_limits_rad[0]) and z == 1.0
    assert not cam.within_limits(10.0, 0, 1) and cam.within_limits(0, 0, 1)


def test_invalid_construction_is_rejected_with_clear_message():
    with pytest.raises(ValueError, match="position_m"):
        PtzCamera("c", position_m=[0, 0])
    with pytest.raises(ValueError, match="rotation"):
        PtzCamera("c", position_m=[0, 0, 0], R_map_mount=np.ones((3, 3)))
    with pytest.raises(ValueError, match="zoom"):
        PtzCamera("c", position_m=[0, 0, 0], zoom_limits=[0.5, 2])
    with pytest.raises(ValueError, match="max_pan_speed"):
        PtzCamera("c", position_m=[0, 0, 0], max_pan_speed_rad_s=0)


def test_R_cam_map_equals_composition_of_mount_pan_tilt_and_optical_axes():
    from ptz_core.camera import R_HEAD_OPTICAL

    rng = np.random.default_rng(5)
    cam = random_camera(rng)
    pan, tilt = rng.uniform(-3, 3, 6), rng.uniform(-1.5, 1.5, 6)
    expected = np.swapaxes(cam.R_map_mount @ cam.R_mount_head(pan, tilt) @ R_HEAD_OPTICAL, -1, -2)
    np.testing.assert_allclose(cam.R_cam_map(pan, tilt), expected, atol=1e-12)


def test_many_cameras_at_once_equal_each_camera_alone_bit_for_bit():
    rng = np.random.default_rng(7)
    cams = [random_camera(rng, distortion=k % 2 == 0) for k in range(5)]
    settings = [(float(rng.uniform(-1, 1)), float(rng.uniform(-0.6, 0.2)), float(rng.uniform(1, 8)))
                for _ in cams]
    pts = np.concatenate([points_in_view(cams[0], *settings[0][:2], rng, 40),
                          rng.uniform(-60, 60, size=(40, 3))])  # some in view, some behind / outside
    u, v, Z, inside = project_in_frustum_many(cams, settings, pts)
    assert u.shape == v.shape == Z.shape == inside.shape == (5, 80)
    for k, (cam, (pan, tilt, zoom)) in enumerate(zip(cams, settings, strict=True)):
        uv1, z1, in1 = cam.project_in_frustum(pts, pan, tilt, zoom)
        assert np.array_equal(u[k], uv1[:, 0], equal_nan=True)
        assert np.array_equal(v[k], uv1[:, 1], equal_nan=True)
        assert np.array_equal(Z[k], z1) and np.array_equal(inside[k], in1)
    assert inside.any() and not inside.all()


def test_quaternion_xyzw_round_trips_rotations():
    from scipy.spatial.transform import Rotation

    mats = [*Rotation.random(200, random_state=4).as_matrix(), np.eye(3), np.diag([1.0, -1.0, -1.0]),
            np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])]
    for R in mats:
        q = np.array(quaternion_xyzw(R))
        assert abs(np.linalg.norm(q) - 1.0) < 1e-12 and q[3] >= 0.0
        assert np.allclose(Rotation.from_quat(q).as_matrix(), R, atol=1e-12)
        np.testing.assert_allclose(rotation_from_quaternion(q), R, rtol=0, atol=2e-15)
    x, y, z, w = quaternion_xyzw(rot_z(0.5))
    assert (x, y) == (0.0, 0.0) and z == pytest.approx(np.sin(0.25)) and w == pytest.approx(np.cos(0.25))
    with pytest.raises(ValueError):
        quaternion_xyzw(np.eye(4))
