"""Recorded plans of the Ilie-Welch planner on generated scenarios (tests/control/test_plan_equivalence.py).

``record`` runs the offline closed loop (ptz_control.offline.run_loop, no budget) on each case and
keeps every cycle's plans, agencies, metric and objective.  ``data/planner_plans.json`` holds the
record made with the planner before its speed work (main 39996a3, issue 19; main 301f37a makes the
same plans); the test checks the planner still makes exactly those plans.  Regenerate it only for a
deliberate change of behaviour:
``python tests/control/plan_record.py``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ptz_control import api, offline
from ptz_control.model import PlannerConfig
from ptz_core.scenario import generate_scenario

DATA = Path(__file__).with_name("data") / "planner_plans.json"

#: (name, generate_scenario arguments, PlannerConfig overrides, cycles, first cycle's time s)
CASES: list[tuple[str, dict[str, Any], dict[str, Any], int, float]] = [
    ("ring4x8", {"n_cameras": 4, "n_targets": 8, "seed": 2, "layout": "ring"}, {}, 6, 5.0),
    ("grid6x12_not_lazy", {"n_cameras": 6, "n_targets": 12, "seed": 3, "layout": "grid"},
     {"lazy": False}, 5, 8.0),
    ("ring10x20", {"n_cameras": 10, "n_targets": 20, "seed": 1, "layout": "ring"}, {}, 6, 5.0),
    ("ring5x6_exhaustive", {"n_cameras": 5, "n_targets": 6, "seed": 5, "layout": "ring"},
     {"search_mode": "exhaustive"}, 4, 12.0),
    ("ring16x32", {"n_cameras": 16, "n_targets": 32, "seed": 4, "layout": "ring"}, {}, 3, 5.0),
]


def record(
    name: str, gen: dict[str, Any], overrides: dict[str, Any], n_cycles: int, t0_s: float
) -> list[dict]:
    """Every cycle's plans ({camera: [[transition_start, dwell_start, dwell_end, pan, tilt, zoom,
    agency, purpose], ...]}), agencies, metric and objective on one generated case (no budget)."""
    n = gen["n_targets"]
    sc = generate_scenario(n_occluders=4, duration_s=60.0, size_m=max(40.0, 8.0 * np.sqrt(n)), **gen)
    pl = api.scenario_planner(sc, PlannerConfig(horizon_steps=20, budget_s=1e9, **overrides))
    out = []
    for r in offline.run_loop(sc, pl, n_cycles=n_cycles, t0_s=t0_s):
        res = r.result
        assert not res.budget_fallback, name
        out.append({
            "t_s": res.t_s,
            "metric": res.metric,
            "objective": res.objective,
            "mode_used": res.mode_used,
            "agencies": {a.id: [sorted(a.members), sorted(a.camera_ids)] for a in res.agencies},
            "plans": {
                c: [[s.transition_start, s.dwell_start, s.dwell_end, s.pan_rad, s.tilt_rad, s.zoom,
                     s.agency_id, s.purpose] for s in p.steps]
                for c, p in sorted(res.plans.items())
            },
        })
    return out


def main() -> None:
    data = {name: record(name, gen, ov, n, t0) for name, gen, ov, n, t0 in CASES}
    DATA.write_text(json.dumps(data, indent=0) + "\n")
    print(f"wrote {DATA} ({DATA.stat().st_size} bytes)", file=sys.stderr)


if __name__ == "__main__":
    main()
