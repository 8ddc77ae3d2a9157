"""game_node: one camera's player in the distributed potential game (Ding et al., Algorithm 1).

One node per camera, no central planner.  Every cycle (one TrackArray on ``tracks_topic``):
round 0: each node broadcasts its current setting on ``proposals_topic`` (a PtzCommand: camera_id,
goal = proposed setting, header.stamp = the cycle's TrackArray stamp, step_index = round).  When all
round-0 proposals are in (or ``round_timeout_s`` passed) every node builds the same game
(potential_game.build_game: all cameras' candidates and terms from the same tracks and settings).
Rounds r >= 1: cameras act in the order of ``camera_ids``; a camera's turn comes when the cameras
before it have proposed for round r (or timed out); it best-responds to the latest proposals and
broadcasts.  A round in which no camera changed ends the cycle (converged); so does ``max_rounds``.
The node then publishes its own setting on /<camera_id>/ptz/command.
"""

from __future__ import annotations

import time

import numpy as np
from rclpy.node import Node

from ptz_common import params
from ptz_common.conversions import ptz_setting_msg, row_major_to_matrix, stamp_to_ns
from ptz_common.diagnostics import NodeHealth
from ptz_common.node_main import run_node
from ptz_control.model import ROIEstimate
from ptz_control.other_papers.potential_game import GameConfig, build_game, nearest_candidate
from ptz_msgs.msg import PtzCommand, TrackArray


