"""The scenario world model: cameras, occluders, targets with trajectories, GPS units, entry zones.

Trajectories of any form are stored as timed ground-plane waypoints, so ground truth at any time is a
piecewise-linear interpolation (``Scenario.target_states``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ptz_core.camera import FloatArray, PtzCamera
from ptz_core.gps import GpsErrorModel, RecordedTrack
from ptz_core.measurement import DetectionModel
from ptz_core.occlusion import StaticOccluders


class ScenarioError(ValueError):
    """A scenario file is malformed; the message names the file, the key and the problem."""


class ScenarioWarning(UserWarning):
    """A scenario loads but something in it is probably not what was meant (file, key, problem)."""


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
        """The camera's id (its model's camera_id)."""
        return self.model.camera_id


@dataclass
class BoxOccluder:
    """A static axis-aligned box (building, container, wall), map frame, m."""

    id: str
    min_m: FloatArray
    max_m: FloatArray

    @property
    def footprint_m(self) -> FloatArray:
        """Ground outline (4, 2), counter-clockwise (for drawing; the occlusion test uses the box)."""
        (x0, y0), (x1, y1) = self.min_m[:2], self.max_m[:2]
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


@dataclass
class PolygonOccluder:
    """A building: a ground footprint polygon (N, 2), counter-clockwise and simple, any shape, extruded
    from z_min_m to z_max_m (map frame, m)."""

    id: str
    footprint_m: FloatArray
    z_min_m: float
    z_max_m: float

    @property
    def min_m(self) -> FloatArray:
        """Bounding box corner (3,)."""
        return np.array([*self.footprint_m.min(axis=0), self.z_min_m])

    @property
    def max_m(self) -> FloatArray:
        """Bounding box corner (3,)."""
        return np.array([*self.footprint_m.max(axis=0), self.z_max_m])


@dataclass
class TargetSpec:
    """A person: id, height and trajectory as timed ground-plane waypoints (K, 3) [t_s, x_m, y_m];
    absent_s (A, 2) [from_s, to_s) intervals in which the person has left the site (and comes back)."""

    id: str
    height_m: float
    waypoints: FloatArray
    role: str = ""
    leaves_at_end: bool = True  # absent after the last waypoint (else stays there until the end)
    absent_s: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))

    def absent_at(self, t_s: float) -> bool:
        """True inside one of the absence intervals [from_s, to_s)."""
        a = self.absent_s
        return bool(a.size and np.any((a[:, 0] <= t_s) & (t_s < a[:, 1])))

    @property
    def start_t_s(self) -> float:
        """Time of the first waypoint, s (the target appears)."""
        return float(self.waypoints[0, 0])

    @property
    def end_t_s(self) -> float:
        """Time of the last waypoint, s."""
        return float(self.waypoints[-1, 0])


@dataclass
class GpsUnitSpec:
    """A GPS receiver carried by a target (it reports the carrier's reference point, its centre), or one
    that replays a recorded track (``recorded``; target_id "" when it stands alone: no ground truth).

    A simulated unit's errors beyond its white noise are ``errors`` (ptz_core.gps); a recorded unit's
    rate_hz and noise are its track's mean rate and stated horizontal sigma (what the planner expects)."""

    id: str
    target_id: str
    rate_hz: float = 1.0
    noise_std_m: float = 1.5  # horizontal, per axis
    vertical_noise_std_m: float = 3.0
    dropout_prob: float = 0.0
    errors: GpsErrorModel = field(default_factory=GpsErrorModel)
    recorded: RecordedTrack | None = None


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
    datum: FloatArray | None  # (lat_deg, lon_deg, alt_m); None: a site that is not geo-registered
    cameras: list[CameraSpec]
    occluders: list[BoxOccluder | PolygonOccluder]
    targets: list[TargetSpec]
    gps_units: list[GpsUnitSpec]
    entry_zones: list[EntryZone]
    description: str = ""
    seed: int = 0
    ground_z_m: float = 0.0
    source: str = ""
    scene_center_m: FloatArray | None = None  # (x, y) where fixed cameras aim (None: the extent's centre)

    def __post_init__(self) -> None:
        self._build_tables()

    def _build_tables(self) -> None:
        """The occluders' solids and the targets' arrays that the per-frame code reads."""
        self.static_occluders = StaticOccluders.from_boxes(self.occluders)
        self.target_ids = [t.id for t in self.targets]
        self.target_heights_m = np.array([t.height_m for t in self.targets], dtype=float)

    def camera(self, camera_id: str) -> CameraSpec:
        """The camera with this id (KeyError naming the scenario's cameras otherwise)."""
        for c in self.cameras:
            if c.id == camera_id:
                return c
        raise KeyError(f"scenario '{self.name}' has no camera '{camera_id}' (has {self.camera_ids})")

    @property
    def camera_ids(self) -> list[str]:
        """Ids of the cameras, in scenario order."""
        return [c.id for c in self.cameras]

    def target(self, target_id: str) -> TargetSpec:
        """The target with this id (KeyError otherwise)."""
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
        """(centre (3,), velocity (3,)) of a target at t_s by linear interpolation of its waypoints."""
        wp = tg.waypoints
        t0, t1 = wp[0, 0], wp[-1, 0]
        if t_s < t0 or (tg.leaves_at_end and t_s > t1) or tg.absent_at(t_s):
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
