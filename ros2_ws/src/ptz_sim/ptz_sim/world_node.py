"""World node: advances a scenario's ground truth and publishes it with simulated GPS.

Publishes ``ground_truth`` (ptz_msgs/GroundTruthArray, latched, evaluation only), ``gps/<unit_id>/fix``
(sensor_msgs/NavSatFix, frame_id = unit id, ENU covariance) and, with ``publish_clock``, ``/clock`` so
the graph (started with use_sim_time) runs at ``rate`` x real time. Subscribes to every scenario
camera's ``<camera_id>/ptz/state`` (``sensor_qos_reliability``) to fill TargetState.visible_from.
Topic names are relative to the node's namespace but ``/clock``, absolute as rclpy's sim-time
subscription is: a network in a namespace NS remaps it for every node (``-r /clock:=/NS/clock``).

Lockstep (``lockstep`` with publish_clock, for ``./scripts/ptz sim --lockstep``): ground truth is
published at the exact grid times k / ground_truth_rate_hz, and the clock waits at each planning
cycle T = n * cycle_s (plus ``barrier_lead_s``) until a /plan stamped >= T has arrived (at most
``barrier_timeout_s`` wall seconds, then it goes on and counts it), so the planner's commands of
cycle T reach the drivers before they expose after T however long the planning took. The clock also
never runs more than ``pace_lead_s`` ahead of the newest /tracks stamp and of every camera's newest
ptz/state stamp: a loaded machine slows the sim clock down instead of making inputs late.

Restart (``resume_file``, ptz_sim.world_resume): the node keeps a resume state there; started again
(after a SIGKILL, by the orchestrator) it continues the same clock origin, rate and scenario time
from the file's bound instead of scenario t = 0 (no start hold: only a wait of at most
``RESUME_MATCH_S`` for its publishers to be matched again), so /clock never jumps and people do not
go back to their starts.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import NavSatFix, NavSatStatus

from ptz_common.conversions import s_to_stamp
from ptz_common.diagnostics import NodeHealth
from ptz_common.node_main import run_node
from ptz_common.params import declare_params
from ptz_common.qos import LATCHED_QOS, sensor_qos
from ptz_core.parameters import load_schema
from ptz_core.scenario import ScenarioError, load_scenario
from ptz_core.world import GpsFix, World
from ptz_msgs.msg import GroundTruthArray, NetworkPlan, PtzState, TargetState, TrackArray
from ptz_msgs.srv import SetRate
from ptz_sim import world_resume
from ptz_sim.world_clock import CycleBarrier
from ptz_sim.world_resume import RESUME_MATCH_S, ResumeError, ResumeState, ResumeWriter


class WorldNode(Node):
    """Thin adapter around ptz_core.world.World (ground truth, GPS) with an optional sim clock."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("world", **kwargs)
        self.health = h = NodeHealth(self)
        # params/world.yaml; rate, visibility_threshold and visible_from_rate_hz may change at run time
        self.params = p = declare_params(self, load_schema("ptz_sim", "world"), h,
                                         validate=self._params_problem, on_change=self._on_params)
        self.rate = p["rate"]  # a set of the parameter (or ~/set_rate, which sets it) changes it
        self.publish_clock, self.lockstep = p["publish_clock"], p["lockstep"]
        self._barrier: CycleBarrier | None = None  # lockstep: built once the scenario is known
        self._gt_k = 0
        self._visible: dict[str, list[str]] = {}
        self._next_visible_s = 0.0
        self.world: World | None = None
        try:
            sc = load_scenario(p["scenario"], seed=p["seed"])
            self.world = world = World(sc, seed=p["seed"], loop=p["loop"])
        except ScenarioError as exc:
            self.get_logger().error(f"cannot load scenario: {exc}")
            h.reject("bad_scenario", str(exc))
            h.set_value("fault", str(exc))
            return
        clock = f"sim x{self.rate}" if self.publish_clock else "ROS"
        self.get_logger().info(
            f"scenario '{sc.name}': {len(sc.cameras)} cameras, {len(sc.targets)} targets, "
            f"{len(sc.gps_units)} GPS units, {sc.duration_s:.0f} s; clock {clock}"
        )
        resumed = self._load_resume()
        # latched: a recorder that matched late still gets the ground truth of the run's first instants
        self.gt_pub = self.create_publisher(GroundTruthArray, "ground_truth", LATCHED_QOS)
        self.gps_pubs = {u.id: self.create_publisher(NavSatFix, f"gps/{u.id}/fix", 10) for u in sc.gps_units}
        self.camera_settings: dict[str, tuple[float, float, float]] = {}
        # lockstep: states, tracks and the first plan come once at t = 0 while the clock is held; asking
        # for the latched (transient_local) history, this node gets them even if it matched late
        in_qos = LATCHED_QOS if self.lockstep else 10
        state_qos = LATCHED_QOS if self.lockstep else sensor_qos(p["sensor_qos_reliability"])
        for c in sc.cameras:
            self.create_subscription(
                PtzState, f"{c.id}/ptz/state", functools.partial(self._on_state, c.id), state_qos
            )
        self._next_gt_s = 0.0
        self._t0_ros_s: float | None = None if resumed is None else resumed.t0_s
        self._hold_until: float | None = None
        self._match_wait_s, self._plan_wait_s = 30.0, p["start_timeout_s"]  # longest start-hold waits
        self._t_floor_s = 0.0  # scenario time never goes below this (a resumed world's start)
        self._resume: ResumeWriter | None = None
        self._fast_forward = resumed is not None and not self.publish_clock  # ROS clock: at the first tick
        if self.publish_clock:
            if self.get_parameter("use_sim_time").value:
                self.get_logger().warning(
                    "publish_clock with use_sim_time: the world is the clock; use_sim_time off"
                )
                self.set_parameters([Parameter("use_sim_time", value=False)])
            self.clock_pub = self.create_publisher(ClockMsg, "/clock", 10)
            # whole seconds when taken from the wall clock: grid stamps of rates dividing 1 Hz align
            if self._t0_ros_s is None:  # (a resumed world keeps its file's)
                self._t0_ros_s = p["clock_start_s"] or float(math.floor(time.time()))
            self._hold_until = time.monotonic() + p["start_hold_s"]
            self._wall0 = time.monotonic()
            self._sim_at_wall0 = 0.0
            if resumed is not None and resumed.started:  # no start hold: only matching, briefly
                self._hold_until = time.monotonic()
                self._match_wait_s = self._plan_wait_s = RESUME_MATCH_S
                self._t_floor_s = resumed.t_s
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            self.create_timer(1.0 / p["clock_rate_hz"], self._tick_clock, clock=steady)
            if self.lockstep:
                self._barrier = CycleBarrier(len(sc.cameras), p["cycle_s"], p["barrier_lead_s"],
                                             p["barrier_timeout_s"], p["pace_lead_s"])
                self.create_subscription(NetworkPlan, "plan", self._on_plan, in_qos)
                self.create_subscription(TrackArray, "tracks", self._on_tracks, in_qos)
        else:
            self.create_timer(1.0 / max(p["ground_truth_rate_hz"], 10.0), self._tick_ros)
        self._last_t_s = 0.0
        if resumed is not None and self.publish_clock:
            self._resume_clock(resumed)
        if p["resume_file"] and self._t0_ros_s is not None:
            self._start_writer(resumed)
        self.create_service(SetRate, "~/set_rate", self._on_set_rate)
        h.add_provider(lambda: {"sim_time_s": f"{self._last_t_s:.3f}", "gps_dropped": world.gps.dropped})

    # ------------------------------------------------------------------ restart
    def _load_resume(self) -> ResumeState | None:
        """The resume_file's state when this is a restart of the same run (else None; a file that
        cannot be used is refused and counted, and the scenario starts at t = 0)."""
        p = self.params
        if not p["resume_file"]:
            return None
        try:
            state = world_resume.load(p["resume_file"])
            if state is not None:
                state.check(scenario=p["scenario"], seed=p["seed"], loop=p["loop"],
                            publish_clock=p["publish_clock"], lockstep=p["lockstep"])
                if p["publish_clock"] and p["clock_start_s"] > 0:
                    state.check(t0_ns=round(p["clock_start_s"] * 1e9))
        except ResumeError as exc:
            self.health.reject("resume_refused", f"{exc}; starting at scenario t = 0")
            return None
        if state is not None:
            self.get_logger().info(
                f"restarted: resuming from {p['resume_file']} (scenario t {state.t_s:.3f} s, clock origin "
                f"{state.t0_s:.3f} s, rate {state.rate:g}{'' if state.started else ', start hold again'})")
        return state

    def _resume_clock(self, state: ResumeState) -> None:
        """A restarted sim clock: the file's rate (a ~/set_rate survives), and, once time had started,
        the scenario from the file's bound on."""
        if state.rate != self.rate:
            res = self.set_parameters([Parameter("rate", value=state.rate)])[0]
            if not res.successful:
                self.health.reject("resume_refused", f"rate {state.rate}: {res.reason}; rate {self.rate}")
        self._wall0 = time.monotonic()
        self._sim_at_wall0 = state.t_s if state.started else 0.0
        if state.started:
            self._resume_from(state.t_s)

    def _resume_from(self, t_s: float) -> None:
        """Continue the scenario at ``t_s``: the GPS fixes and ground truth due before it are skipped
        (the GPS noise stream stays the one of an uninterrupted run)."""
        assert self.world is not None
        self.world.gps.fixes_until(t_s, time_map=self.world.scenario_time_s)
        self._gt_k = math.ceil(t_s * self.params["ground_truth_rate_hz"] - 1e-9)
        self._next_gt_s = self._next_visible_s = self._last_t_s = t_s
        self.health.count("resumed")
        self.health.set_value("resumed_at_s", f"{t_s:.3f}")

    def _start_writer(self, resumed: ResumeState | None) -> None:
        p = self.params
        state = resumed or ResumeState(p["scenario"], p["seed"], p["loop"], p["publish_clock"], p["lockstep"],
                                       round(self._t0_s * 1e9), 0, float(self.rate), False)
        try:
            self._resume = ResumeWriter(p["resume_file"], state)
        except OSError as exc:
            self.health.reject("resume_write_failed", f"{p['resume_file']}: {exc}; a restart starts at t = 0")

    def _allow(self, t_s: float, started: bool = True) -> None:
        """Before publishing scenario time ``t_s``: the resume file's bound covers it."""
        if self._resume is None:
            return
        try:
            self._resume.allow(t_s, self.rate if self.publish_clock else 1.0, started)
        except OSError as exc:
            self.health.reject("resume_write_failed", f"{self.params['resume_file']}: {exc}")

    # ------------------------------------------------------------------ time
    @property
    def _t0_s(self) -> float:
        """ROS time of scenario t = 0: set at start with publish_clock, else at the first tick."""
        assert self._t0_ros_s is not None
        return self._t0_ros_s

    def _sim_t_s(self) -> float:
        return self._sim_at_wall0 + self.rate * (time.monotonic() - self._wall0)

    def _tick_clock(self) -> None:
        if self._hold_until is not None:
            now = time.monotonic()
            # lockstep: also until the first cycle's /plan (every node is up and on the clock by then)
            no_plan = self._barrier is not None and self._barrier.plan_s < 0.0
            p = self.params
            first_plan_due = no_plan and now < self._hold_until + self._plan_wait_s
            missing = any(pub.get_subscription_count() < p["start_subscribers"]
                          for pub in self.gps_pubs.values()) or \
                self.clock_pub.get_subscription_count() < p["start_clock_subscribers"]
            unmatched = missing and now < self._hold_until + self._match_wait_s
            if now < self._hold_until or first_plan_due or unmatched:
                held_t = self._sim_at_wall0  # scenario t = 0, or where a restarted world resumes
                self._allow(held_t, started=held_t > 0.0)
                self.clock_pub.publish(ClockMsg(clock=s_to_stamp(self._t0_s + held_t)))
                return
            held_s = now - self._hold_until + p["start_hold_s"]
            if no_plan:
                self.health.reject("start_timeout", f"no /plan after {held_s:.1f} s; the clock starts anyway")
            if missing:
                self.health.reject("start_unmatched", "GPS fixes or /clock lack subscribers after "
                                   f"{self._match_wait_s:g} s; starting")
            if self._t_floor_s > 0.0:
                self.get_logger().info(f"scenario time resumes at {self._t_floor_s:.3f} s "
                                       f"(held {held_s - p['start_hold_s']:.1f} s)")
            else:
                self.get_logger().info(f"scenario time starts (start hold {held_s:.1f} s)")
            self._hold_until = None
            self._wall0 = time.monotonic()  # scenario time starts now
        t = self._sim_t_s()
        if self._barrier is not None:
            now = time.monotonic()
            held, timed_out = self._barrier.limit(t, now)
            held = max(held, self._t_floor_s)  # a resumed world's start may lie past a cycle's wait
            for cycle_t in timed_out:
                self.health.reject("barrier_timeout", f"no /plan for t = {cycle_t:.1f} s; clock goes on")
            if held < t:
                self._sim_at_wall0, self._wall0 = held, now  # time resumes from there, no jump
                t = held
        self._allow(t)
        self.clock_pub.publish(ClockMsg(clock=s_to_stamp(self._t0_s + t)))
        self._step(t)

    def _on_plan(self, msg: NetworkPlan) -> None:
        assert self._barrier is not None  # subscribed in lockstep only
        self._barrier.on_plan(self._msg_t(msg.header.stamp))

    def _on_tracks(self, msg: TrackArray) -> None:
        assert self._barrier is not None  # subscribed in lockstep only
        self._barrier.on_tracks(self._msg_t(msg.header.stamp))

    def _msg_t(self, stamp: Time) -> float:
        return stamp.sec + stamp.nanosec * 1e-9 - self._t0_s

    def _tick_ros(self) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        if now <= 0.0:  # sim time not started yet
            return
        if self._t0_ros_s is None:
            self._t0_ros_s = now
            if self.params["resume_file"]:
                self._start_writer(None)
        t = now - self._t0_ros_s
        if self._fast_forward:  # resumed on the ROS clock: the scenario went on while the node was down
            self._fast_forward = False
            self._resume_from(t)
        self._allow(t)
        self._step(t)

    def _params_problem(self, values: Mapping[str, Any]) -> str | None:
        if values["rate"] != self.params["rate"] and not self.publish_clock:
            return "rate applies only with publish_clock"
        return None

    def _on_params(self, changed: dict[str, Any]) -> None:
        if "rate" in changed:  # sim time goes on from now at the new rate, without a jump
            self._sim_at_wall0, self._wall0 = self._sim_t_s(), time.monotonic()
            self.rate = float(changed["rate"])

    def _on_set_rate(self, request: SetRate.Request, response: SetRate.Response) -> SetRate.Response:
        """~/set_rate: a set of the ``rate`` parameter (the same checks, the parameter stays current)."""
        result = self.set_parameters([Parameter("rate", value=float(request.rate))])[0]
        response.success = result.successful
        response.message = f"rate {self.rate}" if result.successful else result.reason
        return response

    # ------------------------------------------------------------------ publishing
    def _on_state(self, camera_id: str, msg: PtzState) -> None:
        c = msg.current
        vals = (c.pan_rad, c.tilt_rad, c.zoom)
        if not all(np.isfinite(vals)) or c.zoom < 1.0:
            self.health.reject("bad_ptz_state", f"{camera_id}: {vals}")
            return
        self.camera_settings[camera_id] = vals
        if self._barrier is not None:
            self._barrier.on_state(camera_id, self._msg_t(msg.header.stamp))

    def _step(self, t_s: float) -> None:
        self._last_t_s = t_s
        assert self.world is not None
        gt_rate_hz = self.params["ground_truth_rate_hz"]
        if self.lockstep:
            while self._gt_k / gt_rate_hz <= t_s:
                self._publish_ground_truth(self._gt_k / gt_rate_hz)
                self._gt_k += 1
        elif t_s >= self._next_gt_s:
            self._publish_ground_truth(t_s)
            self._next_gt_s = max(self._next_gt_s + 1.0 / gt_rate_hz, t_s)
        for fix in self.world.gps.fixes_until(t_s, time_map=self.world.scenario_time_s):
            self._publish_fix(fix)

    def _stamp(self, t_s: float) -> Time:
        return s_to_stamp(self._t0_s + t_s)

    def _publish_ground_truth(self, t_s: float) -> None:
        assert self.world is not None
        truth = self.world.ground_truth(t_s)
        if t_s >= self._next_visible_s:  # the costly part (ray casting per camera): at a lower rate
            vis_list = self.world.visible_from(truth, dict(self.camera_settings),
                                               self.params["visibility_threshold"])
            self._visible = dict(zip(truth.ids, vis_list, strict=True))
            self._next_visible_s = t_s + 1.0 / self.params["visible_from_rate_hz"]
        vis = [self._visible.get(i, []) for i in truth.ids]
        msg = GroundTruthArray()
        msg.header.stamp = self._stamp(t_s)
        msg.header.frame_id = "map"
        for i, tid in enumerate(truth.ids):
            ts = TargetState(id=tid, height_m=float(truth.heights_m[i]), visible_from=vis[i])
            ts.position.x, ts.position.y, ts.position.z = (float(v) for v in truth.positions_m[i])
            ts.velocity.x, ts.velocity.y, ts.velocity.z = (float(v) for v in truth.velocities_m_s[i])
            msg.targets.append(ts)
        self.gt_pub.publish(msg)
        self.health.count("ground_truth_published")

    def _publish_fix(self, fix: GpsFix) -> None:
        msg = NavSatFix()
        msg.header.stamp = self._stamp(fix.t_s)
        msg.header.frame_id = fix.unit_id
        msg.status.status = NavSatStatus.STATUS_FIX
        msg.status.service = NavSatStatus.SERVICE_GPS
        msg.latitude, msg.longitude, msg.altitude = fix.lat_deg, fix.lon_deg, fix.alt_m
        msg.position_covariance = [float(v) for v in fix.covariance_enu_m2.ravel()]
        msg.position_covariance_type = fix.covariance_type  # a recorded unit's as recorded
        self.gps_pubs[fix.unit_id].publish(msg)
        self.health.count("gps_fixes_published")


def main(args: list[str] | None = None) -> int:
    return run_node(WorldNode, args)
