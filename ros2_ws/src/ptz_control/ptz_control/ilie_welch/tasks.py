"""Task requirements (Ilie & Welch 2012 section 5): ROI importance, following, entry zones.

- Importance (5.1): u_r of Eq. 32, per ROI.
- Following (5.2 (1)): one ROI much more important than the others; the planner then follows it
  with hand-offs between cameras on its own.
- New targets (5.4 (1)): static ROIs enclosing the entry zones, surveyed by cameras until a track
  appears there (a zone with a track inside its radius is dropped while the track is there).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ptz_control.model import ROIEstimate
from ptz_core.motion import MotionModel

ENTRY_ZONE_PREFIX = "entry:"


@dataclass(frozen=True)
class EntryZoneSpec:
    """An entry zone: centre (3,) m (ground point or centre) and radius m."""

    id: str
    center_m: np.ndarray
    radius_m: float


def entry_zone_rois(
    zones: list[EntryZoneSpec] | tuple,
    track_positions_m: np.ndarray,
    model: MotionModel,
    importance: float = 0.3,
    person_center_z_m: float = 0.9,
) -> list[ROIEstimate]:
    """Static ROIs for the zones with no track inside them (section 5.4 (1)).

    The zone's state is its centre at person height with zero velocity; its position covariance is
    the zone's extent (radius^2 horizontally), reset every cycle since no detections update it, so
    the metric keeps rewarding cameras that survey it.
    """
    tracks = np.asarray(track_positions_m, float).reshape(-1, 3)
    out = []
    for z in zones:
        c = np.asarray(z.center_m, float).reshape(3).copy()
        if abs(c[2]) < 1e-6:
            c[2] = person_center_z_m
        if tracks.size and np.any(np.linalg.norm(tracks[:, :2] - c[:2], axis=1) <= z.radius_m):
            continue
        x = model.initial_state(c, np.zeros(3))
        P = model.initial_covariance(np.diag([z.radius_m**2, z.radius_m**2, 0.25]), velocity_sigma_m_s=0.1)
        out.append(ROIEstimate(ENTRY_ZONE_PREFIX + z.id, x, P, importance=importance, static=True))
    return out


def apply_importance(
    rois: list[ROIEstimate],
    importance: dict[str, float] | None = None,
    follow_id: str | None = None,
    follow_importance: float = 10.0,
) -> list[ROIEstimate]:
    """Set u_r per ROI id (5.1); ``follow_id`` gets ``follow_importance`` (5.2 (1))."""
    importance = importance or {}
    out = []
    for r in rois:
        u = importance.get(r.id, r.importance)
        if follow_id is not None and r.id == follow_id:
            u = follow_importance
        out.append(r if u == r.importance else replace(r, importance=float(u)))
    return out
