"""What every per-camera node (the simulated and real drivers, the detection adapter) does one way: its
names, diagnostics and parameters (camera_node_setup); the messages a driver reads and publishes: a
PtzCommand -> the plain CommandRequest of ptz_core.driver.commands; for its head's state
ptz/state (ptz_msgs/PtzState), joint_states (<id>_pan, <id>_tilt, <id>_zoom) and camera_info (the
intrinsics at the current zoom), all with the same stamp (docs/CONTRACTS.md, the driver contract)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from builtin_interfaces.msg import Time
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, JointState

from ptz_common.conversions import camera_info_msg, ptz_setting_msg, s_to_stamp, stamp_to_ns, stamp_to_s
from ptz_common.diagnostics import NodeHealth
from ptz_common.params import declare_params
from ptz_core.camera import FloatArray, PtzCamera
from ptz_core.driver.commands import CommandRequest
from ptz_core.names import CameraNames, camera_namespace
from ptz_core.parameters import load_schema
from ptz_msgs.msg import PtzCommand, PtzSetting, PtzState

Vec = Sequence[float] | FloatArray  # (3,) pan, tilt, zoom (or their rates)


def joint_names(camera_id: str) -> list[str]:
    return [f"{camera_id}_pan", f"{camera_id}_tilt", f"{camera_id}_zoom"]


def state_messages(camera_id: str, cam: PtzCamera, stamp: Time, current: Vec, goal: Vec,
                   goal_hfov_rad: float, mode: int, time_to_goal_s: float, dwell_end_s: float,
                   velocity: Vec) -> tuple[PtzState, JointState, CameraInfo]:
    """(PtzState, JointState, CameraInfo) of a head at ``stamp``; ``dwell_end_s`` is sent while dwelling."""
    pan, tilt, zoom = (float(v) for v in current)
    g = [float(v) for v in goal]
    msg = PtzState(camera_id=camera_id, mode=mode)
    msg.header.stamp = stamp
    msg.header.frame_id = f"{camera_id}_mount"
    msg.current = ptz_setting_msg(pan, tilt, zoom, float(cam.hfov_rad(zoom)))
    msg.goal = ptz_setting_msg(g[0], g[1], g[2], goal_hfov_rad)
    msg.time_to_goal_s = float(time_to_goal_s)
    if mode == PtzState.MODE_DWELLING and dwell_end_s > 0:
        msg.dwell_end = s_to_stamp(dwell_end_s)
    js = JointState(name=joint_names(camera_id), position=[pan, tilt, zoom],
                    velocity=[float(v) for v in velocity])
    js.header.stamp = stamp
    return msg, js, camera_info_msg(cam, zoom, stamp)


def _setting(m: PtzSetting) -> tuple[float, float, float, float]:
    return (m.pan_rad, m.tilt_rad, m.zoom, m.hfov_rad)


def _stamp_or_none(stamp: Time) -> float | None:
    """A stamp in s, None when unset (zero)."""
    return stamp_to_s(stamp) if stamp_to_ns(stamp) > 0 else None


def command_request(msg: PtzCommand) -> CommandRequest:
    """PtzCommand -> the plain values ptz_sim.driver.commands interprets."""
    step = msg.step
    return CommandRequest(msg.camera_id, _setting(msg.goal), _setting(step.setting),
                          (msg.pan_speed_rad_s, msg.tilt_speed_rad_s, msg.zoom_speed_per_s),
                          _stamp_or_none(step.transition_start), _stamp_or_none(step.dwell_end),
                          _stamp_or_none(msg.header.stamp))


def camera_node_setup(node: Node, package: str,
                      schema: str) -> tuple[CameraNames, NodeHealth, dict[str, Any]]:
    """(names, health, parameters) of a per-camera node (a driver, an adapter): the network's topics
    (diagnostics among them) are the parent namespace's when the node runs in its camera's namespace, so
    the camera_id override is needed before the declarations."""
    override = node._parameter_overrides.get("camera_id")
    cam_param = override.value if override is not None and isinstance(override.value, str) else ""
    names = camera_namespace(node.get_namespace(), cam_param)
    health = NodeHealth(node, topic=names.network("diagnostics"))
    return names, health, declare_params(node, load_schema(package, schema), health)


def camera_topic(names: CameraNames, topic: str) -> str:
    """A topic parameter's name: absolute as given, relative in the camera's namespace."""
    return topic if topic.startswith("/") else names.camera(topic)
