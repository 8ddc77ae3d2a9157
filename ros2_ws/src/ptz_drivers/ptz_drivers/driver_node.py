"""Real PTZ camera driver, one per camera, namespaced by camera id (the topics of the simulated driver,
ptz_sim.camera_driver_node, with the same names, types, stamps and QoS: docs/CONTRACTS.md).

In: ``ptz/command`` (ptz_msgs/PtzCommand).  Out: ``ptz/state`` (ptz_msgs/PtzState), ``joint_states`` and
``camera_info`` at state_rate_hz (ptz_common.driver_messages); diagnostics on the network's ``diagnostics``.
Detections come from a detector through the detection adapter (ptz_drivers.detection_adapter_node).

The head is ptz_drivers.core.device.DeviceHead (the plan-step state machine, command validation shared
with the simulated driver), the device an ONVIF camera (ptz_drivers.onvif_device) polled by
ptz_drivers.core.loop in its own thread; native units map through the camera's calibration
(ptz_drivers.calibration; without a file, linearly over the device's ranges onto the scenario camera's
limits).  Credentials come from ptz_drivers.credentials (environment or an owner-only file), never from
a parameter.  A device that does not answer for fault_after_s puts ptz/state in MODE_FAULT with the
reason; the loop reconnects with back-off.  Bad commands and bad configuration never end the node.
"""

from __future__ import annotations

import collections
from typing import Any

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, JointState

from ptz_common.driver_messages import camera_node_setup, command_request, state_messages
from ptz_common.node_main import run_node
from ptz_core.driver.axes import MODE_FAULT
from ptz_core.driver.commands import CommandBounds
from ptz_core.scenario import ScenarioError, load_scenario
from ptz_drivers.calibration import CalibrationError, PtzCalibration, load_calibration
from ptz_drivers.core.device import Backoff, DeviceHead, DeviceInfo
from ptz_drivers.core.loop import DeviceLoop, DeviceThread
from ptz_drivers.credentials import CredentialsError, load_credentials
from ptz_msgs.msg import PtzCommand, PtzState


def parse_address(address: str) -> tuple[str, int]:
    """"host:port" (port 80 when omitted) -> (host, port); ValueError otherwise."""
    host, _, port = address.strip().rpartition(":")
    if not host:
        host, port = address.strip(), "80"
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"address must be host:port, got {address!r}")
    return host, int(port)


