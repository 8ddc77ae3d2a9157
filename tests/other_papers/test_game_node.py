"""Topic-level: one game node per camera reaches the centralised game's equilibrium through
/game/proposals within the round bound, and each commands its own camera."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.parameter import Parameter

from ptz_common.conversions import matrix_to_row_major, s_to_stamp
from ptz_control.game_node import GameNode
from ptz_control.model import ROIEstimate
from ptz_control.other_papers.game_protocol import nearest_candidate
from ptz_control.other_papers.potential_game import GameConfig, build_game
from ptz_core.motion import MotionModel
from ptz_core.scenario import load_scenario
from ptz_msgs.msg import PtzCommand, Track, TrackArray


@pytest.mark.ros
def test_game_nodes_converge_and_command_their_cameras(ros):
    sc = load_scenario("hallway")
    ids, pos, vel = sc.target_states(5.0)
    P = MotionModel("PV", q=1.0).initial_covariance(np.eye(3) * 0.25)
    nodes = []
    for cid in sc.camera_ids:
        nodes.append(
            ros.add_node(
                GameNode(
                    context=ros.context,
                    parameter_overrides=[
                        Parameter("camera_id", value=cid),
                        Parameter("scenario", value="hallway"),
                        Parameter("max_rounds", value=10),
                        Parameter("round_timeout_s", value=2.0),
                    ],
                )
            )
        )
    probe = ros.make_node("probe")
    cmds = {cid: ros.collect(probe, PtzCommand, f"/{cid}/ptz/command") for cid in sc.camera_ids}
    props = ros.collect(probe, PtzCommand, "/game/proposals", qos=100)
    pub = probe.create_publisher(TrackArray, "/tracks", 10)
    ros.wait_for_subscribers(pub, n=len(nodes))
    ros.wait_until(
        lambda: all(n.count_subscribers("/game/proposals") >= len(nodes) + 1 for n in nodes),
        10.0,
        "proposal subscriptions matched",
    )
    msg = TrackArray()
    msg.header.stamp = s_to_stamp(5.0)
    msg.header.frame_id = "map"
    for i, p, v in zip(ids, pos, vel, strict=True):
        t = Track(id=i, status=Track.STATUS_CONFIRMED, existence_probability=1.0)
        t.position.x, t.position.y, t.position.z = (float(a) for a in p)
        t.velocity.x, t.velocity.y, t.velocity.z = (float(a) for a in v)
        t.covariance = matrix_to_row_major(P)
        msg.tracks.append(t)
    pub.publish(msg)
    for cid in sc.camera_ids:
        cmds[cid].wait_for(1, timeout_s=20.0)
    assert all(n.last_converged for n in nodes), [n.last_rounds for n in nodes]
    assert all(n.last_rounds <= 10 for n in nodes)
    # the distributed result is the centralised game's equilibrium from the same start
    cams = [c.model for c in sc.cameras]
    current = np.array([c.initial_ptz for c in sc.cameras], float)
    rois = [ROIEstimate(i, np.r_[p, v], P) for i, p, v in zip(ids, pos, vel, strict=True)]
    game = build_game(
        cams, rois, GameConfig(max_rounds=10), 1.0, current, None, sc.static_occluders
    )
    choice, values, converged = game.best_response_rounds([0] * len(cams))
    assert converged and np.all(np.diff(values) >= -1e-9)
    for j, cid in enumerate(sc.camera_ids):
        g = cmds[cid].messages[0].goal
        assert np.allclose([g.pan_rad, g.tilt_rad, g.zoom], game.terms[j].candidates[choice[j]], atol=1e-9)
    assert len(props.messages) >= len(nodes) * 2  # round 0 plus at least one round each
    # the potential of the joint proposals on the topic never decreases from round to round
    by_round: dict[int, dict[str, np.ndarray]] = {}
    for m in props.messages:
        by_round.setdefault(m.step_index, {})[m.camera_id] = np.array(
            [m.goal.pan_rad, m.goal.tilt_rad, m.goal.zoom]
        )
    rounds = sorted(by_round)
    assert rounds == list(range(len(rounds))) and len(rounds) - 1 <= 10
    v = []
    for r in rounds:
        joint = [
            nearest_candidate(game.terms[j].candidates, by_round[r][cid])
            for j, cid in enumerate(sc.camera_ids)
        ]
        v.append(game.value(joint))
    assert np.all(np.diff(v) >= -1e-9), v
    assert v[-1] == pytest.approx(values[-1])


@pytest.mark.ros
def test_game_node_rejects_malformed_tracks_and_still_commands(ros):
    node = ros.add_node(
        GameNode(
            context=ros.context,
            parameter_overrides=[
                Parameter("camera_id", value="cam1"),
                Parameter("scenario", value="hallway"),
                Parameter("round_timeout_s", value=0.2),
            ],
        )
    )
    probe = ros.make_node("probe")
    cmds = ros.collect(probe, PtzCommand, "/cam1/ptz/command")
    pub = probe.create_publisher(TrackArray, "/tracks", 10)
    ros.wait_for_subscribers(pub, n=1)
    msg = TrackArray()
    msg.header.stamp = s_to_stamp(3.0)
    bad = Track(id="bad")
    bad.covariance = [float("nan")] * 36
    msg.tracks.append(bad)
    pub.publish(msg)
    # the other three cameras never answer: the node times out, plays alone, and still commands
    cmds.wait_for(1, timeout_s=20.0)
    assert node.health.rejections.get("bad_track", 0) == 1
    assert node.cycles_done == 1
