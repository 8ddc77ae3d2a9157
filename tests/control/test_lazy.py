"""Lazy local planning (Ilie & Welch 2012 section 4.3): a camera's keep-or-transition decision is made
only at the first cycle of its planning step; later cycles leave the step in place in every mode."""

import copy

import numpy as np
from cases import camera
from loop import run

from ptz_control import api
from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.ilie_welch.plans import is_available
from ptz_control.model import PURPOSE_CAPTURE, CameraPlan, CameraState, PlannerConfig, Step

MODES = ("heuristic", "selective", "exhaustive")


def _rois(t: float):
    return [api.make_roi("p", [0.3 * t, 0.0, 0.9], [0.3, 0.0, 0.0], sigma_m=0.5, gps_period_steps=1)]


def _planner(lazy: bool) -> api.Planner:
    cams = [camera("cam0", 0, -30, yaw_deg=90), camera("cam1", -30, 0, yaw_deg=0)]
    cfg = PlannerConfig(lazy=lazy, budget_s=1e9)
    return api.Planner(cams, None, cfg, scene_center_m=[0.0, 0.0, 0.9])


def _all_modes(planner: api.Planner, t: float, states: dict[str, CameraState]):
    """Each mode from the same planner state and inputs (as ptz_control.offline's shadow modes)."""
    out = {}
    for mode in MODES:
        p = copy.deepcopy(planner)
        p.policy.config = p.config = planner.config.with_(search_mode=mode)
        out[mode] = p.step(t, _rois(t), states)
    return out


def _mid_step(planner: api.Planner) -> tuple[Step, dict[str, CameraState]]:
    """Plan cycle 0, then hand cam0 a step it has dwelt in for 3 ticks (past the 2-tick minimum, so
    Algorithm 3 finds it available) and that ends at tick 4 (cycle 0's ticks)."""
    res = planner.step(0.0, _rois(0.0), {})
    agency = next(a.id for a in res.agencies if "cam0" in a.camera_ids)
    s = res.plans["cam0"].steps[0].setting
    step = Step(-3, -2, 4, *map(float, s), agency, PURPOSE_CAPTURE)
    planner.policy.plans["cam0"] = CameraPlan("cam0", agency, (step,))
    return step, {"cam0": CameraState("cam0", *map(float, s))}


def test_camera_mid_step_is_left_in_place_by_every_mode_and_redecided_at_its_step_boundary():
    planner = _planner(lazy=True)
    step, states = _mid_step(planner)
    for t in (1.0, 2.0, 3.0):
        kept = step.shifted(int(t))  # the hand-made step seen at cycle t
        ctx_plan = planner.policy.plans["cam0"].shifted(1)
        assert ctx_plan.steps[0] == kept
        res = _all_modes(planner, t, states)
        if kept.dwell_end > 1:  # mid-step: not re-decided, the step is left exactly as it was
            # (Algorithm 3 would find it available: its dwell has passed the minimum)
            assert -kept.dwell_start + 1 >= planner.config.min_dwell_steps
            for mode, r in res.items():
                assert "cam0" not in r.deciding, mode
                assert r.plans["cam0"].steps[0] == kept, mode
                assert r.plans["cam0"].step_at(0) == kept, mode
        else:  # the step ends now: the next step's first cycle, the decision is due in every mode
            for mode, r in res.items():
                assert "cam0" in r.deciding, mode
            # and it is really explored: exhaustive scores more than BuildPlan's plan for it
            assert res["exhaustive"].plans_evaluated > res["heuristic"].plans_evaluated
        planner.step(t, _rois(t), states)  # the selective loop goes on (its plans carry over)


def test_without_lazy_the_same_camera_is_redecided_mid_step():
    planner = _planner(lazy=False)
    _, states = _mid_step(planner)
    prev = planner.policy.plans["cam0"].shifted(1)
    ctx = PlanningContext(planner.cameras, _rois(1.0), planner.config, planner.occluders)
    assert is_available(ctx, 0, states["cam0"], prev, None)
    res = _all_modes(planner, 1.0, states)
    assert all("cam0" in r.deciding for r in res.values())


def test_lazy_is_deterministic():
    runs = []
    for _ in range(2):
        planner = _planner(lazy=True)
        _, states = _mid_step(planner)
        runs.append([planner.step(t, _rois(t), states) for t in (1.0, 2.0, 3.0, 4.0)])
    for a, b in zip(*runs, strict=True):
        assert a.deciding == b.deciding
        assert {c: p.steps for c, p in a.plans.items()} == {c: p.steps for c, p in b.plans.items()}
        assert np.isclose(a.metric, b.metric, rtol=0, atol=0)


def test_lazy_camera_is_redecided_when_its_agency_leaves_the_kept_field_of_view():
    # Fig. 7's case: a step decided while the target stood still (zoomed in, ending ~14 ticks later)
    # is re-decided once the updated prediction has the running target leave that field of view
    cams = [camera("cam0", 0, -60, yaw_deg=90), camera("cam1", -60, 0, yaw_deg=0)]

    def script(t):
        if t < 8:
            return [("m", [0.0, 0, 0.9], [0, 0, 0], 1.0)]
        if t < 16:
            return [("m", [3.0 * (t - 8), 0, 0.9], [3.0, 0, 0], 1.0)]
        return [("m", [24.0, 0, 0.9], [0, 0, 0], 1.0)]

    results, executed = run(api.Planner(cams, None, PlannerConfig(lazy=True)), script, 26)
    first = results[0].plans["cam0"].steps[0]
    assert first.dwell_end > 9  # cycle 0 decided a capture lasting past the speed-up at t = 8
    assert "cam0" not in results[5].deciding  # left in place while the target stands still
    assert "cam0" in results[8].deciding  # re-decided when the target runs out of view
    zoom = np.array([e["cam0"][0][2] for e in executed])
    assert zoom[11:16].mean() < 0.7 * zoom[3:8].mean()  # zoomed out to follow it (Fig. 7)
    assert zoom[21:26].mean() > 1.5 * zoom[11:16].mean()  # and back in once it stopped
