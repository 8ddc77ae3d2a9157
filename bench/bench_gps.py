#!/usr/bin/env python3
"""The tracker's GPS handling against receivers that behave as real ones do. Run by hand; prints figures.

  source scripts/env.sh && python bench/bench_gps.py [--seeds 0,1,2] [--configs NAME,...]
  source scripts/env.sh && python bench/bench_gps.py --loop exercise --policies selective,static \
      --seeds 0,1,2,3,4 --configs 3d,ground

1. `gps_drift` tracked from its GPS fixes alone (ptz_eval.gps_eval), per tracker configuration and seed:
   track ids per carrier (worst), births, the share of the carriers' seconds with a track, horizontal RMSE
   while the receivers report against their fixes' horizontal RMS error (worst ratio), and the RMSE
   through outages.
2. --loop SCENARIO: the closed loop instead (ptz_eval.runner: world, drivers, tracker feed, planner) per
   policy and configuration, the whole scenario per seed; MOTA, IDSW, FP, FN, RMSE and the realised
   Ilie-Welch metric (ptz_eval.metrics.summarize), means over the seeds.

Configurations: "3d" (the altitude as reported, no GPS hold: the former defaults), "3d+hold",
"ground" (the defaults: east/north only, z held by the ground-plane prior, gps_hold_s 30),
"horizontal", "ground_plane" (the ground-plane motion model, z not estimated) and "ground-hold3".
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from ptz_core.scenario import load_scenario
from ptz_eval import metrics
from ptz_eval.gps_eval import gps_only_tracks
from ptz_eval.runner import RunConfig, run_inprocess
from ptz_tracking.tracker import TrackerConfig

CONFIGS = {
    "3d": {"gps_altitude": "3d", "gps_hold_s": 3.0},
    "3d+hold": {"gps_altitude": "3d", "gps_hold_s": 30.0},
    "ground": {"gps_altitude": "ground", "gps_hold_s": 30.0},
    "horizontal": {"gps_altitude": "horizontal", "gps_hold_s": 30.0},
    "ground_plane": {"ground_plane": True, "gps_altitude": "3d", "gps_hold_s": 3.0},
    "ground-hold3": {"gps_altitude": "ground", "gps_hold_s": 3.0},
}


def gps_only_table(names: list[str], seeds: list[int]) -> None:
    print("gps_drift, GPS fixes alone (3 carriers, 400 s): per configuration, over the seeds")
    print(f"{'config':14s} {'max ids':>7s} {'births':>6s} {'tracked':>7s} {'rmse_h m':>8s} {'fixes m':>7s} "
          f"{'ratio':>5s} {'outage rmse_h m':>15s}")
    for name in names:
        ids, births, cov, rm, fx, out = [], [], [], [], [], []
        for seed in seeds:
            sc = load_scenario("gps_drift", seed=seed)
            runs, tr = gps_only_tracks(sc, seed, TrackerConfig(seed=seed, **CONFIGS[name]))
            births.append(tr.stats["births"])
            for r in runs.values():
                ids.append(len(r.ids))
                cov.append(r.coverage)
                rm.append(r.rmse_h_m)
                fx.append(r.fix_rms_h_m)
                out.append(r.outage_rmse_h_m)
        print(f"{name:14s} {max(ids):7d} {np.mean(births):6.1f} {np.mean(cov):7.1%} {np.mean(rm):8.2f} "
              f"{np.mean(fx):7.2f} {max(np.array(rm) / np.array(fx)):5.2f} {np.nanmean(out):15.2f}")


def loop_table(scenario: str, policies: list[str], names: list[str], seeds: list[int]) -> None:
    print(f"\n{scenario}, closed loop (ptz_eval.runner, whole run): means over seeds {seeds}")
    print(f"{'policy':12s} {'config':14s} {'MOTA':>6s} {'IDSW':>5s} {'FP':>6s} {'FN':>6s} {'RMSE m':>6s} "
          f"{'metric m':>8s} {'s/run':>6s}")
    for policy in policies:
        for name in names:
            rows = []
            t0 = time.perf_counter()
            for seed in seeds:
                log = run_inprocess(scenario, policy, seed, RunConfig(tracker_overrides=CONFIGS[name]))
                row, _ = metrics.summarize(log, load_scenario(scenario, seed=seed))
                rows.append([row[k] for k in ("mota", "idsw", "fp", "fn", "rmse_m", "metric_mean")])
            m = np.mean(np.array(rows, dtype=float), axis=0)
            print(f"{policy:12s} {name:14s} {m[0]:6.3f} {m[1]:5.1f} {m[2]:6.1f} {m[3]:6.1f} {m[4]:6.3f} "
                  f"{m[5]:8.3f} {(time.perf_counter() - t0) / len(seeds):6.0f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--configs", default=",".join(CONFIGS))
    ap.add_argument("--loop", metavar="SCENARIO", default=None, help="the closed loop on SCENARIO instead")
    ap.add_argument("--policies", default="selective,static", help="with --loop")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    names = args.configs.split(",")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if args.loop:
        loop_table(args.loop, args.policies.split(","), names, seeds)
    else:
        gps_only_table(names, seeds)
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
