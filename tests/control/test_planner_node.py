"""Topic-level test of planner_node alone: fake camera states and tracks in, plans and commands out."""

import math

import pytest
from rclpy.parameter import Parameter
from visualization_msgs.msg import MarkerArray

from ptz_common.conversions import ptz_setting_msg, s_to_stamp
from ptz_control.planner_node import PlannerNode
from ptz_msgs.msg import NetworkPlan, PtzCommand, PtzState, Track, TrackArray

CAMS = ["cam1", "cam2", "cam3", "cam4", "cam5", "cam6"]


def _track(tid, x, y, vx=0.0):
    t = Track()
    t.id = tid
    t.status = Track.STATUS_CONFIRMED
    t.position.x, t.position.y, t.position.z = x, y, 0.9
    t.velocity.x = vx
    cov = [0.0] * 36
    for i in range(3):
        cov[i * 7] = 0.25
        cov[(i + 3) * 7] = 0.25
    t.covariance = cov
    return t


@pytest.mark.ros
def test_planner_node_plans_commands_and_drops_silent_cameras(ros):
    node = PlannerNode(
        context=ros.context,
        parameter_overrides=[
            Parameter("cycle_period_s", value=0.5),
            Parameter("state_timeout_s", value=1.0),
            Parameter("horizon_steps", value=10),
            Parameter("budget_s", value=0.4),
        ],
    )
    ros.add_node(node)
    probe = ros.make_node("probe")
    plans = ros.collect(probe, NetworkPlan, "/plan")
    markers = ros.collect(probe, MarkerArray, "/plan/markers")
    cmds = {c: ros.collect(probe, PtzCommand, f"/{c}/ptz/command") for c in CAMS}
    state_pubs = {c: probe.create_publisher(PtzState, f"/{c}/ptz/state", 10) for c in CAMS}
    track_pub = probe.create_publisher(TrackArray, "/tracks", 10)
    silent: set[str] = set()

    def tick():
        now = probe.get_clock().now().nanoseconds * 1e-9
        for c in CAMS:
            if c in silent:
                continue
            m = PtzState()
            m.header.stamp = s_to_stamp(now)
            m.camera_id = c
            m.current = ptz_setting_msg(0.0, -0.3, 1.0, math.radians(90))
            m.mode = PtzState.MODE_DWELLING
            state_pubs[c].publish(m)
        ta = TrackArray()
        ta.header.stamp = s_to_stamp(now)
        ta.tracks = [
            _track("marine1", 20, 30, 1.0),
            _track("civilian", 45, 12),
            _track("bad", float("nan"), 0),
        ]
        track_pub.publish(ta)

    probe.create_timer(0.1, tick)
    plans.wait_for(2, timeout_s=20.0)
    last = plans.messages[-1]
    assert {p.camera_id for p in last.plans} == set(CAMS)
    assert last.policy == "ilie_welch" and math.isfinite(last.metric) and last.metric > 0
    assert last.search_mode_used in (NetworkPlan.SEARCH_HEURISTIC, NetworkPlan.SEARCH_SELECTIVE)
    members = {m for a in last.agencies for m in a.member_track_ids}
    assert {"marine1", "civilian"} <= members and "bad" not in members
    ros.wait_until(lambda: sum(len(c.messages) for c in cmds.values()) > 0, 10.0, "a PTZ command")
    cmd = next(c.messages[0] for c in cmds.values() if c.messages)
    assert cmd.goal.zoom >= 1.0 and cmd.camera_id in CAMS
    markers.wait_for(1, timeout_s=10.0)
    assert node.health.rejections.get("track_malformed", 0) > 0
    # cam3 stops reporting: dropped from the plans; reports again: back
    silent.add("cam3")
    ros.wait_until(
        lambda: plans.messages and "cam3" not in {p.camera_id for p in plans.messages[-1].plans},
        10.0,
        "cam3 dropped",
    )
    silent.clear()
    ros.wait_until(lambda: "cam3" in {p.camera_id for p in plans.messages[-1].plans}, 10.0, "cam3 back")
