"""Algorithm 3 (greedy assignment) and Algorithm 4 (BuildPlan) on hand-made cases."""

import itertools

import numpy as np
from cases import camera, roi

from ptz_control.ilie_welch.aggregation import agency_metrics_batch
from ptz_control.ilie_welch.assignment import greedy_assignment, is_close
from ptz_control.ilie_welch.build_plan import build_plan, plan_for
from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.model import Occluders, PlannerConfig
from ptz_control.views import default_setting


def _gps(r):
    return r.__class__(**{**r.__dict__, "gps_period_steps": 1, "gps_sigma_m": 1.5})


def test_camera_goes_where_it_helps_most_and_leaves_when_it_helps_nowhere():
    # agency A at the origin already watched by two cameras; agency B at (60, 0) by nobody;
    # cam2 sees both; cam3 sits behind a wall that hides everything from it
    cams = [
        camera("cam0", 0, -35, yaw_deg=90),
        camera("cam1", -35, 0, yaw_deg=0),
        camera("cam2", 30, -35, yaw_deg=90),
        camera("cam3", 30, 60, yaw_deg=-90),
    ]
    wall = Occluders(np.array([[10.0, 50.0, 0.0]]), np.array([[50.0, 55.0, 20.0]]))
    rois = [_gps(roi("a", 0, 0)), _gps(roi("b", 60, 0))]
    ctx = PlanningContext(cams, rois, PlannerConfig(), wall)
    agencies = {"A": (0,), "B": (1,)}
    settings = {c.camera_id: default_setting(c, np.array([30.0, 0.0, 0.9])) for c in cams}
    assign = {"cam0": "A", "cam1": "A", "cam2": None, "cam3": None}
    avail = {"cam0": False, "cam1": False, "cam2": True, "cam3": True}
    assert not is_close(ctx, 3, (0,)) and not is_close(ctx, 3, (1,))
    new, plans, n = greedy_assignment(ctx, agencies, assign, avail, settings, {c: None for c in settings})
    assert new["cam3"] is None  # helps nowhere: left unassigned, settings unchanged
    assert plans["cam3"].steps[0].setting.tolist() == settings["cam3"].tolist()
    assert new["cam0"] == "A" and new["cam1"] == "A"  # unavailable cameras keep their agency

    # cam2 goes to the agency where m_after / m_before is smallest: check against the metric itself
    def total(a2):
        out = 0.0
        for a, rr in agencies.items():
            row = {
                c: plan_for(ctx, i, a, agencies, settings[c], None, True, None)
                for i, c in enumerate(settings)
                if ({**assign, "cam2": a2}[c] == a)
            }
            out += agency_metrics_batch(ctx, rr, [row], settings)[0]
        return out

    m = {a2: total(a2) for a2 in ("A", "B")}
    best = min(m, key=m.get)
    assert new["cam2"] == best == "B"  # B has no camera: that is where cam2 helps most
    assert n > 0


def test_camera_leaves_an_agency_that_walks_out_of_its_sight():
    cams = [camera("cam0", 0, -30, yaw_deg=90)]
    wall = Occluders(np.array([[-20.0, -12.0, 0.0]]), np.array([[20.0, -10.0, 12.0]]))
    ctx = PlanningContext(cams, [_gps(roi("a", 0, 0))], PlannerConfig(), wall)
    s = {"cam0": default_setting(cams[0], np.array([0.0, 0.0, 0.9]))}
    new, _plans, _ = greedy_assignment(ctx, {"A": (0,)}, {"cam0": "A"}, {"cam0": True}, s, {"cam0": None})
    assert new["cam0"] is None


def test_build_plan_transitions_during_predicted_occlusion():
    # a person walks along x behind a pillar (for this camera) between ticks ~6 and ~9
    cams = [camera("cam0", 0, -20, z=1.5, yaw_deg=90)]
    pillar = Occluders(np.array([[-1.0, -10.5, 0.0]]), np.array([[1.5, -9.5, 5.0]]))
    r = _gps(roi("a", -8, 0, vx=1.5))
    cfg = PlannerConfig(max_dwell_steps=4)
    ctx = PlanningContext(cams, [r], cfg, pillar)
    vis = ctx.agency_visible(0, (0,))
    occluded = np.flatnonzero(~vis)
    assert occluded.size >= 2  # the case really has an occlusion
    o0, o1 = occluded[0], occluded[-1] + 1
    plan = build_plan(ctx, 0, (0,), "A", 0, default_setting(cams[0], np.array([-8.0, 0, 0.9])))
    steps = plan.steps
    assert all(s.dwell_start <= s.dwell_end for s in steps)
    assert all(a.dwell_end == b.transition_start for a, b in itertools.pairwise(steps))
    # no dwell starts inside the occlusion; the step after it ends its transition when it ends
    assert not any(o0 < s.dwell_start < o1 for s in steps)
    after = [s for s in steps if s.transition_start >= o0 - 1 and s.dwell_start >= o1]
    assert after and after[0].dwell_start == o1
    # captures last at least the minimum dwell (unless cut by the horizon)
    for s in steps:
        if s.dwell_end <= ctx.H:
            assert s.dwell_end - s.dwell_start >= cfg.min_dwell_steps or s.dwell_end == o0


