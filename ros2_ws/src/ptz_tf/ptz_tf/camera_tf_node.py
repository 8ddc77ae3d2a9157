"""TF of the camera network (node ``camera_tf``), for the simulated and the real drivers alike.

Reads the camera network from ``scenario`` (a scenario or live network YAML: poses, calibrations) and
publishes, with relative topic names (a namespace moves them):

- ``tf_static`` (tf2_msgs/TFMessage; reliable, transient_local, depth 1, as tf2's static broadcaster):
  one message with ``map`` -> ``<cam>_mount`` for every camera, at start;
- ``tf`` (tf2_msgs/TFMessage; reliable, volatile, depth 100, as tf2's broadcaster): per accepted
  ``<cam>/ptz/state`` one message with ``<cam>_mount`` -> ``<cam>_head`` -> ``<cam>_optical`` at the
  state's current pan/tilt, stamped with the state's header stamp.

States are taken with ``sensor_qos_reliability`` (best effort by default: a driver publishing with the
sensor-data profile matches, reliable ones too). The transforms come from ptz_core.frames over the one
camera model; which states become transforms is ptz_tf.network (a refused state is counted in
/diagnostics by kind, never fatal).
"""

from __future__ import annotations

from functools import partial
from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from tf2_msgs.msg import TFMessage

from ptz_common.conversions import stamp_to_ns
from ptz_common.diagnostics import NodeHealth
from ptz_common.node_main import run_node
from ptz_common.params import declare_params
from ptz_common.qos import sensor_qos
from ptz_core.frames import Transform
from ptz_core.parameters import load_schema
from ptz_core.scenario import ScenarioError, load_scenario
from ptz_msgs.msg import PtzState
from ptz_tf.network import CameraState, NetworkTf, StateRefusedError, select_cameras

# tf2_ros's StaticBroadcasterQoS and DynamicBroadcasterQoS (tf2_ros/qos.hpp)
TF_STATIC_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
TF_QOS = QoSProfile(depth=100)


def transform_msg(tf: Transform, stamp: Time) -> TransformStamped:
    """A ptz_core.frames.Transform as geometry_msgs/TransformStamped (stamp: builtin_interfaces/Time)."""
    m = TransformStamped()
    m.header.stamp = stamp
    m.header.frame_id = tf.parent
    m.child_frame_id = tf.child
    t, q = m.transform.translation, m.transform.rotation
    t.x, t.y, t.z = tf.translation_m
    q.x, q.y, q.z, q.w = tf.rotation_xyzw
    return m


class CameraTfNode(Node):
    """Thin adapter: parameters, PtzState -> NetworkTf -> TFMessage, diagnostics."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("camera_tf", **kwargs)
        self.health = h = NodeHealth(self)
        p = declare_params(self, load_schema("ptz_tf", "camera_tf"), h)
        self.static_pub = self.create_publisher(TFMessage, "tf_static", TF_STATIC_QOS)
        self.tf_pub = self.create_publisher(TFMessage, "tf", TF_QOS)
        try:
            sc = load_scenario(p["scenario"], seed=p["seed"])
            cameras = select_cameras([c.model for c in sc.cameras], p["camera_ids"])
        except (ScenarioError, KeyError) as exc:
            self.get_logger().error(f"no TF: {exc}")
            h.reject("bad_configuration", str(exc))
            h.set_value("fault", str(exc))
            self.network = NetworkTf([])
            return
        self.network = NetworkTf(cameras)
        state_qos = sensor_qos(p["sensor_qos_reliability"])
        for cid in self.network.camera_ids:
            self.create_subscription(PtzState, f"{cid}/ptz/state", partial(self._on_state, cid), state_qos)
        stamp = self.get_clock().now().to_msg()
        self.static_pub.publish(TFMessage(
            transforms=[transform_msg(tf, stamp) for tf in self.network.static_transforms()]))
        self.get_logger().info(f"TF of {len(cameras)} cameras of '{sc.name}': "
                               f"{', '.join(self.network.camera_ids)}")

    def _on_state(self, camera_id: str, msg: PtzState) -> None:
        state = CameraState(msg.camera_id, stamp_to_ns(msg.header.stamp), msg.current.pan_rad,
                            msg.current.tilt_rad, msg.mode == PtzState.MODE_FAULT)
        try:
            out = self.network.on_state(camera_id, state)
        except StateRefusedError as refused:
            self.health.reject(refused.kind, str(refused))
            return
        self.tf_pub.publish(TFMessage(transforms=[transform_msg(tf, msg.header.stamp) for tf in out]))
        self.health.count("tf_published")


def main(args: list[str] | None = None) -> int:
    return run_node(CameraTfNode, args)
