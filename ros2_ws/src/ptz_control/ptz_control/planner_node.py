"""planner_node: thin ROS adapter over the planner core (ptz_control.api.Planner, any registered policy).

Topic names are relative to the node's namespace (the network's).
In:  tracks (ptz_msgs/TrackArray): the tracker's estimates (the ROIs);
     <camera_id>/ptz/state (ptz_msgs/PtzState) for every camera of the scenario (``sensor_qos_reliability``;
     latched in lockstep).
Out: <camera_id>/ptz/command (ptz_msgs/PtzCommand) when a planned step starts;
     plan (ptz_msgs/NetworkPlan, latched) every cycle; plan/markers (visualization_msgs/MarkerArray:
     fields of view, green capturing / blue transitioning, agencies as discs); diagnostics (cycle time,
     plans evaluated, mode used, metric, rejected inputs).
Cameras whose state is older than state_timeout_s are left out of planning until they report again and
named in diagnostics (``stale_cameras``, ``stale_camera_count``); a camera whose transition outlives
the plan (a time to goal beyond the horizon, or still moving after its commanded step ended) is
pre-empted and re-commanded (ptz_control.camera_watch).

With ``cycle_on_tracks`` (lockstep, ``./scripts/ptz sim --lockstep``) a cycle is not timer-driven: it
runs for the TrackArray stamped on the cycle grid T = k * cycle_period_s, with each camera's
ptz/state stamped T (the in-process runner's order: the tracks and head states as of T), and its
commands and /plan are stamped T.
"""

from __future__ import annotations

import functools
import math
import time
from typing import Any

from geometry_msgs.msg import Point
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from ptz_common.conversions import ptz_setting_msg, s_to_stamp, stamp_to_ns
from ptz_common.diagnostics import NodeHealth
from ptz_common.markers import PlanMarkers
from ptz_common.node_main import run_node
from ptz_common.params import declare_params, refuses_unbuildable
from ptz_common.qos import LATCHED_QOS, sensor_qos
from ptz_control.api import scenario_planner
from ptz_control.camera_watch import CameraWatch, Review, recommand
from ptz_control.ilie_welch.cycle import IlieWelchPolicy
from ptz_control.inputs import roi_estimate
from ptz_control.lockstep import LockstepCycle
from ptz_control.model import (
    PARAMS,
    CameraState,
    PlannerConfig,
    PlanResult,
    ROIEstimate,
    Step,
    setting_tuple,
    timed_step,
)
from ptz_core.scenario import load_scenario
from ptz_msgs.msg import Agency, CameraPlan, NetworkPlan, PlanStep, PtzCommand, PtzState, Track, TrackArray

LOCKSTEP_STATE_WAIT_S = 10.0  # cycle_on_tracks: longest wait (wall) for the camera states of a cycle

MODE_ENUM = {
    "heuristic": NetworkPlan.SEARCH_HEURISTIC,
    "selective": NetworkPlan.SEARCH_SELECTIVE,
    "exhaustive": NetworkPlan.SEARCH_EXHAUSTIVE,
}


def roi_from_track(t: Track, gps_period_steps: int, gps_sigma_m: float) -> ROIEstimate | None:
    """Track -> ROIEstimate (ptz_control.inputs.roi_estimate), or None when malformed."""
    p, v = t.position, t.velocity
    return roi_estimate(t.id, (p.x, p.y, p.z), (v.x, v.y, v.z), t.covariance, gps_period_steps, gps_sigma_m)


def state_from_msg(msg: PtzState) -> CameraState | None:
    """PtzState -> CameraState (None if its setting is not finite)."""
    c, g = msg.current, msg.goal
    vals = [c.pan_rad, c.tilt_rad, c.zoom]
    if not all(math.isfinite(v) for v in vals) or c.zoom < 1.0:
        return None
    moving = msg.mode == PtzState.MODE_TRANSITIONING
    goal = (g.pan_rad, g.tilt_rad, g.zoom) if moving and g.zoom >= 1.0 else None
    return CameraState(
        msg.camera_id,
        *setting_tuple(vals),
        transitioning=moving,
        time_to_goal_s=float(msg.time_to_goal_s),
        goal=goal,
    )


