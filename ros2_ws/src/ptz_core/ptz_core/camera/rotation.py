"""Rotation matrices of the camera model (REP-103 conventions) and the array type alias of ptz_core."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

# Columns are the optical axes (x right, y down, z forward) expressed in the head frame (x fwd, y left, z up).
R_HEAD_OPTICAL: FloatArray = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def rot_x(angle_rad: ArrayLike) -> FloatArray:
    """Rotation about x by ``angle_rad`` (right-handed), shape S + (3, 3)."""
    a = np.asarray(angle_rad, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1), np.stack([z, s, c], -1)], -2)


def rot_y(angle_rad: ArrayLike) -> FloatArray:
    """Rotation about y by ``angle_rad`` (right-handed), shape S + (3, 3)."""
    a = np.asarray(angle_rad, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1), np.stack([-s, z, c], -1)], -2)


def rot_z(angle_rad: ArrayLike) -> FloatArray:
    """Rotation about z by ``angle_rad`` (right-handed), shape S + (3, 3)."""
    a = np.asarray(angle_rad, dtype=float)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def rotation_from_rpy(roll_rad: float, pitch_rad: float, yaw_rad: float) -> FloatArray:
    """REP-103 fixed-axis roll/pitch/yaw: ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``, shape (3, 3).

    Used for a camera's mounting pose (R_map_mount); with REP-103 a positive pitch points x down.
    """
    return rot_z(yaw_rad) @ rot_y(pitch_rad) @ rot_x(roll_rad)
