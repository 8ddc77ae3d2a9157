"""Scenario worlds: cameras, occluders, targets with trajectories, GPS units, entry zones (issue 3).

A scenario is a YAML file a person can write (see ptz_core/scenarios/*.yaml for the built-in ones and
docs for the keys). ``load_scenario(name_or_path, seed)`` validates it and raises ScenarioError naming
the file, the key and the problem. Trajectories of any form (timed waypoints, a path walked at given
speeds with pauses, piecewise velocity) are converted to timed waypoints, so ground truth at any time is
a piecewise-linear interpolation (``Scenario.target_states``).

Built-ins: ``exercise`` (Ilie & Welch 2012 section 6.1.1, the project default), ``lab`` (section 6.2),
``hallway`` (Ilie, Welch & Macenko 2008 section 4.2); ``generate_scenario`` makes scale tests.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ptz_core.camera import FloatArray, PtzCamera, rotation_from_rpy
from ptz_core.measurement import DetectionModel

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
BUILTIN_SCENARIOS = ("exercise", "lab", "hallway")
DEFAULT_SCENARIO = "exercise"


class ScenarioError(ValueError):
    """A scenario file is malformed; the message names the file, the key and the problem."""


@dataclass
class CameraSpec:
    """One camera of a scenario: the geometric model plus the simulated sensor's behaviour."""

    model: PtzCamera
    frame_rate_hz: float = 15.0
    pixel_noise_px: float = 1.0
    detection: DetectionModel = field(default_factory=DetectionModel)
    initial_ptz: FloatArray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))  # pan, tilt, zoom

    @property
    def id(self) -> str:
        return self.model.camera_id


@dataclass
class BoxOccluder:
    """A static axis-aligned box (building, container, wall), map frame, m."""

    id: str
    min_m: FloatArray
    max_m: FloatArray


@dataclass
class TargetSpec:
    """A person: id, height and trajectory as timed ground-plane waypoints (K, 3) [t_s, x_m, y_m]."""

    id: str
    height_m: float
    waypoints: FloatArray
    role: str = ""
    leaves_at_end: bool = True  # absent after the last waypoint (else stays there until the end)

    @property
    def start_t_s(self) -> float:
        return float(self.waypoints[0, 0])

    @property
    def end_t_s(self) -> float:
        return float(self.waypoints[-1, 0])


@dataclass
class GpsUnitSpec:
    """A GPS receiver carried by a target (it reports the carrier's reference point, its centre)."""

    id: str
    target_id: str
    rate_hz: float = 1.0
    noise_std_m: float = 1.5  # horizontal, per axis
    vertical_noise_std_m: float = 3.0
    dropout_prob: float = 0.0


@dataclass
class EntryZone:
    """Where new targets may appear (surveyed by the planner)."""

    id: str
    center_m: FloatArray
    radius_m: float


