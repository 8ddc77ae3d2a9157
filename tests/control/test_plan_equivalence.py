"""The planner's speed work (issue 19) changed no plan: on generated scenarios every cycle's plans,
agencies, metric and objective equal those recorded with the planner before it (plan_record.py)."""

import json

import pytest
from plan_record import CASES, DATA, record


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_plans_equal_the_recorded_plans(case):
    name, gen, overrides, n_cycles, t0_s = case
    want = json.loads(DATA.read_text())[name]
    got = record(name, gen, overrides, n_cycles, t0_s)
    assert len(got) == len(want)
    for k, (g, w) in enumerate(zip(got, want, strict=True)):
        where = f"{name} cycle {k}"
        assert g["agencies"] == w["agencies"], where
        assert g["mode_used"] == w["mode_used"], where
        assert g["plans"].keys() == w["plans"].keys(), where
        for cam, steps in w["plans"].items():
            assert len(g["plans"][cam]) == len(steps), f"{where} {cam}"
            for gs, ws in zip(g["plans"][cam], steps, strict=True):
                assert gs[:3] == ws[:3] and gs[6:] == ws[6:], f"{where} {cam}: {gs} != {ws}"
                assert gs[3:6] == pytest.approx(ws[3:6], abs=1e-12), f"{where} {cam}: {gs} != {ws}"
        assert g["metric"] == pytest.approx(w["metric"], abs=1e-12), where
        assert g["objective"] == pytest.approx(w["objective"], abs=1e-12), where
