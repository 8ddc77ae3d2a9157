"""planner_node's parameters at run time, through the rcl_interfaces services a ROS user's tools call.

A set of horizon_steps and search_mode changes the next /plan (NetworkPlan.search_mode_requested,
horizon_s and how far its steps reach); a read-only parameter, a search mode that does not exist, a
value out of range and values that do not fit together are refused with the reason, change nothing,
and are counted in /diagnostics.
"""

from __future__ import annotations

import math
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters
from rclpy.parameter import Parameter

from ptz_common.conversions import ptz_setting_msg, s_to_stamp, stamp_to_s
from ptz_msgs.msg import NetworkPlan, PtzState, Track, TrackArray

CAMS = ["cam1", "cam2", "cam3", "cam4", "cam5", "cam6"]
CYCLE_S = 0.5


def _track(tid: str, x: float, y: float, vx: float = 0.0) -> Track:
    t = Track(id=tid, status=Track.STATUS_CONFIRMED)
    t.position.x, t.position.y, t.position.z = x, y, 0.9
    t.velocity.x = vx
    t.covariance = [0.25 if i % 7 == 0 else 0.0 for i in range(36)]
    return t


def _call(ros, client: Any, request: Any, timeout_s: float = 20.0) -> Any:
    ros.wait_until(lambda: client.service_is_ready(), timeout_s, f"service {client.srv_name}")
    future = client.call_async(request)
    ros.wait_until(future.done, timeout_s, f"a reply from {client.srv_name}")
    return future.result()


def _set(ros, client: Any, **values: Any) -> list[Any]:
    msgs: list[ParameterMsg] = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
    return _call(ros, client, SetParameters.Request(parameters=msgs)).results


def _reach_s(plan: NetworkPlan) -> float:
    """How far past the plan's stamp its last step ends, s."""
    t0 = stamp_to_s(plan.header.stamp)
    return max(stamp_to_s(s.dwell_end) - t0 for p in plan.plans for s in p.steps)


@pytest.fixture
def planner(ros):
    """A planner_node process fed with six dwelling cameras and two people; a probe with its clients."""
    proc = ros.launch("ptz_control", "planner_node", params={
        "scenario": "exercise", "cycle_period_s": CYCLE_S, "horizon_steps": 12, "budget_s": 0.4,
        "state_timeout_s": 2.0})
    probe = ros.make_node("probe")
    plans = ros.collect(probe, NetworkPlan, "/plan")
    diagnostics = ros.collect(probe, DiagnosticArray, "/diagnostics")
    state_pubs = {c: probe.create_publisher(PtzState, f"/{c}/ptz/state", 10) for c in CAMS}
    track_pub = probe.create_publisher(TrackArray, "/tracks", 10)

    def tick() -> None:
        stamp = s_to_stamp(probe.get_clock().now().nanoseconds * 1e-9)
        for c in CAMS:
            m = PtzState(camera_id=c, mode=PtzState.MODE_DWELLING)
            m.header.stamp = stamp
            m.current = ptz_setting_msg(0.0, -0.3, 1.0, math.radians(90))
            state_pubs[c].publish(m)
        ta = TrackArray(tracks=[_track("p1", 20, 30, 1.0), _track("p2", 45, 12)])
        ta.header.stamp = stamp
        track_pub.publish(ta)

    probe.create_timer(0.1, tick)
    clients = {name: probe.create_client(srv, f"/planner/{name}") for name, srv in (
        ("set_parameters", SetParameters), ("get_parameters", GetParameters),
        ("describe_parameters", DescribeParameters))}
    plans.wait_for(2, timeout_s=60.0)
    yield clients, plans, diagnostics
    assert proc.alive(), proc.output()  # never killed by a bad set


@pytest.mark.ros
def test_a_runtime_set_of_horizon_and_search_mode_changes_the_next_plan(ros, planner):
    clients, plans, _ = planner
    before = plans.messages[-1]
    assert before.search_mode_requested == NetworkPlan.SEARCH_SELECTIVE
    assert before.horizon_s == pytest.approx(12 * CYCLE_S)
    # a plan's steps end at tick H + 1 at the latest (its dwell covers ticks 1..H)
    assert _reach_s(before) > (6 + 1) * CYCLE_S + 1e-6  # past the horizon set next
    results = _set(ros, clients["set_parameters"], horizon_steps=6, search_mode="heuristic")
    assert [r.successful for r in results] == [True, True], [r.reason for r in results]
    n = len(plans.messages)
    # the cycle running during the set may still finish with the old values; the next one has the new
    plans.wait_for(n + 2, timeout_s=30.0)
    after = plans.messages[-1]
    assert after.search_mode_requested == NetworkPlan.SEARCH_HEURISTIC
    assert after.horizon_s == pytest.approx(6 * CYCLE_S)
    assert 0 < _reach_s(after) <= (6 + 1) * CYCLE_S + 1e-6  # lazy decisions kept, cut to the horizon
    got = _call(ros, clients["get_parameters"], GetParameters.Request(names=["horizon_steps", "search_mode"]))
    assert (got.values[0].integer_value, got.values[1].string_value) == (6, "heuristic")


@pytest.mark.ros
def test_a_read_only_parameter_and_a_bad_value_are_refused_with_the_reason(ros, planner):
    clients, plans, diagnostics = planner
    described = _call(ros, clients["describe_parameters"],
                      DescribeParameters.Request(names=["scenario", "horizon_steps"])).descriptors
    assert described[0].read_only and not described[1].read_only
    cases = [
        ({"scenario": "lab"}, "read-only"),
        ({"search_mode": "bogus"}, "'bogus' is not one of ['heuristic', 'selective', 'exhaustive']"),
        ({"horizon_steps": 100}, "out of range"),
        ({"detection_full_height_px": 5.0}, "full_height_px must be greater than min_height_px"),
    ]
    for values, reason in cases:
        (result,) = _set(ros, clients["set_parameters"], **values)
        assert not result.successful and reason in result.reason, (values, result.reason)
    got = _call(ros, clients["get_parameters"], GetParameters.Request(
        names=["scenario", "search_mode", "horizon_steps", "detection_full_height_px"])).values
    assert (got[0].string_value, got[1].string_value, got[2].integer_value, got[3].double_value) == (
        "exercise", "selective", 12, 40.0)
    n = len(plans.messages)
    plans.wait_for(n + 2, timeout_s=30.0)
    assert plans.messages[-1].search_mode_requested == NetworkPlan.SEARCH_SELECTIVE

    def refused() -> int:
        for msg in reversed(diagnostics.messages):
            for status in msg.status:
                if status.name == "/planner":
                    return next((int(kv.value) for kv in status.values
                                 if kv.key == "rejected.refused_parameter"), 0)
        return 0

    ros.wait_until(lambda: refused() == len(cases), 10.0, "the refusals counted in /diagnostics")
