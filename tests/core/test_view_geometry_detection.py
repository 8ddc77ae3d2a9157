"""The detection model's view geometry: apparent size for steep views (top_width_m) and people as
narrower occluders (occluder_width_m), in the simulator's frames."""

from __future__ import annotations

import numpy as np
import pytest

from ptz_core import surrogate
from ptz_core.camera import PtzCamera
from ptz_core.measurement import DetectionModel, frame_rng, simulate_frame
from ptz_core.measurement.batch import frame_geometry, simulate_frames
from ptz_core.measurement.detection import apparent_size_px


def _overhead_camera() -> PtzCamera:
    return _camera("top", [0.0, 0.0, 7.0])


def _camera(cid: str, pos: list[float]) -> PtzCamera:
    return PtzCamera(camera_id=cid, position_m=np.array(pos), width_px=704, height_px=480, max_hfov_deg=55.8)


def test_apparent_size_adds_the_top_view_for_steep_views():
    # straight down: the projected height is ~0, the top-down extent f W / D remains
    s = apparent_size_px(0.0, 600.0, 6.0, 6.0, 0.5)
    assert s == pytest.approx(600.0 * 0.5 / 6.0)
    # horizontal view: height only
    assert apparent_size_px(80.0, 600.0, 10.0, 0.0, 0.5) == pytest.approx(80.0)
    assert apparent_size_px(80.0, 600.0, 10.0, 5.0, 0.0) == pytest.approx(80.0)


def test_a_person_straight_below_is_detectable_with_a_top_view():
    cam = _overhead_camera()
    pos = np.array([[0.3, 0.2, 0.9]])
    pan, tilt = cam.look_at(pos[0])
    height_only = DetectionModel(min_height_px=10.0, full_height_px=30.0)
    top = DetectionModel(min_height_px=10.0, full_height_px=30.0, top_width_m=0.5)
    _, _, p0 = frame_geometry(cam, height_only, pan, tilt, 1.0, pos, np.array([1.8]), None)
    _, _, p1 = frame_geometry(cam, top, pan, tilt, 1.0, pos, np.array([1.8]), None)
    assert p0[0] < 0.2  # the head-feet segment almost a point
    assert p1[0] == pytest.approx(top.p_detect_max)


def test_body_boxes_default_to_the_cubes_and_narrow():
    pos = np.array([[1.0, 2.0, 0.9], [3.0, 1.0, 0.85]])
    a, b = surrogate.cube_boxes_m(pos), surrogate.body_boxes_m(pos)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    lo, hi = surrogate.body_boxes_m(pos, 0.5)
    np.testing.assert_allclose((hi - lo)[..., :2], 0.5)
    np.testing.assert_allclose((hi - lo)[..., 2], 1.0)


def test_a_neighbour_a_metre_off_the_line_of_sight_hides_less_as_a_body():
    # oblique ceiling view: the neighbour stands 0.8 m in front, 0.45 m to the side of the line of sight
    cam = _camera("c", [0.0, 0.0, 7.0])
    target = np.array([6.0, 0.0, 0.9])
    pos = np.array([target, [5.2, 0.45, 0.9]])
    pan, tilt = cam.look_at(target)
    cubes = DetectionModel()
    body = DetectionModel(occluder_width_m=0.5)
    _, v_cube, _ = frame_geometry(cam, cubes, pan, tilt, 1.0, pos, np.array([1.8, 1.8]), None)
    _, v_body, _ = frame_geometry(cam, body, pan, tilt, 1.0, pos, np.array([1.8, 1.8]), None)
    assert v_body[0] > v_cube[0]


def test_batched_frames_equal_single_frames_with_view_geometry():
    cams = [_overhead_camera(), _camera("b", [5.0, 0.0, 2.5])]
    models = [DetectionModel(top_width_m=0.5, occluder_width_m=0.5),
              DetectionModel(top_width_m=0.3, occluder_width_m=0.6)]
    rng = np.random.default_rng(3)
    pos = np.column_stack([rng.uniform(-3, 3, 12), rng.uniform(-3, 3, 12), np.full(12, 0.9)])
    ids = [f"t{i}" for i in range(12)]
    heights = np.full(12, 1.8)
    setts = [(*c.look_at(np.array([0.0, 0.0, 0.9])), 1.0) for c in cams]
    batch = simulate_frames(cams, models, setts, ids, pos, heights, None,
                            [frame_rng(0, c.camera_id, 5) for c in cams])
    for c, m, s, fb in zip(cams, models, setts, batch, strict=True):
        fs = simulate_frame(c, m, *s, ids, pos, heights, None, frame_rng(0, c.camera_id, 5))
        np.testing.assert_array_equal(fs.p_detect, fb.p_detect)
        np.testing.assert_array_equal(fs.uv_px, fb.uv_px)
        np.testing.assert_array_equal(fs.height_px, fb.height_px)
