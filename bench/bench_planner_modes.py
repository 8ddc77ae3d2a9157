"""Acceptance 2 figures on `exercise` (ROS-free closed loop, ptz_control.offline): mean metric of
active control vs static cameras over the full run, and how often selective / heuristic search
pick the same plan as exhaustive (within 1 mm of its objective), with the mean difference otherwise.

ROI estimates are ground truth + covariances from a per-target filter with the shared Kalman code,
updated by the executed camera settings and GPS (see ptz_control/offline.py).

Run: python bench/bench_planner_modes.py [--cycles N] [--start S]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ptz_control import offline
from ptz_control.model import PlannerConfig
from ptz_core.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cycles", type=int, default=None, help="planning cycles (default: whole scenario)")
    ap.add_argument("--start", type=float, default=0.0, help="start time, s")
    ap.add_argument("--max-exhaustive", type=int, default=5000, help="exhaustive is 'tractable' below this")
    a = ap.parse_args()
    sc = load_scenario("exercise")
    cfg = PlannerConfig(budget_s=1e9, max_exhaustive_plans=a.max_exhaustive)
    t0 = time.perf_counter()
    static = offline.run_loop(
        sc, offline.scenario_planner(sc, cfg, "static"), n_cycles=a.cycles, t0_s=a.start
    )
    active = offline.run_loop(
        sc,
        offline.scenario_planner(sc, cfg),
        n_cycles=a.cycles,
        t0_s=a.start,
        shadow_modes=("heuristic", "exhaustive"),
    )
    n = len(active)
    m_static = np.mean([r.result.metric for r in static])
    m_active = np.mean([r.result.metric for r in active])
    print(f"exercise, {n} cycles from t={a.start:.0f} s ({time.perf_counter() - t0:.0f} s to run)")
    print(
        f"mean metric (all cameras count, m): active selective {m_active:.4f}  static {m_static:.4f}  "
        f"ratio {m_active / m_static:.3f}"
    )
    tract = [
        r
        for r in active
        if r.shadow["exhaustive"].mode_used == "exhaustive" and not r.shadow["exhaustive"].budget_fallback
    ]
    print(f"exhaustive tractable (<= {a.max_exhaustive} plans per agency): {len(tract)} of {n} cycles")
    for mode, res_of in (("selective", lambda r: r.result), ("heuristic", lambda r: r.shadow["heuristic"])):
        d = np.array([res_of(r).objective - r.shadow["exhaustive"].objective for r in tract])
        same = np.abs(d) <= 1e-3
        diff = d[~same]
        rel = diff / np.array([r.shadow["exhaustive"].objective for r in tract])[~same]
        print(
            f"{mode:9s}: same as exhaustive in {same.sum()}/{len(tract)} cycles ({100 * same.mean():.1f} %), "
            f"mean objective difference otherwise {diff.mean() if diff.size else 0.0:.4f} m "
            f"({100 * rel.mean() if rel.size else 0.0:.2f} % of exhaustive's)"
        )
        # the same comparison on the network metric (every camera counts for every ROI, cf. Fig. 10)
        dn = np.array([res_of(r).metric - r.shadow["exhaustive"].metric for r in tract])
        same_n = np.abs(dn) <= 1e-3
        print(
            f"{'':9s}  network metric within 1 mm in {same_n.sum()}/{len(tract)} cycles "
            f"({100 * same_n.mean():.1f} %), mean |difference| otherwise "
            f"{np.abs(dn[~same_n]).mean() if (~same_n).any() else 0.0:.4f} m"
        )
    ct = {
        m: np.median([(r.result if m == "selective" else r.shadow[m]).compute_time_s for r in active])
        for m in ("heuristic", "selective", "exhaustive")
    }
    print("median cycle time (s): " + "  ".join(f"{m} {v:.3f}" for m, v in ct.items()))


if __name__ == "__main__":
    main()