class PtzDriverNode(Node):
    """Thin adapter: parameters, messages <-> DeviceHead, the device thread, diagnostics."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("device_driver", **kwargs)
        self.names, self.health, self.params = camera_node_setup(self, "ptz_drivers", "device_driver")
        h, p = self.health, self.params
        self.camera_id = self.names.camera_id
        cam_topic = self.names.camera
        self.state_pub = self.create_publisher(PtzState, cam_topic("ptz/state"), 10)
        self.joint_pub = self.create_publisher(JointState, cam_topic("joint_states"), 10)
        self.info_pub = self.create_publisher(CameraInfo, cam_topic("camera_info"), 10)
        self._events: collections.deque[tuple[str, str]] = collections.deque(maxlen=100)
        self._thread: DeviceThread | None = None
        self.loop: DeviceLoop | None = None
        self.head: DeviceHead | None = None
        self.fault_reason = ""
        try:
            self._start(p)
        except (ScenarioError, KeyError, ValueError, CalibrationError, CredentialsError) as exc:
            self.fault_reason = str(exc).strip("'\"")
            self.get_logger().error(f"camera driver in fault: {self.fault_reason}")
            h.reject("bad_configuration", self.fault_reason)
        h.set_value("fault", self.fault_reason)
        h.add_provider(self._diagnostics)
        self.create_timer(1.0 / p["state_rate_hz"], self._publish_state)

    def _start(self, p: dict[str, Any]) -> None:
        if not self.camera_id:
            raise ValueError("no camera_id parameter and no namespace")
        if not p["address"]:
            raise ValueError(f"camera '{self.camera_id}': no device address (the network file's devices:)")
        host, port = parse_address(p["address"])
        scenario = load_scenario(p["scenario"])
        self.cam = scenario.camera(self.camera_id).model
        fixed = load_calibration(p["calibration"]) if p["calibration"] else None
        creds = load_credentials(self.camera_id, p["credentials_file"])
        bounds = CommandBounds(p["min_speed_fraction"], p["max_step_lead_s"])
        self.head = DeviceHead(self.cam, self._now_s(), bounds, p["settle_tolerance"], p["fault_after_s"])
        # the client library loads only for a configured camera
        from ptz_drivers.onvif_device import OnvifDevice

        device = OnvifDevice(host, port, creds.user if creds else None, creds.password if creds else None,
                             p["profile_token"])

        def calibrate(info: DeviceInfo) -> PtzCalibration:
            if fixed is not None:
                return fixed
            (x0, x1), (y0, y1), (z0, z1) = info.ranges
            return PtzCalibration.linear(self.cam, (x0, x1), (y0, y1), (z0, z1))

        backoff = Backoff(p["reconnect_min_s"], p["reconnect_max_s"])
        self.loop = DeviceLoop(self.head, device, self._now_s, 1.0 / p["poll_rate_hz"],
                               p["request_timeout_s"], backoff, calibrate)
        self.loop.on_event = lambda kind, text: self._events.append((kind, text))
        self._cmd_sub = self.create_subscription(PtzCommand, self.names.camera("ptz/command"),
                                                 self._on_command, 10)
        self._thread = DeviceThread(self.loop)
        self._thread.start()
        who = f", {creds}" if creds else ", no credentials"
        self.get_logger().info(f"camera '{self.camera_id}': ONVIF device {host}:{port}{who}")

    # ------------------------------------------------------------------ helpers
    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _diagnostics(self) -> dict[str, object]:
        if self.loop is None:
            return {}
        s = self.loop.stats
        out: dict[str, object] = {"connects": s.connects, "polls": s.polls, "moves_sent": s.moves_sent,
                                  "device_fault": self.head.fault_reason if self.head else ""}
        out.update({f"device_{k}": v for k, v in s.failures.items()})
        if s.info is not None:
            out["profile"] = s.info.profile
        return out

    # ------------------------------------------------------------------ inputs
    def _on_command(self, msg: PtzCommand) -> None:
        assert self.head is not None
        out = self.head.command(command_request(msg), self.camera_id, self._now_s())
        for r in out.rejections:
            self.health.reject(r.reason, r.text)
        if out.goal_ptz is not None:
            self.health.count("commands_accepted")

    # ------------------------------------------------------------------ outputs
    def _publish_state(self) -> None:
        while self._events:
            kind, text = self._events.popleft()
            if kind == "connected":
                self.get_logger().info(f"camera '{self.camera_id}' connected: {text}")
            else:
                self.health.reject(f"device_{kind}", text)
        now = self._now_s()
        stamp = self.get_clock().now().to_msg()
        st = self.head.state(now) if self.head is not None else None
        if st is None or st.mode == MODE_FAULT or not np.all(np.isfinite(st.current)):
            reason = self.fault_reason or (st.fault_reason if st is not None else "")
            reason = reason or "no device status yet"
            msg = PtzState(camera_id=self.camera_id, mode=MODE_FAULT, fault_reason=reason[:500])
            msg.header.stamp = stamp
            msg.header.frame_id = f"{self.camera_id}_mount"
            if st is not None and np.all(np.isfinite(st.current)):
                msg.current.pan_rad, msg.current.tilt_rad, msg.current.zoom = (float(v) for v in st.current)
            self.state_pub.publish(msg)
            return
        goal_hfov = float(self.cam.hfov_rad(st.goal[2]))
        msg, js, info = state_messages(self.camera_id, self.cam, stamp, st.current, st.goal, goal_hfov,
                                       st.mode, st.time_to_goal_s, st.dwell_end_s, st.velocity)
        self.state_pub.publish(msg)
        self.joint_pub.publish(js)
        self.info_pub.publish(info)

    def destroy_node(self) -> None:
        if self._thread is not None:
            self._thread.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    return run_node(PtzDriverNode, args)
