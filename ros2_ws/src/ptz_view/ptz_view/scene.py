"""The 3D scene of the network in ``map`` as Foxglove SceneUpdates, without ROS.

Inputs are message-like objects with the ROS field names (rclpy messages in the live node, rosbags'
deserialised messages in the exporter), so one conversion serves both. Shapes come from
ptz_core.view_geometry (the RViz markers use the same): tracks as `sigma`-sigma covariance ellipsoids
with id and status, each camera's view pyramid at its current setting coloured by mode, agencies as
discs with member counts, GPS fixes, ground truth, and the static site (extent, occluders, mounts).
An entity keeps its id for as long as the thing it draws exists; what disappeared since the previous
update of a layer is deleted by id in the next one.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from foxglove.messages import (
    Color,
    CubePrimitive,
    CylinderPrimitive,
    KeyValuePair,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneEntityDeletion,
    SceneEntityDeletionType,
    SceneUpdate,
    SpherePrimitive,
    TextPrimitive,
    Timestamp,
    TriangleListPrimitive,
    Vector3,
)

from ptz_core.camera import PtzCamera
from ptz_core.footprint import prism_triangles_m
from ptz_core.frames import MAP_FRAME
from ptz_core.geodesy import wgs84_to_enu
from ptz_core.scenario import Scenario
from ptz_core.view_geometry import (
    covariance_ellipsoid,
    frustum_segments_m,
    ground_corners_m,
    id_rgb,
    view_reach_m,
)

# ptz_msgs constants (the message packages are not imported here: ROS-free)
TRACK_STATUS = {0: "tentative", 1: "confirmed", 2: "coasting"}
MODE_NAMES = {
    0: "idle",
    1: "transitioning",
    2: "capturing",
    3: "fault",
}  # PtzState.mode (dwelling = capturing)
MODE_COLORS = {0: (0.7, 0.7, 0.7), 1: (0.2, 0.4, 1.0), 2: (0.1, 0.9, 0.1), 3: (1.0, 0.1, 0.1)}
IDENTITY = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)


def stamp_ns(stamp: Any) -> int:
    """A builtin_interfaces/Time-like object -> integer ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def timestamp(t_ns: int) -> Timestamp:
    t_ns = max(int(t_ns), 0)
    return Timestamp(t_ns // 1_000_000_000, t_ns % 1_000_000_000)


def color(rgb: Sequence[float], a: float = 1.0) -> Color:
    return Color(r=float(rgb[0]), g=float(rgb[1]), b=float(rgb[2]), a=float(a))


def vec(p: Sequence[float] | np.ndarray) -> Vector3:
    return Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def pose(p: Sequence[float] | np.ndarray, q: Sequence[float] | None = None) -> Pose:
    orient = IDENTITY if q is None else Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))
    return Pose(position=vec(p), orientation=orient)


def _label(
    text: str, at: Sequence[float] | np.ndarray, rgb: Sequence[float] = (1.0, 1.0, 1.0)
) -> TextPrimitive:
    return TextPrimitive(
        pose=pose(at), billboard=True, font_size=14.0, scale_invariant=True, color=color(rgb), text=text
    )


def _xyz(p: Any) -> np.ndarray:  # a geometry_msgs/Point or Vector3-like
    return np.array([float(p.x), float(p.y), float(p.z)])


