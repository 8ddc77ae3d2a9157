"""Planner benchmarks: run by hand, prints figures; one run, medians.

1. Planning cycle time on `exercise` (6 cameras, 6 ROIs, horizon 20) for heuristic, selective and
   exhaustive search, on the same inputs (a selective closed loop; each cycle every mode plans
   from the same planner state).  Bar: selective median <= 100 ms.
2. Metric evaluations per second: the vectorised core (ptz_control.ilie_welch.metric.evaluate) vs the
   straightforward filterpy loop of Algorithm 1 (metric_reference) on the same plans, values
   asserted equal (1e-9).  Bar: >= 20x.
3. Scale sweep up to 32 cameras x 64 ROIs (ptz_core.scenario.generate_scenario) with selective
   search and the time budget: cycle time and whether the budget held (cycle <= 1 s).
4. Scale sweep without a budget (selective search, no fallback: every cycle the full search),
   this tree beside the planner of ``--baseline`` (a git revision, default the one before the
   speed work of issue 19), each size run in a subprocess, the two one after the other: median
   and max cycle time (and the median CPU time, less sensitive to other load), the speed-up, and
   whether both made the same plans.  Bars: 32 x 64 median
   < 1 s, 16 x 32 median < 0.3 s.

5. Where a cycle's CPU time goes (``--shares SCENARIO``): the share of global assignment (Algorithm 3),
   local planning (Algorithms 5-7, the part the paper plans per agency in parallel), the final
   network evaluation (Eq. 32) and the rest, over 8 cycles without a budget; what bounds a planner
   that plans agencies in parallel.

Run: python bench/bench_planner.py [--cycles 40] [--quick] [--lazy off|on|both] [--modes-only]
     [--scale-only] [--scale-cycles 8] [--baseline REV | --baseline none] [--shares SCENARIO]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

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
        sc = _scale_scenario(n_cam, n_roi)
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


#: the planner before the speed work of issue 19 (main 301f37a): the baseline of [4]
BASELINE_REV = "301f37a"
REPO = Path(__file__).resolve().parents[1]
SCALE_SIZES = [(2, 4), (4, 8), (8, 16), (16, 32), (32, 64)]
SCALE_BARS_S = {(16, 32): 0.3, (32, 64): 1.0}


def _scale_scenario(n_cam: int, n_roi: int):
    """The generated ring scenario of the scale sweeps ([3], [4])."""
    return generate_scenario(
        n_cameras=n_cam,
        n_targets=n_roi,
        n_occluders=4,
        seed=1,
        duration_s=60.0,
        size_m=max(40.0, 8.0 * np.sqrt(n_roi)),
    )


def scale_worker(n_cam: int, n_roi: int, n_cycles: int) -> None:
    """One size of [4] in this process (whichever ptz_control PYTHONPATH gives): prints JSON with the
    cycle times and a digest of every cycle's plans and metric."""
    sc = _scale_scenario(n_cam, n_roi)
    pl = api.scenario_planner(sc, PlannerConfig(horizon_steps=20, budget_s=1e9))
    cpu_s: list[float] = []
    step = pl.step

    def timed_step(*args, **kw):  # the cycle's CPU time too: less sensitive to other load than wall time
        c0 = time.process_time()
        out = step(*args, **kw)
        cpu_s.append(time.process_time() - c0)
        return out

    pl.step = timed_step  # type: ignore[method-assign]
    recs = offline.run_loop(sc, pl, n_cycles=n_cycles, t0_s=5.0)
    plans = [(sorted((c, p.steps) for c, p in r.result.plans.items()), r.result.metric) for r in recs]
    print(json.dumps({
        "cpu_s": cpu_s,
        "times_s": [r.result.compute_time_s for r in recs],
        "fallbacks": sum(r.result.budget_fallback for r in recs),
        "plans": hashlib.sha1(repr(plans).encode()).hexdigest(),
    }))


