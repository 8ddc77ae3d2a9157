"""Scenario files: validation of a parsed YAML document into a Scenario, and loading by name or path.

A scenario is a YAML file a person can write (ptz_core/scenarios/*.yaml are the built-in ones; docs
list the keys). Every error is a ScenarioError naming the file, the key path and the problem. Target
trajectories may be timed waypoints, a path walked at given speeds with pauses, or piecewise velocity
segments; all become timed waypoints.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ptz_core import footprint
from ptz_core.camera import FloatArray
from ptz_core.occlusion import StaticOccluders
from ptz_core.scenario.cameras import CAMERA_KEYS, parse_camera
from ptz_core.scenario.generated import generated_from_spec
from ptz_core.scenario.gps_units import parse_gps_units
from ptz_core.scenario.model import (
    BoxOccluder,
    EntryZone,
    PolygonOccluder,
    Scenario,
    ScenarioError,
    TargetSpec,
)
from ptz_core.scenario.reader import YamlReader

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
BUILTIN_SCENARIOS = ("exercise", "lab", "hallway", "gps_drift", "campus", "plaza")
DEFAULT_SCENARIO = "exercise"

_TOP_KEYS = {
    "name", "description", "duration_s", "extent_m", "datum", "ground_z_m", "camera_defaults", "cameras",
    "occluders", "targets", "gps_units", "gps_defaults", "entry_zones", "scene_center_m",
    "devices",  # a live network's real cameras: read by ptz_drivers.network, not part of the Scenario
}  # fmt: skip
_TARGET_KEYS = {
    "id", "height_m", "role", "waypoints", "path", "speed_m_s", "speeds_m_s", "start_t_s", "start_m",
    "segments", "leaves_at_end", "absent_s",
}  # fmt: skip


def _parse_occluder(
    r: YamlReader, raw: Any, where: str, k: int, ground_z: float
) -> BoxOccluder | PolygonOccluder:
    """A box given by min_m / max_m corners or by a ground footprint (center_m, size_m) and height_m; or
    a building: a polygon footprint_m [[x_m, y_m], ...] extruded from the ground to height_m."""
    d = r.mapping(raw, where, {"id", "min_m", "max_m", "center_m", "size_m", "height_m", "footprint_m"})
    oid = r.string(d, "id", where, f"occluder{k + 1}")
    if "footprint_m" in d:
        extra = sorted({"min_m", "max_m", "center_m", "size_m"} & set(d))
        if extra:
            raise r.fail(where, f"footprint_m takes height_m, not {extra}")
        rows = r.seq(d["footprint_m"], f"{where}.footprint_m")
        pts = [r.vec({f"footprint_m[{i}]": row}, f"footprint_m[{i}]", where, 2) for i, row in enumerate(rows)]
        try:
            xy = footprint.normalise_footprint(np.array(pts).reshape(-1, 2))
        except ValueError as exc:
            raise r.fail(f"{where}.footprint_m", str(exc)) from None
        h = r.num(d, "height_m", where, lo=0.0, lo_open=True)
        return PolygonOccluder(oid, xy, ground_z, ground_z + h)
    if "min_m" in d or "max_m" in d:
        lo, hi = r.vec(d, "min_m", where, 3), r.vec(d, "max_m", where, 3)
    else:
        c = r.vec(d, "center_m", where, 2)
        s = r.vec(d, "size_m", where, 2)
        h = r.num(d, "height_m", where, lo=0.0, lo_open=True)
        lo = np.array([c[0] - s[0] / 2, c[1] - s[1] / 2, ground_z])
        hi = np.array([c[0] + s[0] / 2, c[1] + s[1] / 2, ground_z + h])
    if np.any(hi <= lo):
        raise r.fail(where, f"box must have max > min on every axis, got min {lo.tolist()} max {hi.tolist()}")
    return BoxOccluder(oid, lo, hi)


def _timed_waypoints(r: YamlReader, d: dict, where: str) -> FloatArray:
    """The ``waypoints`` form: rows [t_s, x_m, y_m] with non-decreasing times."""
    rows = r.seq(d["waypoints"], f"{where}.waypoints")
    wp = np.array([r.vec({"w": row}, "w", f"{where}.waypoints[{i}]", 3) for i, row in enumerate(rows)])
    wp = wp.reshape(-1, 3)
    if len(wp) == 0:
        raise r.fail(f"{where}.waypoints", "needs at least one [t_s, x_m, y_m]")
    if np.any(np.diff(wp[:, 0]) < 0):
        raise r.fail(f"{where}.waypoints", "times must not decrease")
    return wp


def _path_waypoints(r: YamlReader, d: dict, where: str) -> FloatArray:
    """The ``path`` form: points [x_m, y_m] or [x_m, y_m, pause_s] walked at speed_m_s (or per-leg
    speeds_m_s) from start_t_s."""
    rows = r.seq(d["path"], f"{where}.path")
    pts = [r.vec({"p": row}, "p", f"{where}.path[{i}]", (2, 3)) for i, row in enumerate(rows)]
    if len(pts) < 1:
        raise r.fail(f"{where}.path", "needs at least one point")
    if "speeds_m_s" in d:
        speeds = r.vec(d, "speeds_m_s", where, max(len(pts) - 1, 1))
    else:
        speeds = np.full(max(len(pts) - 1, 1), r.num(d, "speed_m_s", where, lo=0.0, lo_open=True))
    if np.any(speeds <= 0):
        raise r.fail(f"{where}.speeds_m_s", "speeds must be > 0")
    t = r.num(d, "start_t_s", where, 0.0, lo=0.0)
    wp = []
    for i, p in enumerate(pts):
        if i > 0:
            t += float(np.hypot(*(p[:2] - pts[i - 1][:2]))) / speeds[i - 1]
        wp.append([t, p[0], p[1]])
        if len(p) == 3 and p[2] > 0:  # pause at this point
            t += float(p[2])
            wp.append([t, p[0], p[1]])
    return np.array(wp)


def _segment_waypoints(r: YamlReader, d: dict, where: str) -> FloatArray:
    """The ``segments`` form: from start_m at start_t_s, legs of constant velocity_m_s for duration_s."""
    start = r.vec(d, "start_m", where, 2)
    t = r.num(d, "start_t_s", where, 0.0, lo=0.0)
    wp = [[t, start[0], start[1]]]
    pos = start.copy()
    for i, seg in enumerate(r.seq(d["segments"], f"{where}.segments")):
        sw = f"{where}.segments[{i}]"
        s = r.mapping(seg, sw, {"duration_s", "velocity_m_s"})
        dur = r.num(s, "duration_s", sw, lo=0.0, lo_open=True)
        v = r.vec(s, "velocity_m_s", sw, 2)
        pos = pos + v * dur
        t += dur
        wp.append([t, pos[0], pos[1]])
    return np.array(wp)


_TRAJECTORY_FORMS = {"waypoints": _timed_waypoints, "path": _path_waypoints, "segments": _segment_waypoints}


def _parse_target(r: YamlReader, raw: Any, where: str) -> TargetSpec:
    """A person with exactly one trajectory form (waypoints, path or segments)."""
    d = r.mapping(raw, where, _TARGET_KEYS)
    tid = r.string(d, "id", where)
    height = r.num(d, "height_m", where, 1.75, lo=0.3, hi=2.5)
    forms = [k for k in _TRAJECTORY_FORMS if k in d]
    if len(forms) != 1:
        raise r.fail(where, "give exactly one trajectory: waypoints, path (+ speed_m_s) or segments")
    wp = _TRAJECTORY_FORMS[forms[0]](r, d, where)
    role = str(d.get("role", ""))
    return TargetSpec(
        tid, height, wp, role, r.boolean(d, "leaves_at_end", where, True), _absences(r, d, where)
    )


def _absences(r: YamlReader, d: dict, where: str) -> FloatArray:
    """absent_s: [from_s, to_s] intervals (from < to, in time order, not overlapping) in which the
    person is away (left the site and comes back)."""
    rows = r.seq(d.get("absent_s", []), f"{where}.absent_s")
    a = np.array([r.vec({f"absent_s[{i}]": row}, f"absent_s[{i}]", where, 2) for i, row in enumerate(rows)])
    a = a.reshape(-1, 2)
    if np.any(a[:, 1] <= a[:, 0]):
        raise r.fail(f"{where}.absent_s", f"each interval needs from_s < to_s, got {a.tolist()}")
    if np.any(a[1:, 0] < a[:-1, 1]):
        raise r.fail(f"{where}.absent_s", f"intervals must be in time order, not overlapping: {a.tolist()}")
    return a


def _parse_entry_zones(r: YamlReader, d: dict, ground_z: float) -> list[EntryZone]:
    """entry_zones; a 2-D centre lies on the ground."""
    zones = []
    for i, z in enumerate(r.seq(d.get("entry_zones", []), "entry_zones")):
        w = f"entry_zones[{i}]"
        zd = r.mapping(z, w, {"id", "center_m", "radius_m"})
        c = r.vec(zd, "center_m", w, (2, 3))
        c3 = np.array([c[0], c[1], c[2] if c.size == 3 else ground_z])
        zones.append(
            EntryZone(r.string(zd, "id", w, f"zone{i + 1}"), c3, r.num(zd, "radius_m", w, lo=0, lo_open=True))
        )
    return zones


def _cross_check(r: YamlReader, sc: Scenario) -> None:
    """Checks across entries: unique ids per kind, GPS units on known targets, no camera inside a box."""
    for kind, items in (
        ("cameras", sc.cameras),
        ("targets", sc.targets),
        ("gps_units", sc.gps_units),
        ("occluders", sc.occluders),
        ("entry_zones", sc.entry_zones),
    ):
        ids = [it.id for it in items]
        dup = sorted({i for i in ids if ids.count(i) > 1})
        if dup:
            raise r.fail(kind, f"duplicate id(s) {dup}")
    tids = {t.id for t in sc.targets}
    if sc.gps_units and sc.datum is None:
        raise r.fail("datum", "missing key: GPS units report WGS-84 fixes, which need the site's datum")
    for i, g in enumerate(sc.gps_units):
        if g.target_id not in tids and (g.target_id or g.recorded is None):  # a recorded unit may stand alone
            raise r.fail(
                f"gps_units[{i}].target_id", f"unknown target '{g.target_id}' (targets: {sorted(tids)})"
            )
    for i, c in enumerate(sc.cameras):
        p = c.model.position_m
        for o in sc.occluders:
            if StaticOccluders.from_boxes([o]).contains(p):
                raise r.fail(f"cameras[{i}].position_m", f"camera '{c.id}' is inside occluder '{o.id}'")


def scenario_from_dict(
    doc: Any, source: str = "<dict>", seed: int = 0, base_dir: Path | None = None
) -> Scenario:
    """Validate a parsed scenario document and build the Scenario (errors name source and key)."""
    r = YamlReader(source)
    d = r.mapping(doc, "top level", _TOP_KEYS)
    name = r.string(d, "name", "top level", Path(source).stem)
    duration = r.num(d, "duration_s", "top level", lo=0.0, lo_open=True)
    extent = r.vec(d, "extent_m", "top level", 4)
    if extent[1] <= extent[0] or extent[3] <= extent[2]:
        raise r.fail("extent_m", f"must be [xmin, xmax, ymin, ymax] with max > min, got {extent.tolist()}")
    datum = r.vec(d, "datum", "top level", 3, default=None)  # None: not geo-registered
    if datum is not None and not (-90 <= datum[0] <= 90 and -180 <= datum[1] <= 180):
        raise r.fail("datum", f"must be [lat_deg, lon_deg, alt_m], got {datum.tolist()}")
    ground_z = r.num(d, "ground_z_m", "top level", 0.0)
    base_dir = base_dir if base_dir is not None else Path(source).resolve().parent
    # where fixed cameras aim (static, default initial views): the tracked area's centre, else the extent's
    aim = r.vec(d, "scene_center_m", "top level", 2, default=None)
    if aim is not None and not (extent[0] <= aim[0] <= extent[1] and extent[2] <= aim[1] <= extent[3]):
        raise r.fail("scene_center_m", f"must be [x, y] inside extent_m, got {aim.tolist()}")
    centre_xy = aim if aim is not None else np.array([extent[0] + extent[1], extent[2] + extent[3]]) / 2
    site_center = np.array([centre_xy[0], centre_xy[1], ground_z + 1.0])
    defaults = r.mapping(d.get("camera_defaults", {}), "camera_defaults", CAMERA_KEYS - {"id"})
    cameras = [
        parse_camera(r, c, f"cameras[{i}]", defaults, base_dir, site_center)
        for i, c in enumerate(r.seq(d.get("cameras"), "cameras"))
    ]
    if not cameras:
        raise r.fail("cameras", "needs at least one camera")
    occluders = [
        _parse_occluder(r, o, f"occluders[{i}]", i, ground_z)
        for i, o in enumerate(r.seq(d.get("occluders", []), "occluders"))
    ]
    targets = [
        _parse_target(r, t, f"targets[{i}]") for i, t in enumerate(r.seq(d.get("targets", []), "targets"))
    ]
    sc = Scenario(
        name=name, duration_s=duration, extent_m=extent, datum=datum, cameras=cameras, occluders=occluders,
        targets=targets, gps_units=parse_gps_units(r, d, base_dir, duration),
        entry_zones=_parse_entry_zones(r, d, ground_z),
        description=str(d.get("description", "")), seed=int(seed), ground_z_m=ground_z, source=source,
        scene_center_m=aim,
    )
    _cross_check(r, sc)
    return sc


def builtin_scenario_path(name: str) -> Path:
    """The file of a built-in scenario (ptz_core/scenarios/<name>.yaml, installed with the package)."""
    return SCENARIO_DIR / f"{name}.yaml"


def list_scenarios() -> list[str]:
    """Names of the built-in scenario files."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def load_scenario(name_or_path: str | Path = DEFAULT_SCENARIO, seed: int = 0) -> Scenario:
    """Load a built-in scenario by name (exercise, lab, hallway), ``generated:<args>``, or a YAML path.

    ``generated:cameras=8,targets=30,occluders=4,layout=ring`` calls generate_scenario.
    """
    s = str(name_or_path)
    if s.startswith("generated"):
        return generated_from_spec(s, seed)
    path = Path(s)
    if not path.suffix and not path.exists():
        path = builtin_scenario_path(s)
        if not path.is_file():
            raise ScenarioError(
                f"unknown scenario '{s}': built-ins are {list_scenarios()}, or give a YAML path"
            )
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path}: not valid YAML ({exc})") from None
    return scenario_from_dict(doc, source=str(path), seed=seed, base_dir=path.resolve().parent)
