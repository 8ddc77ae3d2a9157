"""Foxglove view of the running network (node ``view``): a Foxglove WebSocket server (foxglove-sdk) on
``host``:``port`` (127.0.0.1:8765 by default) serving the channels of ptz_view.view.View.

Thin adapter: it subscribes to the network's topics (relative names, so a namespace moves them:
tracks, plan, ground_truth, <cam>/ptz/state, <cam>/camera_info, <cam>/detections, <cam>/preview/image
and preview/camera_info, gps/<unit>/fix, tf, tf_static, diagnostics; QoS: input_qos), hands each
message to the View (constant work), and renders at ``scene_rate_hz`` on a steady timer. The server
never makes the graph wait: logging only queues a message for each client, and a client's queue
(``message_backlog``) drops its oldest message when that client does not read.
"""

from __future__ import annotations

import contextlib
import os
from functools import partial
from pathlib import Path
from typing import Any

import foxglove
from diagnostic_msgs.msg import DiagnosticArray
from foxglove.websocket import Capability
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image, NavSatFix
from tf2_msgs.msg import TFMessage

from ptz_common.diagnostics import NodeHealth
from ptz_common.node_main import run_node
from ptz_common.params import declare_params
from ptz_core.parameters import load_schema
from ptz_core.scenario import ScenarioError
from ptz_msgs.msg import DetectionArray, GroundTruthArray, NetworkPlan, PtzState, TrackArray
from ptz_view.network import network_view
from ptz_view.view import Input, View, input_topics

MESSAGE_TYPES: dict[str, Any] = {
    "ptz_msgs/msg/TrackArray": TrackArray,
    "ptz_msgs/msg/NetworkPlan": NetworkPlan,
    "ptz_msgs/msg/GroundTruthArray": GroundTruthArray,
    "ptz_msgs/msg/PtzState": PtzState,
    "ptz_msgs/msg/DetectionArray": DetectionArray,
    "sensor_msgs/msg/CameraInfo": CameraInfo,
    "sensor_msgs/msg/Image": Image,
    "sensor_msgs/msg/NavSatFix": NavSatFix,
    "tf2_msgs/msg/TFMessage": TFMessage,
    "diagnostic_msgs/msg/DiagnosticArray": DiagnosticArray,
}
TF_STATIC_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)  # tf2_ros's static listener


def input_qos(inp: Input) -> QoSProfile:
    """Sensor streams best effort (a reliable publisher matches too); tracks, plan, ground truth and the
    preview image reliable (a best-effort image of a few MB, sent in many fragments, is lost whole when
    one fragment is: under load none arrived); tf_static latched; each with its input's depth."""
    if inp.kind == "tf_static":
        return TF_STATIC_QOS
    rel = ReliabilityPolicy.BEST_EFFORT if inp.sensor else ReliabilityPolicy.RELIABLE
    return QoSProfile(depth=inp.depth, reliability=rel, durability=DurabilityPolicy.VOLATILE)


def renice_threads(niceness: int) -> int:
    """Raise the niceness of every thread of this process to `niceness` (Linux niceness is per thread:
    the middleware's and the WebSocket server's threads exist by the time this runs), and of its
    scheduler autogroup: with autogroups on (the default of desktop and many server kernels) each
    session shares the CPU as one group whatever its threads' niceness, and every node the orchestrator
    starts has a session of its own. The group only when this process leads its session (else the
    group is a terminal's or a supervisor's, not the view's). Returns how many threads were changed;
    never lowers one."""
    with contextlib.suppress(OSError, ValueError):  # no autogroups (or not Linux): threads only
        if os.getsid(0) != os.getpid():
            raise ValueError("not a session leader")
        group = Path("/proc/self/autogroup")
        current = int(group.read_text().split("nice")[-1])
        if current < niceness:
            group.write_text(str(niceness))
    changed = 0
    for task in Path("/proc/self/task").glob("*"):
        try:
            tid = int(task.name)
            if os.getpriority(os.PRIO_PROCESS, tid) < niceness:
                os.setpriority(os.PRIO_PROCESS, tid, niceness)
                changed += 1
        except (OSError, ValueError):
            continue
    return changed


class ViewNode(Node):
    """Parameters, subscriptions -> View.offer, a steady timer -> View.render, the server's lifetime."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("view", **kwargs)
        self.health = h = NodeHealth(self)
        p = declare_params(self, load_schema("ptz_view", "view"), h)
        self.server: Any = None
        try:
            builder, cameras, units = network_view(
                p["scenario"], p["seed"], p["camera_ids"], p["gps_units"], sigma=p["marker_sigma"]
            )
        except (ScenarioError, KeyError) as exc:
            self.get_logger().error(f"no view: {exc}")
            h.reject("bad_configuration", str(exc))
            h.set_value("fault", str(exc))
            return
        self.fox_context = foxglove.Context()
        self.server = foxglove.start_server(
            name=f"ptz-network {self.get_namespace()}",
            host=p["host"],
            port=p["port"],
            context=self.fox_context,
            capabilities=[Capability.Time],
            message_backlog_size=p["message_backlog"],
        )
        self.view = View(
            builder,
            self.fox_context,
            static_period_s=p["static_period_s"],
            stats_period_s=p["stats_period_s"],
            frame_window_s=p["frame_window_s"],
            on_reject=h.reject,
        )
        for inp, key, topic in input_topics(cameras, units):
            self.create_subscription(
                MESSAGE_TYPES[inp.msgtype], topic, partial(self.view.offer, inp.kind, key), input_qos(inp)
            )
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / p["scene_rate_hz"], self._render, clock=self._steady)
        if p["niceness"] > 0:
            renice_threads(p["niceness"])
        h.set_value("host", p["host"])
        h.set_value("port", self.server.port)
        h.add_provider(lambda: {f"logged.{k}": v for k, v in sorted(self.view.logged.items())})
        self.get_logger().info(
            f"Foxglove WebSocket server on ws://{p['host']}:{self.server.port} "
            f"({len(cameras)} cameras of '{builder.scenario.name}')"
        )

    def _render(self) -> None:
        t_ns = self.get_clock().now().nanoseconds
        self.health.count("renders")
        self.health.count("messages_logged", self.view.render(t_ns, period_ns=self._steady.now().nanoseconds))
        self.server.broadcast_time(t_ns)

    def destroy_node(self) -> None:
        if self.server is not None:
            self.server.stop()
            self.server = None
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    return run_node(ViewNode, args)
