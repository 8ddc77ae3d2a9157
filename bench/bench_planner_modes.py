"""Search-mode figures on `exercise` (ROS-free closed loop, ptz_control.offline): mean metric of
active control vs static cameras over the full run, and how often selective / heuristic search
pick the same plan as exhaustive (within 1 mm of its objective), with the mean difference otherwise
(Ilie & Welch 2012 section 6.1, Fig. 9-10: 94 % and 72 % of 151 tractable cycles out of 170).

ROI estimates are ground truth + covariances from a per-target filter with the shared Kalman code,
updated by the executed camera settings and GPS (see ptz_control/offline.py).  Each cycle the
heuristic and exhaustive modes plan from the selective loop's planner state on the same inputs.
Lazy planning (PlannerConfig.lazy, section 4.3) on and off are run side by side; a cycle is left
out of the agreement figures when exhaustive was intractable (more than --max-exhaustive plans in
an agency: it fell back to selective), as the paper left out its intractable cycles.

Run: python bench/bench_planner_modes.py [--cycles N] [--start S] [--lazy both|on|off]
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np

from ptz_control import api, offline
from ptz_control.model import PlannerConfig
from ptz_core.scenario import load_scenario


def agreement(active: list[offline.LoopRecord], max_exhaustive: int) -> None:
    """Print the mode agreement figures of one closed loop with heuristic / exhaustive shadows."""
    n = len(active)
    why = Counter()
    for r in active:
        ex = r.shadow["exhaustive"]
        if ex.mode_used != "exhaustive":
            why[f"exhaustive over {max_exhaustive} plans in an agency (used {ex.mode_used})"] += 1
        elif ex.budget_fallback:
            why["exhaustive ran out of its time budget"] += 1
    tract = [r for r in active if offline.exhaustive_tractable(r)]
    print(
        f"    cycles {n}; exhaustive tractable in {len(tract)}; "
        f"left out {n - len(tract)}: {dict(why) or 'none'}"
    )
    n_dec = Counter(len(r.result.deciding) for r in tract)
    print(
        "    cameras re-deciding their first step per tractable cycle (Algorithm 5's C_avail.): "
        + ", ".join(f"{k}: {v} cycles" for k, v in sorted(n_dec.items()))
    )
    for mode in ("selective", "heuristic"):
        a = offline.mode_agreement(active, mode)
        some = [r for r in tract if r.result.deciding]
        some_same = offline.mode_agreement(some, mode).same if some else 0
        print(
            f"    {mode:9s}: same as exhaustive in {a.same}/{a.tractable} cycles "
            f"({100 * a.share:.1f} %), mean objective difference otherwise "
            f"{a.mean_difference_m:.4f} m (median {a.median_difference_m:.4f} m, "
            f"{100 * a.relative_difference:.2f} % of exhaustive's); in the {len(some)} cycles "
            f"where some camera re-decided: {some_same}/{len(some)}"
        )
        # the same comparison on the network metric (every camera counts for every ROI, cf. Fig. 10)
        print(
            f"    {'':9s}  network metric within 1 mm in {a.same_network}/{a.tractable} cycles "
            f"({100 * a.same_network / max(a.tractable, 1):.1f} %), mean |difference| otherwise "
            f"{a.mean_network_difference_m:.4f} m"
        )
    ct = {
        m: np.median([(r.result if m == "selective" else r.shadow[m]).compute_time_s for r in active])
        for m in ("heuristic", "selective", "exhaustive")
    }
    print("    median cycle time (s): " + "  ".join(f"{m} {v:.3f}" for m, v in ct.items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cycles", type=int, default=None, help="planning cycles (default: whole scenario)")
    ap.add_argument("--start", type=float, default=0.0, help="start time, s")
    ap.add_argument("--max-exhaustive", type=int, default=5000, help="exhaustive is 'tractable' below this")
    ap.add_argument("--lazy", choices=("both", "on", "off"), default="both", help="PlannerConfig.lazy")
    a = ap.parse_args()
    sc = load_scenario("exercise")
    base = PlannerConfig(budget_s=1e9, max_exhaustive_plans=a.max_exhaustive)
    t0 = time.perf_counter()
    static = offline.run_loop(
        sc, api.scenario_planner(sc, base, "static"), n_cycles=a.cycles, t0_s=a.start
    )
    m_static = np.mean([r.result.metric for r in static])
    print(
        f"exercise, {len(static)} cycles from t={a.start:.0f} s; static cameras mean metric {m_static:.4f} m"
    )
    for lazy in {"both": (True, False), "on": (True,), "off": (False,)}[a.lazy]:
        t1 = time.perf_counter()
        active = offline.run_loop(
            sc,
            api.scenario_planner(sc, base.with_(lazy=lazy)),
            n_cycles=a.cycles,
            t0_s=a.start,
            shadow_modes=("heuristic", "exhaustive"),
        )
        m_active = np.mean([r.result.metric for r in active])
        print(
            f"lazy {'on ' if lazy else 'off'} ({time.perf_counter() - t1:.0f} s to run): mean metric "
            f"(all cameras count, m) active selective {m_active:.4f}  static {m_static:.4f}  "
            f"ratio {m_active / m_static:.3f}"
        )
        agreement(active, a.max_exhaustive)
    print(f"({time.perf_counter() - t0:.0f} s in all)")


if __name__ == "__main__":
    main()
