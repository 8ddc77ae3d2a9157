"""game_node: one camera's player in the distributed potential game (Ding et al., Algorithm 1).

One node per camera, no central planner.  Every cycle (one TrackArray on ``tracks_topic``) the node
plays the protocol of ptz_control.other_papers.game_protocol (rounds, camera order, timeouts, convergence,
pre-emption) with the other nodes over ``proposals_topic``: a proposal is a PtzCommand with camera_id,
goal = proposed setting, header.stamp = the cycle's TrackArray stamp, step_index = round.  Every node
builds the same game (potential_game.build_game: all cameras' candidates and terms from the same
tracks and round-0 settings, the view angles remembered by potential_game.ViewAngleMemory).  At the
end of a cycle the node publishes its own setting on <camera_id>/ptz/command (names relative to the
node's namespace, the network's).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from rclpy.node import Node

from ptz_common.conversions import ns_to_stamp, ptz_setting_msg, row_major_to_matrix, stamp_to_ns
from ptz_common.diagnostics import NodeHealth
from ptz_common.node_main import run_node
from ptz_common.params import declare_params
from ptz_control.model import ROIEstimate
from ptz_control.other_papers.game_protocol import Actions, CycleOutcome, GameProtocol, Proposal
from ptz_control.other_papers.potential_game import GameConfig, GameState, ViewAngleMemory, build_game
from ptz_core.parameters import load_schema
from ptz_core.scenario import load_scenario
from ptz_msgs.msg import PtzCommand, TrackArray


class GameNode(Node):
    """Thin ROS adapter: messages <-> ptz_control.other_papers.game_protocol.GameProtocol for one camera."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("game_node", **kwargs)
        self.health = NodeHealth(self)
        p = declare_params(self, load_schema("ptz_control", "game_node"), self.health)
        self.camera_id, self.dt_s, scenario = p["camera_id"], p["cycle_s"], p["scenario"]
        sc = load_scenario(scenario)
        self.cameras = [c.model for c in sc.cameras]
        self.ids = [c.camera_id for c in self.cameras]
        if self.camera_id not in self.ids:
            raise ValueError(f"camera_id '{self.camera_id}' is not in scenario '{scenario}' ({self.ids})")
        self.me = self.ids.index(self.camera_id)
        self.config = GameConfig(max_rounds=p["max_rounds"], pixel_noise_px=p["pixel_noise_px"],
                                 p_bar=p["p_bar"], seed=p["seed"])
        self.occluders = sc.static_occluders
        initial = {c.id: np.asarray(c.initial_ptz, float) for c in sc.cameras}
        self.protocol = GameProtocol(self.ids, self.camera_id, initial, p["max_rounds"], p["round_timeout_s"])
        self.view_angles = ViewAngleMemory(self.cameras, self.config)
        self.pub_prop = self.create_publisher(PtzCommand, p["proposals_topic"], 50)
        self.pub_cmd = self.create_publisher(PtzCommand, f"{self.camera_id}/ptz/command", 10)
        self.create_subscription(PtzCommand, p["proposals_topic"], self._on_proposal, 50)
        self.create_subscription(TrackArray, p["tracks_topic"], self._on_tracks, 10)
        self.create_timer(0.02, self._step)
        self._rois: dict[int, list[ROIEstimate]] = {}  # the ROIs of the cycle being played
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
        cycle = stamp_to_ns(msg.header.stamp)

        def build(current: np.ndarray) -> GameState:
            return build_game(self.cameras, rois, self.config, self.dt_s, current,
                              self.view_angles.best_angle_rad, self.occluders)

        self._rois[cycle] = rois
        self._act(self.protocol.start_cycle(cycle, build, time.monotonic()))  # may finish the one before
        self._rois = {cycle: rois}

    def _on_proposal(self, msg: PtzCommand) -> None:
        s = np.array([msg.goal.pan_rad, msg.goal.tilt_rad, msg.goal.zoom], float)
        p = Proposal(stamp_to_ns(msg.header.stamp), int(msg.step_index), msg.camera_id, s)
        self._act(self.protocol.receive(p, time.monotonic()))

    def _step(self) -> None:
        self._act(self.protocol.step(time.monotonic()))

    # -- outputs -------------------------------------------------------------------------------
    def _act(self, acts: Actions) -> None:
        if acts.rejection is not None:
            self.health.reject(*acts.rejection)
        for p in acts.proposals:
            self.pub_prop.publish(self._msg(p.setting, ns_to_stamp(p.cycle), "game", p.round))
        for o in acts.finished:
            self._finish(o)

    def _msg(self, setting: np.ndarray, stamp: Time, frame_id: str, step_index: int = 0) -> PtzCommand:
        m = PtzCommand()
        m.header.stamp = stamp
        m.header.frame_id = frame_id
        m.camera_id = self.camera_id
        cam = self.cameras[self.me]
        m.goal = ptz_setting_msg(setting[0], setting[1], setting[2], float(cam.hfov_rad(setting[2])))
        m.step_index = step_index
        return m

    def _finish(self, o: CycleOutcome) -> None:
        if isinstance(o.game, GameState):  # the game build() made
            self.view_angles.record(o.game, o.choices[-1], self._rois.get(o.cycle, []))
        self.pub_cmd.publish(self._msg(o.setting, self.get_clock().now().to_msg(), f"{self.camera_id}_mount"))
        self.last_rounds, self.last_converged = o.rounds, o.converged
        self.cycles_done += 1
        self.health.count("cycles")
        self.health.count("converged" if o.converged else "not_converged")
        self.health.set_value("last_rounds", o.rounds)


def main(args: list[str] | None = None) -> int:
    return run_node(GameNode, args)