class GameNode(Node):
    """Thin ROS adapter around ptz_control.potential_game for one camera."""

    def __init__(self, **kwargs) -> None:
        super().__init__("game_node", **kwargs)
        self.health = NodeHealth(self)
        h = self.health
        self.camera_id = params.declare(self, "camera_id", "cam1", "This node's camera", health=h)
        scenario = params.declare(
            self, "scenario", "exercise", "Scenario (name or YAML path) giving all cameras' models", health=h
        )
        self.max_rounds = params.declare(
            self, "max_rounds", 10, "Round bound per cycle", min_value=1, max_value=100, health=h
        )
        self.round_timeout_s = params.declare(
            self,
            "round_timeout_s",
            0.5,
            "Wait this long for a camera's proposal before using its last one",
            min_value=0.01,
            max_value=10.0,
            health=h,
        )
        self.dt_s = params.declare(
            self, "cycle_s", 1.0, "Prediction horizon of a cycle, s", min_value=0.05, max_value=10.0, health=h
        )
        noise = params.declare(
            self,
            "pixel_noise_px",
            1.0,
            "Measurement noise sigma, px",
            min_value=0.01,
            max_value=100.0,
            health=h,
        )
        p_bar = params.declare(
            self,
            "p_bar",
            100.0,
            "Tracking threshold on U_T (Eq. 14), 1/m^2",
            min_value=0.0,
            max_value=1e9,
            health=h,
        )
        tracks_topic = params.declare(self, "tracks_topic", "/tracks", "TrackArray input", health=h)
        prop_topic = params.declare(
            self, "proposals_topic", "/game/proposals", "Shared proposals topic", health=h
        )
        from ptz_core.scenario import load_scenario

        sc = load_scenario(scenario)
        self.cameras = [c.model for c in sc.cameras]
        self.ids = [c.camera_id for c in self.cameras]
        if self.camera_id not in self.ids:
            raise ValueError(f"camera_id '{self.camera_id}' is not in scenario '{scenario}' ({self.ids})")
        self.me = self.ids.index(self.camera_id)
        self.initial = {c.id: np.asarray(c.initial_ptz, float) for c in sc.cameras}
        self.config = GameConfig(max_rounds=self.max_rounds, pixel_noise_px=noise, p_bar=p_bar)
        self.box_min, self.box_max = sc.occluder_min_m, sc.occluder_max_m
        self.known = dict(self.initial)  # latest setting of every camera
        self.pub_prop = self.create_publisher(PtzCommand, prop_topic, 50)
        self.pub_cmd = self.create_publisher(PtzCommand, f"/{self.camera_id}/ptz/command", 10)
        self.create_subscription(PtzCommand, prop_topic, self._on_proposal, 50)
        self.create_subscription(TrackArray, tracks_topic, self._on_tracks, 10)
        self.create_timer(0.02, self._step)
        self.cycle: int | None = None
        self.cycles_done = 0
        self.last_rounds = 0
        self.last_converged = False

    # -- inputs --------------------------------------------------------------------------------
    def _on_tracks(self, msg: TrackArray) -> None:
        rois = []
        for t in msg.tracks:
            try:
                P = row_major_to_matrix(t.covariance, 6)
                x = np.array(
                    [t.position.x, t.position.y, t.position.z, t.velocity.x, t.velocity.y, t.velocity.z]
                )
                if not (np.all(np.isfinite(x)) and np.all(np.isfinite(P))) or np.any(
                    np.linalg.eigvalsh(0.5 * (P + P.T)) <= 0
                ):
                    raise ValueError("non-finite or not positive definite")
            except ValueError as exc:
                self.health.reject("bad_track", str(exc))
                continue
            rois.append(ROIEstimate(t.id, x, P))
        if self.cycle is not None:
            self._finish(converged=False)  # a new cycle pre-empts an unfinished one
        self.cycle = stamp_to_ns(msg.header.stamp)
        self.rois = rois
        self.props: dict[tuple[int, str], np.ndarray] = {}
        self.game = None
        self.round = 0
        self.round_started = time.monotonic()
        self._propose(0, self.known[self.camera_id])

    def _on_proposal(self, msg: PtzCommand) -> None:
        if msg.camera_id not in self.ids:
            self.health.reject("unknown_camera", msg.camera_id)
            return
        s = np.array([msg.goal.pan_rad, msg.goal.tilt_rad, msg.goal.zoom], float)
        if not np.all(np.isfinite(s)):
            self.health.reject("bad_proposal", "non-finite setting")
            return
        if self.cycle is None or stamp_to_ns(msg.header.stamp) != self.cycle:
            if msg.step_index == 0:
                self.known[msg.camera_id] = s
            return
        self.props[(int(msg.step_index), msg.camera_id)] = s
        self._step()

    def _propose(self, rnd: int, setting: np.ndarray) -> None:
        from ptz_common.conversions import ns_to_stamp

        m = PtzCommand()
        m.header.stamp = ns_to_stamp(self.cycle)
        m.header.frame_id = "game"
        m.camera_id = self.camera_id
        cam = self.cameras[self.me]
        m.goal = ptz_setting_msg(setting[0], setting[1], setting[2], float(cam.hfov_rad(setting[2])))
        m.step_index = rnd
        self.props[(rnd, self.camera_id)] = np.asarray(setting, float)
        self.pub_prop.publish(m)

    # -- the protocol ----------------------------------------------------------------------------
    def _latest(self, cid: str, upto: int) -> np.ndarray:
        for r in range(upto, -1, -1):
            if (r, cid) in self.props:
                return self.props[(r, cid)]
        return self.known[cid]

    def _step(self) -> None:
        if self.cycle is None:
            return
        timed_out = time.monotonic() - self.round_started > self.round_timeout_s
        if self.game is None:
            if not (all((0, c) in self.props for c in self.ids) or timed_out):
                return
            current = np.array([self._latest(c, 0) for c in self.ids])
            for c, s in zip(self.ids, current, strict=True):
                self.known[c] = s
            self.game = build_game(
                self.cameras, self.rois, self.config, self.dt_s, current, None, self.box_min, self.box_max
            )
            self.choice = [0] * len(self.ids)  # candidate 0 = current setting
            self.round = 1
            self.round_started = time.monotonic()
        r = self.round
        before = self.ids[: self.me]
        if (r, self.camera_id) not in self.props and (all((r, c) in self.props for c in before) or timed_out):
            choice = [
                nearest_candidate(self.game.terms[j].candidates, self._latest(c, r if j < self.me else r - 1))
                for j, c in enumerate(self.ids)
            ]
            b = self.game.best_response(self.me, choice)
            self._propose(r, self.game.terms[self.me].candidates[b])
        if all((r, c) in self.props for c in self.ids) or (timed_out and (r, self.camera_id) in self.props):
            changed = any(
                np.any(np.abs(self._latest(c, r) - self._latest(c, r - 1)) > 1e-9) for c in self.ids
            )
            if not changed:
                self._finish(converged=True)
            elif r >= self.max_rounds:
                self._finish(converged=False)
            else:
                self.round += 1
                self.round_started = time.monotonic()

    def _finish(self, converged: bool) -> None:
        r = self.round
        mine = self._latest(self.camera_id, r)
        for c in self.ids:
            self.known[c] = self._latest(c, r)
        cam = self.cameras[self.me]
        cmd = PtzCommand()
        cmd.header.stamp = self.get_clock().now().to_msg()
        cmd.header.frame_id = f"{self.camera_id}_mount"
        cmd.camera_id = self.camera_id
        cmd.goal = ptz_setting_msg(mine[0], mine[1], mine[2], float(cam.hfov_rad(mine[2])))
        self.pub_cmd.publish(cmd)
        self.last_rounds, self.last_converged = r, converged
        self.cycles_done += 1
        self.health.count("cycles")
        self.health.count("converged" if converged else "not_converged")
        self.health.set_value("last_rounds", r)
        self.cycle = None


def main(args=None) -> int:
    return run_node(GameNode, args)
