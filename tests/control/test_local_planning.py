"""Algorithms 5-7: FindChoices, search modes and the time budget's fallback."""

import time

import numpy as np
from cases import camera, roi

from ptz_control.assignment import agency_metrics_batch, build_plan
from ptz_control.context import PlanningContext
from ptz_control.local_planning import find_choices, local_planning, selective_subset
from ptz_control.model import PlannerConfig
from ptz_control.policies import default_setting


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
        m: local_planning(ctx, "A", (0, 1), [0, 1], base, fs, avail, m, far)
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
    res = local_planning(ctx, "A", (0, 1), [0, 1, 2], base, fs, avail, "exhaustive", time.perf_counter() - 1)
    assert res.budget_fallback and res.mode_used == "heuristic"
    assert all(res.plans[c] is base[c] for c in fs)  # heuristic = BuildPlan's plans
    # too many combinations for exhaustive: falls back to selective even with time left
    ctx.config.max_exhaustive_plans = 2
    res = local_planning(ctx, "A", (0, 1), [0, 1, 2], base, fs, avail, "exhaustive", time.perf_counter() + 60)
    assert res.budget_fallback and res.mode_used == "selective"