def _occluder_prims(o: Any) -> dict[str, Any]:
    """A box occluder as a brown cube; a building (polygon footprint extruded) as its walls and roof in
    triangles with its outline at roof and base."""
    rgb = (0.55, 0.45, 0.35)
    if not hasattr(o, "z_min_m"):
        lo, hi = np.asarray(o.min_m, float), np.asarray(o.max_m, float)
        cube = CubePrimitive(pose=pose((lo + hi) / 2.0), size=vec(hi - lo), color=color(rgb, 0.8))
        return {"cubes": [cube]}
    tris = prism_triangles_m(o.footprint_m, o.z_min_m, o.z_max_m).reshape(-1, 3)
    outline = [
        LinePrimitive(
            type=LinePrimitiveLineType.LineLoop,
            thickness=0.1,
            points=[Point3(x=float(x), y=float(y), z=float(z)) for x, y in o.footprint_m],
            color=color((0.3, 0.25, 0.2), 1.0),
        )
        for z in (o.z_min_m, o.z_max_m)
    ]
    return {
        "triangles": [
            TriangleListPrimitive(
                pose=pose((0.0, 0.0, 0.0)),
                points=[Point3(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in tris],
                color=color(rgb, 0.8),
            )
        ],
        "lines": outline,
    }


class Layer:
    """One SceneUpdate channel's entities: the ids of the last update, so the next deletes the gone."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._ids: set[str] = set()

    def update(self, t_ns: int, entities: list[SceneEntity], ids: Iterable[str]) -> SceneUpdate:
        """A SceneUpdate adding/replacing `entities` (whose ids are `ids`) and deleting what was shown
        before and is not any more."""
        now = set(ids)
        gone = sorted(self._ids - now)
        self._ids = now
        ts = timestamp(t_ns)
        return SceneUpdate(
            deletions=[
                SceneEntityDeletion(timestamp=ts, type=SceneEntityDeletionType.MatchingId, id=i) for i in gone
            ],
            entities=entities,
        )


class SceneBuilder:
    """The scene of one network (its scenario or live network file: site, cameras, datum)."""

    def __init__(self, scenario: Scenario, cameras: Sequence[PtzCamera], sigma: float = 2.0) -> None:
        self.scenario = scenario
        self.cameras = {c.camera_id: c for c in cameras}
        self.sigma = float(sigma)
        self.corners_m = ground_corners_m(scenario.extent_m, scenario.ground_z_m)
        self.layers = {n: Layer(n) for n in ("tracks", "cameras", "agencies", "gps", "ground_truth")}

    def _entity(
        self, t_ns: int, eid: str, metadata: dict[str, str] | None = None, **prims: Any
    ) -> SceneEntity:
        meta = [KeyValuePair(key=k, value=v) for k, v in (metadata or {}).items()]
        return SceneEntity(timestamp=timestamp(t_ns), frame_id=MAP_FRAME, id=eid, metadata=meta, **prims)

    # ------------------------------------------------------------------ static
    def site(self, t_ns: int) -> SceneUpdate:
        """Extent outline on the ground, occluder boxes, each camera's mount with its id."""
        ents = [
            self._entity(
                t_ns,
                "extent",
                lines=[
                    LinePrimitive(
                        type=LinePrimitiveLineType.LineLoop,
                        thickness=0.1,
                        points=[Point3(x=c[0], y=c[1], z=c[2]) for c in self.corners_m],
                        color=color((0.8, 0.8, 0.8), 0.8),
                    )
                ],
            )
        ]
        for o in self.scenario.occluders:
            ents.append(self._entity(t_ns, f"occluder/{o.id}", **_occluder_prims(o)))
        for cid, cam in self.cameras.items():
            p = cam.position_m
            ents.append(
                self._entity(
                    t_ns,
                    f"mount/{cid}",
                    cubes=[CubePrimitive(pose=pose(p), size=vec((0.4, 0.4, 0.4)), color=color(id_rgb(cid)))],
                    texts=[_label(cid, p + np.array([0.0, 0.0, 0.8]))],
                )
            )
        return SceneUpdate(entities=ents)

    # ------------------------------------------------------------------ dynamic layers
    def tracks(self, msg: Any) -> SceneUpdate:
        """A TrackArray: per track its ellipsoid (colour of its id, faint when tentative) and a label
        'id[:8] status'."""
        t_ns = stamp_ns(msg.header.stamp)
        ents, ids = [], []
        for tr in msg.tracks:
            cov = np.asarray(tr.covariance, dtype=float).reshape(6, 6)
            pos = _xyz(tr.position)
            if not (np.all(np.isfinite(cov[:3, :3])) and np.all(np.isfinite(pos))):
                continue
            q, size = covariance_ellipsoid(cov, self.sigma)
            status = TRACK_STATUS.get(int(tr.status), str(int(tr.status)))
            rgb = id_rgb(str(tr.id))
            ents.append(
                self._entity(
                    t_ns,
                    str(tr.id),
                    {"status": status, "existence_probability": f"{float(tr.existence_probability):.3f}"},
                    spheres=[
                        SpherePrimitive(
                            pose=pose(pos, q),
                            size=vec(size),
                            color=color(rgb, 0.2 if status == "tentative" else 0.5),
                        )
                    ],
                    texts=[_label(f"{str(tr.id)[:8]} {status}", pos + np.array([0.0, 0.0, 1.2]), rgb)],
                )
            )
            ids.append(str(tr.id))
        return self.layers["tracks"].update(t_ns, ents, ids)

    def cameras_view(self, t_ns: int, states: dict[str, Any]) -> SceneUpdate:
        """Each camera's view pyramid at its latest PtzState's current setting, reaching the site's
        farthest ground corner, coloured by mode (capturing green, transitioning blue, idle grey, fault
        red)."""
        ents, ids = [], []
        for cid, st in sorted(states.items()):
            cam = self.cameras.get(cid)
            if cam is None:
                continue
            c = st.current
            pan, tilt, zoom = float(c.pan_rad), float(c.tilt_rad), float(c.zoom)
            if not all(math.isfinite(v) for v in (pan, tilt, zoom)) or zoom <= 0:
                continue
            mode = int(st.mode)
            rgb = MODE_COLORS.get(mode, (1.0, 1.0, 1.0))
            seg = frustum_segments_m(cam, pan, tilt, zoom, view_reach_m(cam, self.corners_m))
            ents.append(
                self._entity(
                    t_ns,
                    f"fov/{cid}",
                    {"camera_id": cid, "mode": MODE_NAMES.get(mode, str(mode)), "zoom": f"{zoom:.2f}"},
                    lines=[
                        LinePrimitive(
                            type=LinePrimitiveLineType.LineList,
                            thickness=0.08,
                            points=[Point3(x=p[0], y=p[1], z=p[2]) for p in seg],
                            color=color(rgb, 0.9),
                        )
                    ],
                )
            )
            ids.append(f"fov/{cid}")
        return self.layers["cameras"].update(t_ns, ents, ids)

    def agencies(self, msg: Any) -> SceneUpdate:
        """A NetworkPlan's agencies: a disc of the agency's diameter (+1 m) at its centroid, coloured by
        agency id, labelled with its member count and cameras."""
        t_ns = stamp_ns(msg.header.stamp)
        ents, ids = [], []
        for a in msg.agencies:
            c = _xyz(a.centroid)
            d = max(1.0, float(a.diameter_m) + 1.0)
            n, cams = len(a.member_track_ids), ",".join(a.camera_ids) or "-"
            eid = f"agency/{a.id}"
            ents.append(
                self._entity(
                    t_ns,
                    eid,
                    {"members": str(n), "cameras": cams},
                    cylinders=[
                        CylinderPrimitive(
                            pose=pose((c[0], c[1], self.scenario.ground_z_m + 0.05)),
                            size=vec((d, d, 0.1)),
                            bottom_scale=1.0,
                            top_scale=1.0,
                            color=color(id_rgb(str(a.id)), 0.35),
                        )
                    ],
                    texts=[
                        _label(
                            f"agency {a.id}: {n} tracks, cams {cams}",
                            (c[0], c[1], self.scenario.ground_z_m + 0.5),
                        )
                    ],
                )
            )
            ids.append(eid)
        return self.layers["agencies"].update(t_ns, ents, ids)

    def gps(self, t_ns: int, fixes: dict[str, Any]) -> SceneUpdate:
        """The latest NavSatFix per GPS unit in map (ENU about the scenario's datum), a sphere of its
        horizontal sigma; fixes without a position (status < 0, NaN), or on a site without a datum, are
        not drawn."""
        ents, ids = [], []
        datum = self.scenario.datum
        for unit, fx in sorted(fixes.items()):
            lat, lon, alt = float(fx.latitude), float(fx.longitude), float(fx.altitude)
            finite = all(math.isfinite(v) for v in (lat, lon, alt))
            if datum is None or int(fx.status.status) < 0 or not finite:
                continue
            p = np.asarray(wgs84_to_enu(lat, lon, alt, datum), dtype=float).reshape(3)
            cov = np.asarray(fx.position_covariance, dtype=float)
            s = (
                math.sqrt(max(float(cov[0]), float(cov[4]), 0.01))
                if cov.size == 9 and np.all(np.isfinite(cov))
                else 1.0
            )
            eid = f"gps/{unit}"
            ents.append(
                self._entity(
                    t_ns,
                    eid,
                    {"unit": unit},
                    spheres=[
                        SpherePrimitive(
                            pose=pose(p), size=vec((2 * s, 2 * s, 0.2)), color=color((1.0, 0.85, 0.1), 0.4)
                        )
                    ],
                    texts=[_label(f"gps {unit}", p + np.array([0.0, 0.0, 0.6]), (1.0, 0.85, 0.1))],
                )
            )
            ids.append(eid)
        return self.layers["gps"].update(t_ns, ents, ids)

    def ground_truth(self, msg: Any) -> SceneUpdate:
        """A GroundTruthArray (simulation only): each person as a grey box of their height."""
        t_ns = stamp_ns(msg.header.stamp)
        ents, ids = [], []
        for tg in msg.targets:
            p = _xyz(tg.position)
            h = max(0.1, float(tg.height_m))
            eid = f"truth/{tg.id}"
            base = np.array([p[0], p[1], self.scenario.ground_z_m + h / 2.0])
            ents.append(
                self._entity(
                    t_ns,
                    eid,
                    {"visible_from": ",".join(tg.visible_from)},
                    cubes=[
                        CubePrimitive(
                            pose=pose(base), size=vec((0.4, 0.4, h)), color=color((0.9, 0.9, 0.9), 0.6)
                        )
                    ],
                    texts=[_label(str(tg.id), base + np.array([0.0, 0.0, h / 2 + 0.3]), (0.9, 0.9, 0.9))],
                )
            )
            ids.append(eid)
        return self.layers["ground_truth"].update(t_ns, ents, ids)
