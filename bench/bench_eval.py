#!/usr/bin/env python3
"""Speed of the in-process run (ptz_eval.runner): simulated seconds per wall second, per policy.

    python bench/bench_eval.py [--scenario exercise] [--duration 30] [--policies static,selective,...]

Prints, per policy: wall time, CPU time of this process, sim s / wall s, sim s / CPU s (the
machine is shared, so CPU time is the steadier figure), the policy's decision time per cycle
(mean, median and p90 of the logged plan compute times: metrics.cycle_time, the report's cycle-time
columns), and the time spent evaluating the run log (metrics.summarize).
"""

from __future__ import annotations

import argparse
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="exercise")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--duration", type=float, default=30.0, help="sim seconds per run")
    ap.add_argument("--policies", default=None, help="comma-separated; default: every policy")
    args = ap.parse_args()

    from ptz_core.scenario import load_scenario
    from ptz_eval import metrics
    from ptz_eval.runner import RunConfig, available_policies, run_inprocess

    names = args.policies.split(",") if args.policies else available_policies()
    sc = load_scenario(args.scenario, seed=args.seed)
    run_inprocess(args.scenario, "static", args.seed, RunConfig(duration_s=1.0))  # imports, caches
    print(f"in-process run of '{sc.name}', {args.duration:.0f} s of sim time per policy, seed {args.seed}")
    print(f"{'policy':<22}{'wall s':>8}{'cpu s':>8}{'sim/wall':>10}{'sim/cpu':>10}{'plan ms':>9}"
          f"{'p50 ms':>8}{'p90 ms':>8}{'eval s':>8}")
    for name in names:
        c0, w0 = time.process_time(), time.perf_counter()
        log = run_inprocess(args.scenario, name, args.seed, RunConfig(duration_s=args.duration))
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        e0 = time.perf_counter()
        metrics.summarize(log, sc)
        ev = time.perf_counter() - e0
        ct = metrics.cycle_time(log)
        plan_ms, p50_ms, p90_ms = (1e3 * ct[k] for k in ("plan_compute_mean_s", "cycle_time_median_s",
                                                          "cycle_time_p90_s"))
        print(f"{name:<22}{wall:8.1f}{cpu:8.1f}{args.duration / wall:10.2f}{args.duration / cpu:10.2f}"
              f"{plan_ms:9.1f}{p50_ms:8.1f}{p90_ms:8.1f}{ev:8.2f}", flush=True)


if __name__ == "__main__":
    main()
