"""Decision time per planning cycle of every policy on a scenario (issue 7, acceptance 5).

    python bench/bench_policies.py                     # exercise, 20 cycles from t = 10 s
    python bench/bench_policies.py --scenario lab --cycles 40 --policies mi_2010,potential_game

Tracks are the scenario's ground truth with a fixed covariance (the tracker is not in the loop), so
the figures are the policies' own compute time; cameras report the setting chosen in the previous cycle.
The planner's own policies (ilie_welch, static, random) run through ptz_control.policies with the
same inputs, the issue-7 ones through their uniform interface (ptz_control.rule_policies).
The Ilie-Welch planner runs once per search mode with no time budget (exhaustive falls back to
selective in an agency with more than max_exhaustive_plans combinations; the modes used are
printed).  Prints median / p90 / max per cycle, side by side.  Run by hand; nothing is asserted.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ptz_control import policies as planner_policies
from ptz_control.model import SEARCH_MODES, CameraState, Occluders, PlannerConfig, ROIEstimate
from ptz_control.registry import available_policies, make_policy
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
    mine = available_policies()
    planner_names = sorted(planner_policies.POLICIES)
    # the Ilie-Welch planner once per search mode (section 6.1.2: heuristic / selective / exhaustive)
    planner_rows = [f"ilie_welch:{m}" if n == "ilie_welch" else n for n in planner_names
                    for m in (SEARCH_MODES if n == "ilie_welch" else ("",))]
    names = planner_rows + mine if args.policies is None else args.policies.split(",")
    print(
        f"scenario {sc.name}: {len(cams)} cameras, {len(sc.targets)} targets, "
        f"{args.cycles} cycles of {args.dt} s"
    )
    print(f"{'policy':<22}{'median ms':>10}{'p90 ms':>10}{'max ms':>10}{'people':>8}  modes used")
    centre = np.array([(sc.extent_m[0] + sc.extent_m[1]) / 2, (sc.extent_m[2] + sc.extent_m[3]) / 2, 0.9])
    for name in names:
        base = name.partition(":")[0]
        if name in mine:
            pol = make_policy(
                name, cams, occluders=occ, extent_m=sc.extent_m, dt_s=args.dt, ground_z_m=sc.ground_z_m
            )
        else:
            mode = name.partition(":")[2]
            cfg = PlannerConfig(search_mode=mode or "selective", budget_s=1e9)
            pol = planner_policies.make_policy(base, cfg)
        current = np.tile([0.0, 0.0, 1.0], (len(cams), 1))
        times = []
        people = []
        used: dict[str, int] = {}
        for k in range(args.cycles):
            t = args.t0 + k * args.dt
            ids, pos, vel = sc.target_states(t)
            rois = [ROIEstimate(i, np.r_[p, v], P) for i, p, v in zip(ids, pos, vel, strict=True)]
            states = [CameraState(c.camera_id, *current[j]) for j, c in enumerate(cams)]
            t0 = time.perf_counter()
            if name in mine:
                res = pol.plan(t, rois, states)
            else:
                problem = planner_policies.PlanningProblem(
                    t, cams, rois, {s.camera_id: s for s in states}, occ, centre
                )
                res = pol.plan(problem)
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
            + (", ".join(f"{m} {n}" for m, n in sorted(used.items())) if base == "ilie_welch" else "")
        )


if __name__ == "__main__":
    main()
