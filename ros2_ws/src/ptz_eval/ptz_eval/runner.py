"""In-process run of a policy on a scenario: no DDS, one deterministic loop on simulated time.

The same code as the ROS graph, stepped in time order (Ilie & Welch 2012 section 6.1.2 ran its
parameter sweeps this way): the world node's ground truth, visible_from and GPS simulation
(ptz_core.world.World), the camera heads' axis motion (ptz_sim.driver.axes.PtzAxes, the driver
node's code, commanded at the times ptz_control.model.timed_step gives, as the planner node stamps
them), their exposure and state grids (ptz_sim.driver.schedule, the lockstep driver's), the
simulated detections (ptz_core.measurement.simulate_frame, the driver node's code, its noise from
measurement.frame_rng keyed by seed, camera and exposure slot as the driver draws it; the cameras
exposing at one instant go through measurement.simulate_frames, which returns exactly their
simulate_frame frames), the tracker node's feed (ptz_tracking.feed.TrackerFeed:
the tracks of each grid stamp t from the inputs stamped <= t - tracker_input_delay_s, in the node's
order) and the planner core (ptz_control.api.Planner over any policy of
ptz_control.registry, built as the planner node builds it).

Events per tick of the simulated clock, in this order at equal times: ground truth sample, camera
frames (each camera at its frame rate, none while its head is transitioning), GPS fixes (each
unit at its rate, with its dropout), tracker output, camera state samples, planner cycle (every
``cycle_s``; the commands it issues are applied to the heads at once).  Everything random is drawn
from generators seeded from ``seed`` as the nodes seed them, and the planner's wall-clock budget is
off by default, so the same seed gives the same log on any machine.  Differences to the graph:
no message latency; unless the graph runs in lockstep (``./scripts/ptz sim --lockstep``) its
drivers extrapolate the latest /ground_truth, expose on timer ticks and apply commands on arrival;
ground truth is logged at ``ground_truth_rate_hz``.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ptz_control.api import scenario_planner
from ptz_control.inputs import roi_estimate
from ptz_control.model import CameraState, PlannerConfig, PlanResult, timed_step
from ptz_control.registry import POLICIES
from ptz_core import surrogate
from ptz_core.measurement import frame_rng, simulate_frame, simulate_frames
from ptz_core.scenario import load_scenario
from ptz_core.world import World
from ptz_eval.runlog import RunLog, RunLogBuilder
from ptz_sim.driver.axes import MODE_TRANSITIONING, PtzAxes
from ptz_sim.driver.schedule import FIRST_FRAME_SLOT, TimeGrid
from ptz_tracking.feed import KIND_FRAME, KIND_GPS, TrackerFeed
from ptz_tracking.measurements import COVARIANCE_TYPE_DIAGONAL_KNOWN, CameraFrame, GpsFix
from ptz_tracking.tracker import TrackerConfig

SEARCH_MODE_CODE = {"heuristic": 0, "selective": 1, "exhaustive": 2}


@dataclass
class RunConfig:
    """Rates and options of an in-process run."""

    duration_s: float | None = None  # None: the scenario's duration
    cycle_s: float = 1.0  # planning cycle (section 4)
    tracker_rate_hz: float = 10.0  # TrackArray outputs
    ground_truth_rate_hz: float = 10.0
    camera_state_rate_hz: float = 20.0  # the driver's state_rate_hz
    tracker_input_delay_s: float = 0.3  # the tracker node's input_delay_s: tracks at t use inputs <= t - this
    visibility_threshold: float = surrogate.DEFAULT_OCCLUSION_THRESHOLD  # visible_from (section 6.1.1)
    planner_overrides: dict[str, Any] = field(default_factory=dict)  # PlannerConfig fields
    tracker_overrides: dict[str, Any] = field(default_factory=dict)  # TrackerConfig fields
    entry_zones: bool = True  # the planner node's entry_zones
    roi_gps_period_steps: int = 1  # the planner node's gps_period_steps: expected GPS per ROI, cycles
    roi_gps_sigma_m: float = 1.5  # the planner node's gps_sigma_m
    # cameras exposing together simulated in one pass (measurement.simulate_frames); False: one
    # simulate_frame per camera, the driver node's call. The log is the same either way.
    batch_frames: bool = True


# ----------------------------------------------------------------------------------------------
# The loop
# ----------------------------------------------------------------------------------------------
def _times(rate_hz: float, t_end: float) -> np.ndarray:
    """Times 0, 1 / rate_hz, ... up to t_end (inclusive), s."""
    return TimeGrid(0.0, rate_hz).times_until(t_end)


def _plan_steps(res: PlanResult, t_s: float, dt_s: float) -> list[tuple]:
    """The cycle's planned steps as the planner node puts them on /plan (ptz_control.model.timed_step)."""
    out = []
    for cid, plan in res.plans.items():
        for step in plan.steps:
            ts = timed_step(step, t_s, dt_s)
            out.append((cid, ts.transition_start_s, ts.dwell_start_s, ts.dwell_end_s, step.pan_rad,
                        step.tilt_rad, step.zoom, int(step.purpose)))
    return out


