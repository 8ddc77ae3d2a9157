"""ptz_msgs/Track -> planner ROI estimate: the one conversion every planning node uses (no rclpy)."""

from __future__ import annotations

import numpy as np

from ptz_control.model import ROIEstimate
from ptz_msgs.msg import Track


def roi_from_track(t: Track, gps_period_steps: int = 0, gps_sigma_m: float = 3.0) -> ROIEstimate | None:
    """Track -> ROIEstimate (state [x, y, z, vx, vy, vz], m and m/s; 6x6 covariance), or None.

    None when the track is malformed: no id, non-finite state or covariance, or a covariance that
    is not positive definite (after symmetrising), since the metric's Kalman steps need one.
    """
    x = np.array([t.position.x, t.position.y, t.position.z, t.velocity.x, t.velocity.y, t.velocity.z])
    P = np.asarray(t.covariance, dtype=float).reshape(6, 6)
    if not t.id or not np.all(np.isfinite(x)) or not np.all(np.isfinite(P)):
        return None
    P = 0.5 * (P + P.T)
    try:
        np.linalg.cholesky(P)
    except np.linalg.LinAlgError:
        return None
    return ROIEstimate(t.id, x, P, gps_period_steps=gps_period_steps, gps_sigma_m=gps_sigma_m)
