"""Decision time per planning cycle of every policy on a scenario.

    python bench/bench_policies.py                     # exercise, 20 cycles from t = 10 s
    python bench/bench_policies.py --scenario lab --cycles 40 --policies mi_2010,potential_game

Tracks are the scenario's ground truth with a fixed covariance (the tracker is not in the loop), so
the figures are the policies' own compute time; cameras report the setting chosen in the previous cycle.
Every policy of the comparison (ptz_control.registry) is built for the scenario's site and called
through the one Policy interface with the same inputs.
The Ilie-Welch planner runs once per search mode with no time budget (exhaustive falls back to
selective in an agency with more than max_exhaustive_plans combinations; the modes used are
printed).  Prints median / p90 / max per cycle, side by side.  Run by hand; nothing is asserted.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ptz_control.model import CameraState, Occluders, PlannerConfig, ROIEstimate
from ptz_control.policy import PlanningProblem, Site
from ptz_control.registry import POLICIES, comparison_policies, make_policy
from ptz_core.motion import MotionModel
from ptz_core.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="exercise")
    ap.add_argument("--cycles", type=int, default=20)
    ap.add_argument("--t0", type=float, default=10.0)
    ap.add_argument("--dt", type=float, default=1.0)
    ap.add_argument("--policies", default=None, help="comma list (default: all registered)")
    args = ap.parse_args()
    sc = load_scenario(args.scenario)
    cams = [c.model for c in sc.cameras]
    occ = Occluders.from_boxes(sc.occluders)
    mm = MotionModel("PV", q=1.0)
    P = mm.initial_covariance(np.eye(3) * 0.3**2)
    names = comparison_policies() if args.policies is None else args.policies.split(",")
    print(
        f"scenario {sc.name}: {len(cams)} cameras, {len(sc.targets)} targets, "
        f"{args.cycles} cycles of {args.dt} s"
    )
    print(f"{'policy':<22}{'median ms':>10}{'p90 ms':>10}{'max ms':>10}{'people':>8}  modes used")
    site = Site(cams, occ, np.asarray(sc.extent_m, float), sc.ground_z_m)
    for name in names:
        pol = make_policy(name, PlannerConfig(dt_s=args.dt, budget_s=1e9), site)
        current = np.tile([0.0, 0.0, 1.0], (len(cams), 1))
        times = []
        people = []
        used: dict[str, int] = {}
        for k in range(args.cycles):
            t = args.t0 + k * args.dt
            ids, pos, vel = sc.target_states(t)
            rois = [ROIEstimate(i, np.r_[p, v], P) for i, p, v in zip(ids, pos, vel, strict=True)]
            states = {c.camera_id: CameraState(c.camera_id, *current[j]) for j, c in enumerate(cams)}
            t0 = time.perf_counter()
            res = pol.plan(PlanningProblem(t, cams, rois, states, occ, site.scene_center_m))
            times.append(time.perf_counter() - t0)
            people.append(len(rois))
            mode_used = getattr(res, "mode_used", "")
            used[mode_used] = used.get(mode_used, 0) + 1
            for j, c in enumerate(cams):
                plan = res.plans.get(c.camera_id)
                step = plan.step_at(0) if plan is not None else None
                if step is not None:
                    current[j] = step.setting
        ms = np.array(times) * 1000
        print(
            f"{name:<22}{np.median(ms):>10.1f}{np.percentile(ms, 90):>10.1f}"
            f"{ms.max():>10.1f}{np.mean(people):>8.1f}  "
            + (", ".join(f"{m} {n}" for m, n in sorted(used.items())) if POLICIES[name].search_mode else "")
        )


if __name__ == "__main__":
    main()
