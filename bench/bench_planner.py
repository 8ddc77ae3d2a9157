"""Planner benchmarks: run by hand, prints figures; one run, medians.

1. Planning cycle time on `exercise` (6 cameras, 6 ROIs, horizon 20) for heuristic, selective and
   exhaustive search, on the same inputs (a selective closed loop; each cycle every mode plans
   from the same planner state).  Bar: selective median <= 100 ms.
2. Metric evaluations per second: the vectorised core (ptz_control.ilie_welch.metric.evaluate) vs the
   straightforward filterpy loop of Algorithm 1 (metric_reference) on the same plans, values
   asserted equal (1e-9).  Bar: >= 20x.
3. Scale sweep up to 32 cameras x 64 ROIs (ptz_core.scenario.generate_scenario) with selective
   search and the time budget: cycle time and whether the budget held (cycle <= 1 s).

Run: python bench/bench_planner.py [--cycles 40] [--quick] [--lazy off|on|both] [--modes-only]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ptz_control import api, offline
from ptz_control.ilie_welch import metric
from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.model import PlannerConfig
from ptz_core.scenario import generate_scenario, load_scenario


def bench_modes(n_cycles: int, lazy: bool = True) -> None:
    sc = load_scenario("exercise")
    cfg = PlannerConfig(horizon_steps=20, budget_s=1e9, lazy=lazy)
    pl = api.scenario_planner(sc, cfg)
    recs = offline.run_loop(sc, pl, n_cycles=n_cycles, t0_s=10.0, shadow_modes=("heuristic", "exhaustive"))
    times = {"heuristic": [], "selective": [], "exhaustive": []}
    evals = {k: [] for k in times}
    for r in recs:
        for m in times:
            res = r.result if m == "selective" else r.shadow[m]
            times[m].append(res.compute_time_s)
            evals[m].append(res.plans_evaluated)
    n_rois = np.median([len({x for a in r.result.agencies for x in a.members}) for r in recs])
    print(
        f"[1] exercise: 6 cameras, median {n_rois:.0f} ROIs, horizon 20, {len(recs)} cycles (t = 10..), "
        f"lazy {'on' if lazy else 'off'}"
    )
    for m in times:
        t = np.array(times[m])
        print(
            f"    {m:10s} cycle time median {1e3 * np.median(t):7.1f} ms"
            f"  p90 {1e3 * np.percentile(t, 90):7.1f} ms"
            f"  max {1e3 * t.max():7.1f} ms  plans evaluated median {np.median(evals[m]):.0f}"
        )
    ok = np.median(times["selective"]) <= 0.100
    print(f"    selective median <= 100 ms: {'YES' if ok else 'NO'}")


def bench_metric(n_plans: int, n_ref: int) -> None:
    sc = load_scenario("exercise")
    cfg = PlannerConfig(horizon_steps=20, budget_s=1e9)
    pl = api.scenario_planner(sc, cfg)
    offline.run_loop(sc, pl, n_cycles=12, t0_s=30.0)
    # the planner's own candidate plans of this cycle: one network plan per agency alternative
    ids, pos, vel = sc.target_states(42.0)

    rois = [
        api.make_roi(i, p, v, gps_period_steps=1, gps_sigma_m=1.5)
        for i, p, v in zip(ids, pos, vel, strict=True)
    ]
    ctx = PlanningContext(pl.cameras, rois, cfg, pl.occluders)
    rng = np.random.default_rng(0)
    C = len(pl.cameras)
    S = np.empty((n_plans, C, cfg.horizon_steps, 3))
    for j, cam in enumerate(pl.cameras):
        tgt = ctx.pos[rng.integers(len(rois), size=n_plans), 0]
        pan, tilt = cam.look_at(tgt)
        S[:, j, :, 0] = pan[:, None]
        S[:, j, :, 1] = tilt[:, None]
        S[:, j, :, 2] = rng.uniform(1.0, 8.0, size=(n_plans, 1))
    cap = rng.uniform(size=(n_plans, C, cfg.horizon_steps)) > 0.15
    roi_idx, cam_idx = np.arange(len(rois)), np.arange(C)
    metric.evaluate(ctx, roi_idx, cam_idx, S[:2], cap[:2])  # warm-up
    ctx._cache.clear()
    t0 = time.perf_counter()
    vec = metric.evaluate(ctx, roi_idx, cam_idx, S, cap)
    t_vec = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = metric.metric_reference(ctx, roi_idx, cam_idx, S[:n_ref], cap[:n_ref])
    t_ref = time.perf_counter() - t0
    err = float(np.max(np.abs(vec[:n_ref] - ref)))
    assert err <= 1e-9, err
    r_vec, r_ref = n_plans / t_vec, n_ref / t_ref
    print(
        f"[2] metric, {len(rois)} ROIs x 2 points x {C} cameras x H {cfg.horizon_steps}: vectorised "
        f"{r_vec:8.1f} plans/s ({n_plans} plans in one call), filterpy loop {r_ref:6.2f} plans/s "
        f"({n_ref} plans); speed-up {r_vec / r_ref:.0f}x (>= 20x: {'YES' if r_vec / r_ref >= 20 else 'NO'}); "
        f"max |difference| {err:.1e} m"
    )
    # per-call (K = 1, as greedy/local planning often calls it): still vectorised over ROIs/points/cameras
    t0 = time.perf_counter()
    for k in range(n_ref):
        ctx._cache.clear()
        metric.evaluate(ctx, roi_idx, cam_idx, S[k : k + 1], cap[k : k + 1])
    r_one = n_ref / (time.perf_counter() - t0)
    print(f"    one plan per call: vectorised {r_one:.1f} plans/s ({r_one / r_ref:.0f}x the loop)")


def bench_scale(sizes, n_cycles: int, budget_s: float) -> None:
    print(f"[3] scale sweep, selective + budget {budget_s:.2f} s, cycle 1 s, {n_cycles} cycles each")
    for n_cam, n_roi in sizes:
        sc = generate_scenario(
            n_cameras=n_cam,
            n_targets=n_roi,
            n_occluders=4,
            seed=1,
            duration_s=60.0,
            size_m=max(40.0, 8.0 * np.sqrt(n_roi)),
        )
        cfg = PlannerConfig(horizon_steps=20, budget_s=budget_s)
        pl = api.scenario_planner(sc, cfg)
        recs = offline.run_loop(sc, pl, n_cycles=n_cycles, t0_s=5.0)
        t = np.array([r.result.compute_time_s for r in recs])
        fb = sum(r.result.budget_fallback for r in recs)
        modes = sorted({r.result.mode_used for r in recs})
        print(
            f"    {n_cam:3d} cameras x {n_roi:3d} ROIs: cycle median {1e3 * np.median(t):7.1f} ms, max "
            f"{1e3 * t.max():7.1f} ms, within 1 s: {'YES' if t.max() <= 1.0 else 'NO'}; budget fallbacks "
            f"{fb}/{len(recs)}, modes used {modes}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cycles", type=int, default=40)
    ap.add_argument("--quick", action="store_true", help="fewer cycles / sizes")
    ap.add_argument("--lazy", choices=("off", "on", "both"), default="on", help="PlannerConfig.lazy in [1]")
    ap.add_argument("--modes-only", action="store_true", help="only [1], the cycle times of the modes")
    a = ap.parse_args()
    n = 10 if a.quick else a.cycles
    for lazy in {"off": (False,), "on": (True,), "both": (True, False)}[a.lazy]:
        bench_modes(n, lazy)
    if a.modes_only:
        return
    bench_metric(200, 3 if a.quick else 10)
    sizes = [(6, 6), (12, 16), (32, 64)] if a.quick else [(6, 6), (8, 12), (16, 32), (32, 64)]
    bench_scale(sizes, 4 if a.quick else 8, 0.8)


if __name__ == "__main__":
    main()