@dataclass
class Scenario:
    """A complete simulated world (see module docstring)."""

    name: str
    duration_s: float
    extent_m: FloatArray  # (xmin, xmax, ymin, ymax)
    datum: FloatArray  # (lat_deg, lon_deg, alt_m)
    cameras: list[CameraSpec]
    occluders: list[BoxOccluder]
    targets: list[TargetSpec]
    gps_units: list[GpsUnitSpec]
    entry_zones: list[EntryZone]
    description: str = ""
    seed: int = 0
    ground_z_m: float = 0.0
    source: str = ""

    def __post_init__(self) -> None:
        self._build_tables()

    def _build_tables(self) -> None:
        self.occluder_min_m = np.array([o.min_m for o in self.occluders], dtype=float).reshape(-1, 3)
        self.occluder_max_m = np.array([o.max_m for o in self.occluders], dtype=float).reshape(-1, 3)
        self.target_ids = [t.id for t in self.targets]
        self.target_heights_m = np.array([t.height_m for t in self.targets], dtype=float)

    def camera(self, camera_id: str) -> CameraSpec:
        for c in self.cameras:
            if c.id == camera_id:
                return c
        raise KeyError(f"scenario '{self.name}' has no camera '{camera_id}' (has {self.camera_ids})")

    @property
    def camera_ids(self) -> list[str]:
        return [c.id for c in self.cameras]

    def target(self, target_id: str) -> TargetSpec:
        for t in self.targets:
            if t.id == target_id:
                return t
        raise KeyError(f"scenario '{self.name}' has no target '{target_id}'")

    def target_states(self, t_s: float) -> tuple[list[str], FloatArray, FloatArray]:
        """Ground truth at ``t_s``: (ids [M], positions_m (M, 3) of the centres, velocities_m_s (M, 3)).

        Targets not yet present or already gone are absent. Velocity is that of the current leg.
        """
        ids, pos, vel, _ = self.target_states_with_heights(t_s)
        return ids, pos, vel

    def target_states_with_heights(self, t_s: float) -> tuple[list[str], FloatArray, FloatArray, FloatArray]:
        """As target_states, plus heights_m (M,)."""
        ids: list[str] = []
        pos: list[FloatArray] = []
        vel: list[FloatArray] = []
        heights: list[float] = []
        for tg in self.targets:
            state = self._state(tg, t_s)
            if state is None:
                continue
            ids.append(tg.id)
            pos.append(state[0])
            vel.append(state[1])
            heights.append(tg.height_m)
        if not ids:
            return [], np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
        return ids, np.array(pos), np.array(vel), np.array(heights)

    def target_state(self, target_id: str, t_s: float) -> tuple[FloatArray, FloatArray] | None:
        """(position_m (3,), velocity_m_s (3,)) of one target at t_s, or None when it is absent."""
        return self._state(self.target(target_id), t_s)

    def _state(self, tg: TargetSpec, t_s: float) -> tuple[FloatArray, FloatArray] | None:
        wp = tg.waypoints
        t0, t1 = wp[0, 0], wp[-1, 0]
        if t_s < t0 or (tg.leaves_at_end and t_s > t1):
            return None
        if t_s >= t1 or len(wp) == 1:
            xy, v = wp[-1, 1:3] if t_s >= t1 else wp[0, 1:3], np.zeros(2)
        else:
            k = int(np.clip(np.searchsorted(wp[:, 0], t_s, side="right") - 1, 0, len(wp) - 2))
            dt = wp[k + 1, 0] - wp[k, 0]
            if dt > 0:
                v = (wp[k + 1, 1:3] - wp[k, 1:3]) / dt
                xy = wp[k, 1:3] + v * (t_s - wp[k, 0])
            else:
                v, xy = np.zeros(2), wp[k + 1, 1:3]
        return (np.array([xy[0], xy[1], self.ground_z_m + tg.height_m / 2.0]), np.array([v[0], v[1], 0.0]))


