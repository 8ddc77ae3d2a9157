"""The planner's camera liveness (ptz_control.camera_watch, ROS-free): stale cameras, and transitions
that outlive the plan pre-empted and re-commanded instead of waited for."""

from __future__ import annotations

import pytest
from cases import roi

from ptz_control import api
from ptz_control.camera_watch import CameraWatch, recommand
from ptz_control.model import CameraState, PlannerConfig
from ptz_core.scenario import load_scenario

CAMS = ["cam1", "cam2", "cam3"]


def _state(cid: str, moving: bool = False, ttg: float = 0.0) -> CameraState:
    return CameraState(cid, 0.1, -0.3, 2.0, transitioning=moving, time_to_goal_s=ttg,
                       goal=(1.0, -0.3, 2.0) if moving else None)


def test_stale_cameras_are_the_silent_and_the_never_heard_once_that_long():
    w = CameraWatch(CAMS)
    w.on_state("cam1", 10.0, _state("cam1"))
    assert w.review(10.5, 2.0, 20.0, 1.0).stale == []  # the watch's start: cam2, cam3 not yet late
    w.on_state("cam2", 11.0, _state("cam2"))
    review = w.review(12.6, 2.0, 20.0, 1.0)
    assert review.stale == ["cam1", "cam3"]  # cam1 silent 2.6 s, cam3 never heard in 2.1 s
    assert list(review.states) == ["cam2"]  # only the reporting cameras are planned
    w.on_state("cam1", 12.7, _state("cam1"))
    assert w.review(12.8, 2.0, 20.0, 1.0).stale == ["cam3"]
    # a state received while a sim clock still read 0 (lockstep: latched states before the first /clock)
    w = CameraWatch(CAMS)
    for c in CAMS:
        w.on_state(c, 0.0, _state(c))
    assert w.review(1.7e9, 2.0, 20.0, 1.0).stale == []
    assert w.review(1.7e9 + 2.5, 2.0, 20.0, 1.0).stale == CAMS  # and silent since


def test_a_transition_beyond_the_horizon_or_past_its_step_is_pre_empted():
    w = CameraWatch(CAMS)
    w.on_state("cam1", 5.0, _state("cam1", moving=True, ttg=3.0e6))  # 1e-6 rad/s: 35 days
    w.on_state("cam2", 5.0, _state("cam2", moving=True, ttg=2.0))  # an ordinary move
    w.on_state("cam3", 5.0, _state("cam3", moving=True, ttg=2.0))
    w.on_command("cam2", dwell_end_s=9.0)
    w.on_command("cam3", dwell_end_s=3.0)  # its step ended 2 s ago and it is still moving
    review = w.review(5.0, 2.0, horizon_s=20.0, grace_s=1.0)
    assert set(review.preempted) == {"cam1", "cam3"}
    assert "beyond the 20 s horizon" in review.preempted["cam1"] and "after" in review.preempted["cam3"]
    assert not review.states["cam1"].transitioning and review.states["cam1"].goal is None
    assert review.states["cam1"].setting.tolist() == [0.1, -0.3, 2.0]  # planned stopped where it is
    assert review.states["cam2"].transitioning  # left alone
    assert w.review(5.0, 2.0, horizon_s=20.0, grace_s=3.0).preempted.keys() == {"cam1"}  # within grace


@pytest.fixture(scope="module")
def planner_case():
    sc = load_scenario("exercise")
    return sc, [roi("p1", 20.0, 30.0, vx=1.0, gps_period_steps=1), roi("p2", 45.0, 12.0, gps_period_steps=1)]


def _planner(sc) -> api.Planner:
    return api.scenario_planner(sc, PlannerConfig(horizon_steps=10, budget_s=1e9))


def test_without_pre_emption_a_stuck_camera_is_never_re_commanded(planner_case):
    """The fault: a camera reporting a weeks-long transition is unavailable to Algorithm 3; it waits for
    its plan's next step (here 8 cycles; never when that step keeps its setting)."""
    sc, rois = planner_case
    planner = _planner(sc)
    ids = [c.id for c in sc.cameras]
    stuck = ids[0]
    for k in range(3):  # planned normally, then another commander's 1e-6 rad/s slew takes it
        planner.step(float(k), rois, {c: _state(c) for c in ids})
    commanded: set[str] = set()
    for k in range(3, 11):
        states = {c: _state(c) for c in ids} | {stuck: _state(stuck, moving=True, ttg=3.0e6)}
        res = planner.step(float(k), rois, states)
        commanded |= set(res.commands)
    assert stuck not in commanded  # not re-commanded while it reports the endless transition
    assert res.plans[stuck].steps[0].transition_start < 0  # its old step, kept as if it were under way


def test_pre_empted_camera_is_re_planned_and_re_commanded_every_cycle_it_stays_stuck(planner_case):
    sc, rois = planner_case
    planner = _planner(sc)
    ids = [c.id for c in sc.cameras]
    stuck = ids[0]
    watch = CameraWatch(ids)
    cfg = planner.config
    for k in range(3):
        for c in ids:
            watch.on_state(c, float(k), _state(c, moving=c == stuck, ttg=3.0e6 if c == stuck else 0.0))
        review = watch.review(float(k), 2.0, cfg.horizon_steps * cfg.dt_s, cfg.dt_s)
        assert list(review.preempted) == [stuck]
        for cid in review.preempted:
            planner.policy.release(cid)
        res = planner.step(float(k), rois, review.states)
        commands = recommand(res, review.preempted, review.states)
        assert stuck in commands, k  # a fresh plan step for it, each cycle it still reports the fault
        step = commands[stuck]
        assert step.transition_start == 0 and step.dwell_end >= 1
        assert res.plans[stuck].steps  # and it is planned again (not left "unavailable")


def test_recommand_holds_a_camera_without_a_plan_where_it_is():
    from ptz_control.model import PlanResult

    res = PlanResult(0.0, {}, [], 0.0)
    out = recommand(res, {"cam1": "why"}, {"cam1": _state("cam1")})
    s = out["cam1"]
    assert (s.transition_start, s.dwell_start, s.dwell_end) == (0, 0, 1)
    assert s.setting.tolist() == [0.1, -0.3, 2.0]
