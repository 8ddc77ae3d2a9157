"""ROS-free conversion of tracker output to the planner's inputs, shared by planner_node and the
in-process runner (ptz_eval.runner) so both hand the planner exactly the same ROI estimates."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ptz_control.model import ROIEstimate


def roi_estimate(track_id: str, position_m: ArrayLike, velocity_m_s: ArrayLike, covariance: ArrayLike,
                 gps_period_steps: int, gps_sigma_m: float) -> ROIEstimate | None:
    """One track (position (3,) m, velocity (3,) m/s, covariance (6, 6) or (36,) of [p, v]) -> the
    ROIEstimate the metric starts from (Algorithm 1), or None when malformed: no id, non-finite
    values or a non-positive variance. The covariance is symmetrised (it may come through a message).
    ``gps_period_steps`` / ``gps_sigma_m``: the GPS the metric expects for this ROI (0 = none).
    """
    x = np.concatenate([np.asarray(position_m, dtype=float).reshape(3),
                        np.asarray(velocity_m_s, dtype=float).reshape(3)])
    P = np.asarray(covariance, dtype=float).reshape(6, 6)
    if not track_id or not np.all(np.isfinite(x)) or not np.all(np.isfinite(P)):
        return None
    P = 0.5 * (P + P.T)
    if np.any(np.diag(P) <= 0.0):
        return None
    return ROIEstimate(track_id, x, P, gps_period_steps=gps_period_steps, gps_sigma_m=gps_sigma_m)
