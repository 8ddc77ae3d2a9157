"""In-process run of a policy on a scenario: no DDS, one deterministic loop on simulated time.

The same code as the ROS graph, stepped in time order (Ilie & Welch 2012 section 6.1.2 ran its
parameter sweeps this way): the scenario's ground truth (ptz_core.scenario), the camera heads'
axis motion (ptz_sim.driver_core.PtzAxes, the driver node's code), the simulated detections
(ptz_core.measurement.simulate_frame, the driver node's code), GPS fixes, the tracker core
(ptz_tracking.tracker.Tracker) and the planner core (ptz_control: api.Planner for the policies of
ptz_control.policies, the SettingsPolicy registry for the issue-7 policies).

Events per tick of the simulated clock, in this order at equal times: ground truth sample, camera
frames (each camera at its frame rate, none while its head is transitioning), GPS fixes (each
unit at its rate, with its dropout), tracker output, planner cycle (every ``cycle_s``; the commands
it issues are applied to the heads at once), camera state samples.  Everything random is drawn
from generators seeded from ``seed``, so the same seed gives the same log.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ptz_core import geodesy, surrogate
from ptz_core.measurement import simulate_frame, target_visibility
from ptz_eval.runlog import RunLog, RunLogBuilder

SEARCH_MODE_CODE = {"heuristic": 0, "selective": 1, "exhaustive": 2}
BASE_POLICIES = ("static", "heuristic", "selective", "exhaustive")


@dataclass
class RunConfig:
    """Rates and options of an in-process run."""

    duration_s: float | None = None  # None: the scenario's duration
    cycle_s: float = 1.0  # planning cycle (section 4)
    tracker_rate_hz: float = 10.0  # TrackArray outputs
    ground_truth_rate_hz: float = 10.0
    camera_state_rate_hz: float = 10.0
    visibility_threshold: float = surrogate.DEFAULT_OCCLUSION_THRESHOLD  # visible_from (section 6.1.1)
    planner_overrides: dict[str, Any] = field(default_factory=dict)  # PlannerConfig fields
    tracker_overrides: dict[str, Any] = field(default_factory=dict)  # TrackerConfig fields
    entry_zones: bool = True


# ----------------------------------------------------------------------------------------------
# Policies: one adapter over both registries of ptz_control
# ----------------------------------------------------------------------------------------------
def available_policies() -> list[str]:
    """Every policy the comparison runs: the four of section 6.1.2, then every registered one."""
    from ptz_control import policies as pol
    from ptz_control import rule_policies

    names = list(BASE_POLICIES)
    for n in sorted(pol.POLICIES):
        if n not in ("ilie_welch", "static") and n not in names:
            names.append(n)
    for n in _rule_policy_names():
        if n not in names:
            names.append(n)
    return names


def _rule_policy_names() -> list[str]:
    """Names in the SettingsPolicy registry; while a policy module is missing, the ones that load."""
    import importlib

    from ptz_control import rule_policies

    try:
        return rule_policies.available_policies()
    except ImportError:
        for mod in ("mi_policy", "potential_game", "pss"):
            try:
                importlib.import_module(f"ptz_control.{mod}")
            except ImportError:
                continue
        return sorted(rule_policies._REGISTRY)


class _PolicyAdapter:
    """plan(t_s, rois, states dict) -> PlanResult for either kind of ptz_control policy."""

    def __init__(self, name: str, scenario, cfg, seed: int, entry_zones: bool) -> None:
        from ptz_control import offline, rule_policies
        from ptz_control import policies as pol
        from ptz_control.context import Occluders

        self.name = name
        mode = None
        base = name
        if name in SEARCH_MODE_CODE:
            base, mode = "ilie_welch", name
        elif name.startswith("ilie_welch_") and name[len("ilie_welch_"):] in SEARCH_MODE_CODE:
            base, mode = "ilie_welch", name[len("ilie_welch_"):]
        if mode is not None:
            cfg = cfg.with_(search_mode=mode)
        self.config = cfg
        self.search_mode = mode or cfg.search_mode
        self._planner = None
        self._settings = None
        if base in pol.POLICIES:
            self._planner = offline.scenario_planner(scenario, cfg, base, entry_zones=entry_zones)
            self.cameras = self._planner.cameras
        elif name in _rule_policy_names():
            cams = [c.model for c in scenario.cameras]
            self._settings = rule_policies.make_policy(
                name, cams, occluders=Occluders.from_boxes(scenario.occluders), extent_m=scenario.extent_m,
                dt_s=cfg.dt_s, ground_z_m=scenario.ground_z_m, seed=seed)
            self.cameras = cams
            self.search_mode = "heuristic"
        else:
            raise ValueError(f"unknown policy {name!r}; known: {available_policies()}")

    def plan(self, t_s: float, rois, states: dict):
        if self._planner is not None:
            return self._planner.step(t_s, rois, states)
        res = self._settings.plan(t_s, rois, list(states.values()))
        # single-step plans whose transition starts now: all of them are commands
        if not res.commands:
            res.commands = {cid: p.steps[0] for cid, p in res.plans.items() if p.steps}
        return res


# ----------------------------------------------------------------------------------------------
# The loop
# ----------------------------------------------------------------------------------------------
def _times(rate_hz: float, t_end: float) -> np.ndarray:
    n = int(np.floor(t_end * rate_hz + 1e-9)) + 1
    return np.arange(n) / rate_hz


def _visible_from(scenario, cams, axes, t_s: float, pos: np.ndarray, threshold: float) -> list[list[str]]:
    """Ids of the cameras whose frustum (at their current setting) holds each target unoccluded."""
    out: list[list[str]] = [[] for _ in range(len(pos))]
    if len(pos) == 0:
        return out
    for cam, ax in zip(cams, axes, strict=True):
        if ax.transitioning(t_s):
            continue
        p, t, z = ax.setting_at(t_s)
        inside = cam.in_frustum(pos, p, t, z)
        vis = target_visibility(cam, p, t, z, pos, scenario.occluder_min_m, scenario.occluder_max_m)
        for i in np.flatnonzero(inside & (vis >= threshold)):
            out[i].append(cam.camera_id)
    return out


def run_inprocess(scenario_name: str, policy: str, seed: int = 0, config: RunConfig | None = None,
                  progress=None) -> RunLog:
    """Run ``policy`` on a scenario in-process and return its RunLog (meta has wall/sim timing)."""
    from ptz_control.model import CameraState, PlannerConfig, ROIEstimate
    from ptz_core.scenario import load_scenario
    from ptz_sim.driver_core import MODE_TRANSITIONING, PtzAxes
    from ptz_tracking.measurements import COVARIANCE_TYPE_DIAGONAL_KNOWN, CameraFrame, GpsFix
    from ptz_tracking.tracker import STATUS_TENTATIVE, Tracker, TrackerConfig

    rc = config or RunConfig()
    sc = load_scenario(scenario_name, seed=seed)
    t_end = float(rc.duration_s if rc.duration_s is not None else sc.duration_s)
    # no wall-clock budget unless asked for: the search mode must not depend on the machine's load
    pcfg = PlannerConfig(dt_s=rc.cycle_s).with_(**{"budget_s": 1e9, **rc.planner_overrides})
    adapter = _PolicyAdapter(policy, sc, pcfg, seed, rc.entry_zones)
    cams = [c.model for c in sc.cameras]
    cam_ids = [c.camera_id for c in cams]
    axes = [PtzAxes(c.model, c.initial_ptz, 0.0) for c in sc.cameras]
    tracker = Tracker(cams, replace(TrackerConfig(seed=seed), **rc.tracker_overrides), datum=tuple(sc.datum))
    cam_rngs = [np.random.default_rng([seed, 1, i]) for i in range(len(cams))]
    gps_rng = np.random.default_rng([seed, 2])
    gps_units = list(sc.gps_units)
    unit_ids = {g.id for g in gps_units}

    builder = RunLogBuilder(cam_ids, meta={
        "scenario": sc.name, "seed": int(seed), "policy": policy, "source": "inprocess",
        "duration_s": t_end, "cycle_s": rc.cycle_s, "search_mode": adapter.search_mode,
        "max_hfov_rad": [float(c.max_hfov_rad) for c in cams],
        "frame_rate_hz": [float(c.frame_rate_hz) for c in sc.cameras],
    })
    for tid in sc.target_ids:
        builder.target_index(tid)

    # event queue: (time, order, seq, kind, index)
    ORDER = {"gt": 0, "frame": 1, "gps": 2, "tracks": 3, "plan": 4, "state": 5}
    events: list[tuple[float, int, int, str, int]] = []
    seq = 0

    def push(times: np.ndarray, kind: str, idx: int = 0) -> None:
        nonlocal seq
        for t in times:
            events.append((float(t), ORDER[kind], seq, kind, idx))
            seq += 1

    push(_times(rc.ground_truth_rate_hz, t_end), "gt")
    for i, spec in enumerate(sc.cameras):
        push(_times(spec.frame_rate_hz, t_end), "frame", i)
    for j, g in enumerate(gps_units):
        if g.rate_hz > 0:
            push(_times(g.rate_hz, t_end), "gps", j)
    push(_times(rc.tracker_rate_hz, t_end), "tracks")
    push(_times(1.0 / rc.cycle_s, t_end), "plan")
    push(_times(rc.camera_state_rate_hz, t_end), "state")
    heapq.heapify(events)
    frame_index = [0] * len(cams)
    n_plans = 0
    wall0 = time.perf_counter()
    last_progress = -1.0

    while events:
        t, _, _, kind, idx = heapq.heappop(events)
        if kind == "gt":
            ids, pos, vel = sc.target_states(t)
            builder.add_ground_truth(t, ids, pos, vel,
                                     _visible_from(sc, cams, axes, t, pos, rc.visibility_threshold))
            if progress is not None and t - last_progress >= 10.0:
                last_progress = t
                progress(t, t_end)
        elif kind == "frame":
            ax, cam, spec = axes[idx], cams[idx], sc.cameras[idx]
            if ax.transitioning(t):
                continue
            p, ti, z = (float(v) for v in ax.setting_at(t))
            ids, pos, _vel, heights = sc.target_states_with_heights(t)
            fd = simulate_frame(cam, spec.detection, p, ti, z, ids, pos, heights, sc.occluder_min_m,
                                sc.occluder_max_m, cam_rngs[idx])
            frame_index[idx] += 1
            hfov = float(cam.hfov_rad(z))
            builder.add_frame(t, cam.camera_id, p, ti, z, hfov, list(fd.ground_truth_ids), fd.uv_px,
                              fd.height_px, fd.width_px)
            tracker.add_camera_frame(CameraFrame(cam.camera_id, t, p, ti, z, fd.uv_px, fd.covariance_px2,
                                                 list(fd.ground_truth_ids), frame_index[idx]))
        elif kind == "gps":
            g = gps_units[idx]
            ids, pos, _vel = sc.target_states(t)
            if g.target_id not in ids:
                continue
            if g.dropout_prob > 0 and gps_rng.random() < g.dropout_prob:
                continue
            true = pos[ids.index(g.target_id)]
            sig = np.array([g.noise_std_m, g.noise_std_m, g.vertical_noise_std_m])
            enu = true + sig * gps_rng.standard_normal(3)
            lat, lon, alt = geodesy.enu_to_wgs84(enu, sc.datum)
            tracker.add_gps_fix(GpsFix(g.id, t, float(lat), float(lon), float(alt), np.diag(sig**2),
                                       COVARIANCE_TYPE_DIAGONAL_KNOWN, 0, g.target_id))
        elif kind == "tracks":
            tr = tracker.tracks(t)
            builder.add_tracks(t, [x.id for x in tr], np.array([x.position_m for x in tr]).reshape(-1, 3),
                               np.array([x.velocity_m_s for x in tr]).reshape(-1, 3),
                               np.array([x.covariance for x in tr]).reshape(-1, 6, 6), [x.status for x in tr],
                               [x.existence_probability for x in tr], [x.ground_truth_id for x in tr])
        elif kind == "plan":
            tr = [x for x in tracker.tracks(t) if x.status != STATUS_TENTATIVE]
            rois = []
            for x in tr:
                gps = [s for s in x.updated_by if s in unit_ids]
                unit = next((g for g in gps_units if g.id in gps), None)
                period = max(1, round(1.0 / (unit.rate_hz * pcfg.dt_s))) if unit and unit.rate_hz > 0 else 0
                rois.append(ROIEstimate(x.id, np.concatenate([x.position_m, x.velocity_m_s]), x.covariance,
                                        gps_period_steps=period,
                                        gps_sigma_m=float(unit.noise_std_m) if unit else 3.0))
            states = {}
            for cam, ax in zip(cams, axes, strict=True):
                cur = ax.setting_at(t)
                moving = ax.mode_at(t) == MODE_TRANSITIONING
                states[cam.camera_id] = CameraState(cam.camera_id, float(cur[0]), float(cur[1]), float(cur[2]),
                                                    transitioning=moving, time_to_goal_s=ax.time_to_goal_s(t),
                                                    goal=tuple(float(v) for v in ax.goal_ptz))
            res = adapter.plan(t, rois, states)
            n_plans += 1
            for cid, step in res.commands.items():
                k = cam_ids.index(cid)
                axes[k].command(step.setting, t, transition_start_s=t + step.transition_start * pcfg.dt_s,
                                dwell_end_s=t + step.dwell_end * pcfg.dt_s)
            agencies = [(a.centroid_m, a.diameter_m, list(a.camera_ids), len(a.members)) for a in res.agencies]
            builder.add_plan(t, float(res.metric), SEARCH_MODE_CODE.get(res.mode_used, 255),
                             bool(res.budget_fallback), float(res.compute_time_s), agencies)
        else:  # camera state
            for cam, ax in zip(cams, axes, strict=True):
                cur = ax.setting_at(t)
                builder.add_camera_state(t, cam.camera_id, float(cur[0]), float(cur[1]), float(cur[2]),
                                         float(cam.hfov_rad(cur[2])), int(ax.mode_at(t)))
    wall = time.perf_counter() - wall0
    builder.meta["wall_time_s"] = wall
    builder.meta["sim_per_wall"] = t_end / wall if wall > 0 else float("inf")
    builder.meta["plans"] = n_plans
    return builder.finish()
