"""Algorithms 5-7: FindChoices, search modes and the time budget's fallback."""

import time

import numpy as np
from cases import camera, roi

from ptz_control.ilie_welch.aggregation import agency_metrics_batch
from ptz_control.ilie_welch.build_plan import build_plan
from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.ilie_welch.local_planning import AgencyJob, find_choices, plan_agencies, selective_subset
from ptz_control.model import PlannerConfig
from ptz_control.views import default_setting


def _case():
    cams = [
        camera("cam0", 0, -35, yaw_deg=90),
        camera("cam1", -35, 0, yaw_deg=0),
        camera("cam2", -25, -25, yaw_deg=45),
    ]
    rois = [roi("a", 0, 0, 0.8, 0.2, gps_period_steps=1), roi("b", 2, 1, 0.6, 0.0, gps_period_steps=1)]
    ctx = PlanningContext(cams, rois, PlannerConfig())
    fs = {c.camera_id: default_setting(c, np.array([0.0, 0.0, 0.9])) for c in cams}
    base = {c.camera_id: build_plan(ctx, i, (0, 1), "A", 0, fs[c.camera_id]) for i, c in enumerate(cams)}
    return ctx, fs, base


def test_find_choices_respects_min_dwell_and_widest_fov():
    ctx, fs, _ = _case()
    d, choices = find_choices(ctx, 0, (0, 1), fs["cam0"])
    cfg = ctx.config
    assert choices and min(choices) == d + cfg.min_dwell_steps
    assert max(choices) <= d + cfg.max_dwell_steps
    assert selective_subset(choices, 3)[0] == choices[0] and selective_subset(choices, 3)[-1] == choices[-1]


def test_exhaustive_beats_or_equals_selective_beats_or_equals_heuristic():
    ctx, fs, base = _case()
    avail = dict.fromkeys(fs, True)
    far = time.perf_counter() + 60
    res = {
        m: plan_agencies(ctx, [AgencyJob("A", (0, 1), [0, 1])], base, fs, avail, m, far)["A"]
        for m in ("selective", "exhaustive")
    }
    m_h = agency_metrics_batch(ctx, (0, 1), [{c: base[c] for c in ("cam0", "cam1")}], fs)[0]
    m_s, m_e = res["selective"].metric, res["exhaustive"].metric
    assert m_e <= m_s + 1e-12 <= m_h + 2e-12
    assert res["exhaustive"].plans_evaluated > res["selective"].plans_evaluated > 1
    assert not res["exhaustive"].budget_fallback and res["exhaustive"].mode_used == "exhaustive"
    # the reported metric is the metric of the returned plans
    m_chk = agency_metrics_batch(ctx, (0, 1), [res["exhaustive"].plans], fs)[0]
    assert np.isclose(m_chk, m_e)


def test_budget_exhausted_falls_back_and_says_so():
    ctx, fs, base = _case()
    avail = dict.fromkeys(fs, True)
    job = AgencyJob("A", (0, 1), [0, 1, 2])
    res = plan_agencies(ctx, [job], base, fs, avail, "exhaustive", time.perf_counter() - 1)["A"]
    assert res.budget_fallback and res.mode_used == "heuristic"
    assert all(res.plans[c] is base[c] for c in fs)  # heuristic = BuildPlan's plans
    # too many combinations for exhaustive: falls back to selective even with time left
    ctx.config.max_exhaustive_plans = 2
    res = plan_agencies(ctx, [job], base, fs, avail, "exhaustive", time.perf_counter() + 60)["A"]
    assert res.budget_fallback and res.mode_used == "selective"


def test_selective_seed_combinations():
    """Selective mode's seeds: BuildPlan's plan and spread first-step choices (shortest and longest)
    per free camera, all combinations, fewer choices when the product would pass the cap."""
    from ptz_control.ilie_welch.local_planning import _seed_combos, candidate_plans

    ctx, fs, base = _case()
    cands = [
        candidate_plans(ctx, i, (0, 1), "A", base[c], fs[c], True, "exhaustive") for i, c in enumerate(fs)
    ]
    choice = [[i for i, p in enumerate(cs) if i > 0 and p.steps[0].dwell_start > 0] for cs in cands]
    assert all(len(ch) >= 3 for ch in choice)
    seeds = _seed_combos(cands[:2], 3, 64)
    assert len(seeds) == len(set(seeds)) == 16  # (1 + 3) ** 2
    for j in range(2):
        picked = {s[j] for s in seeds}
        assert 0 in picked and choice[j][0] in picked and choice[j][-1] in picked
        assert picked <= {0, *choice[j]}
    capped = _seed_combos(cands, 3, 30)  # 4 ** 3 > 30: two choices per camera, 3 ** 3 = 27
    assert len(capped) == 27
    fixed = [cands[0], cands[1][:1]]  # a camera with only its current plan takes no part
    assert {s[1] for s in _seed_combos(fixed, 3, 64)} == {0}
    assert _seed_combos([c[:1] for c in cands], 3, 64) == []
