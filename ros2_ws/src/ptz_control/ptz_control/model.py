"""Core data types of the planner (ROS-free): configuration, ROI estimates, camera states, plans.

Time is discretised in planning cycles ("ticks") of ``PlannerConfig.dt_s`` seconds (Ilie & Welch 2012
section 4: one complete optimisation per 1 s cycle).  Tick 0 is the cycle's start time; the metric
evaluates ticks 1 .. H (H = ``horizon_steps``).  A plan step occupies a transition [transition_start,
dwell_start) and a dwell [dwell_start, dwell_end) in ticks; the camera captures at the dwell's ticks.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from ptz_core.measurement import DetectionModel
from ptz_core.motion import MotionModel
from ptz_core.occlusion import StaticOccluders
from ptz_core.parameters import load_schema

PURPOSE_CAPTURE = 0
PURPOSE_SURVEY = 1
PURPOSE_PARK = 2

SETTING_TOL = np.array([1e-3, 1e-3, 1e-2])  # pan rad, tilt rad, zoom: "the same setting"


#: the site's static occluders (boxes and extruded polygon footprints) with their one segment test
Occluders = StaticOccluders


#: the planner node's parameters (params/planner.yaml): every PlannerConfig default is declared there
PARAMS = load_schema("ptz_control", "planner")
_d = PARAMS.default
#: PlannerConfig fields whose parameter has another name
FIELD_PARAMS = {"dt_s": "cycle_period_s"}
#: the metric's DetectionModel fields that are parameters ``detection_<field>`` (the others, false
#: positives, visibility ramp, sensor and focus noise, are not part of the planner's metric)
DETECTION_PARAMS = ("p_detect_max", "min_height_px", "full_height_px", "base_noise_px",
                    "distance_noise_px2_per_m2")
SEARCH_MODES = PARAMS["search_mode"].choices or ()


def _detection(values: Mapping[str, Any]) -> DetectionModel:
    return DetectionModel(**{f: values[f"detection_{f}"] for f in DETECTION_PARAMS})


def _motion(values: Mapping[str, Any]) -> MotionModel:
    # PV: the tracks' state (TrackArray: position, velocity, 6x6 covariance) is what the metric predicts
    return MotionModel("PV", q=values["motion_q"])


@dataclass
class PlannerConfig:
    """Tunables of the Ilie-Welch planner; each default is its parameter's (params/planner.yaml, the
    paper's values where it gives them), ``from_params`` maps the node's values."""

    dt_s: float = _d("cycle_period_s")  # planning cycle (section 4)
    horizon_steps: int = _d("horizon_steps")  # H, 10-28 in section 6.1.2
    min_dwell_steps: int = _d("min_dwell_steps")  # c.UninterruptibleDwellDuration (ticks)
    max_dwell_steps: int = _d("max_dwell_steps")  # longest capture explored ("predefined number of seconds")
    occlusion_threshold: float = _d("occlusion_threshold")  # section 6.1.1
    # measurement model shared with the simulator (ptz_core.measurement): ms ramps with the person's
    # apparent height (Eq. 30-31), R grows with distance (section 3.1.2, the 2008 paper's factors)
    detection: DetectionModel = field(default_factory=lambda: _detection(PARAMS.defaults()))
    person_height_m: float = _d("person_height_m")
    fov_margin: float = _d("fov_margin")  # fractional FoV margin of ComputeSettings (Algorithm 8)
    # D of Algorithm 2 (the paper varied it over 2.5-25 m without a default).  Agencies are exclusive
    # (one camera, one agency), so D must let several cameras share a group: 90 deg cameras 30-80 m
    # away see about 60 m (docs/planner.md shows what smaller D does)
    cluster_diameter_m: float = _d("cluster_diameter_m")
    cluster_hysteresis: float = _d("cluster_hysteresis")  # an agency splits only beyond D (1 + hysteresis)
    # IsClose(): cameras farther than this from an agency are not tried
    max_range_m: float = _d("max_range_m")
    search_mode: str = _d("search_mode")
    selective_choices: int = _d("selective_choices")  # first-step end choices per camera (spread subset)
    selective_keeps: int = _d("selective_keeps")  # lengths of keeping the current settings (spread subset)
    selective_rounds: int = _d("selective_rounds")  # coordinate-descent rounds (stops when no gain)
    selective_seed_choices: int = _d("selective_seed_choices")  # choices per camera whose combinations
    #   are all tried (Algorithm 6's backtracking over a small set) before the coordinate descent
    selective_seed_plans: int = _d("selective_seed_plans")  # at most this many seed combinations per agency
    max_exhaustive_plans: int = _d("max_exhaustive_plans")  # more combinations fall back to selective
    budget_s: float = _d("budget_s")  # per-cycle compute budget; over it, cheaper modes are used
    global_period_cycles: int = _d("global_period_cycles")  # global assignment every N cycles (section 4)
    switch_margin: float = _d("switch_margin")  # a camera changes agency only for a relative gain above this
    max_agencies_per_camera: int = _d("max_agencies_per_camera")  # IsClose(): the nearest few agencies
    # share of budget_s global assignment may use
    global_budget_fraction: float = _d("global_budget_fraction")
    motion: MotionModel = field(default_factory=lambda: _motion(PARAMS.defaults()))
    chunk_plans: int = _d("chunk_plans")  # metric batch size (memory vs overhead)
    # lazy planning (section 4.3, ptz_control.ilie_welch.lazy): a camera's keep-or-transition decision
    # is made at the first cycle of its planning step and left in place until it is due again; False
    # re-decides every camera Algorithm 3 finds available at every cycle (docs/planner.md compares both)
    lazy: bool = _d("lazy")
    # camera frames a dwelling camera delivers per planning cycle (frame rate x dt_s).  Each frame
    # detects the person independently with ms, so the cycle's measurement succeeds when any frame
    # does, ms_c = 1 - (1 - ms)^n, and then averages the E[k | k >= 1] = n ms / ms_c detections
    # (R divided by that).  1: the paper's one measurement per cycle (Eq. 30-31).  Counting every
    # frame makes wide views worth much more: a person detected in few frames is still seen each cycle.
    frames_per_cycle: int = _d("frames_per_cycle")

    @classmethod
    def from_params(cls, values: Mapping[str, Any]) -> PlannerConfig:
        """The planner node's parameter values (every one of params/planner.yaml) -> PlannerConfig;
        max_dwell_steps is raised to min_dwell_steps. ValueError for values that do not fit together."""
        kw = {f.name: values[FIELD_PARAMS.get(f.name, f.name)] for f in fields(cls)
              if f.name not in ("detection", "motion")}
        kw["max_dwell_steps"] = max(kw["max_dwell_steps"], kw["min_dwell_steps"])
        return cls(detection=_detection(values), motion=_motion(values), **kw)

    def __post_init__(self) -> None:
        if self.search_mode not in SEARCH_MODES:
            raise ValueError(f"search_mode must be one of {SEARCH_MODES}, got {self.search_mode!r}")
        if self.horizon_steps < 1 or self.dt_s <= 0:
            raise ValueError("horizon_steps >= 1 and dt_s > 0 required")
        if self.min_dwell_steps < 1 or self.max_dwell_steps < self.min_dwell_steps:
            raise ValueError("need 1 <= min_dwell_steps <= max_dwell_steps")
        if int(self.frames_per_cycle) != self.frames_per_cycle or self.frames_per_cycle < 1:
            raise ValueError(f"frames_per_cycle must be an integer >= 1, got {self.frames_per_cycle!r}")

    def with_(self, **kw: Any) -> PlannerConfig:
        """A copy with some fields changed."""
        return replace(self, **kw)


@dataclass(frozen=True)
class ROIEstimate:
    """A region of interest: the tracker's current estimate of one person (or a static entry zone).

    x (n,) state [x, y, z, vx, vy, vz] (m, m/s) of the person's centre; P (n, n) its covariance.
    importance is u_r of Eq. 32; gps_period_steps > 0 adds a 3D GPS measurement every that many
    ticks (section 6.1.1, "incorporated directly into the metric") with noise gps_sigma_m.
    """

    id: str
    x: np.ndarray
    P: np.ndarray
    importance: float = 1.0
    gps_period_steps: int = 0
    gps_sigma_m: float = 3.0
    static: bool = False  # entry-zone ROI (section 5.4): no motion prediction beyond its model
    gps_vertical_sigma_m: float | None = None  # GPS altitude noise (None: same as horizontal)


@dataclass(frozen=True)
class CameraState:
    """What a camera reports: its current setting and whether it is mid-transition."""

    camera_id: str
    pan_rad: float
    tilt_rad: float
    zoom: float
    transitioning: bool = False
    time_to_goal_s: float = 0.0
    goal: tuple[float, float, float] | None = None

    @property
    def setting(self) -> np.ndarray:
        return np.array([self.pan_rad, self.tilt_rad, self.zoom])


def setting_tuple(setting: Iterable[Any]) -> tuple[float, float, float]:
    """(pan_rad, tilt_rad, zoom) as floats from any 3-sequence (ValueError otherwise)."""
    pan, tilt, zoom = (float(v) for v in setting)
    return pan, tilt, zoom


@dataclass(frozen=True)
class Step:
    """One planning step: transition [transition_start, dwell_start), dwell [dwell_start, dwell_end)."""

    transition_start: int
    dwell_start: int
    dwell_end: int
    pan_rad: float
    tilt_rad: float
    zoom: float
    agency_id: str | None = None
    purpose: int = PURPOSE_CAPTURE

    @property
    def setting(self) -> np.ndarray:
        return np.array([self.pan_rad, self.tilt_rad, self.zoom])

    def shifted(self, ticks: int) -> Step:
        return replace(
            self,
            transition_start=self.transition_start - ticks,
            dwell_start=self.dwell_start - ticks,
            dwell_end=self.dwell_end - ticks,
        )


@dataclass(frozen=True)
class TimedStep:
    """A plan step placed on the clock: the head's goal and its phase boundaries, s."""

    goal_ptz: np.ndarray  # (3,) pan_rad, tilt_rad, zoom
    transition_start_s: float
    dwell_start_s: float
    dwell_end_s: float


