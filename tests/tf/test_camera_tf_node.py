"""camera_tf_node: /tf_static latched with every mount, one /tf per accepted state, bad states counted."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

from ptz_common.conversions import ns_to_stamp, stamp_to_ns
from ptz_core.camera import rotation_from_quaternion
from ptz_core.scenario import load_scenario
from ptz_msgs.msg import PtzState
from ptz_tf.camera_tf_node import CameraTfNode

pytestmark = pytest.mark.ros

SCENARIO = "hallway"
CAMERAS = {c.id: c.model for c in load_scenario(SCENARIO).cameras}
STATIC_LISTENER_QOS = QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL)  # tf2's
SENSOR_QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)


def state(camera_id: str, t_ns: int, pan: float, tilt: float, mode: int = PtzState.MODE_DWELLING,
          msg_camera_id: str | None = None) -> PtzState:
    m = PtzState(camera_id=camera_id if msg_camera_id is None else msg_camera_id, mode=mode)
    m.header.stamp = ns_to_stamp(t_ns)
    m.header.frame_id = f"{camera_id}_mount"
    m.current.pan_rad, m.current.tilt_rad, m.current.zoom = pan, tilt, 1.0
    return m


def matrix(tf) -> tuple[np.ndarray, np.ndarray]:
    t, q = tf.transform.translation, tf.transform.rotation
    return rotation_from_quaternion([q.x, q.y, q.z, q.w]), np.array([t.x, t.y, t.z])


def test_static_and_moving_transforms(ros):
    node = ros.add_node(CameraTfNode(context=ros.context,
                                     parameter_overrides=[Parameter("scenario", value=SCENARIO)]))
    probe = ros.make_node("probe")
    # a listener that joins after the node published: the latched message still arrives
    static = ros.collect(probe, TFMessage, "/tf_static", qos=STATIC_LISTENER_QOS)
    (msg,) = static.wait_for(1, timeout_s=10)
    assert [(t.header.frame_id, t.child_frame_id) for t in msg.transforms] == [
        ("map", f"{cid}_mount") for cid in CAMERAS]
    for t in msg.transforms:
        R, p = matrix(t)
        cam = CAMERAS[t.child_frame_id.removesuffix("_mount")]
        np.testing.assert_allclose(R, cam.R_map_mount, atol=1e-12)
        np.testing.assert_allclose(p, cam.position_m, atol=0)

    tf = ros.collect(probe, TFMessage, "/tf", qos=100)
    pub = probe.create_publisher(PtzState, "/cam2/ptz/state", SENSOR_QOS)  # a best-effort driver
    ros.wait_for_subscribers(pub)
    ros.wait_until(lambda: node.tf_pub.get_subscription_count() >= 1, 10, "the /tf listener")
    t0 = 1_700_000_000_123_456_789
    settings = [(0.3, -0.2), (0.31, -0.21), (-1.0, 0.1)]
    for k, (pan, tilt) in enumerate(settings):
        pub.publish(state("cam2", t0 + k * 50_000_000, pan, tilt))
        tf.wait_for(k + 1, timeout_s=10)  # one at a time: best effort may drop a burst
    cam = CAMERAS["cam2"]
    for k, (m, (pan, tilt)) in enumerate(zip(tf.messages, settings, strict=True)):
        assert [(t.header.frame_id, t.child_frame_id) for t in m.transforms] == [
            ("cam2_mount", "cam2_head"), ("cam2_head", "cam2_optical")]  # one message per state
        assert {stamp_to_ns(t.header.stamp) for t in m.transforms} == {t0 + k * 50_000_000}
        (R1, t1), (R2, t2) = matrix(m.transforms[0]), matrix(m.transforms[1])
        R_map_optical = cam.R_map_mount @ R1 @ R2
        np.testing.assert_allclose(R_map_optical.T, cam.R_cam_map(pan, tilt), atol=1e-12)
        assert not t1.any() and not t2.any()
    assert node.health.counters["tf_published"] == 3


def test_bad_states_are_counted_and_publish_nothing(ros):
    node = ros.add_node(CameraTfNode(context=ros.context,
                                     parameter_overrides=[Parameter("scenario", value=SCENARIO)]))
    probe = ros.make_node("probe")
    tf = ros.collect(probe, TFMessage, "/tf", qos=100)
    pub = probe.create_publisher(PtzState, "/cam1/ptz/state", 10)  # a reliable driver matches too
    ros.wait_for_subscribers(pub)
    ros.wait_until(lambda: node.tf_pub.get_subscription_count() >= 1, 10, "the /tf listener")
    t0 = 1_000_000_000
    bad = [
        (state("cam1", t0, float("nan"), 0.0), "bad_ptz"),
        (state("cam1", t0, 0.0, float("inf")), "bad_ptz"),
        (state("cam1", 0, 0.0, 0.0), "bad_stamp"),
        (state("cam1", t0, 0.0, 0.0, mode=PtzState.MODE_FAULT), "fault_state"),
        (state("cam1", t0, 0.0, 0.0, msg_camera_id="cam3"), "camera_id_mismatch"),
    ]
    for m, _ in bad:
        pub.publish(m)
    pub.publish(state("cam1", t0 + 10, 0.1, 0.0))  # good
    pub.publish(state("cam1", t0 + 5, 0.1, 0.0))  # older than the last published
    expected = {"bad_ptz": 2, "bad_stamp": 1, "fault_state": 1, "camera_id_mismatch": 1, "stale_stamp": 1}
    ros.wait_until(lambda: node.health.rejections == expected, 10, f"rejections {expected}")
    tf.wait_for(1, timeout_s=10)
    assert [stamp_to_ns(m.transforms[0].header.stamp) for m in tf.messages] == [t0 + 10]


def test_topics_are_relative_and_a_bad_network_is_a_fault_not_a_crash(ros):
    node = ros.add_node(CameraTfNode(context=ros.context, namespace="/net_a",
                                     parameter_overrides=[Parameter("scenario", value=SCENARIO),
                                                          Parameter("camera_ids", value=["cam3"])]))
    probe = ros.make_node("probe")
    static = ros.collect(probe, TFMessage, "/net_a/tf_static", qos=STATIC_LISTENER_QOS)
    (msg,) = static.wait_for(1, timeout_s=10)
    assert [t.child_frame_id for t in msg.transforms] == ["cam3_mount"]
    assert node.tf_pub.topic_name == "/net_a/tf"
    ros.wait_until(lambda: probe.count_subscribers("/net_a/cam3/ptz/state") == 1, 10, "the subscription")
    bad = ros.add_node(CameraTfNode(context=ros.context, namespace="/net_b",
                                    parameter_overrides=[Parameter("scenario", value=SCENARIO),
                                                         Parameter("camera_ids", value=["cam9"])]))
    assert bad.network.camera_ids == [] and bad.health.rejections == {"bad_configuration": 1}
