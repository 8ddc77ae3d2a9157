"""Acceptance 2 (issue 18): vision_msgs/Detection2DArray + the camera's state -> ptz_msgs/DetectionArray.
Boxes of known people seen by a camera at a known PTZ make the tracker's tracks at those people; boxes
exposed while the head moves are dropped and counted.  Also: the adapter's ROS-free rules and the
vendored vision_msgs' type hashes."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pytest
from ament_index_python.packages import get_package_share_directory
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter
from sensor_msgs.msg import CameraInfo
from vision_msgs.msg import Detection2DArray

from ptz_common.conversions import camera_info_msg, ptz_setting_msg, s_to_stamp, stamp_to_s
from ptz_core.scenario import load_scenario
from ptz_drivers.core.history import StateHistory
from ptz_drivers.detection_adapter import AdapterConfig, Box, adapt_frame
from ptz_drivers.detection_adapter_node import DetectionAdapterNode, box_array
from ptz_drivers.sim_boxes import boxes_seen
from ptz_msgs.msg import DetectionArray, PtzState, TrackArray

# RIHS01 of upstream's definitions (ros-perception/vision_msgs ros2 e77fa2d, Jazzy's 4.1.1), computed
# from upstream's .msg files with rosbags over its Jazzy store of std_msgs / geometry_msgs
UPSTREAM_RIHS01 = {
    "Detection2DArray": "RIHS01_214274120007f4a683866481336b70310268cfa107aebe9d594a6acf75bda968",
    "Detection2D": "RIHS01_0d12b69df5c593b3455b7346fac8205437a7d4bcb09b9e0e0b2dde787ded38ea",
    "BoundingBox2D": "RIHS01_008eacbb0cf8f26e83795547bed013eec3675485ef386ec056d80eaaf1c1ce2f",
    "Pose2D": "RIHS01_b0b5d1d7b4c20dd4fcde3ed1d4b289a919290572007d67a97043814db25d3648",
    "Point2D": "RIHS01_eab0e83f44ab4de92ceaf76dd7d0e7638f2bdd1d16ffbe16c7a136c48e407247",
    "ObjectHypothesisWithPose": "RIHS01_41c12344c0396c48b81df12467c192d99b2a0eb1463c5c37194e4223251c80bc",
    "ObjectHypothesis": "RIHS01_51da43cec11c01957a64d1e05a24acd18aae7745ec30b74348ad5f6d634f7f90",
}


def history(moving_from: float | None = None) -> StateHistory:
    h = StateHistory()
    for k in range(21):
        t = k * 0.05
        h.add(t, [0.1, -0.2, 2.0], moving_from is not None and t >= moving_from)
    return h


def test_a_box_becomes_a_detection_at_its_centre_with_size_and_score_covariance():
    cfg = AdapterConfig()
    frame = adapt_frame([Box(100.0, 200.0, 40.0, 120.0, 0.81, "person"),
                         Box(300.0, 200.0, 80.0, 240.0, 0.81, "0")], 0.5, history(), cfg, 640, 480)
    assert frame.ptz is not None and frame.ptz == pytest.approx([0.1, -0.2, 2.0])
    small, big = frame.detections
    assert (small.u_px, small.v_px, small.height_px, small.width_px) == (100.0, 200.0, 120.0, 40.0)
    assert small.covariance_px2[0] == pytest.approx((1.0 + 0.05 * 40.0 / 0.9) ** 2)
    assert big.covariance_px2[3] > small.covariance_px2[3]  # a bigger box: a less certain centre
    less_sure = adapt_frame([Box(100.0, 200.0, 40.0, 120.0, 0.36, "person")], 0.5, history(), cfg, 640, 480)
    assert less_sure.detections[0].covariance_px2[0] > small.covariance_px2[0]


def test_boxes_left_out_are_counted_by_reason():
    frame = adapt_frame([Box(1, 1, 5, 5, 0.9, "car"), Box(1, 1, 5, 5, 0.1, "person"),
                         Box(float("nan"), 1, 5, 5, 0.9, "person"), Box(1, 1, -5, 5, 0.9, "person"),
                         Box(900, 1, 5, 5, 0.9, "person")], 0.5, history(), AdapterConfig(), 640, 480)
    assert frame.detections == []
    assert frame.counts == {"not_person": 1, "low_score": 1, "bad_box": 2, "outside_image": 1}


def test_frames_while_moving_or_without_state_are_dropped():
    assert adapt_frame([], 0.7, history(moving_from=0.6), AdapterConfig(), 640, 480).dropped == "moving"
    assert adapt_frame([], 0.5, history(moving_from=0.6), AdapterConfig(), 640, 480).dropped == ""
    assert adapt_frame([], 5.0, history(), AdapterConfig(), 640, 480).dropped == "no_state"


@pytest.mark.parametrize("name", sorted(UPSTREAM_RIHS01))
def test_the_vendored_types_hash_as_upstreams(name):
    """The built type description's hash is upstream's (so a real detector's topic matches ours)."""
    share = Path(get_package_share_directory("vision_msgs"))
    desc = json.loads((share / "msg" / f"{name}.json").read_text())
    built = {h["type_name"]: h["hash_string"] for h in desc["type_hashes"]}
    assert built[f"vision_msgs/msg/{name}"] == UPSTREAM_RIHS01[name]


CAMERA = "cam1"
PTZ = np.array([0.0, -0.35, 1.5])
PEOPLE_M = np.array([[3.5, 1.2, 0.9], [5.5, 4.2, 0.85]])  # centres; both in view of cam1 at PTZ
HEIGHTS_M = np.array([1.8, 1.7])


def state_msg(cam, ptz, stamp_s, mode):
    msg = PtzState(camera_id=CAMERA, mode=mode)
    msg.header.stamp = s_to_stamp(stamp_s)
    msg.current = ptz_setting_msg(*(float(v) for v in ptz), float(cam.hfov_rad(ptz[2])))
    return msg


@pytest.mark.ros
def test_boxes_of_known_people_make_tracks_at_them_and_moving_frames_are_dropped(ros):
    from dataclasses import replace

    sc = load_scenario("hallway")
    cam = sc.camera(CAMERA).model
    model = replace(sc.camera(CAMERA).detection, false_positives_per_frame=0.0)
    ros.add_node(DetectionAdapterNode(context=ros.context, parameter_overrides=[
        Parameter("scenario", value="hallway"), Parameter("camera_id", value=CAMERA)]))
    tracker = ros.launch("ptz_tracking", "tracker_node", params={
        "scenario": "hallway", "camera_ids": [CAMERA], "discover": False, "publish_rate_hz": 10.0})
    probe = ros.make_node("probe")
    tracks = ros.collect(probe, TrackArray, "/tracks")
    dets = ros.collect(probe, DetectionArray, f"/{CAMERA}/detections")
    diags = ros.collect(probe, DiagnosticArray, "/diagnostics")
    state_pub = probe.create_publisher(PtzState, f"/{CAMERA}/ptz/state", 10)
    info_pub = probe.create_publisher(CameraInfo, f"/{CAMERA}/camera_info", 10)
    box_pub = probe.create_publisher(Detection2DArray, f"/{CAMERA}/detections_2d", 10)
    ros.wait_for_subscribers(box_pub)
    ros.wait_for_subscribers(state_pub, n=2)  # the adapter and the tracker
    rng = np.random.default_rng(7)

    def run(duration_s, moving):
        t_end = time.time() + duration_s
        k = 0
        while time.time() < t_end:
            now = time.time()
            ptz = PTZ + (np.array([0.3 * math.sin(now), 0.0, 0.0]) if moving else 0.0)
            mode = PtzState.MODE_TRANSITIONING if moving else PtzState.MODE_IDLE
            state_pub.publish(state_msg(cam, ptz, now, mode))
            info_pub.publish(camera_info_msg(cam, float(ptz[2]), s_to_stamp(now)))
            if k % 2 == 1:  # 10 Hz frames, exposed between two states
                boxes = boxes_seen(cam, model, PTZ, ["a", "b"], PEOPLE_M, HEIGHTS_M, sc.static_occluders, rng)
                box_pub.publish(box_array(boxes, s_to_stamp(now - 0.025)))
            k += 1
            time.sleep(0.05)

    try:
        run(6.0, moving=False)
        ros.wait_until(lambda: len(dets.messages) >= 20, 20, "adapted frames")
        ros.wait_until(lambda: tracks.messages and len(tracks.messages[-1].tracks) >= 2, 30, "two tracks")
        last = tracks.messages[-1].tracks
        xy = np.array([[tr.position.x, tr.position.y] for tr in last])
        for person in PEOPLE_M[:, :2]:
            assert np.min(np.linalg.norm(xy - person, axis=1)) < 0.5  # a track at each person
        assert np.all(np.min(np.linalg.norm(xy[:, None] - PEOPLE_M[None, :, :2], axis=2), axis=1) < 1.0)
        frame = dets.messages[-1]
        assert frame.camera_id == CAMERA and frame.width_px == cam.width_px
        assert [frame.ptz.pan_rad, frame.ptz.tilt_rad, frame.ptz.zoom] == pytest.approx(PTZ, abs=1e-6)
        assert len(frame.detections) >= 1 and frame.detections[0].covariance_px2[0] > 1.0
        # the head moves: its frames are dropped (none published) and counted
        n_before = len(dets.messages)
        t_move = time.time()
        run(2.0, moving=True)
        time.sleep(0.3)
        moved = [m for m in dets.messages[n_before:] if stamp_to_s(m.header.stamp) > t_move]
        assert moved == []

        def dropped():
            key = "count.frames_dropped_moving"
            vals = [int(kv.value) for arr in list(diags.messages) for s in arr.status
                    if "detection_adapter" in s.name for kv in s.values if kv.key == key]
            return max(vals, default=0)

        ros.wait_until(lambda: dropped() >= 10, 10, "frames_dropped_moving in diagnostics")
        assert tracker.alive()
    except BaseException:
        print(tracker.output())
        raise