# ---------------------------------------------------------------------------------------------- parsing
class _Reader:
    """Typed access to a YAML mapping with errors that name the file and key path."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, problem: str) -> ScenarioError:
        return ScenarioError(f"{self.source}: {where}: {problem}")

    def mapping(self, value: Any, where: str, allowed: set[str] | None = None) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(where, f"expected a mapping, got {type(value).__name__}")
        if allowed is not None:
            unknown = sorted(set(value) - allowed)
            if unknown:
                raise self.fail(where, f"unknown key(s) {unknown}; allowed: {sorted(allowed)}")
        return value

    def seq(self, value: Any, where: str) -> list[Any]:
        if not isinstance(value, list):
            raise self.fail(where, f"expected a list, got {type(value).__name__}")
        return value

    def num(
        self,
        d: dict,
        key: str,
        where: str,
        default: Any = ...,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
    ) -> float:
        if key not in d:
            if default is ...:
                raise self.fail(where, f"missing key '{key}'")
            return default
        v = d[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise self.fail(f"{where}.{key}", f"expected a finite number, got {v!r}")
        v = float(v)
        if lo is not None and (v < lo or (lo_open and v <= lo)):
            raise self.fail(f"{where}.{key}", f"must be {'>' if lo_open else '>='} {lo}, got {v}")
        if hi is not None and v > hi:
            raise self.fail(f"{where}.{key}", f"must be <= {hi}, got {v}")
        return v

    def vec(self, d: dict, key: str, where: str, n: int | tuple[int, ...], default: Any = ...) -> FloatArray:
        if key not in d:
            if default is ...:
                raise self.fail(where, f"missing key '{key}'")
            return default
        v = d[key]
        ns = (n,) if isinstance(n, int) else n
        try:
            arr = np.asarray(v, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise self.fail(f"{where}.{key}", f"expected a list of numbers, got {v!r}") from None
        if arr.size not in ns or not np.all(np.isfinite(arr)):
            raise self.fail(
                f"{where}.{key}", f"expected {' or '.join(map(str, ns))} finite numbers, got {v!r}"
            )
        return arr

    def string(self, d: dict, key: str, where: str, default: Any = ...) -> str:
        if key not in d:
            if default is ...:
                raise self.fail(where, f"missing key '{key}'")
            return default
        v = d[key]
        if not isinstance(v, (str, int)) or isinstance(v, bool) or str(v) == "":
            raise self.fail(f"{where}.{key}", f"expected a non-empty string, got {v!r}")
        return str(v)

    def boolean(self, d: dict, key: str, where: str, default: bool) -> bool:
        v = d.get(key, default)
        if not isinstance(v, bool):
            raise self.fail(f"{where}.{key}", f"expected true or false, got {v!r}")
        return v


_CAMERA_KEYS = {
    "id", "position_m", "mount_rpy_deg", "mount_yaw_toward_m", "calibration", "calibrated_zoom",
    "image_size_px", "max_hfov_deg", "pan_limits_deg", "tilt_limits_deg", "zoom_limits",
    "max_pan_speed_deg_s", "max_tilt_speed_deg_s", "zoom_speed_per_s", "frame_rate_hz", "pixel_noise_px",
    "distortion", "initial_ptz", "detection",
}  # fmt: skip
_DETECTION_KEYS = {f.name for f in fields(DetectionModel)}
_TOP_KEYS = {
    "name", "description", "duration_s", "extent_m", "datum", "ground_z_m", "camera_defaults", "cameras",
    "occluders", "targets", "gps_units", "gps_defaults", "entry_zones",
}  # fmt: skip


def _parse_camera(
    r: _Reader, raw: Any, where: str, defaults: dict, base_dir: Path, site_center: FloatArray
) -> CameraSpec:
    spec = dict(defaults)
    spec.update(r.mapping(raw, where, _CAMERA_KEYS))
    r.mapping(spec, where, _CAMERA_KEYS)
    cid = r.string(spec, "id", where)
    pos = r.vec(spec, "position_m", where, 3, default=None)
    kwargs: dict[str, Any] = {}
    if "mount_rpy_deg" in spec and "mount_yaw_toward_m" in spec:
        raise r.fail(where, "give mount_rpy_deg or mount_yaw_toward_m, not both")
    R = None
    if "mount_rpy_deg" in spec:
        R = rotation_from_rpy(*np.radians(r.vec(spec, "mount_rpy_deg", where, 3)))
    elif "mount_yaw_toward_m" in spec:
        if pos is None:
            raise r.fail(where, "mount_yaw_toward_m needs position_m")
        toward = r.vec(spec, "mount_yaw_toward_m", where, (2, 3))
        d = toward[:2] - pos[:2]
        if np.hypot(*d) < 1e-9:
            raise r.fail(f"{where}.mount_yaw_toward_m", "must differ from the camera position")
        R = rotation_from_rpy(0.0, 0.0, float(np.arctan2(d[1], d[0])))
    if "pan_limits_deg" in spec:
        kwargs["pan_limits_rad"] = np.radians(r.vec(spec, "pan_limits_deg", where, 2))
    if "tilt_limits_deg" in spec:
        kwargs["tilt_limits_rad"] = np.radians(r.vec(spec, "tilt_limits_deg", where, 2))
    if "zoom_limits" in spec:
        kwargs["zoom_limits"] = r.vec(spec, "zoom_limits", where, 2)
    if "max_pan_speed_deg_s" in spec:
        kwargs["max_pan_speed_rad_s"] = np.radians(
            r.num(spec, "max_pan_speed_deg_s", where, lo=0, lo_open=True)
        )
    if "max_tilt_speed_deg_s" in spec:
        kwargs["max_tilt_speed_rad_s"] = np.radians(
            r.num(spec, "max_tilt_speed_deg_s", where, lo=0, lo_open=True)
        )
    if "zoom_speed_per_s" in spec:
        kwargs["zoom_speed_per_s"] = r.num(spec, "zoom_speed_per_s", where, lo=0, lo_open=True)
    try:
        if "calibration" in spec:
            from ptz_core.calibration import CalibrationError, camera_from_calibration, load_calibration

            path = Path(r.string(spec, "calibration", where))
            path = path if path.is_absolute() else base_dir / path
            try:
                calib = load_calibration(path)
                model = camera_from_calibration(
                    calib,
                    cid,
                    calibrated_zoom=r.num(spec, "calibrated_zoom", where, 1.0, lo=1.0),
                    position_m=pos,
                    R_map_mount=R,
                    **kwargs,
                )
            except CalibrationError as exc:
                raise r.fail(f"{where}.calibration", str(exc)) from None
        else:
            if pos is None:
                raise r.fail(where, "missing key 'position_m' (or a calibration with rvec/tvec)")
            if "image_size_px" in spec:
                w, h = r.vec(spec, "image_size_px", where, 2)
                kwargs["width_px"], kwargs["height_px"] = int(w), int(h)
            if "max_hfov_deg" in spec:
                kwargs["max_hfov_deg"] = r.num(spec, "max_hfov_deg", where, lo=0, hi=179, lo_open=True)
            if "distortion" in spec:
                kwargs["distortion"] = r.vec(spec, "distortion", where, (4, 5))
            model = PtzCamera(cid, position_m=pos, R_map_mount=np.eye(3) if R is None else R, **kwargs)
    except ValueError as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise r.fail(where, str(exc)) from None
    rate = r.num(spec, "frame_rate_hz", where, 15.0, lo=0.1, hi=240.0)
    noise = r.num(spec, "pixel_noise_px", where, 1.0, lo=0.0)
    det_raw = r.mapping(spec.get("detection", {}), f"{where}.detection", _DETECTION_KEYS)
    det_kwargs = {}
    for k in det_raw:
        if k == "dynamic_occlusion":
            det_kwargs[k] = r.boolean(det_raw, k, f"{where}.detection", True)
        else:
            det_kwargs[k] = r.num(det_raw, k, f"{where}.detection", lo=0.0)
    det_kwargs.setdefault("base_noise_px", noise)
    try:
        detection = DetectionModel(**det_kwargs)
    except ValueError as exc:
        raise r.fail(f"{where}.detection", str(exc)) from None
    if "initial_ptz" in spec:
        ip = r.mapping(spec["initial_ptz"], f"{where}.initial_ptz", {"pan_deg", "tilt_deg", "zoom"})
        init = np.array(
            [
                np.radians(r.num(ip, "pan_deg", f"{where}.initial_ptz", 0.0)),
                np.radians(r.num(ip, "tilt_deg", f"{where}.initial_ptz", 0.0)),
                r.num(ip, "zoom", f"{where}.initial_ptz", 1.0, lo=1.0),
            ]
        )
    else:
        pan, tilt = model.look_at(site_center)
        init = np.array([float(pan), float(tilt), float(model.zoom_limits[0])])
    p, t, z = model.clip_setting(*init)
    return CameraSpec(
        model=model,
        frame_rate_hz=rate,
        pixel_noise_px=noise,
        detection=detection,
        initial_ptz=np.array([float(p), float(t), float(z)]),
    )


def _parse_occluder(r: _Reader, raw: Any, where: str, k: int, ground_z: float) -> BoxOccluder:
    d = r.mapping(raw, where, {"id", "min_m", "max_m", "center_m", "size_m", "height_m"})
    oid = r.string(d, "id", where, f"occluder{k + 1}")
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


def _parse_target(r: _Reader, raw: Any, where: str) -> TargetSpec:
    d = r.mapping(
        raw,
        where,
        {
            "id",
            "height_m",
            "role",
            "waypoints",
            "path",
            "speed_m_s",
            "speeds_m_s",
            "start_t_s",
            "start_m",
            "segments",
            "leaves_at_end",
        },
    )
    tid = r.string(d, "id", where)
    height = r.num(d, "height_m", where, 1.75, lo=0.3, hi=2.5)
    forms = [k for k in ("waypoints", "path", "segments") if k in d]
    if len(forms) != 1:
        raise r.fail(where, "give exactly one trajectory: waypoints, path (+ speed_m_s) or segments")
    form = forms[0]
    if form == "waypoints":
        rows = r.seq(d["waypoints"], f"{where}.waypoints")
        wp = []
        for i, row in enumerate(rows):
            arr = r.vec({"w": row}, "w", f"{where}.waypoints[{i}]", 3)
            wp.append(arr)
        wp = np.array(wp).reshape(-1, 3)
        if len(wp) == 0:
            raise r.fail(f"{where}.waypoints", "needs at least one [t_s, x_m, y_m]")
        if np.any(np.diff(wp[:, 0]) < 0):
            raise r.fail(f"{where}.waypoints", "times must not decrease")
    elif form == "path":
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
        wp = np.array(wp)
    else:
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
        wp = np.array(wp)
    role = str(d.get("role", ""))
    return TargetSpec(tid, height, wp, role, r.boolean(d, "leaves_at_end", where, True))


def scenario_from_dict(
    doc: Any, source: str = "<dict>", seed: int = 0, base_dir: Path | None = None
) -> Scenario:
    """Validate a parsed scenario document and build the Scenario (errors name source and key)."""
    r = _Reader(source)
    d = r.mapping(doc, "top level", _TOP_KEYS)
    name = r.string(d, "name", "top level", Path(source).stem)
    duration = r.num(d, "duration_s", "top level", lo=0.0, lo_open=True)
    extent = r.vec(d, "extent_m", "top level", 4)
    if extent[1] <= extent[0] or extent[3] <= extent[2]:
        raise r.fail("extent_m", f"must be [xmin, xmax, ymin, ymax] with max > min, got {extent.tolist()}")
    datum = r.vec(d, "datum", "top level", 3)
    if not (-90 <= datum[0] <= 90 and -180 <= datum[1] <= 180):
        raise r.fail("datum", f"must be [lat_deg, lon_deg, alt_m], got {datum.tolist()}")
    ground_z = r.num(d, "ground_z_m", "top level", 0.0)
    base_dir = base_dir if base_dir is not None else Path(source).resolve().parent
    site_center = np.array([(extent[0] + extent[1]) / 2, (extent[2] + extent[3]) / 2, ground_z + 1.0])
    defaults = r.mapping(d.get("camera_defaults", {}), "camera_defaults", _CAMERA_KEYS - {"id"})
    cameras = [
        _parse_camera(r, c, f"cameras[{i}]", defaults, base_dir, site_center)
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
    gdef = r.mapping(
        d.get("gps_defaults", {}),
        "gps_defaults",
        {"rate_hz", "noise_std_m", "vertical_noise_std_m", "dropout_prob"},
    )
    gps = []
    for i, g in enumerate(r.seq(d.get("gps_units", []), "gps_units")):
        w = f"gps_units[{i}]"
        gd = dict(gdef)
        gd.update(
            r.mapping(
                g, w, {"id", "target_id", "rate_hz", "noise_std_m", "vertical_noise_std_m", "dropout_prob"}
            )
        )
        gps.append(
            GpsUnitSpec(
                id=r.string(gd, "id", w),
                target_id=r.string(gd, "target_id", w),
                rate_hz=r.num(gd, "rate_hz", w, 1.0, lo=0.0, hi=100.0, lo_open=True),
                noise_std_m=r.num(gd, "noise_std_m", w, 1.5, lo=0.0),
                vertical_noise_std_m=r.num(gd, "vertical_noise_std_m", w, 3.0, lo=0.0),
                dropout_prob=r.num(gd, "dropout_prob", w, 0.0, lo=0.0, hi=1.0),
            )
        )
    zones = []
    for i, z in enumerate(r.seq(d.get("entry_zones", []), "entry_zones")):
        w = f"entry_zones[{i}]"
        zd = r.mapping(z, w, {"id", "center_m", "radius_m"})
        c = r.vec(zd, "center_m", w, (2, 3))
        c3 = np.array([c[0], c[1], c[2] if c.size == 3 else ground_z])
        zones.append(
            EntryZone(r.string(zd, "id", w, f"zone{i + 1}"), c3, r.num(zd, "radius_m", w, lo=0, lo_open=True))
        )
    # cross-checks
    for kind, items in (
        ("cameras", cameras),
        ("targets", targets),
        ("gps_units", gps),
        ("occluders", occluders),
        ("entry_zones", zones),
    ):
        ids = [it.id for it in items]
        dup = sorted({i for i in ids if ids.count(i) > 1})
        if dup:
            raise r.fail(kind, f"duplicate id(s) {dup}")
    tids = {t.id for t in targets}
    for i, g in enumerate(gps):
        if g.target_id not in tids:
            raise r.fail(
                f"gps_units[{i}].target_id", f"unknown target '{g.target_id}' (targets: {sorted(tids)})"
            )
    for i, c in enumerate(cameras):
        p = c.model.position_m
        for o in occluders:
            if np.all(p > o.min_m) and np.all(p < o.max_m):
                raise r.fail(f"cameras[{i}].position_m", f"camera '{c.id}' is inside occluder '{o.id}'")
    return Scenario(
        name=name,
        duration_s=duration,
        extent_m=extent,
        datum=datum,
        cameras=cameras,
        occluders=occluders,
        targets=targets,
        gps_units=gps,
        entry_zones=zones,
        description=str(d.get("description", "")),
        seed=int(seed),
        ground_z_m=ground_z,
        source=source,
    )


def builtin_scenario_path(name: str) -> Path:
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
        kwargs: dict[str, Any] = {}
        if ":" in s:
            for part in s.split(":", 1)[1].split(","):
                if not part.strip():
                    continue
                k, _, v = part.partition("=")
                k = {"cameras": "n_cameras", "targets": "n_targets", "occluders": "n_occluders"}.get(
                    k.strip(), k.strip()
                )
                if k not in ("n_cameras", "n_targets", "n_occluders", "layout", "duration_s"):
                    raise ScenarioError(f"{s}: unknown generator argument '{k}'")
                kwargs[k] = v.strip() if k == "layout" else float(v) if k == "duration_s" else int(v)
        return generate_scenario(seed=seed, **kwargs)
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


def generate_scenario(
    n_cameras: int = 8,
    n_targets: int = 30,
    n_occluders: int = 4,
    layout: str = "ring",
    seed: int = 0,
    duration_s: float = 120.0,
    size_m: float = 60.0,
) -> Scenario:
    """A scale-test world: N cameras on a ring (poles around the site) or a grid (ceiling-like), M
    targets doing bounded random walks (new heading every 2-6 s, 0.5-1.8 m/s), K random boxes."""
    if layout not in ("ring", "grid"):
        raise ScenarioError(f"generate_scenario: layout must be 'ring' or 'grid', got {layout!r}")
    if n_cameras < 1 or n_targets < 0 or n_occluders < 0:
        raise ScenarioError("generate_scenario: need n_cameras >= 1, n_targets >= 0, n_occluders >= 0")
    rng = np.random.default_rng(seed)
    half = size_m / 2.0
    centre = np.array([0.0, 0.0, 1.0])
    cams = []
    if layout == "ring":
        for i in range(n_cameras):
            a = 2 * np.pi * i / n_cameras
            p = np.array([1.1 * half * np.cos(a), 1.1 * half * np.sin(a), 8.0])
            cams.append(
                PtzCamera(
                    f"cam{i + 1}",
                    p,
                    rotation_from_rpy(0, 0, a + np.pi),
                    pan_limits_rad=np.radians([-170, 170]),
                )
            )
    else:
        g = int(np.ceil(np.sqrt(n_cameras)))
        xs = np.linspace(-half, half, g + 2)[1:-1]
        for i in range(n_cameras):
            p = np.array([xs[i % g], xs[i // g], 10.0])
            cams.append(PtzCamera(f"cam{i + 1}", p, tilt_limits_rad=np.radians([-90, 0])))
    cameras = []
    for c in cams:
        pan, tilt = c.look_at(centre)
        cameras.append(CameraSpec(c, initial_ptz=np.array([*c.clip_setting(pan, tilt, 1.0)], dtype=float)))
    occ = []
    for k in range(n_occluders):
        c = rng.uniform(-0.6 * half, 0.6 * half, 2)
        s = rng.uniform(2.0, 10.0, 2)
        h = rng.uniform(2.0, 6.0)
        occ.append(BoxOccluder(f"box{k + 1}", np.array([*(c - s / 2), 0.0]), np.array([*(c + s / 2), h])))
    targets = []
    for m in range(n_targets):
        t = 0.0
        p = rng.uniform(-0.8 * half, 0.8 * half, 2)
        wp = [[t, *p]]
        while t < duration_s:
            dt = rng.uniform(2.0, 6.0)
            speed = rng.uniform(0.5, 1.8)
            a = rng.uniform(0, 2 * np.pi)
            q = p + speed * dt * np.array([np.cos(a), np.sin(a)])
            q = np.clip(q, -0.9 * half, 0.9 * half)
            t += dt
            wp.append([t, *q])
            p = q
        targets.append(TargetSpec(f"t{m + 1}", float(rng.uniform(1.5, 1.95)), np.array(wp), "walker", False))
    gps = [GpsUnitSpec(f"gps_{t.id}", t.id) for t in targets]
    zones = [EntryZone("edge_w", np.array([-half, 0.0, 0.0]), 5.0)]
    return Scenario(
        name=f"generated_{layout}_{n_cameras}c_{n_targets}t_{n_occluders}o",
        duration_s=duration_s,
        extent_m=np.array([-half - 10, half + 10, -half - 10, half + 10]),
        datum=np.array([40.0, -75.0, 0.0]),
        cameras=cameras,
        occluders=occ,
        targets=targets,
        gps_units=gps,
        entry_zones=zones,
        description="generated scale test",
        seed=seed,
        source="generated",
    )