def run_inprocess(scenario_name: str, policy: str, seed: int = 0, config: RunConfig | None = None,
                  progress=None) -> RunLog:
    """Run ``policy`` on a scenario in-process and return its RunLog (meta has wall/sim timing)."""
    rc = config or RunConfig()
    if policy not in POLICIES:
        raise ValueError(f"unknown policy {policy!r}; one of {sorted(POLICIES)}")
    sc = load_scenario(scenario_name, seed=seed)
    t_end = float(rc.duration_s if rc.duration_s is not None else sc.duration_s)
    # no wall-clock budget unless asked for: the search mode must not depend on the machine's load
    pcfg = PlannerConfig(dt_s=rc.cycle_s).with_(**{"budget_s": 1e9, **rc.planner_overrides})
    planner = scenario_planner(sc, pcfg, policy, entry_zones=rc.entry_zones, seed=seed)
    entry = POLICIES[policy]
    search_mode = entry.search_mode or (pcfg.search_mode if policy == "ilie_welch" else None)
    cams = [c.model for c in sc.cameras]
    cam_ids = [c.camera_id for c in cams]
    axes = [PtzAxes(c.model, c.initial_ptz, 0.0) for c in sc.cameras]
    world = World(sc, seed)
    gps_units = list(sc.gps_units)
    # the tracker node's feed: inputs applied in (stamp, kind, source) order, input_delay_s late; tracks
    # at its grid stamps as the node publishes them (no tentative tracks).  The track ids come from
    # TrackerConfig.seed, not from the node's derivation (TrackerFeed seed=): fcfs breaks ties by track id
    rank = {c.camera_id: i for i, c in enumerate(cams)}
    rank.update({u.id: i for i, u in enumerate(gps_units)})
    tracker = TrackerFeed(cams, replace(TrackerConfig(seed=seed), **rc.tracker_overrides), tuple(sc.datum),
                          rc.tracker_rate_hz, rc.tracker_input_delay_s, source_rank=rank)

    builder = RunLogBuilder(cam_ids, meta={
        "scenario": sc.name, "seed": int(seed), "policy": policy, "source": "inprocess",
        "duration_s": t_end, "cycle_s": rc.cycle_s, "search_mode": search_mode,
        "max_hfov_rad": [float(c.max_hfov_rad) for c in cams],
        "frame_rate_hz": [float(c.frame_rate_hz) for c in sc.cameras],
    })
    for tid in sc.target_ids:
        builder.target_index(tid)

    # event queue: (time, order, seq, kind, index)
    # camera states before the planner: the state stamped T is the head before cycle T's commands (the
    # graph's drivers publish it before the planner, which plans on it, can have commanded anything)
    ORDER = {"gt": 0, "frame": 1, "gps": 2, "tracks": 3, "state": 4, "plan": 5}
    events: list[tuple[float, int, int, str, int]] = []
    seq = 0

    def push(times: np.ndarray, kind: str, idx: int = 0) -> None:
        nonlocal seq
        for t in times:
            events.append((float(t), ORDER[kind], seq, kind, idx))
            seq += 1

    push(_times(rc.ground_truth_rate_hz, t_end), "gt")
    # the lockstep driver's grids (ptz_sim.driver.schedule): exposures from slot 1, states from 0
    frame_grids = [TimeGrid(0.0, spec.frame_rate_hz) for spec in sc.cameras]
    for i, grid in enumerate(frame_grids):
        push(grid.times_until(t_end, FIRST_FRAME_SLOT), "frame", i)
    gps_times = [_times(g.rate_hz, t_end) for g in gps_units if g.rate_hz > 0]
    if gps_times:
        push(np.unique(np.concatenate(gps_times)), "gps")
    push(_times(rc.tracker_rate_hz, t_end), "tracks")
    push(_times(1.0 / rc.cycle_s, t_end), "plan")
    push(TimeGrid(0.0, rc.camera_state_rate_hz).times_until(t_end), "state")
    heapq.heapify(events)
    frame_index = [0] * len(cams)
    n_plans = 0
    wall0 = time.perf_counter()
    last_progress = -1.0

    while events:
        t, _, _, kind, idx = heapq.heappop(events)
        if kind == "gt":
            truth = world.ground_truth(t)
            settings = {c.camera_id: tuple(float(v) for v in ax.setting_at(t)) for c, ax in zip(cams, axes,
                                                                                              strict=True)}
            vis = world.visible_from(truth, settings, rc.visibility_threshold)
            builder.add_ground_truth(t, truth.ids, truth.positions_m, truth.velocities_m_s, vis)
            if progress is not None and t - last_progress >= 10.0:
                last_progress = t
                progress(t, t_end)
        elif kind == "frame":
            # every camera exposing at t (consecutive in the queue, camera order): nothing between
            # them changes a head, so their frames are simulated together (simulate_frames), each
            # with the draws simulate_frame makes from its own frame_rng
            group = [idx]
            while events and events[0][0] == t and events[0][3] == "frame":
                group.append(heapq.heappop(events)[4])
            group = [i for i in group if not axes[i].transitioning(t)]
            if not group:
                continue
            # cameras sharing an exposure time (and a ground-truth tick at t) share the sample (World keeps
            # the last one); the runner's World does not loop, so this is the scenario's truth at t
            truth = world.ground_truth(t)
            ids, pos, heights = truth.ids, truth.positions_m, truth.heights_m
            setts = [tuple(float(v) for v in axes[i].setting_at(t)) for i in group]
            # slot on the exposure grid: the noise key
            rngs = [frame_rng(seed, cams[i].camera_id, frame_grids[i].slot(t)) for i in group]
            models = [sc.cameras[i].detection for i in group]
            if rc.batch_frames:
                fds = simulate_frames([cams[i] for i in group], models, setts, ids, pos, heights,
                                      sc.occluder_min_m, sc.occluder_max_m, rngs)
            else:
                fds = [simulate_frame(cams[i], m, *st, ids, pos, heights, sc.occluder_min_m,
                                      sc.occluder_max_m, r) for i, m, st, r in zip(group, models, setts, rngs,
                                                                                  strict=True)]
            for i, (p, ti, z), fd in zip(group, setts, fds, strict=True):
                cam = cams[i]
                hfov = float(cam.hfov_rad(z))
                gts = list(fd.ground_truth_ids)
                builder.add_frame(t, cam.camera_id, p, ti, z, hfov, gts, fd.uv_px, fd.height_px, fd.width_px)
                tracker.receive(round(t * 1e9), KIND_FRAME, cam.camera_id,
                                CameraFrame(cam.camera_id, t, p, ti, z, fd.uv_px, fd.covariance_px2,
                                            gts if any(gts) else None, frame_index[i]), t)
                frame_index[i] += 1
        elif kind == "gps":
            for fix in world.gps.fixes_until(t):
                # a NavSatFix carries no ground-truth id, so the tracker node passes none either
                tracker.receive(round(fix.t_s * 1e9), KIND_GPS, fix.unit_id,
                                GpsFix(fix.unit_id, fix.t_s, fix.lat_deg, fix.lon_deg, fix.alt_m,
                                       fix.covariance_enu_m2, COVARIANCE_TYPE_DIAGONAL_KNOWN, 0, ""), t)
        elif kind == "tracks":  # as the tracker node publishes /tracks
            for t_k_ns, tr in tracker.due(round(t * 1e9)):
                builder.add_tracks(t_k_ns / 1e9, [x.id for x in tr],
                                   np.array([x.position_m for x in tr]).reshape(-1, 3),
                                   np.array([x.velocity_m_s for x in tr]).reshape(-1, 3),
                                   np.array([x.covariance for x in tr]).reshape(-1, 6, 6),
                                   [x.status for x in tr], [x.existence_probability for x in tr],
                                   [x.ground_truth_id for x in tr])
        elif kind == "plan":
            tr = tracker.latest_tracks  # the planner node plans on the latest /tracks
            # the planner node's conversion: the same expected GPS for every ROI
            rois = [r for x in tr if (r := roi_estimate(x.id, x.position_m, x.velocity_m_s, x.covariance,
                                                        rc.roi_gps_period_steps, rc.roi_gps_sigma_m))]
            states = {}
            for cam, ax in zip(cams, axes, strict=True):
                cur = ax.setting_at(t)
                moving = ax.mode_at(t) == MODE_TRANSITIONING
                states[cam.camera_id] = CameraState(
                    cam.camera_id, float(cur[0]), float(cur[1]), float(cur[2]), transitioning=moving,
                    time_to_goal_s=ax.time_to_goal_s(t), goal=tuple(float(v) for v in ax.goal_ptz))
            res = planner.step(t, rois, states)
            compute_s = float(res.compute_time_s)  # the policy's own figure, as on /plan
            n_plans += 1
            for cid, step in res.commands.items():
                timed = timed_step(step, t, pcfg.dt_s)  # the planner node's PtzCommand times
                ax = axes[cam_ids.index(cid)]
                ax.command(timed.goal_ptz, t, transition_start_s=timed.transition_start_s,
                           dwell_end_s=timed.dwell_end_s)
            agencies = [(a.centroid_m, a.diameter_m, list(a.camera_ids), len(a.members))
                        for a in res.agencies]
            builder.add_plan(t, float(res.metric), SEARCH_MODE_CODE.get(res.mode_used, 255),
                             bool(res.budget_fallback), compute_s, agencies, _plan_steps(res, t, pcfg.dt_s))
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
