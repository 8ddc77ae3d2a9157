"""In-process run of a policy on a scenario: no DDS, one deterministic loop on simulated time.

The same code as the ROS graph, stepped in time order (Ilie & Welch 2012 section 6.1.2 ran its
parameter sweeps this way): the world node's ground truth, visible_from and GPS simulation
(ptz_core.world.World), the camera heads' axis motion (ptz_sim.driver.axes.PtzAxes, the driver
node's code, commanded at the times ptz_control.model.timed_step gives, as the planner node stamps
them), their exposure and state grids (ptz_sim.driver.schedule, the lockstep driver's), the
simulated detections (ptz_core.measurement.simulate_frame, the driver node's code, its noise from
measurement.frame_rng keyed by seed, camera and exposure slot as the driver draws it; the cameras
exposing at one instant go through measurement.simulate_frames, which returns exactly their
simulate_frame frames), the tracker node's feed (ptz_tracking.feed.TrackerFeed: the tracks of each
grid stamp t from the inputs stamped <= t - tracker_input_delay_s, in the node's order) and the
planner core (ptz_control.api.Planner over any policy of ptz_control.registry, built as the planner
node builds it).

Events per tick of the simulated clock, in this order at equal times: ground truth sample, camera
frames (each camera at its frame rate, none while its head is transitioning), GPS fixes (each
unit at its rate, with its dropout), tracker output, camera state samples, planner cycle (every
``cycle_s``; the commands it issues are applied to the heads at once).  Everything random is drawn
from generators seeded from ``seed`` as the nodes seed them, and the planner's wall-clock budget is
off by default, so the same seed gives the same log on any machine.

``RunConfig.clock_start_s`` reproduces a lockstep graph run (``./scripts/ptz sim --lockstep``) to the
last bit: the graph's clock reads clock_start_s at scenario time 0 and every message stamp is whole
nanoseconds, so with it the loop computes in that clock's seconds and passes every time through a
stamp where the graph does (ptz_core.clock), derives the track ids as the tracker node does, and
logs scenario times (the clock's minus clock_start_s, as ptz_eval.bag.shift_times does to a bag).
Without it (the default) times are plain scenario seconds.  Other differences to the graph: no
message latency; a graph not in lockstep extrapolates the latest /ground_truth in its drivers,
exposes on timer ticks and applies commands on arrival; ground truth is logged at
``ground_truth_rate_hz``.
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ptz_control.api import scenario_planner
from ptz_control.inputs import roi_estimate
from ptz_control.model import CameraState, PlannerConfig, PlanResult, setting_tuple, timed_step
from ptz_control.registry import POLICIES
from ptz_core.clock import ns_to_s, s_to_ns, stamped_s
from ptz_core.measurement import frame_rng, simulate_frame, simulate_frames
from ptz_core.parameters import load_schema
from ptz_core.scenario import Scenario, load_scenario
from ptz_core.world import World
from ptz_eval.runlog import RunLog, RunLogBuilder
from ptz_sim.driver.axes import MODE_TRANSITIONING, PtzAxes
from ptz_sim.driver.schedule import FIRST_FRAME_SLOT, TimeGrid
from ptz_tracking.feed import KIND_FRAME, KIND_GPS, TrackerFeed
from ptz_tracking.measurements import CameraFrame, GpsFix
from ptz_tracking.tracker import TrackerConfig

SEARCH_MODE_CODE = {"heuristic": 0, "selective": 1, "exhaustive": 2}
# at equal times: ground truth, frames, GPS, tracker output, camera states, planning cycle; the state
# stamped T is the head before cycle T's commands (the graph's drivers publish it before the planner,
# which plans on it, can have commanded anything)
ORDER = {"gt": 0, "frame": 1, "gps": 2, "tracks": 3, "state": 4, "plan": 5}


# the nodes' parameter schemas: the run's rates and options default to the graph's node parameters
_PLANNER = load_schema("ptz_control", "planner").default
_TRACKER = load_schema("ptz_tracking", "tracker").default
_DRIVER = load_schema("ptz_sim", "camera_driver").default
_WORLD = load_schema("ptz_sim", "world").default


@dataclass
class RunConfig:
    """Rates and options of an in-process run; each default is the node parameter it stands for."""

    duration_s: float | None = None  # None: the scenario's duration
    cycle_s: float = _PLANNER("cycle_period_s")  # planning cycle (section 4)
    tracker_rate_hz: float = _TRACKER("publish_rate_hz")  # TrackArray outputs
    # the log's ground-truth rate (an evaluation setting: the world node publishes at its own
    # ground_truth_rate_hz, 30 Hz; the run itself does not depend on it)
    ground_truth_rate_hz: float = 10.0
    camera_state_rate_hz: float = _DRIVER("state_rate_hz")  # the driver's ptz/state rate
    # the tracker node's input_delay_s: tracks at t use inputs <= t - this
    tracker_input_delay_s: float = _TRACKER("input_delay_s")
    visibility_threshold: float = _WORLD("visibility_threshold")  # visible_from (section 6.1.1)
    planner_overrides: dict[str, Any] = field(default_factory=dict)  # PlannerConfig fields
    tracker_overrides: dict[str, Any] = field(default_factory=dict)  # TrackerConfig fields
    entry_zones: bool = _PLANNER("entry_zones")  # the planner node's entry_zones
    roi_gps_period_steps: int = _PLANNER("gps_period_steps")  # expected GPS per ROI, cycles
    roi_gps_sigma_m: float = _PLANNER("gps_sigma_m")  # the planner node's gps_sigma_m
    # cameras exposing together simulated in one pass (measurement.simulate_frames); False: one
    # simulate_frame per camera, the driver node's call. The log is the same either way.
    batch_frames: bool = True
    # the lockstep graph's clock reading at scenario time 0, s (its world's clock_start_s): the run is
    # then that graph's run (module doc); None: plain scenario time
    clock_start_s: float | None = None


@dataclass(frozen=True)
class GraphClock:
    """Scenario time -> the node graph's clock (RunConfig.clock_start_s), and through its stamps.

    ``at`` is what the lockstep world and drivers compute in (clock seconds, start + t); ``stamped``
    is a time after a message stamp (whole nanoseconds); ``scenario`` undoes ``at`` for the log.  With
    no start every one is the identity (scenario seconds, as the loop always had).
    """

    start_s: float | None

    def at(self, t_s: float) -> float:
        return t_s if self.start_s is None else self.start_s + t_s

    def stamped(self, t_clock_s: float) -> float:
        return t_clock_s if self.start_s is None else stamped_s(t_clock_s)

    def scenario(self, t_clock_s: float) -> float:
        return t_clock_s if self.start_s is None else t_clock_s - self.start_s

    def grid_s(self, t_ns: int) -> float:
        """A tracker grid stamp as the log has it: the feed's seconds, or (on the graph's clock) the
        stamp as read from the message, in scenario time."""
        return t_ns / 1e9 if self.start_s is None else ns_to_s(t_ns) - self.start_s


def _plan_steps(res: PlanResult, t_s: float, dt_s: float, clock: GraphClock) -> list[tuple]:
    """The cycle's planned steps as the planner node puts them on /plan (ptz_control.model.timed_step)."""
    out = []
    for cid, plan in res.plans.items():
        for step in plan.steps:
            ts = timed_step(step, t_s, dt_s)
            times = (
                clock.scenario(clock.stamped(v))
                for v in (ts.transition_start_s, ts.dwell_start_s, ts.dwell_end_s)
            )
            out.append((cid, *times, step.pan_rad, step.tilt_rad, step.zoom, int(step.purpose)))
    return out