def timed_step(step: Step, cycle_t_s: float, dt_s: float) -> TimedStep:
    """A step of the plan made at cycle time ``cycle_t_s`` -> the times its command carries (ticks
    before the cycle, e.g. a step that started earlier, count as the cycle's start).  Shared by the
    planner node's PtzCommand and the in-process runner's head command."""
    return TimedStep(step.setting, cycle_t_s + max(step.transition_start, 0) * dt_s,
                     cycle_t_s + max(step.dwell_start, 0) * dt_s, cycle_t_s + max(step.dwell_end, 0) * dt_s)


@dataclass(frozen=True)
class CameraPlan:
    """The plan of one camera up to the horizon: consecutive steps."""

    camera_id: str
    agency_id: str | None
    steps: tuple[Step, ...]

    def timeline(self, horizon_steps: int, hold_setting: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Settings (H, 3) [pan, tilt, zoom] and capture flags (H,) at ticks 1..H.

        Ticks not covered by any step hold ``hold_setting`` (or the last step's setting) and capture:
        a camera that is not moving still measures what it sees.
        """
        H = horizon_steps
        settings = np.empty((H, 3))
        settings[:] = hold_setting
        capture = np.ones(H, dtype=bool)
        for s in self.steps:  # tick t is row t - 1
            lo, hi = max(s.transition_start - 1, 0), max(s.dwell_start - 1, 0)
            if hi > lo:
                capture[lo:hi] = False  # transitioning: transition_start <= t < dwell_start
            settings[hi:] = (s.pan_rad, s.tilt_rad, s.zoom)  # t >= dwell_start
        return settings, capture

    def shifted(self, ticks: int) -> CameraPlan:
        """The same plan seen one or more cycles later (ticks relative to the new cycle start)."""
        return CameraPlan(self.camera_id, self.agency_id, tuple(s.shifted(ticks) for s in self.steps))

    def step_at(self, tick: int) -> Step | None:
        """The step whose transition or dwell contains ``tick``."""
        for s in self.steps:
            if s.transition_start <= tick < s.dwell_end:
                return s
        return None


@dataclass
class AgencyInfo:
    """An agency (section 4.2): ROIs planned together, and the cameras assigned to them."""

    id: str
    members: list[str]
    camera_ids: list[str] = field(default_factory=list)
    centroid_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    diameter_m: float = 0.0


@dataclass
class PlanResult:
    """Outcome of one planning cycle."""

    t_s: float
    plans: dict[str, CameraPlan]
    agencies: list[AgencyInfo]
    metric: float
    policy: str = "ilie_welch"
    mode_requested: str = "none"  # a search mode of SEARCH_MODES, or "none" (a policy that does not search)
    mode_used: str = "none"
    budget_fallback: bool = False
    global_assignment_ran: bool = False
    plans_evaluated: int = 0
    compute_time_s: float = 0.0
    commands: dict[str, Step] = field(default_factory=dict)  # steps whose transition starts now
    agency_metrics: dict[str, float] = field(default_factory=dict)
    # Metric(A, P) = sum over agencies of Metric({a}, P_a), what global assignment and local planning
    # minimise (only an agency's cameras count for it); ``metric`` counts every camera for every ROI
    objective: float = float("nan")
    # cameras whose first planning step local planning explored this cycle (Algorithms 5-7); with
    # PlannerConfig.lazy the others left their current step in place
    deciding: tuple[str, ...] = ()
