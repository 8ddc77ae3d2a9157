"""ptz_tf.network (camera_tf_node's ROS-free core): which reported states become transforms."""

from __future__ import annotations

import numpy as np
import pytest

from ptz_core import frames
from ptz_core.scenario import load_scenario
from ptz_tf.network import CameraState, NetworkTf, StateRefusedError, select_cameras

CAMERAS = [c.model for c in load_scenario("exercise").cameras]


def test_static_transforms_are_every_cameras_mount():
    net = NetworkTf(CAMERAS)
    static = net.static_transforms()
    assert [(t.parent, t.child) for t in static] == [("map", f"{c.camera_id}_mount") for c in CAMERAS]
    for t, cam in zip(static, CAMERAS, strict=True):
        R, p = t.matrix()
        np.testing.assert_allclose(R, cam.R_map_mount, atol=1e-14)
        np.testing.assert_allclose(p, cam.position_m, atol=0)


def test_a_state_gives_the_head_and_optical_transforms_of_its_setting():
    net = NetworkTf(CAMERAS)
    cam = CAMERAS[1]
    out = net.on_state(cam.camera_id, CameraState(cam.camera_id, 5_000, 0.4, -0.3))
    assert out == frames.moving_transforms(cam, 0.4, -0.3)
    R, _ = frames.compose([frames.static_transform(cam), *out])
    np.testing.assert_allclose(R.T, cam.R_cam_map(0.4, -0.3), atol=1e-12)
    # an empty camera_id in the message is the topic's camera
    assert len(net.on_state(cam.camera_id, CameraState("", 6_000, 0.0, 0.0))) == 2


@pytest.mark.parametrize(("topic", "state", "kind"), [
    ("nope", CameraState("nope", 1, 0.0, 0.0), "unknown_camera"),
    ("cam1", CameraState("cam2", 1, 0.0, 0.0), "camera_id_mismatch"),
    ("cam1", CameraState("cam1", 1, 0.0, 0.0, fault=True), "fault_state"),
    ("cam1", CameraState("cam1", 0, 0.0, 0.0), "bad_stamp"),
    ("cam1", CameraState("cam1", 1, float("nan"), 0.0), "bad_ptz"),
    ("cam1", CameraState("cam1", 1, 0.0, float("-inf")), "bad_ptz"),
])
def test_bad_states_are_refused_by_kind(topic, state, kind):
    with pytest.raises(StateRefusedError) as refused:
        NetworkTf(CAMERAS).on_state(topic, state)
    assert refused.value.kind == kind, refused.value


def test_a_state_not_newer_than_the_last_published_is_refused_per_camera():
    net = NetworkTf(CAMERAS)
    net.on_state("cam1", CameraState("cam1", 100, 0.0, 0.0))
    for ns in (100, 99):
        with pytest.raises(StateRefusedError, match="not after the last published 100 ns") as refused:
            net.on_state("cam1", CameraState("cam1", ns, 0.1, 0.0))
        assert refused.value.kind == "stale_stamp"
    net.on_state("cam2", CameraState("cam2", 50, 0.0, 0.0))  # each camera on its own
    net.on_state("cam1", CameraState("cam1", 101, 0.0, 0.0))  # a refused state left the last stamp at 100


def test_select_cameras():
    ids = [c.camera_id for c in CAMERAS]
    assert [c.camera_id for c in select_cameras(CAMERAS, [""])] == ids
    assert [c.camera_id for c in select_cameras(CAMERAS, [ids[2], ids[0]])] == [ids[0], ids[2]]
    with pytest.raises(KeyError, match="no camera"):
        select_cameras(CAMERAS, ["zzz"])
