"""A camera's TF frames from the one camera model (ptz_core.camera.PtzCamera), without ROS.

Tree per camera (REP-103 axes, REP-105 ``map``)::

    map --(static: position_m, R_map_mount)--> <id>_mount
        --(pan about mount z, then tilt: R_mount_head(pan, tilt))--> <id>_head
        --(fixed: R_HEAD_OPTICAL)--> <id>_optical

Mount and head are body frames (x forward, y left, z up); the optical frame is x right, y down,
z forward. Pan and tilt rotate about the optical centre (``position_m``), so only the static transform
has a translation. A transform parent -> child is the child's pose in the parent, as TF has it:
``p_parent = R(q) @ p_child + t``. Composing the chain gives the inverse of the camera model's
``R_cam_map`` / ``t_cam_map``, which tests/core/test_frames.py checks to 1e-12.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ptz_core.camera import R_HEAD_OPTICAL, FloatArray, PtzCamera, quaternion_xyzw, rotation_from_quaternion

MAP_FRAME = "map"


def mount_frame(camera_id: str) -> str:
    """TF frame id of a camera's fixed base (the frame of its PtzState and PtzCommand headers)."""
    return f"{camera_id}_mount"


def head_frame(camera_id: str) -> str:
    """TF frame id of a camera's pan/tilt head (the mount after pan, then tilt)."""
    return f"{camera_id}_head"


@dataclass(frozen=True)
class Transform:
    """The pose of frame ``child`` in frame ``parent``: translation (m) and unit quaternion (x, y, z, w)."""

    parent: str
    child: str
    translation_m: tuple[float, float, float]
    rotation_xyzw: tuple[float, float, float, float]

    def matrix(self) -> tuple[FloatArray, FloatArray]:
        """(R (3, 3), t (3,)) with ``p_parent = R @ p_child + t``."""
        return rotation_from_quaternion(self.rotation_xyzw), np.array(self.translation_m, dtype=float)


def _transform(parent: str, child: str, R: ArrayLike, t_m: ArrayLike = (0.0, 0.0, 0.0)) -> Transform:
    tx, ty, tz = (float(v) for v in np.asarray(t_m, dtype=float).reshape(3))
    return Transform(parent, child, (tx, ty, tz), quaternion_xyzw(R))


def static_transform(cam: PtzCamera) -> Transform:
    """``map`` -> ``<id>_mount``: the camera's mounting pose (it never moves)."""
    return _transform(MAP_FRAME, mount_frame(cam.camera_id), cam.R_map_mount, cam.position_m)


def head_transform(cam: PtzCamera, pan_rad: float, tilt_rad: float) -> Transform:
    """``<id>_mount`` -> ``<id>_head`` at a pan/tilt: the camera model's ``R_mount_head(pan, tilt)``."""
    return _transform(mount_frame(cam.camera_id), head_frame(cam.camera_id),
                      cam.R_mount_head(float(pan_rad), float(tilt_rad)))


def optical_transform(cam: PtzCamera) -> Transform:
    """``<id>_head`` -> ``<id>_optical``: the fixed body -> optical axes (x right, y down, z forward)."""
    return _transform(head_frame(cam.camera_id), cam.optical_frame, R_HEAD_OPTICAL)


def moving_transforms(cam: PtzCamera, pan_rad: float, tilt_rad: float) -> tuple[Transform, Transform]:
    """The transforms below the mount at one pan/tilt: (mount -> head, head -> optical)."""
    return head_transform(cam, pan_rad, tilt_rad), optical_transform(cam)


def camera_transforms(cam: PtzCamera, pan_rad: float, tilt_rad: float) -> tuple[Transform, ...]:
    """The whole chain map -> mount -> head -> optical at one pan/tilt."""
    return (static_transform(cam), *moving_transforms(cam, pan_rad, tilt_rad))


def compose(chain: Iterable[Transform]) -> tuple[FloatArray, FloatArray]:
    """(R, t) of the last child's pose in the first parent: a chain parent -> ... -> child, in order."""
    R, t = np.eye(3), np.zeros(3)
    expected: str | None = None
    for tf in chain:
        if expected is not None and tf.parent != expected:
            raise ValueError(f"broken chain: {tf.parent} -> {tf.child} follows a transform to {expected}")
        Ri, ti = tf.matrix()
        R, t = R @ Ri, R @ ti + t
        expected = tf.child
    return R, t


def setting_problem(pan_rad: float, tilt_rad: float) -> str | None:
    """Why a reported pan/tilt cannot be a head pose (not finite), or None."""
    if not (math.isfinite(pan_rad) and math.isfinite(tilt_rad)):
        return f"pan {pan_rad!r} / tilt {tilt_rad!r} not finite"
    return None