def step_msg(step: Step, t0_s: float, dt_s: float, hfov_rad: float) -> PlanStep:
    """A step of the plan made at ``t0_s`` -> PlanStep (times by ptz_control.model.timed_step)."""
    timed = timed_step(step, t0_s, dt_s)
    m = PlanStep()
    m.setting = ptz_setting_msg(step.pan_rad, step.tilt_rad, step.zoom, hfov_rad)
    m.transition_start = s_to_stamp(timed.transition_start_s)
    m.dwell_start = s_to_stamp(timed.dwell_start_s)
    m.dwell_end = s_to_stamp(timed.dwell_end_s)
    m.agency_id = step.agency_id or ""
    m.purpose = int(step.purpose)
    return m


# why parameter values make no PlannerConfig (e.g. a detection ramp upside down), or None
config_problem = refuses_unbuildable(PlannerConfig.from_params)


class PlannerNode(Node):
    """Parameters -> PlannerConfig; /tracks + ptz/state -> Planner.step every cycle -> commands, plan.

    A parameter set at run time (every one not read-only in params/planner.yaml) takes effect at the
    next cycle: the configuration is rebuilt and handed to the planner, which keeps its decisions.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("planner", **kwargs)
        self.health = h = NodeHealth(self)
        self.params = p = declare_params(self, PARAMS, h, validate=config_problem,
                                         on_change=self._on_params)
        self._params_changed = False
        why = config_problem(p)
        if why is not None:  # values that pass one by one but not together: the configuration's defaults
            h.reject("bad_parameter", f"{why}; planning with the default configuration")
        cfg = PlannerConfig.from_params(p) if why is None else PlannerConfig(dt_s=p["cycle_period_s"])
        sc = load_scenario(p["scenario"])
        self.cameras = {c.id: c.model for c in sc.cameras}
        self.config = cfg
        self.planner = scenario_planner(sc, cfg, p["policy"], entry_zones=True)
        self._entry_zones = list(self.planner.entry_zones)  # surveyed while entry_zones is true
        self._apply_tasks()
        self.searches = isinstance(self.planner.policy, IlieWelchPolicy)  # reports the search mode it used
        self.watch = CameraWatch(list(self.cameras))  # receive times, stale cameras, overlong transitions
        self._stale: set[str] = set()
        self.tracks: TrackArray | None = None
        self.tracks_rx_s = -1e9
        self.step_index: dict[str, int] = {}
        self.cmd_pubs = {
            cid: self.create_publisher(PtzCommand, f"{cid}/ptz/command", 10) for cid in self.cameras
        }
        self.lockstep = p["cycle_on_tracks"]
        # lockstep: the tracks and states of scenario t = 0 come once, while the clock is held; latched
        # (transient_local) they reach this node even if it matched their publishers after that
        in_qos = LATCHED_QOS if self.lockstep else 10
        state_qos = LATCHED_QOS if self.lockstep else sensor_qos(p["sensor_qos_reliability"])
        for cid in self.cameras:
            self.create_subscription(PtzState, f"{cid}/ptz/state", functools.partial(self._on_state, cid),
                                     state_qos)
        self.create_subscription(TrackArray, "tracks", self._on_tracks, in_qos)
        self._lockstep = LockstepCycle(round(cfg.dt_s * 1e9), wait_s=LOCKSTEP_STATE_WAIT_S)
        self.plan_pub = self.create_publisher(NetworkPlan, "plan", LATCHED_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, "plan/markers", 10)
        extent_m = self.planner.site.extent_m
        assert extent_m is not None  # Site.__post_init__ sets it
        self.plan_markers = PlanMarkers(extent_m, self.planner.site.ground_z_m)
        if self.lockstep:
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            self.timer = self.create_timer(0.1, self._try_cycle, clock=steady)  # the states' wait timeout
        else:
            self.timer = self.create_timer(cfg.dt_s, self._cycle)
        h.set_value("policy", p["policy"])
        h.set_value("cameras_known", len(self.cameras))

    # ------------------------------------------------------------------ parameters
    def _on_params(self, changed: dict[str, Any]) -> None:
        """A successful set: the next cycle plans with it."""
        self._params_changed = True

    def _apply_tasks(self) -> None:
        p, planner = self.params, self.planner
        planner.entry_zones = self._entry_zones if p["entry_zones"] else []
        planner.entry_zone_importance = p["entry_zone_importance"]
        planner.follow_id = p["follow_track_id"] or None
        planner.follow_importance = p["follow_importance"]

    def _apply_params(self) -> None:
        """Rebuild the configuration from the current values and give it to the planner."""
        self._params_changed = False
        self.config = PlannerConfig.from_params(self.params)
        self.planner.configure(self.config)
        self._apply_tasks()
        self.health.count("reconfigured")

    # ------------------------------------------------------------------ inputs
    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_state(self, cid: str, msg: PtzState) -> None:
        if msg.camera_id and msg.camera_id != cid:
            self.health.reject("state_wrong_camera", f"{msg.camera_id} on {cid}/ptz/state")
            return
        st = state_from_msg(msg)
        if st is None:
            self.health.reject("state_malformed", f"{cid}/ptz/state")
            return
        cs = CameraState(cid, st.pan_rad, st.tilt_rad, st.zoom, st.transitioning, st.time_to_goal_s, st.goal)
        self.watch.on_state(cid, self._now_s(), cs)
        if self.lockstep:
            self._lockstep.add_state(cid, stamp_to_ns(msg.header.stamp), cs)
            self._try_cycle()

    def _on_tracks(self, msg: TrackArray) -> None:
        self.tracks = msg
        self.tracks_rx_s = self._now_s()
        if self.lockstep:
            self._lockstep.offer_tracks(stamp_to_ns(msg.header.stamp), msg, time.monotonic())
            self._try_cycle()

    def _try_cycle(self) -> None:
        """Lockstep: plan the pending cycle once every reporting camera's state stamped T is in."""
        timeout_ns = round(self.params["state_timeout_s"] * 1e9)
        cycle = self._lockstep.take(list(self.cameras), time.monotonic(), timeout_ns)
        if cycle is None:
            return
        t_ns, tracks, states, counts = cycle
        for name in counts:
            self.health.count(name)
        self._plan(t_ns * 1e-9, tracks, self._review(t_ns * 1e-9, states))

    # ------------------------------------------------------------------ cycle
    def _cycle(self) -> None:
        now, p = self._now_s(), self.params
        tracks = self.tracks if self.tracks is not None and now - self.tracks_rx_s <= p["track_timeout_s"] \
            else None
        self._plan(now, tracks, self._review(now))

    def _review(self, now: float, states: dict[str, CameraState] | None = None) -> Review:
        """The cameras to plan with (ptz_control.camera_watch): stale ones named in diagnostics and
        logged when they go silent or come back, overlong transitions pre-empted."""
        cfg, h = self.config, self.health
        review = self.watch.review(now, self.params["state_timeout_s"], cfg.horizon_steps * cfg.dt_s,
                                   cfg.dt_s, states)
        stale = set(review.stale)
        if stale - self._stale:
            self.get_logger().warning(f"cameras silent for over state_timeout_s, left out of planning: "
                                      f"{', '.join(sorted(stale - self._stale))}")
            h.count("cameras_gone_stale", len(stale - self._stale))
        if self._stale - stale:
            self.get_logger().info(f"cameras reporting again: {', '.join(sorted(self._stale - stale))}")
        self._stale = stale
        h.set_value("stale_cameras", ",".join(review.stale))
        h.set_value("stale_camera_count", len(review.stale))
        for cid, why in review.preempted.items():
            h.reject("overlong_transition", f"{cid}: {why}; re-planned and re-commanded")
            self.planner.policy.release(cid)
        return review

    def _plan(self, now: float, tracks: TrackArray | None, review: Review) -> None:
        """One planning cycle at time ``now`` from these tracks and the reviewed camera states."""
        t0 = time.perf_counter()
        if self._params_changed:
            self._apply_params()
        states = review.states
        live = list(states)
        rois: list[ROIEstimate] = []
        if tracks is not None:
            for t in tracks.tracks:
                if t.status == Track.STATUS_TENTATIVE:
                    continue
                r = roi_from_track(t, self.params["gps_period_steps"], self.params["gps_sigma_m"])
                if r is None:
                    self.health.reject("track_malformed", t.id)
                    continue
                rois.append(r)
        if not live:
            self.health.set_value("cameras_planned", 0)
            return
        try:
            res = self.planner.step(now, rois, states, cameras=[self.cameras[c] for c in live])
        except Exception as exc:  # noqa: BLE001 - never let a bad cycle kill the node
            self.health.reject("planning_error", repr(exc))
            return
        for cid, step in recommand(res, review.preempted, states).items():
            if cid not in res.commands:  # a pre-empted camera the policy did not command itself
                self.planner.policy.last_commanded[cid] = step.setting
            self._command(cid, step, now)
        self.plan_pub.publish(self._plan_msg(res, now))
        self.marker_pub.publish(self._markers(res, states, now))
        h = self.health
        h.count("cycles")
        h.count("plans_evaluated", res.plans_evaluated)
        h.set_value("cycle_time_s", f"{time.perf_counter() - t0:.4f}")
        h.set_value("mode_used", res.mode_used)
        h.set_value("budget_fallback", res.budget_fallback)
        h.set_value("metric_m", f"{res.metric:.4f}")
        h.set_value("cameras_planned", len(live))
        h.set_value("rois", len(rois))
        if res.budget_fallback:
            h.count("budget_fallbacks")

    def _command(self, cid: str, step: Step, now: float) -> None:
        cam = self.cameras[cid]
        m = PtzCommand()
        m.header.stamp = s_to_stamp(now)
        m.header.frame_id = "map"
        m.camera_id = cid
        hfov = float(cam.hfov_rad(step.zoom))
        m.goal = ptz_setting_msg(step.pan_rad, step.tilt_rad, step.zoom, hfov)
        m.step = step_msg(step, now, self.config.dt_s, hfov)
        self.watch.on_command(cid, timed_step(step, now, self.config.dt_s).dwell_end_s)
        self.step_index[cid] = self.step_index.get(cid, -1) + 1
        m.step_index = self.step_index[cid]
        self.cmd_pubs[cid].publish(m)
        self.health.count("commands")

    def _plan_msg(self, res: PlanResult, now: float) -> NetworkPlan:
        m = NetworkPlan()
        m.header.stamp = s_to_stamp(now)
        m.header.frame_id = "map"
        m.policy = res.policy
        for a in res.agencies:
            am = Agency()
            am.id = a.id
            am.member_track_ids = list(a.members)
            am.camera_ids = list(a.camera_ids)
            am.centroid = Point(x=float(a.centroid_m[0]), y=float(a.centroid_m[1]), z=float(a.centroid_m[2]))
            am.diameter_m = float(a.diameter_m)
            m.agencies.append(am)
        for cid, plan in res.plans.items():
            cp = CameraPlan()
            cp.camera_id = cid
            cp.agency_id = plan.agency_id or ""
            cam = self.cameras[cid]
            cp.steps = [step_msg(s, now, self.config.dt_s, float(cam.hfov_rad(s.zoom))) for s in plan.steps]
            m.plans.append(cp)
        m.metric = float(res.metric)
        m.horizon_s = self.config.horizon_steps * self.config.dt_s
        m.search_mode_requested = MODE_ENUM.get(res.mode_requested, NetworkPlan.SEARCH_NONE)
        m.search_mode_used = (
            MODE_ENUM.get(res.mode_used, NetworkPlan.SEARCH_NONE)
            if self.searches
            else NetworkPlan.SEARCH_NONE
        )
        m.budget_fallback = bool(res.budget_fallback)
        m.global_assignment_ran = bool(res.global_assignment_ran)
        m.plans_evaluated = int(res.plans_evaluated)
        m.compute_time_s = float(res.compute_time_s)
        return m

    def _markers(self, res: PlanResult, states: dict[str, CameraState], now: float) -> MarkerArray:
        """Fields of view at the cameras' current settings (capturing: dwelling and not waiting for a
        step to start) and the agencies, stamped like the plan."""
        views = []
        for cid, st in states.items():
            plan = res.plans.get(cid)
            step = plan.step_at(0) if plan else None
            capturing = not st.transitioning and not (step is not None and step.dwell_start > 0)
            views.append((self.cameras[cid], st.pan_rad, st.tilt_rad, st.zoom, capturing))
        header = Header(stamp=s_to_stamp(now), frame_id="map")
        return self.plan_markers.array(header, views, res.agencies, lifetime_s=2.0 * self.config.dt_s)


def main(args: list[str] | None = None) -> int:
    return run_node(PlannerNode, args)


if __name__ == "__main__":
    main()
