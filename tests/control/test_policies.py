"""The one policy interface and its registry; the rule-based baselines (Sommerlade & Reid 2010, Fig. 5)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from ptz_control import api
from ptz_control.baselines.rules import ScanPolicy, TargetSelectionPolicy
from ptz_control.model import CameraState, Occluders, ROIEstimate
from ptz_control.policy import PlanningProblem, Policy, Site
from ptz_control.registry import POLICIES, comparison_policies, make_policy, policy_names
from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel
from ptz_core.scenario import load_scenario

P0 = MotionModel("PV", q=1.0).initial_covariance(np.eye(3) * 0.1)


def _roi(i, p):
    return ROIEstimate(i, np.r_[p, 0.0, 0.0, 0.0], P0)


def test_scan_cycles_through_its_pattern_at_fixed_zoom():
    cam = PtzCamera("c", np.array([0.0, 0.0, 6.0]))
    pol = ScanPolicy(site=Site([cam], extent_m=(-30, 30, -30, 30)), zoom=3.0, scan_dwell_steps=2)
    n = len(pol.patterns[0])
    assert n >= 4
    out = np.array([pol.decide(float(t), [], np.zeros((1, 3)))[0][0] for t in range(2 * n)])
    assert np.allclose(out[:, 2], 3.0)
    assert np.allclose(out[0], out[1]) and not np.allclose(out[1], out[2])  # dwell of 2 cycles
    assert np.allclose(out[: 2 * n : 2], pol.patterns[0])  # every set point once per period
    assert np.ptp(out[:, 0]) > 1.0  # it sweeps the pan range


def test_fcfs_serves_targets_in_arrival_order_with_fixed_dwell():
    cam = PtzCamera("c", np.array([0.0, 0.0, 6.0]))
    site = Site([cam], extent_m=(-30, 30, -30, 30))
    pol = TargetSelectionPolicy(site=site, rule="fcfs", target_dwell_steps=3)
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
    pol = TargetSelectionPolicy(site=Site([cam], extent_m=(-30, 30, -30, 30)), seed=3, rule="random",
                                target_dwell_steps=1)
    pts = np.array([[10.0, -6.0, 0.9], [12.0, 0.0, 0.9], [10.0, 6.0, 0.9]])
    rois = [_roi(f"t{j}", p) for j, p in enumerate(pts)]
    pans = {round(float(pol.decide(float(t), rois, np.zeros((1, 3)))[0][0, 0]), 6) for t in range(30)}
    assert {round(float(cam.look_at(p)[0]), 6) for p in pts} <= pans


@pytest.fixture(scope="module")
def exercise():
    sc = load_scenario("exercise")
    return sc, [c.model for c in sc.cameras]


def test_every_policy_has_the_one_interface(exercise):
    """Every registered policy is built the same way and plans one cycle through Policy.plan."""
    sc, cams = exercise
    ids, pos, vel = sc.target_states(40.0)
    rois = [ROIEstimate(i, np.r_[p, v], P0) for i, p, v in zip(ids, pos, vel, strict=True)]
    states = {c.camera_id: CameraState(c.camera_id, 0.0, 0.0, 1.0) for c in cams}
    occ = Occluders.from_boxes(sc.occluders)
    site = Site(cams, occ, np.asarray(sc.extent_m, float), sc.ground_z_m)
    assert set(policy_names()) == {"static", "fixed", "heuristic", "selective", "exhaustive", "ilie_welch",
                                   "random", "hold", "pss_2008", "mi_2010", "mi_2010_independent",
                                   "potential_game", "scan", "fcfs", "random_target"}
    for name in policy_names():
        pol = make_policy(name, site=site)
        assert isinstance(pol, Policy) and pol.name == name and POLICIES[name].description
        res = pol.plan(PlanningProblem(40.0, cams, rois, states, occ, site.scene_center_m))
        assert res.policy == name
        if name == "hold":
            assert not res.plans and not res.commands
            continue
        assert set(res.plans) == {c.camera_id for c in cams}
        for cam in cams:
            step = res.plans[cam.camera_id].steps[0]
            assert np.all(np.isfinite(step.setting)) and cam.within_limits(*step.setting), (name, step)


def test_settings_policies_command_every_camera_each_cycle(exercise):
    """A policy choosing one setting per camera per cycle (here MI) commands each camera every cycle,
    through the same Planner the planner node and the in-process runner use."""
    sc, cams = exercise
    planner = api.scenario_planner(sc, policy="mi_2010")
    ids, pos, vel = sc.target_states(40.0)
    rois = [ROIEstimate(i, np.r_[p, v], P0) for i, p, v in zip(ids, pos, vel, strict=True)]
    for t in (40.0, 41.0):
        res = planner.step(t, rois)
        assert set(res.commands) == {c.camera_id for c in cams}
        assert res.compute_time_s > 0


def test_registry_is_explicit():
    """The comparison's policies are the registry's, in its order; an unknown name is refused."""
    names = comparison_policies()
    assert names[:5] == ["static", "fixed", "heuristic", "selective", "exhaustive"]
    assert "hold" not in names and "ilie_welch" not in names
    assert make_policy("exhaustive").config.search_mode == "exhaustive"
    with pytest.raises(ValueError, match="unknown policy"):
        make_policy("selectve")


def test_fixed_holds_each_cameras_installed_view(tmp_path):
    """``fixed`` commands and holds every camera's installed view (the scenario's initial_ptz), where
    ``static`` aims all of them at the scene centre; a camera without one falls back to static's view."""
    doc = {
        "name": "installed", "duration_s": 20.0, "extent_m": [0, 40, 0, 30],
        "cameras": [
            {"id": "c1", "position_m": [0, 0, 6], "initial_ptz": {"pan_deg": 10, "tilt_deg": -20, "zoom": 3}},
            {"id": "c2", "position_m": [40, 30, 6], "initial_ptz": {"pan_deg": -120, "tilt_deg": -35}},
        ],
        "targets": [{"id": "a", "waypoints": [[0, 10, 10], [20, 30, 20]]}],
    }
    path = tmp_path / "installed.yaml"
    path.write_text(yaml.safe_dump(doc))
    sc = load_scenario(path)
    installed = {c.id: c.initial_ptz for c in sc.cameras}
    rois = [_roi("a", [10.0, 10.0, 0.9])]
    fixed, static = api.scenario_planner(sc, policy="fixed"), api.scenario_planner(sc, policy="static")
    for t in (0.0, 1.0, 2.0):
        res = fixed.step(t, rois)
        for cid, plan in res.plans.items():
            assert all(np.allclose(s.setting, installed[cid]) for s in plan.steps)
        assert np.isfinite(res.metric) and res.policy == "fixed"
        assert set(res.commands) == ({"c1", "c2"} if t == 0.0 else set())  # commanded once, then held
    st = static.step(0.0, rois)
    assert not np.allclose(st.plans["c1"].steps[0].setting, installed["c1"])
    bare = make_policy("fixed", site=Site([c.model for c in sc.cameras]))  # no installed views known
    res = bare.plan(PlanningProblem(0.0, bare.cameras, rois, scene_center_m=np.array([20.0, 15.0, 0.9])))
    for c in bare.cameras:
        np.testing.assert_allclose(res.plans[c.camera_id].steps[0].setting, [*c.look_at([20, 15, 0.9]), 1.0])


def test_planner_transition_time_takes_an_endless_pan_the_shorter_way():
    """The planner's transition ticks come from the camera model: 20 deg through 180 deg on a 360 deg
    head, 340 deg on an end-stopped one."""
    from ptz_control.ilie_welch.context import PlanningContext
    from ptz_control.model import PlannerConfig

    cfg = PlannerConfig()
    speed = np.radians(20.0)
    cams = [PtzCamera("e", [0, 0, 5], endless_pan=True, max_pan_speed_rad_s=speed),
            PtzCamera("s", [0, 0, 5], max_pan_speed_rad_s=speed)]
    ctx = PlanningContext(cams, [], cfg)
    a, b = np.array([np.radians(170.0), 0.0, 1.0]), np.array([np.radians(-170.0), 0.0, 1.0])
    assert ctx.transition_ticks(0, a, b) == max(1, int(np.ceil(1.0 / cfg.dt_s - 1e-9)))
    assert ctx.transition_ticks(1, a, b) == int(np.ceil(17.0 / cfg.dt_s - 1e-9))
