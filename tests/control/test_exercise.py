"""The planner on the built-in `exercise` scenario (ROS-free closed loop, ptz_control.offline).

ROI estimates: ground truth positions/velocities with covariances from a per-target Kalman filter
(the shared ptz_core.kalman code) updated by the cameras' executed settings and the GPS fixes.
test_full_run_figures runs the whole scenario with the default planner (lazy, selective)
and checks the paper's thresholds; bench/bench_planner_modes.py prints the same figures (and the
lazy-off ablation).  The loop is deterministic (no noise), so the figures do not vary between runs.
"""

import numpy as np
import pytest

from ptz_control import api, offline
from ptz_control.model import PlannerConfig
from ptz_core.scenario import load_scenario


@pytest.fixture(scope="module")
def exercise():
    return load_scenario("exercise")


def test_active_control_beats_static_cameras(exercise):
    # the first 40 s (approach and danger-zone crossing); the full 170 s run is in
    # bench/bench_planner_modes.py (there too active < static)
    n = 40
    cfg = PlannerConfig(budget_s=1e9)
    active = offline.run_loop(
        exercise, api.scenario_planner(exercise, cfg, "ilie_welch"), n_cycles=n, t0_s=0.0
    )
    static = offline.run_loop(
        exercise, api.scenario_planner(exercise, cfg, "static"), n_cycles=n, t0_s=0.0
    )
    m_active = np.mean([r.result.metric for r in active])
    m_static = np.mean([r.result.metric for r in static])
    assert m_active < m_static
    assert all(r.result.agencies for r in active)


def test_selective_close_to_exhaustive_and_better_than_heuristic(exercise):
    cfg = PlannerConfig(budget_s=1e9, max_exhaustive_plans=3000)
    recs = offline.run_loop(
        exercise,
        api.scenario_planner(exercise, cfg),
        n_cycles=6,
        t0_s=40.0,
        shadow_modes=("heuristic", "exhaustive"),
    )
    for r in recs:
        ex, he = r.shadow["exhaustive"], r.shadow["heuristic"]
        if offline.exhaustive_tractable(r):
            assert ex.objective <= r.result.objective + 1e-9  # exhaustive explores a superset
        assert r.result.objective <= he.objective + 1e-9


def test_full_run_figures(exercise):
    """Over the full run (>= 150 cycles where exhaustive is tractable, at most 5000
    plans per agency, as in the bench), active control beats static cameras on the mean metric and
    selective / heuristic pick exhaustive's plan (within 1 mm) in >= 94 % / >= 72 % of the cycles
    (the paper's figures, section 6.1.2)."""
    cfg = PlannerConfig(budget_s=1e9, max_exhaustive_plans=5000)
    assert cfg.lazy and cfg.search_mode == "selective"  # the defaults are what is measured
    active = offline.run_loop(
        exercise, api.scenario_planner(exercise, cfg), shadow_modes=("heuristic", "exhaustive")
    )
    static = offline.run_loop(exercise, api.scenario_planner(exercise, cfg, "static"))
    assert len(active) == len(static) == 170
    assert np.mean([r.result.metric for r in active]) < np.mean([r.result.metric for r in static])
    selective = offline.mode_agreement(active, "selective")
    heuristic = offline.mode_agreement(active, "heuristic")
    assert selective.tractable >= 150
    assert selective.share >= 0.94, selective
    assert heuristic.share >= 0.72, heuristic
    # exhaustive explores a superset of both modes' plans: it is never worse where tractable
    for r in active:
        if offline.exhaustive_tractable(r):
            ex = r.shadow["exhaustive"].objective
            assert ex <= r.result.objective + 1e-9 and ex <= r.shadow["heuristic"].objective + 1e-9
