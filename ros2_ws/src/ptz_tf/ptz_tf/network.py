"""The TF of a camera network from its cameras' reported states, without ROS (camera_tf_node's core).

The geometry is ptz_core.frames (the one camera model); this module decides which reported states
become transforms: a state for another camera, a fault state, an unset stamp, a non-finite pan/tilt or
a stamp not newer than the camera's last published one is refused with a diagnostics kind, so TF
listeners never get a pose the camera did not have (nor one out of time order per frame).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ptz_core.camera import PtzCamera
from ptz_core.frames import Transform, moving_transforms, setting_problem, static_transform


class StateRefusedError(ValueError):
    """A state that gives no transforms; ``kind`` is its diagnostics key, the message says why."""

    def __init__(self, kind: str, detail: str) -> None:
        super().__init__(detail)
        self.kind = kind


@dataclass(frozen=True)
class CameraState:
    """What a PtzState says about the head pose, as plain values."""

    camera_id: str
    stamp_ns: int
    pan_rad: float
    tilt_rad: float
    fault: bool = False


class NetworkTf:
    """Static mount poses of every camera and the head/optical transforms of each accepted state."""

    def __init__(self, cameras: Sequence[PtzCamera]) -> None:
        self.cameras = {c.camera_id: c for c in cameras}
        self._last_ns: dict[str, int] = {}

    @property
    def camera_ids(self) -> list[str]:
        return list(self.cameras)

    def static_transforms(self) -> list[Transform]:
        """``map`` -> ``<id>_mount`` of every camera, in the network's order."""
        return [static_transform(c) for c in self.cameras.values()]

    def on_state(self, topic_camera_id: str, state: CameraState) -> tuple[Transform, Transform]:
        """(mount -> head, head -> optical) at the state's pan/tilt; StateRefusedError says why not."""
        cam = self.cameras.get(topic_camera_id)
        if cam is None:
            raise StateRefusedError("unknown_camera", f"no camera '{topic_camera_id}' in the network")
        if state.camera_id and state.camera_id != topic_camera_id:
            raise StateRefusedError("camera_id_mismatch",
                                    f"state of '{state.camera_id}' on the topic of '{topic_camera_id}'")
        if state.fault:
            raise StateRefusedError("fault_state", f"'{topic_camera_id}' reports a fault")
        if state.stamp_ns <= 0:
            raise StateRefusedError("bad_stamp", f"'{topic_camera_id}' state with an unset stamp")
        why = setting_problem(state.pan_rad, state.tilt_rad)
        if why is not None:
            raise StateRefusedError("bad_ptz", f"'{topic_camera_id}': {why}")
        last = self._last_ns.get(topic_camera_id)
        if last is not None and state.stamp_ns <= last:
            raise StateRefusedError("stale_stamp", f"'{topic_camera_id}' state stamped {state.stamp_ns} ns, "
                                                   f"not after the last published {last} ns")
        self._last_ns[topic_camera_id] = state.stamp_ns
        return moving_transforms(cam, state.pan_rad, state.tilt_rad)


def select_cameras(cameras: Sequence[PtzCamera], camera_ids: Sequence[str]) -> list[PtzCamera]:
    """The cameras named in `camera_ids` (blank entries ignored; none named: all), in the network's order.

    A name the network lacks is a KeyError naming the network's cameras.
    """
    wanted = [c for c in camera_ids if c]
    have = [c.camera_id for c in cameras]
    missing = [c for c in wanted if c not in have]
    if missing:
        raise KeyError(f"no camera {missing} in the network (has {have})")
    return [c for c in cameras if not wanted or c.camera_id in wanted]
