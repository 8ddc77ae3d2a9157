"""Rule-based baselines (Sommerlade & Reid 2010, Fig. 5) and the uniform policy interface."""

from __future__ import annotations

import numpy as np
import pytest

from ptz_control import policies as planner_policies
from ptz_control.baselines.rules import ScanPolicy, TargetSelectionPolicy
from ptz_control.model import CameraState, Occluders, ROIEstimate
from ptz_control.registry import available_policies, make_policy
from ptz_control.rule_policies import register_with_planner
from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel
from ptz_core.scenario import load_scenario

P0 = MotionModel("PV", q=1.0).initial_covariance(np.eye(3) * 0.1)


def _roi(i, p):
    return ROIEstimate(i, np.r_[p, 0.0, 0.0, 0.0], P0)


def test_scan_cycles_through_its_pattern_at_fixed_zoom():
    cam = PtzCamera("c", np.array([0.0, 0.0, 6.0]))
    pol = ScanPolicy([cam], extent_m=(-30, 30, -30, 30), zoom=3.0, scan_dwell_steps=2)
    n = len(pol.patterns[0])
    assert n >= 4
    out = np.array([pol.decide(float(t), [], np.zeros((1, 3)))[0][0] for t in range(2 * n)])
    assert np.allclose(out[:, 2], 3.0)
    assert np.allclose(out[0], out[1]) and not np.allclose(out[1], out[2])  # dwell of 2 cycles
    assert np.allclose(out[: 2 * n : 2], pol.patterns[0])  # every set point once per period
    assert np.ptp(out[:, 0]) > 1.0  # it sweeps the pan range


def test_fcfs_serves_targets_in_arrival_order_with_fixed_dwell():
    cam = PtzCamera("c", np.array([0.0, 0.0, 6.0]))
    pol = TargetSelectionPolicy([cam], rule="fcfs", target_dwell_steps=3, extent_m=(-30, 30, -30, 30))
    a, b = np.array([10.0, -5.0, 0.9]), np.array([10.0, 5.0, 0.9])
    served = []
    rois = [_roi("a", a)]
    for t in range(12):
        if t == 1:
            rois = [_roi("a", a), _roi("b", b)]
        s = pol.decide(float(t), rois, np.zeros((1, 3)))[0][0]
        pan_a, pan_b = cam.look_at(a)[0], cam.look_at(b)[0]
        served.append("a" if abs(s[0] - pan_a) < 1e-6 else "b" if abs(s[0] - pan_b) < 1e-6 else "-")
        assert s[2] > 2.0  # zoomed onto a person
    assert served[:9] == ["a"] * 3 + ["b"] * 3 + ["a"] * 3, served


def test_random_selection_visits_every_target():
    cam = PtzCamera("c", np.array([0.0, 0.0, 6.0]))
    pol = TargetSelectionPolicy(
        [cam], rule="random", target_dwell_steps=1, extent_m=(-30, 30, -30, 30), seed=3
    )
    pts = np.array([[10.0, -6.0, 0.9], [12.0, 0.0, 0.9], [10.0, 6.0, 0.9]])
    rois = [_roi(f"t{j}", p) for j, p in enumerate(pts)]
    pans = {round(float(pol.decide(float(t), rois, np.zeros((1, 3)))[0][0, 0]), 6) for t in range(30)}
    assert {round(float(cam.look_at(p)[0]), 6) for p in pts} <= pans


@pytest.fixture(scope="module")
def exercise():
    sc = load_scenario("exercise")
    return sc, [c.model for c in sc.cameras]


def test_every_policy_has_the_uniform_interface(exercise):
    sc, cams = exercise
    ids, pos, vel = sc.target_states(40.0)
    rois = [ROIEstimate(i, np.r_[p, v], P0) for i, p, v in zip(ids, pos, vel, strict=True)]
    states = [CameraState(c.camera_id, 0.0, 0.0, 1.0) for c in cams]
    names = available_policies()
    assert {
        "pss_2008",
        "mi_2010",
        "mi_2010_independent",
        "potential_game",
        "scan",
        "fcfs",
        "random_target",
    } <= set(names)
    for name in names:
        pol = make_policy(name, cams, occluders=Occluders.from_boxes(sc.occluders), extent_m=sc.extent_m)
        res = pol.plan(40.0, rois, states)
        assert res.policy == name and set(res.plans) == {c.camera_id for c in cams}
        st = pol.settings(res)
        assert st.shape == (len(cams), 3) and np.all(np.isfinite(st))
        for cam, s in zip(cams, st, strict=True):
            assert cam.within_limits(*s), (name, cam.camera_id, s)


def test_registered_with_the_planner(exercise):
    sc, cams = exercise
    register_with_planner()
    for name in ("pss_2008", "mi_2010", "potential_game", "scan", "fcfs", "random_target"):
        assert name in planner_policies.POLICIES
    pol = planner_policies.make_policy("potential_game")
    ids, pos, vel = sc.target_states(40.0)
    rois = [ROIEstimate(i, np.r_[p, v], P0) for i, p, v in zip(ids, pos, vel, strict=True)]
    res = pol.plan(planner_policies.PlanningProblem(t_s=40.0, cameras=cams, rois=rois))
    assert res.policy == "potential_game" and set(res.plans) == {c.camera_id for c in cams}
