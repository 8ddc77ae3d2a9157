"""Algorithm 8 ComputeSettings: the predicted points end up inside the frustum."""

import numpy as np
from cases import camera

from ptz_control.ilie_welch.settings import compute_settings, compute_settings_table


def test_encloses_all_points_in_frustum():
    rng = np.random.default_rng(5)
    cam = camera("c", 0, 0, 6.0, yaw_deg=30)
    for _ in range(40):
        center = np.array([rng.uniform(10, 40), 0, 0.9])
        ang = np.radians(30) + rng.uniform(-0.8, 0.8)
        center[:2] = np.linalg.norm(center[:2]) * np.array([np.cos(ang), np.sin(ang)])
        pts = center + rng.normal(0, rng.uniform(0.5, 4.0), size=(12, 3)) * [1, 1, 0.3]
        pan, tilt, zoom, fits = compute_settings(cam, pts, margin=0.05)
        if fits:
            assert cam.in_frustum(pts, pan, tilt, zoom).all()
            # tight: without the margin the enclosing FoV would be narrower, still enclosing
            p2, t2, z2, _ = compute_settings(cam, pts, margin=1e-6)
            assert z2 >= zoom and cam.in_frustum(pts, p2, t2, z2).all()


def test_respects_aspect_ratio_and_limits():
    cam = camera("c", 0, 0, 6.0)
    # a tall, narrow set: the vertical extent decides the zoom
    pts = np.array([[20.0, 0.0, 0.0], [20.0, 0.0, 2.0]])
    pan, tilt, zoom, fits = compute_settings(cam, pts, margin=0.0)
    assert fits and abs(pan) < 1e-9
    uv, _ = cam.project(pts, pan, tilt, zoom)
    assert np.isclose(np.ptp(uv[:, 1]), cam.height_px, rtol=0.02)  # fills the image height
    # too wide for the widest FoV: not enclosed, zoom clipped to the minimum
    wide = np.array([[5.0, -20.0, 1.0], [5.0, 20.0, 1.0]])
    *_, z, ok = compute_settings(cam, wide)
    assert not ok and z == cam.zoom_limits[0]


def test_table_matches_single_windows_and_widest_fov():
    rng = np.random.default_rng(2)
    cam = camera("c", 0, 0, 6.0)
    pts = np.array([20.0, 0.0, 0.9]) + np.cumsum(rng.normal(0, 1.0, size=(15, 4, 3)), axis=0) * [1, 1, 0.1]
    S, fits = compute_settings_table(cam, pts, 6)
    for d in range(15):
        for length in range(6):
            if d + length < 15:
                ref = compute_settings(cam, pts[d : d + length + 1].reshape(-1, 3))
                assert np.allclose(S[d, length], ref[:3], atol=1e-9) and fits[d, length] == ref[3]
            else:
                assert not fits[d, length]
