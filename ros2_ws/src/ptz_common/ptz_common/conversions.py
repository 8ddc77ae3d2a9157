"""Message <-> core conversions shared by the nodes (times, PTZ settings, covariance arrays)."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from numpy.typing import ArrayLike
from sensor_msgs.msg import CameraInfo

from ptz_core.calibration import camera_info_fields
from ptz_core.camera import PtzCamera
from ptz_core.clock import NS_PER_S, ns_to_s, s_to_ns
from ptz_msgs.msg import PtzSetting


def stamp_to_ns(stamp: Time) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def stamp_to_s(stamp: Time) -> float:
    """builtin_interfaces/Time -> float seconds (ptz_core.clock.ns_to_s)."""
    return ns_to_s(stamp_to_ns(stamp))


def ns_to_stamp(t_ns: int) -> Time:
    """Integer nanoseconds (>= 0) -> builtin_interfaces/Time."""
    t_ns = max(int(t_ns), 0)
    return Time(sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S)


def s_to_stamp(t_s: float) -> Time:
    """Float seconds (>= 0, finite) -> builtin_interfaces/Time, rounded to the nanosecond (ptz_core.clock)."""
    return ns_to_stamp(s_to_ns(t_s))


def ptz_setting_msg(pan_rad: float, tilt_rad: float, zoom: float, hfov_rad: float) -> PtzSetting:
    """Build a ptz_msgs/PtzSetting."""
    return PtzSetting(pan_rad=float(pan_rad), tilt_rad=float(tilt_rad), zoom=float(zoom),
                      hfov_rad=float(hfov_rad))


def camera_info_msg(cam: PtzCamera, zoom: float, stamp: Time, scale: float = 1.0) -> CameraInfo:
    """sensor_msgs/CameraInfo of the camera at `zoom` in its optical frame; `scale` != 1 describes the
    image resized by it (ptz_core.calibration.camera_info_fields)."""
    f = camera_info_fields(cam, zoom, scale)
    info = CameraInfo(width=f["width"], height=f["height"], distortion_model=f["distortion_model"], d=f["d"],
                      k=f["k"], r=f["r"], p=f["p"])
    info.header.stamp = stamp
    info.header.frame_id = cam.optical_frame
    return info


def matrix_to_row_major(m: np.ndarray) -> list[float]:
    """(n, n) array -> flat row-major list, as message covariance fields hold it."""
    return [float(v) for v in np.asarray(m, dtype=float).ravel()]


def row_major_to_matrix(values: ArrayLike, n: int) -> np.ndarray:
    """Flat row-major sequence of n*n floats -> (n, n) array (ValueError on a wrong length)."""
    arr = np.asarray(values, dtype=float)
    if arr.size != n * n:
        raise ValueError(f"expected {n * n} covariance values, got {arr.size}")
    return arr.reshape(n, n)
