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

from ptz_core.camera import R_HEAD_OPTICAL, FloatArray, PtzCamera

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
        return rotation_matrix(self.rotation_xyzw), np.array(self.translation_m, dtype=float)


def quaternion_xyzw(R: ArrayLike) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w), w >= 0, of a rotation matrix (3, 3).

    Shepperd's method: the branch of the largest of trace and diagonal keeps the square root away from
    zero, so the quaternion is accurate to rounding for every rotation (half turns included).
    """
    m = np.asarray(R, dtype=float)
    if m.shape != (3, 3):
        raise ValueError(f"a rotation matrix is (3, 3), got {m.shape}")
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    k = int(np.argmax([tr, m[0, 0], m[1, 1], m[2, 2]]))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    v = np.array(q)
    v /= np.linalg.norm(v)
    if v[3] < 0.0:
        v = -v
    return (float(v[0]), float(v[1]), float(v[2]), float(v[3]))


def rotation_matrix(q_xyzw: ArrayLike) -> FloatArray:
    """Rotation matrix (3, 3) of a quaternion (x, y, z, w), normalised first."""
    x, y, z, w = np.asarray(q_xyzw, dtype=float) / np.linalg.norm(q_xyzw)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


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