def _baseline_tree(rev: str, dest: Path) -> Path:
    """ptz_control and ptz_core of git revision ``rev`` under dest; returns the PYTHONPATH entries'
    parent (dest/ros2_ws/src)."""
    paths = ["ros2_ws/src/ptz_control/ptz_control", "ros2_ws/src/ptz_core/ptz_core"]
    archive = dest / "baseline.tar"
    with archive.open("wb") as f:
        subprocess.run(["git", "-C", str(REPO), "archive", rev, *paths], stdout=f, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(dest, filter="data")
    return dest / "ros2_ws" / "src"


def _run_worker(n_cam: int, n_roi: int, n_cycles: int, pythonpath: list[str]) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([*pythonpath, env.get("PYTHONPATH", "")])
    out = subprocess.run(
        [sys.executable, __file__, "--scale-worker", str(n_cam), str(n_roi), str(n_cycles)],
        env=env, check=True, capture_output=True, text=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_scale_no_budget(sizes, n_cycles: int, baseline: str | None) -> None:
    load0 = os.getloadavg()
    print(
        f"[4] scale sweep, selective, no budget (no fallback), horizon 20, {n_cycles} cycles each, this tree"
        + (f" beside {baseline}" if baseline else "")
        + f"; load average {load0[0]:.1f} {load0[1]:.1f} {load0[2]:.1f} ({os.cpu_count()} cores)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        base_src = _baseline_tree(baseline, Path(tmp)) if baseline else None
        for n_cam, n_roi in sizes:
            new = _run_worker(n_cam, n_roi, n_cycles, [])
            t = np.array(new["times_s"])
            line = (
                f"    {n_cam:3d} cameras x {n_roi:3d} ROIs: median {1e3 * np.median(t):7.1f} ms"
                f" (CPU {1e3 * np.median(new['cpu_s']):6.1f}), max {1e3 * t.max():7.1f} ms"
            )
            if base_src is not None:
                paths = [str(base_src / "ptz_control"), str(base_src / "ptz_core")]
                old = _run_worker(n_cam, n_roi, n_cycles, paths)
                tb = np.array(old["times_s"])
                same = "same plans" if old["plans"] == new["plans"] else "PLANS DIFFER"
                line += (
                    f" | {baseline}: median {1e3 * np.median(tb):7.1f} ms"
                    f" (CPU {1e3 * np.median(old['cpu_s']):6.1f}), max {1e3 * tb.max():7.1f} ms"
                    f" | median speed-up {np.median(tb) / np.median(t):4.1f}x, {same}"
                )
            bar = SCALE_BARS_S.get((n_cam, n_roi))
            if bar is not None:
                line += f" | median < {bar:g} s: {'YES' if np.median(t) < bar else 'NO'}"
            print(line + (f", fallbacks {new['fallbacks']}" if new["fallbacks"] else ""), flush=True)
    load1 = os.getloadavg()
    print(f"    load average after: {load1[0]:.1f} {load1[1]:.1f} {load1[2]:.1f}")


def bench_shares(scenario: str, n_cycles: int = 8) -> None:
    """[5] The CPU time of each part of the Ilie-Welch cycle (wrapped where cycle.py calls them)."""
    from ptz_control.ilie_welch import cycle as cy

    acc: dict[str, float] = {}

    def timed(obj: object, attr: str, key: str) -> None:
        f = getattr(obj, attr)

        def g(*args, **kw):
            t = time.process_time()
            try:
                return f(*args, **kw)
            finally:
                acc[key] = acc.get(key, 0.0) + time.process_time() - t

        setattr(obj, attr, g)

    timed(cy, "greedy_assignment", "global assignment (Alg. 3)")
    timed(cy.IlieWelchPolicy, "_local_planning", "local planning (Alg. 5-7)")
    timed(cy.IlieWelchPolicy, "_result", "final evaluation (Eq. 32)")
    sc = load_scenario(scenario)
    pl = api.scenario_planner(sc, PlannerConfig(horizon_steps=20, budget_s=1e9))
    t0 = time.process_time()
    recs = offline.run_loop(sc, pl, n_cycles=n_cycles, t0_s=min(20.0, 0.5 * sc.duration_s))
    total = time.process_time() - t0
    agencies = [len(r.result.agencies) for r in recs]
    print(f"\n[5] {scenario}: {len(sc.cameras)} cameras, {len(sc.targets)} people, {n_cycles} cycles, "
          f"{np.median(agencies):.0f} agencies per cycle (median); CPU {total / n_cycles:.2f} s per cycle")
    for key, v in acc.items():
        print(f"  {key:28s} {100 * v / total:5.1f} %")
    print(f"  {'the rest':28s} {100 * (total - sum(acc.values())) / total:5.1f} %")
    local = acc.get("local planning (Alg. 5-7)", 0.0) / total
    if np.median(agencies) < 2:
        print("  one agency per cycle: local planning has nothing to spread over workers")
    else:
        print(f"  local planning spread over workers, the whole cycle at best: {1 / (1 - local / 2):.2f}x "
              f"(2 workers), {1 / (1 - local):.2f}x (any number)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cycles", type=int, default=40)
    ap.add_argument("--quick", action="store_true", help="fewer cycles / sizes")
    ap.add_argument("--lazy", choices=("off", "on", "both"), default="on", help="PlannerConfig.lazy in [1]")
    ap.add_argument("--modes-only", action="store_true", help="only [1], the cycle times of the modes")
    ap.add_argument("--scale-only", action="store_true", help="only [4], the scale sweep without a budget")
    ap.add_argument("--scale-cycles", type=int, default=8, help="cycles per size in [4]")
    ap.add_argument("--baseline", default=BASELINE_REV, help="git revision [4] compares with, or 'none'")
    ap.add_argument("--scale-worker", nargs=3, type=int, metavar=("CAMERAS", "ROIS", "CYCLES"),
                    help=argparse.SUPPRESS)
    ap.add_argument("--shares", metavar="SCENARIO", help="only [5]: where a cycle's CPU time goes")
    a = ap.parse_args()
    if a.shares:
        bench_shares(a.shares)
        return
    if a.scale_worker:
        scale_worker(*a.scale_worker)
        return
    baseline = None if a.baseline == "none" else a.baseline
    if a.scale_only:
        bench_scale_no_budget(SCALE_SIZES, a.scale_cycles, baseline)
        return
    n = 10 if a.quick else a.cycles
    for lazy in {"off": (False,), "on": (True,), "both": (True, False)}[a.lazy]:
        bench_modes(n, lazy)
    if a.modes_only:
        return
    bench_metric(200, 3 if a.quick else 10)
    sizes = [(6, 6), (12, 16), (32, 64)] if a.quick else [(6, 6), (8, 12), (16, 32), (32, 64)]
    bench_scale(sizes, 4 if a.quick else 8, 0.8)
    bench_scale_no_budget([(16, 32), (32, 64)] if a.quick else SCALE_SIZES, a.scale_cycles, baseline)


if __name__ == "__main__":
    main()
