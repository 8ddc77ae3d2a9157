"""World + 6 drivers + tracker + planner on `exercise` at a sped-up sim clock.

The cameras follow their agencies (their states' goals are the planner's commanded settings) and the
run's mean metric beats the same graph's run with the static-cameras policy.
"""

import math

import numpy as np
import pytest

from ptz_msgs.msg import NetworkPlan, PtzCommand, PtzState, TrackArray

CAMS = ["cam1", "cam2", "cam3", "cam4", "cam5", "cam6"]
RATE = 2.0
SIM_S = 36.0


def _run_graph(ros, policy: str):
    common = {"scenario": "exercise", "use_sim_time": True}
    procs = [
        ros.launch(
            "ptz_sim", "world_node", params={**common, "rate": RATE, "publish_clock": True}, name="world"
        )
    ]
    for c in CAMS:
        procs.append(
            ros.launch(
                "ptz_sim",
                "camera_driver_node",
                params={**common, "frame_rate_hz": 5.0},
                ros_args=["-r", f"__ns:=/{c}"],
                name=f"driver_{c}",
            )
        )
    procs.append(ros.launch("ptz_tracking", "tracker_node", params=common, name="tracker"))
    procs.append(
        ros.launch(
            "ptz_control",
            "planner_node",
            params={**common, "policy": policy, "budget_s": 0.5, "horizon_steps": 15},
            name="planner",
        )
    )
    return procs


def _stop(procs):
    for p in reversed(procs):
        p.stop()


def _collect_run(ros, policy: str):
    probe = ros.make_node(f"probe_{policy}")
    plans = ros.collect(probe, NetworkPlan, "/plan")
    tracks = ros.collect(probe, TrackArray, "/tracks")
    cmds = {c: ros.collect(probe, PtzCommand, f"/{c}/ptz/command") for c in CAMS}
    states = {c: ros.collect(probe, PtzState, f"/{c}/ptz/state") for c in CAMS}
    procs = _run_graph(ros, policy)
    try:
        tracks.wait_for(1, timeout_s=60.0)
        plans.wait_for(int(SIM_S), timeout_s=SIM_S / RATE * 4 + 60.0)
    finally:
        _stop(procs)
    return plans.messages, cmds, states


@pytest.mark.ros
@pytest.mark.slow
def test_full_graph_active_beats_static(ros):
    plans, cmds, states = _collect_run(ros, "ilie_welch")
    with_rois = [p for p in plans if p.agencies]
    assert len(with_rois) >= 10
    m_active = float(np.mean([p.metric for p in with_rois if math.isfinite(p.metric)]))
    # the cameras follow the plan: each commanded camera's state goal reaches a commanded setting
    followed = 0
    for c in CAMS:
        goals = [(m.goal.pan_rad, m.goal.tilt_rad, m.goal.zoom) for m in cmds[c].messages]
        seen = [(s.goal.pan_rad, s.goal.tilt_rad, s.goal.zoom) for s in states[c].messages]
        if goals and any(np.allclose(g, s, atol=1e-3) for g in goals[-3:] for s in seen[-50:]):
            followed += 1
    assert followed >= 4
    # over the second half of the run (the last few plans alone depend on where the squad happens
    # to be when a slow machine stops the run: a fresh CI machine once saw only two there)
    half = with_rois[len(with_rois) // 2 :]
    agency_cams = {c for p in half for a in p.agencies for c in a.camera_ids}
    per_plan = [sorted({c for a in p.agencies for c in a.camera_ids}) for p in half]
    assert len(agency_cams) >= 3, per_plan
    plans_s, _, _ = _collect_run(ros, "static")
    with_rois_s = [p for p in plans_s if p.metric > 0]
    m_static = float(np.mean([p.metric for p in with_rois_s]))
    print(
        f"full graph: mean metric active {m_active:.3f} m ({len(with_rois)} plans), static {m_static:.3f} m; "
        f"{followed} cameras followed their commands; agency cameras {sorted(agency_cams)}"
    )
    assert m_active < m_static, (m_active, m_static)