class InProcessRun:
    """One run's world, heads, tracker feed and planner, stepped by ``run`` (module doc)."""

    def __init__(self, sc: Scenario, policy: str, seed: int, rc: RunConfig) -> None:
        self.sc, self.policy, self.seed, self.rc = sc, policy, int(seed), rc
        self.t_end = float(rc.duration_s if rc.duration_s is not None else sc.duration_s)
        self.clock = GraphClock(rc.clock_start_s)
        t0 = self.clock.at(0.0)
        # no wall-clock budget unless asked for: the search mode must not depend on the machine's load
        self.pcfg = PlannerConfig(dt_s=rc.cycle_s).with_(**{"budget_s": 1e9, **rc.planner_overrides})
        self.planner = scenario_planner(sc, self.pcfg, policy, entry_zones=rc.entry_zones, seed=seed)
        self.cams = [c.model for c in sc.cameras]
        self.cam_ids = [c.camera_id for c in self.cams]
        self.axes = [PtzAxes(c.model, c.initial_ptz, t0) for c in sc.cameras]
        self.world = World(sc, seed)
        # the lockstep driver's grids (ptz_sim.driver.schedule) on the graph's clock: exposures from
        # slot 1, states from 0
        self.frame_grids = [TimeGrid(t0, spec.frame_rate_hz) for spec in sc.cameras]
        self.state_grid = TimeGrid(t0, rc.camera_state_rate_hz)
        self.frame_index = [0] * len(self.cams)
        # the tracker node's feed: inputs applied in (stamp, kind, source) order, input_delay_s late; tracks
        # at its grid stamps as the node publishes them (no tentative tracks).  In plain scenario time the
        # track ids come from TrackerConfig.seed (fcfs breaks ties by track id); on the graph's clock from
        # the node's derivation, as the node sees the same first stamp
        rank = {c.camera_id: i for i, c in enumerate(self.cams)}
        rank.update({u.id: i for i, u in enumerate(sc.gps_units)})
        tcfg = replace(TrackerConfig(seed=seed), **rc.tracker_overrides)
        self.tracker = TrackerFeed(
            self.cams,
            tcfg,
            None if sc.datum is None else tuple(sc.datum),
            rc.tracker_rate_hz,
            rc.tracker_input_delay_s,
            seed=None if rc.clock_start_s is None else seed,
            source_rank=rank,
        )
        entry = POLICIES[policy]
        self.builder = RunLogBuilder(
            self.cam_ids,
            meta={
                "scenario": sc.name,
                "seed": self.seed,
                "policy": policy,
                "source": "inprocess",
                "duration_s": self.t_end,
                "cycle_s": rc.cycle_s,
                "search_mode": entry.search_mode
                or (self.pcfg.search_mode if policy == "ilie_welch" else None),
                "max_hfov_rad": [float(c.max_hfov_rad) for c in self.cams],
                "frame_rate_hz": [float(c.frame_rate_hz) for c in sc.cameras],
                "clock_start_s": rc.clock_start_s,
            },
        )
        for tid in sc.target_ids:
            self.builder.target_index(tid)
        self.n_plans = 0

    # ------------------------------------------------------------------ the loop
    def _events(self) -> list[tuple[float, int, int, str, int, int]]:
        """(scenario time, ORDER, sequence, kind, camera index, grid slot) of every event, as a heap."""
        rc, t_end = self.rc, self.t_end
        events: list[tuple[float, int, int, str, int, int]] = []

        def push(grid: TimeGrid, kind: str, idx: int = 0, first: int = 0) -> None:
            for k, t in enumerate(grid.times_until(t_end, first), start=first):
                events.append((float(t), ORDER[kind], len(events), kind, idx, k))

        push(TimeGrid(0.0, rc.ground_truth_rate_hz), "gt")
        for i, spec in enumerate(self.sc.cameras):
            push(TimeGrid(0.0, spec.frame_rate_hz), "frame", i, FIRST_FRAME_SLOT)
        gps = [TimeGrid(0.0, g.rate_hz).times_until(t_end) if g.recorded is None
               else self.world.gps.fix_times_until(i, t_end)  # a recorded unit's fixes at their times
               for i, g in enumerate(self.sc.gps_units) if g.rate_hz > 0]
        for t in np.unique(np.concatenate(gps)) if gps else ():
            events.append((float(t), ORDER["gps"], len(events), "gps", 0, 0))
        push(TimeGrid(0.0, rc.tracker_rate_hz), "tracks")
        push(TimeGrid(0.0, 1.0 / rc.cycle_s), "plan")
        push(TimeGrid(0.0, rc.camera_state_rate_hz), "state")
        heapq.heapify(events)
        return events

    def run(self, progress: Callable[[float, float], None] | None = None) -> RunLog:
        """Step every event in time order; the run's log (meta has wall / sim timing)."""
        events = self._events()
        wall0 = time.perf_counter()
        last_progress = -1.0
        while events:
            t, _, _, kind, idx, k = heapq.heappop(events)
            if kind == "gt":
                self._ground_truth(t)
                if progress is not None and t - last_progress >= 10.0:
                    last_progress = t
                    progress(t, self.t_end)
            elif kind == "frame":
                # every camera exposing at t (consecutive in the queue, camera order): nothing between them
                # changes a head, so their frames are simulated together
                group = [(idx, k)]
                while events and events[0][0] == t and events[0][3] == "frame":
                    group.append(heapq.heappop(events)[4:6])
                self._frames(group)
            elif kind == "gps":
                self._gps(t)
            elif kind == "tracks":
                self._tracks(t)
            elif kind == "plan":
                self._plan(t)
            else:
                self._states(k)
        wall = time.perf_counter() - wall0
        meta = self.builder.meta
        meta["wall_time_s"] = wall
        meta["sim_per_wall"] = self.t_end / wall if wall > 0 else float("inf")
        meta["plans"] = self.n_plans
        return self.builder.finish()

    # ------------------------------------------------------------------ the nodes' parts
    def _ground_truth(self, t: float) -> None:
        """The world node's ground truth (and visible_from at the heads' settings)."""
        truth = self.world.ground_truth(t)
        at = self.clock.at(t)
        settings = {
            c.camera_id: setting_tuple(ax.setting_at(at))
            for c, ax in zip(self.cams, self.axes, strict=True)
        }
        vis = self.world.visible_from(truth, settings, self.rc.visibility_threshold)
        t_log = self.clock.scenario(self.clock.stamped(at))
        self.builder.add_ground_truth(t_log, truth.ids, truth.positions_m, truth.velocities_m_s, vis)

    def _frames(self, group: list[tuple[int, int]]) -> None:
        """The drivers' exposures of slot k (camera i, slot k) at one instant, into the tracker feed."""
        clock, sc = self.clock, self.sc
        shots = [(i, k, self.frame_grids[i].time_s(k)) for i, k in group]
        shots = [(i, k, t_k) for i, k, t_k in shots if not self.axes[i].transitioning(t_k)]
        if not shots:
            return
        # the truth at the exposure, on the scenario's time line (the driver's t_k - start); cameras sharing
        # an exposure time (and a ground-truth tick then) share the sample, World keeps the last one
        truth = self.world.ground_truth(clock.scenario(shots[0][2]))
        ids, pos, heights = truth.ids, truth.positions_m, truth.heights_m
        setts = [setting_tuple(self.axes[i].setting_at(t_k)) for i, _, t_k in shots]
        rngs = [frame_rng(self.seed, self.cam_ids[i], k) for i, k, _ in shots]  # the slot: the noise key
        models = [sc.cameras[i].detection for i, _, _ in shots]
        cams = [self.cams[i] for i, _, _ in shots]
        if self.rc.batch_frames:
            fds = simulate_frames(
                cams, models, setts, ids, pos, heights, sc.static_occluders, rngs
            )
        else:
            fds = [
                simulate_frame(c, m, *st, ids, pos, heights, sc.static_occluders, r)
                for c, m, st, r in zip(cams, models, setts, rngs, strict=True)
            ]
        for (i, _, t_k), (p, ti, z), fd in zip(shots, setts, fds, strict=True):
            cam = self.cams[i]
            gts = list(fd.ground_truth_ids)
            t_stamp = clock.stamped(t_k)
            self.builder.add_frame(
                clock.scenario(t_stamp),
                cam.camera_id,
                p,
                ti,
                z,
                float(cam.hfov_rad(z)),
                gts,
                fd.uv_px,
                fd.height_px,
                fd.width_px,
            )
            frame = CameraFrame(
                cam.camera_id,
                t_stamp,
                p,
                ti,
                z,
                fd.uv_px,
                fd.covariance_px2,
                gts if any(gts) else None,
                self.frame_index[i],
            )
            self.tracker.receive(s_to_ns(t_k), KIND_FRAME, cam.camera_id, frame, t_stamp)
            self.frame_index[i] += 1

    def _gps(self, t: float) -> None:
        """The world node's GPS fixes due at t, into the tracker feed (a NavSatFix carries no ground
        truth, so none goes in)."""
        for fix in self.world.gps.fixes_until(t):
            at = self.clock.at(fix.t_s)
            self.tracker.receive(
                s_to_ns(at),
                KIND_GPS,
                fix.unit_id,
                GpsFix(
                    fix.unit_id,
                    self.clock.stamped(at),
                    fix.lat_deg,
                    fix.lon_deg,
                    fix.alt_m,
                    fix.covariance_enu_m2,
                    fix.covariance_type,
                    0,
                    "",
                ),
                self.clock.stamped(self.clock.at(t)),
            )

    def _tracks(self, t: float) -> None:
        """The tracker node's /tracks of the grid stamps the clock has reached."""
        for t_k_ns, tr in self.tracker.due(s_to_ns(self.clock.at(t))):
            self.builder.add_tracks(
                self.clock.grid_s(t_k_ns),
                [x.id for x in tr],
                np.array([x.position_m for x in tr]).reshape(-1, 3),
                np.array([x.velocity_m_s for x in tr]).reshape(-1, 3),
                np.array([x.covariance for x in tr]).reshape(-1, 6, 6),
                [x.status for x in tr],
                [x.existence_probability for x in tr],
                [x.ground_truth_id for x in tr],
            )

    def _states(self, j: int) -> None:
        """The drivers' ptz/state of state slot j."""
        at = self.state_grid.time_s(j)
        t_log = self.clock.scenario(self.clock.stamped(at))
        for cam, ax in zip(self.cams, self.axes, strict=True):
            cur = ax.setting_at(at)
            self.builder.add_camera_state(
                t_log,
                cam.camera_id,
                float(cur[0]),
                float(cur[1]),
                float(cur[2]),
                float(cam.hfov_rad(cur[2])),
                int(ax.mode_at(at)),
            )

    def _plan(self, t: float) -> None:
        """The planner node's cycle at t: the latest /tracks and the heads' states stamped t; its
        commands act on the heads at once (at their stamps, as the lockstep drivers apply them)."""
        clock, rc = self.clock, self.rc
        now = s_to_ns(clock.at(t)) * 1e-9 if clock.start_s is not None else t  # the node's t_ns * 1e-9
        rois = [
            r
            for x in self.tracker.latest_tracks
            if (
                r := roi_estimate(
                    x.id,
                    x.position_m,
                    x.velocity_m_s,
                    x.covariance,
                    rc.roi_gps_period_steps,
                    rc.roi_gps_sigma_m,
                )
            )
        ]  # the planner node's conversion
        at = self.state_grid.time_s(self.state_grid.slot(clock.at(t)))  # the states stamped t: the drivers'
        states = {}
        for cam, ax in zip(self.cams, self.axes, strict=True):
            cur = ax.setting_at(at)
            moving = ax.mode_at(at) == MODE_TRANSITIONING
            states[cam.camera_id] = CameraState(
                cam.camera_id,
                float(cur[0]),
                float(cur[1]),
                float(cur[2]),
                transitioning=moving,
                time_to_goal_s=ax.time_to_goal_s(at),
                goal=setting_tuple(ax.goal_ptz),
            )
        res = self.planner.step(now, rois, states)
        self.n_plans += 1
        for cid, step in res.commands.items():
            timed = timed_step(step, now, self.pcfg.dt_s)  # the planner node's PtzCommand times
            self.axes[self.cam_ids.index(cid)].command(
                timed.goal_ptz,
                clock.stamped(now),
                transition_start_s=clock.stamped(timed.transition_start_s),
                dwell_end_s=clock.stamped(timed.dwell_end_s),
            )
        agencies = [(a.centroid_m, a.diameter_m, list(a.camera_ids), len(a.members)) for a in res.agencies]
        self.builder.add_plan(
            clock.scenario(clock.stamped(now)),
            float(res.metric),
            SEARCH_MODE_CODE.get(res.mode_used, 255),
            bool(res.budget_fallback),
            float(res.compute_time_s),
            agencies,
            _plan_steps(res, now, self.pcfg.dt_s, clock),
        )


def run_inprocess(
    scenario_name: str,
    policy: str,
    seed: int = 0,
    config: RunConfig | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> RunLog:
    """Run ``policy`` on a scenario in-process and return its RunLog (meta has wall/sim timing)."""
    if policy not in POLICIES:
        raise ValueError(f"unknown policy {policy!r}; one of {sorted(POLICIES)}")
    return InProcessRun(load_scenario(scenario_name, seed=seed), policy, seed, config or RunConfig()).run(
        progress
    )