def test_final_network_and_agency_metrics_in_one_run_equal_separate_evaluations():
    from ptz_control.ilie_welch.aggregation import (
        agencies_metrics,
        network_and_agencies_metrics,
        network_metric,
    )

    cams = [
        camera("cam0", 0, -35, yaw_deg=90),
        camera("cam1", -35, 0, yaw_deg=0),
        camera("cam2", 30, -35, yaw_deg=90),
    ]
    rois = [_gps(roi("a", 0, 0, 0.5, 0.0)), roi("b", 3, 1), roi("c", 40, 5, 0.0, 0.8)]
    ctx = PlanningContext(cams, rois, PlannerConfig())
    fs = {c.camera_id: default_setting(c, np.array([10.0, 0.0, 0.9])) for c in cams}
    plans = {
        "cam0": build_plan(ctx, 0, (0,), "A", 0, fs["cam0"]),
        "cam1": build_plan(ctx, 1, (0,), "A", 0, fs["cam1"]),
        "cam2": build_plan(ctx, 2, (1, 2), "B", 0, fs["cam2"]),
    }
    rows = [((0,), {"cam0": plans["cam0"], "cam1": plans["cam1"]}), ((1, 2), {"cam2": plans["cam2"]})]
    ids = ctx.camera_ids
    holds = [fs[c] for c in ids]
    per_roi, obj = network_and_agencies_metrics(ctx, [plans[c] for c in ids], holds, rows)
    want_net = network_metric(ctx, [[plans[c] for c in ids]], holds, per_roi=True)[0]
    want_obj = agencies_metrics(ctx, rows, fs)
    np.testing.assert_allclose(per_roi, want_net, atol=1e-12)
    np.testing.assert_allclose(obj, want_obj, atol=1e-12)
    # the network metric counts every camera: cam2 (agency B's) also measures a, A's cameras also b
    assert per_roi[0] < obj[0] - 1e-3 and per_roi[1:].sum() < obj[1] - 1e-3


def test_build_plan_drops_a_spent_capture_instead_of_delaying_the_next_transition():
    """A current capture whose last dwell tick is now (dwell_end 1) and that cannot be prolonged
    (the agency is out of its view) scores nothing in ticks 1..H: BuildPlan starts the next
    transition now rather than one tick later, and that plan scores better.  A capture that still
    covers the agency is prolonged and kept."""
    from ptz_control.ilie_welch.settings import compute_settings
    from ptz_control.model import Step

    cams = [camera("cam0", 0, -30, yaw_deg=90)]
    ctx = PlanningContext(cams, [_gps(roi("a", 0, 0))], PlannerConfig(), None)
    pts = ctx.enclose_points[[0], 1].reshape(-1, 3)
    aside = compute_settings(cams[0], pts + np.array([25.0, 0.0, 0.0]), ctx.config.fov_margin)[:3]
    on = compute_settings(cams[0], pts, ctx.config.fov_margin)[:3]
    spent = Step(-9, -8, 1, *map(float, aside), "A")
    plan = build_plan(ctx, 0, (0,), "A", 0, np.array(aside), prolong_step=spent)
    assert plan.steps[0].transition_start == 0 and plan.steps[0] != spent
    _, cap = plan.timeline(ctx.H, np.array(aside))
    late = build_plan(ctx, 0, (0,), "A", 0, np.array(aside), first_steps=(spent,))  # the spent tick kept
    _, cap_late = late.timeline(ctx.H, np.array(aside))
    assert cap.sum() > cap_late.sum()  # one more tick of capture of the agency
    m = agency_metrics_batch(ctx, (0,), [{"cam0": plan}, {"cam0": late}], {"cam0": np.array(aside)})
    assert m[0] < m[1]
    covering = Step(-9, -8, 1, *map(float, on), "A")
    kept = build_plan(ctx, 0, (0,), "A", 0, np.array(on), prolong_step=covering)
    assert kept.steps[0].dwell_start == -8 and kept.steps[0].dwell_end > 1  # prolonged, not dropped


def test_greedy_scoring_a_few_cameras_per_round_makes_the_same_choices(monkeypatch):
    """GreedyAssignment scores GREEDY_LOOKAHEAD cameras per round after the first: one camera per round
    and every pending camera per round (the earlier way) give the same assignments and plans, over
    cycles where some cameras move and others stay (so the rounds really differ)."""
    import ptz_control.ilie_welch.assignment as assignment
    from ptz_control import api, offline
    from ptz_core.scenario import generate_scenario

    sc = generate_scenario(n_cameras=8, n_targets=14, n_occluders=3, seed=6, duration_s=30.0, size_m=40.0)
    rounds = {}
    batch = assignment._Greedy.batch

    def counted(self, pending):
        rounds[key] += 1
        return batch(self, pending)

    monkeypatch.setattr(assignment._Greedy, "batch", counted)
    results = []
    for key in (1, 4, 10**6):
        rounds[key] = 0
        monkeypatch.setattr(assignment, "GREEDY_LOOKAHEAD", key)
        pl = api.scenario_planner(sc, PlannerConfig(budget_s=1e9, cluster_diameter_m=15.0))
        recs = offline.run_loop(sc, pl, n_cycles=4, t0_s=6.0)
        results.append([({a.id: sorted(a.camera_ids) for a in r.result.agencies},
                         {c: p.steps for c, p in r.result.plans.items()}, r.result.metric) for r in recs])
    assert rounds[1] > rounds[10**6]  # fewer cameras per round: more rounds
    assert results[0] == results[1] == results[2]
