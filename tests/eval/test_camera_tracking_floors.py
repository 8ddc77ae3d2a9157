"""Floors under the camera tracking figures of the README's "Tracking without GPS" tables (issues 21 and
16): the in-process run of the built-in lab and plaza, scored as ptz_eval scores them.  The floors sit
below the measured figures (lab seed 0 at 90 s: static 0.934, selective 0.887, 2 and 4 id switches;
plaza: see the README) so that seeds and load do not flake; the lab's id-switch ceiling is the issue's one
per person-minute.
"""

from __future__ import annotations

import pytest

from ptz_core.scenario import load_scenario
from ptz_eval import metrics
from ptz_eval.runner import RunConfig, run_inprocess


def _person_minutes(sc, duration_s: float, period_s: float = 1.0) -> float:
    """Person-minutes present in [0, duration_s] (the ground truth's people, sampled each period_s)."""
    n = 0
    t = 0.0
    while t <= duration_s:
        n += len(sc.target_states(t)[0])
        t += period_s
    return n * period_s / 60.0


def _score(name: str, policy: str, seed: int, duration_s: float) -> tuple[dict, float]:
    sc = load_scenario(name, seed=seed)
    lg = run_inprocess(name, policy, seed, RunConfig(duration_s=duration_s))
    return metrics.mot_metrics(lg, metrics.EvalParams(), sc.target_ids), _person_minutes(sc, duration_s)


@pytest.mark.slow
@pytest.mark.parametrize("policy", ["static", "selective"])
def test_lab_tracks_everyone_camera_only_civilians_included(policy):
    m, pm = _score("lab", policy, 0, 90.0)
    assert m["mota"] >= 0.85, m  # the per-seed minimum
    assert m["idsw"] <= pm, (m, pm)



#: plaza, static, seed 0, first 30 s: measured MOTA 0.904, 38 id switches over 13.5 person-minutes (2.8 per
#: person-minute). The MOTA floor is the issue's 0.85; the id-switch ceiling only guards against getting
#: worse: issue 16's one per person-minute is not met yet (docs/tracker.md "Tracking without GPS")
PLAZA_MOTA_FLOOR = 0.85
PLAZA_IDSW_PER_PERSON_MINUTE = 4.0


@pytest.mark.slow
def test_plaza_crowd_floor():
    m, pm = _score("plaza", "static", 0, 30.0)
    assert m["mota"] >= PLAZA_MOTA_FLOOR, m
    assert m["idsw"] <= PLAZA_IDSW_PER_PERSON_MINUTE * pm, (m, pm)
