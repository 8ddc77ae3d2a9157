"""Simulated PTZ camera driver, one per camera, namespaced by camera id.

Names (ptz_core.names.camera_namespace): in the camera's namespace (NS/<camera_id>, camera_id from
its last component or the parameter) the camera topics are relative and the network's (the world's
``ground_truth``, lockstep ``plan``, ``diagnostics``) are the parent NS's; in a network namespace NS
(or the root) with a ``camera_id`` parameter they are ``<camera_id>/...`` and ``ground_truth``.
In: ``ptz/command`` (ptz_msgs/PtzCommand) and ``ground_truth``.
Out: ``ptz/state`` (ptz_msgs/PtzState), ``joint_states`` (<id>_pan, <id>_tilt, <id>_zoom) and
``camera_info`` (intrinsics at the current zoom) at state_rate_hz; ``detections`` (ptz_msgs/DetectionArray,
one per captured frame, none while the head is transitioning); optionally ``preview/image`` (a rendered
view) with its own ``preview/camera_info``.

The axes move per ptz_sim.driver.axes (plan step honoured); what a command means (validation,
clipping, lockstep stamping) is ptz_sim.driver.commands, the lockstep exposure and state grids
ptz_sim.driver.schedule (shared with the in-process runner); frames are simulated by
ptz_core.measurement.simulate_frame from the latest ground truth extrapolated to the exposure time.
Bad commands are clipped (out of limits) or refused (NaN, for another camera, slew speeds below
``min_speed_fraction`` of the max, a plan step more than ``max_step_lead_s`` ahead), counted by kind in
diagnostics, never fatal: the head keeps its last valid command.

Lockstep (``scenario_start_s`` > 0, the ROS time of scenario t = 0, as the world's clock_start_s):
the driver replicates the in-process runner (ptz_eval.runner) exactly. Exposures are on the grid
t_k = start + k / frame_rate (k >= 1), each simulated ``frame_delay_s`` after t_k from the exact
ground truth of the scenario at t_k, with the noise of measurement.frame_rng(seed, id, k); ptz/state
is published on the grid start + j / state_rate; a command takes effect at its header stamp (the
planning cycle it belongs to): it is applied, in stamp order, before anything stamped later is
computed, so its effect does not depend on when it arrives (one arriving after a frame it should
have changed is applied late and counted as ``late_command``).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image, JointState

from ptz_common.conversions import camera_info_msg, ptz_setting_msg, s_to_stamp, stamp_to_s
from ptz_common.drain import take_queued
from ptz_common.driver_messages import camera_node_setup, command_request, state_messages
from ptz_common.node_main import run_node
from ptz_common.qos import LATCHED_QOS
from ptz_core.measurement import frame_rng, simulate_frame
from ptz_core.scenario import CameraSpec, Scenario, ScenarioError, load_scenario
from ptz_msgs.msg import (
    Detection,
    DetectionArray,
    GroundTruthArray,
    NetworkPlan,
    PtzCommand,
    PtzState,
)
from ptz_sim.driver.axes import MODE_FAULT, PlanGate
from ptz_sim.driver.commands import CommandBounds, DriverHead
from ptz_sim.driver.schedule import LockstepSchedule


class CameraDriverNode(Node):
    """Thin adapter: parameters, messages <-> PtzAxes / simulate_frame, timers, diagnostics."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("camera_driver", **kwargs)
        self.names, self.health, self.params = camera_node_setup(self, "ptz_sim", "camera_driver")
        h, p = self.health, self.params
        self.seed, self.scenario_start_s = p["seed"], p["scenario_start_s"]
        self.camera_id = self.names.camera_id
        self.fault_reason = ""
        self.spec: CameraSpec | None = None
        self.scenario: Scenario | None = None
        if not self.camera_id:
            self.fault_reason = "no camera_id parameter and no namespace"
        else:
            try:
                self.scenario = load_scenario(p["scenario"], seed=self.seed)
                self.spec = self.scenario.camera(self.camera_id)
            except (ScenarioError, KeyError) as exc:
                self.fault_reason = str(exc)
        cam_topic, net_topic = self.names.camera, self.names.network
        # lockstep: the state stamped t = 0 comes once, while the clock is held; latched (transient_local)
        # it still reaches the planner and world if they match this publisher later
        self.state_pub = self.create_publisher(PtzState, cam_topic("ptz/state"),
                                               LATCHED_QOS if self.scenario_start_s > 0 else 10)
        if self.spec is None:
            self.get_logger().error(f"camera driver in fault: {self.fault_reason}")
            h.reject("bad_configuration", self.fault_reason)
            h.set_value("fault", self.fault_reason)
            self.create_timer(1.0 / p["state_rate_hz"], self._publish_fault)
            return
        self.cam = self.spec.model
        self.model = self.spec.detection
        if p["false_positives_per_frame"] >= 0:
            self.model = replace(self.model, false_positives_per_frame=float(p["false_positives_per_frame"]))
        self.frame_rate_hz = p["frame_rate_hz"] if p["frame_rate_hz"] > 0 else self.spec.frame_rate_hz
        self.rng = np.random.default_rng([self.seed, *self.camera_id.encode()])
        self.lockstep = self.scenario_start_s > 0
        self.head = DriverHead(self.cam, self.spec.initial_ptz,
                               self.scenario_start_s if self.lockstep else self._now_s(), self.lockstep,
                               CommandBounds(p["min_speed_fraction"], p["max_step_lead_s"]))
        self.axes = self.head.axes
        self.frame_index = 0
        self._t_first_s: float | None = None
        self.goal_hfov = float(self.cam.hfov_rad(self.axes.goal_ptz[2]))
        self._truth: GroundTruthArray | None = None
        self._truth_t_s = 0.0
        self.joint_pub = self.create_publisher(JointState, cam_topic("joint_states"), 10)
        self.info_pub = self.create_publisher(CameraInfo, cam_topic("camera_info"), 10)
        self.det_pub = self.create_publisher(DetectionArray, cam_topic("detections"), 10)
        self._cmd_sub = self.create_subscription(PtzCommand, cam_topic("ptz/command"), self._on_command, 10)
        self.create_subscription(GroundTruthArray, net_topic("ground_truth"), self._on_truth, 10)
        if self.lockstep:
            gate = None
            if p["plan_cycle_s"] > 0:
                gate = PlanGate(self.scenario_start_s, p["plan_cycle_s"], p["plan_wait_s"])
                self.create_subscription(NetworkPlan, net_topic("plan"), self._on_plan, 10)
            self._schedule = LockstepSchedule(self.scenario_start_s, self.frame_rate_hz, p["state_rate_hz"],
                                              p["frame_delay_s"], gate)
            # a steady (wall) timer reading the node clock: a sim clock held at a cycle still gets the
            # state stamped on it
            self.create_timer(0.01, self._lockstep_tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        else:
            self.create_timer(1.0 / p["state_rate_hz"], self._publish_state)
            self.create_timer(1.0 / self.frame_rate_hz, self._capture_frame)
        if p["publish_image"]:
            # the rendered view is image_scale x the camera's size: its own camera_info beside it
            self.image_pub = self.create_publisher(Image, cam_topic("preview/image"), 2)
            self.preview_info_pub = self.create_publisher(CameraInfo, cam_topic("preview/camera_info"), 2)
            self.create_timer(1.0 / p["image_rate_hz"], self._publish_image)
        assert self.scenario is not None  # the spec came from it
        self._static = self.scenario.static_occluders
        h.add_provider(lambda: {"frame_index": self.frame_index, "mode": self.axes.mode_at(self._now_s())})
        self.get_logger().info(
            f"camera '{self.camera_id}' of '{self.scenario.name}' at {self.cam.position_m.tolist()}, "
            f"{self.frame_rate_hz:g} Hz frames, state {p['state_rate_hz']:g} Hz"
        )

    # ------------------------------------------------------------------ helpers
    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _publish_fault(self) -> None:
        msg = PtzState(camera_id=self.camera_id, mode=MODE_FAULT, fault_reason=self.fault_reason[:500])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.state_pub.publish(msg)

    # ------------------------------------------------------------------ inputs
    def _on_truth(self, msg: GroundTruthArray) -> None:
        t = stamp_to_s(msg.header.stamp)
        if t < self._truth_t_s:
            self.health.reject("stale_ground_truth", f"stamp {t:.3f} older than {self._truth_t_s:.3f}")
            return
        self._truth, self._truth_t_s = msg, t

    def _on_command(self, msg: PtzCommand) -> None:
        out = self.head.command(command_request(msg), self.camera_id, self._now_s())
        for r in out.rejections:
            self.health.reject(r.reason, r.text)
        if out.late:
            self.health.count("late_command")
        if out.goal_ptz is not None:
            self.goal_hfov = float(self.cam.hfov_rad(out.goal_ptz[2]))
            self.health.count("commands_accepted")

    # ------------------------------------------------------------------ lockstep
    def _on_plan(self, msg: NetworkPlan) -> None:
        """A cycle's /plan: its commands were published before it, so take any still queued first."""
        for cmd, _ in take_queued(self._cmd_sub, 100, self.health, "ptz/command"):
            self._on_command(cmd)
        if self._schedule.gate is not None:
            self._schedule.gate.on_plan(stamp_to_s(msg.header.stamp))

    def _lockstep_tick(self) -> None:
        """Compute what the schedule says is due now (ptz_sim.driver.schedule): frames, then states."""
        due = self._schedule.due(self._now_s(), time.monotonic())
        for cycle_t in due.plan_timeouts:
            self.health.reject("plan_wait_timeout", f"no /plan for {cycle_t:.2f} s; going on")
        if due.frames_skipped:
            self.health.count("frames_skipped_clock_jump", due.frames_skipped)
        t0 = self.scenario_start_s
        assert self.scenario is not None  # frames are captured only without a fault
        for k, t_k in due.frames:
            axes = self.head.frame_axes(t_k)
            if axes.transitioning(t_k):
                self.health.count("frames_skipped_transitioning")
                continue
            pan, tilt, zoom = (float(v) for v in axes.setting_at(t_k))
            ids, pos, _vel, heights = self.scenario.target_states_with_heights(t_k - t0)
            self._simulate_and_publish(t_k, pan, tilt, zoom, ids, pos, heights,
                                       frame_rng(self.seed, self.camera_id, k))
        for t_s in due.states:
            self.head.state_axes(t_s)
            self._publish_state(t_s)

    # ------------------------------------------------------------------ outputs
    def _publish_state(self, t_s: float | None = None) -> None:
        now = self._now_s() if t_s is None else t_s
        stamp = s_to_stamp(now) if now > 0 else self.get_clock().now().to_msg()
        dt = 1e-3
        vel = (self.axes.setting_at(now + dt) - self.axes.setting_at(now)) / dt
        msg, js, info = state_messages(self.camera_id, self.cam, stamp, self.axes.setting_at(now),
                                       self.axes.goal_ptz, self.goal_hfov, self.axes.mode_at(now),
                                       self.axes.time_to_goal_s(now), self.axes.dwell_end_s, vel)
        self.state_pub.publish(msg)
        self.joint_pub.publish(js)
        self.info_pub.publish(info)

    def _truth_at(self, t_s: float) -> tuple[list[str], np.ndarray, np.ndarray]:
        msg = self._truth
        if msg is None or abs(t_s - self._truth_t_s) > self.params["ground_truth_timeout_s"]:
            return [], np.zeros((0, 3)), np.zeros(0)
        n = len(msg.targets)
        ids = [tg.id for tg in msg.targets]
        pos = np.array([[tg.position.x, tg.position.y, tg.position.z] for tg in msg.targets]).reshape(n, 3)
        vel = np.array([[tg.velocity.x, tg.velocity.y, tg.velocity.z] for tg in msg.targets]).reshape(n, 3)
        heights = np.array([tg.height_m for tg in msg.targets])
        return ids, pos + vel * (t_s - self._truth_t_s), heights

    def _capture_frame(self) -> None:
        t = self._now_s()
        if t <= 0.0:
            return
        if self._t_first_s is None:
            self._t_first_s = t
        if t <= self._t_first_s:
            return  # no frame at the first clock reading (scenario t = 0): frames from t > 0
        if self.axes.transitioning(t):
            self.health.count("frames_skipped_transitioning")
            return
        pan, tilt, zoom = (float(v) for v in self.axes.setting_at(t))
        ids, pos, heights = self._truth_at(t)
        self._simulate_and_publish(t, pan, tilt, zoom, ids, pos, heights, self.rng)

    def _simulate_and_publish(self, t: float, pan: float, tilt: float, zoom: float, ids: list[str],
                              pos: np.ndarray, heights: np.ndarray, rng: np.random.Generator) -> None:
        fr = simulate_frame(
            self.cam,
            self.model,
            pan,
            tilt,
            zoom,
            ids,
            pos,
            heights,
            self._static,
            rng,
            autofocus=self.params["autofocus"],
        )
        msg = DetectionArray(
            camera_id=self.camera_id,
            width_px=self.cam.width_px,
            height_px=self.cam.height_px,
            frame_index=self.frame_index,
        )
        msg.header.stamp = s_to_stamp(t)
        msg.header.frame_id = self.cam.optical_frame
        msg.ptz = ptz_setting_msg(pan, tilt, zoom, float(self.cam.hfov_rad(zoom)))
        uv, cov = fr.uv_px.tolist(), fr.covariance_px2.reshape(-1, 4).tolist()
        hpx, wpx, conf = fr.height_px.tolist(), fr.width_px.tolist(), fr.confidence.tolist()
        msg.detections = [
            Detection(
                u_px=uv[k][0],
                v_px=uv[k][1],
                covariance_px2=cov[k],
                height_px=hpx[k],
                width_px=wpx[k],
                confidence=conf[k],
                ground_truth_id=fr.ground_truth_ids[k],
            )
            for k in range(len(fr))
        ]
        self.det_pub.publish(msg)
        self.frame_index += 1
        self.health.count("frames_published")
        self.health.count("detections_published", len(fr))

    def _publish_image(self) -> None:
        from ptz_sim.render import render_view  # imports cv2: only drivers that publish images pay for it

        t = self._now_s()
        pan, tilt, zoom = (float(v) for v in self.axes.setting_at(t))
        ids, pos, heights = self._truth_at(t)
        img = render_view(
            self.cam,
            pan,
            tilt,
            zoom,
            pos,
            heights,
            ids,
            self._static,
            scale=self.params["image_scale"],
            transitioning=self.axes.transitioning(t),
        )
        msg = Image(
            height=img.shape[0],
            width=img.shape[1],
            encoding="bgr8",
            is_bigendian=0,
            step=img.shape[1] * 3,
            data=img.tobytes(),
        )
        msg.header.stamp = s_to_stamp(t) if t > 0 else self.get_clock().now().to_msg()
        msg.header.frame_id = self.cam.optical_frame
        self.image_pub.publish(msg)
        scale = self.params["image_scale"]
        self.preview_info_pub.publish(camera_info_msg(self.cam, zoom, msg.header.stamp, scale))


def main(args: list[str] | None = None) -> int:
    return run_node(CameraDriverNode, args)
