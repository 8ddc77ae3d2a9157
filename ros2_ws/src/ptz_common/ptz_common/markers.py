"""visualization_msgs markers of the tracks and the plan, for RViz and Foxglove.

A marker's id stays the same for as long as the thing it draws (a track, a camera, an agency)
exists, so a viewer keeps its colour and history; what disappeared since the last array is deleted
explicitly. Colours come from the id, not from a position in a list.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ptz_core.camera import PtzCamera
from ptz_core.view_geometry import (
    covariance_ellipsoid,
    frustum_segments_m,
    ground_corners_m,
    id_rgb,
    view_reach_m,
)


class MarkerIds:
    """Stable int32 marker ids per key (a track UUID, a camera id): an id is kept while its key is
    drawn, and freed for reuse only after a DELETE of it was published."""

    def __init__(self) -> None:
        self._ids: dict[str, int] = {}
        self._free: list[int] = []
        self._next = 0

    def id_of(self, key: str) -> int:
        """The id of a key, allocated at its first use."""
        if key not in self._ids:
            if self._free:
                self._ids[key] = self._free.pop()
            else:
                self._ids[key], self._next = self._next, self._next + 1
        return self._ids[key]

    def release_missing(self, keys: Iterable[str]) -> list[int]:
        """Forget every key not in `keys`; their ids (to be deleted by the caller) are returned."""
        keep = set(keys)
        gone = [k for k in self._ids if k not in keep]
        ids = [self._ids.pop(k) for k in gone]
        self._free.extend(ids)
        return ids


def id_color(key: str, alpha: float = 1.0, value: float = 0.9) -> ColorRGBA:
    """A colour fixed by a key (ptz_core.view_geometry.id_rgb), the same in every message and every run."""
    r, g, b = id_rgb(key, value)
    return ColorRGBA(r=r, g=g, b=b, a=alpha)


def _point(p: Sequence[float] | np.ndarray) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def _deletes(header: Header, ns: str, ids: Iterable[int]) -> list[Marker]:
    return [Marker(header=header, ns=ns, id=i, action=Marker.DELETE) for i in ids]


class TrackMarkers:
    """/tracks/markers: per track a covariance ellipsoid (`sigma` x the position sigma along each
    principal axis) and its short id as text, coloured by the track id (tentative ones faint)."""

    def __init__(self, sigma: float) -> None:
        self.sigma = float(sigma)
        self.ids = MarkerIds()

    def array(self, header: Header, tracks: Sequence[Any], tentative_status: int) -> MarkerArray:
        """The markers of one TrackArray; `tracks` carry id, status, position_m (3,), covariance (6, 6)."""
        out = MarkerArray()
        for i in self.ids.release_missing(t.id for t in tracks):
            out.markers += _deletes(header, "track_covariance", [i]) + _deletes(header, "track_id", [i])
        for t in tracks:
            k = self.ids.id_of(t.id)
            tentative = int(t.status) == tentative_status
            q, size = covariance_ellipsoid(t.covariance, self.sigma)
            ell = Marker(header=header, ns="track_covariance", id=k, type=Marker.SPHERE, action=Marker.ADD)
            ell.pose.position = _point(t.position_m)
            ell.pose.orientation.x, ell.pose.orientation.y, ell.pose.orientation.z, ell.pose.orientation.w = q
            ell.scale.x, ell.scale.y, ell.scale.z = size
            ell.color = id_color(t.id, 0.2 if tentative else 0.5)
            txt = Marker(header=header, ns="track_id", id=k, type=Marker.TEXT_VIEW_FACING, action=Marker.ADD)
            txt.pose.position = _point(np.asarray(t.position_m) + np.array([0.0, 0.0, 1.2]))
            txt.pose.orientation.w = 1.0
            txt.scale.z = 0.5
            txt.color = id_color(t.id, 0.6 if tentative else 1.0, value=1.0)
            txt.text = str(t.id)[:8]
            out.markers += [ell, txt]
        return out


class PlanMarkers:
    """/plan/markers: each planned camera's field of view as a pyramid reaching across the scene
    (green while capturing, blue while moving) and each agency as a disc, coloured by agency id."""

    def __init__(self, extent_m: Sequence[float] | np.ndarray, ground_z_m: float = 0.0) -> None:
        self.corners_m = ground_corners_m(extent_m, ground_z_m)
        self.cam_ids, self.agency_ids = MarkerIds(), MarkerIds()

    def depth_m(self, cam: PtzCamera) -> float:
        """How far a camera's pyramid reaches: to the scene's farthest ground corner."""
        return view_reach_m(cam, self.corners_m)

    def array(self, header: Header, views: Sequence[tuple[PtzCamera, float, float, float, bool]],
              agencies: Sequence[Any], lifetime_s: float) -> MarkerArray:
        """`views`: (camera, pan_rad, tilt_rad, zoom, capturing) per planned camera; `agencies` carry
        id, centroid_m (3,) and diameter_m."""
        out = MarkerArray()
        life = Duration(sec=int(lifetime_s), nanosec=int((lifetime_s % 1.0) * 1e9))
        out.markers += _deletes(header, "fov", self.cam_ids.release_missing(v[0].camera_id for v in views))
        out.markers += _deletes(header, "agency", self.agency_ids.release_missing(a.id for a in agencies))
        for cam, pan, tilt, zoom, capturing in views:
            mk = Marker(header=header, ns="fov", id=self.cam_ids.id_of(cam.camera_id), type=Marker.LINE_LIST,
                        action=Marker.ADD, lifetime=life)
            mk.scale.x = 0.08
            mk.color = ColorRGBA(r=0.1, g=0.9, b=0.1, a=0.9) if capturing else ColorRGBA(r=0.2, g=0.4, b=1.0,
                                                                                         a=0.9)
            mk.points = [_point(p) for p in frustum_segments_m(cam, pan, tilt, zoom, self.depth_m(cam))]
            out.markers.append(mk)
        for a in agencies:
            mk = Marker(header=header, ns="agency", id=self.agency_ids.id_of(a.id), type=Marker.CYLINDER,
                        action=Marker.ADD, lifetime=life)
            mk.pose.position = Point(x=float(a.centroid_m[0]), y=float(a.centroid_m[1]), z=0.05)
            mk.pose.orientation.w = 1.0
            mk.scale.x = mk.scale.y = max(1.0, float(a.diameter_m) + 1.0)
            mk.scale.z = 0.1
            mk.color = id_color(str(a.id), 0.5)
            out.markers.append(mk)
        return out
