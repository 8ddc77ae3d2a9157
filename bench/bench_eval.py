#!/usr/bin/env python3
"""Speed of the in-process run (ptz_eval.runner): simulated seconds per wall second, per policy.

    python bench/bench_eval.py [--scenario exercise] [--duration 30] [--policies static,selective,...]
    python bench/bench_eval.py --policies selective --duration 40 --frame-paths --repeat 2
    python bench/bench_eval.py --policies selective --duration 40 --save-log /tmp/ref   # e.g. old tree
    python bench/bench_eval.py --policies selective --duration 40 --reference /tmp/ref  # same log?

Prints, per policy: wall time, CPU time of this process, sim s / wall s, sim s / CPU s (the
machine is shared, so CPU time is the steadier figure), the policy's decision time per cycle
(mean, median and p90 of the logged plan compute times: metrics.cycle_time, the report's cycle-time
columns), and the time spent evaluating the run log (metrics.summarize).

--frame-paths runs every policy twice per repeat, interleaved: one simulate_frame per camera (the
driver node's call, RunConfig.batch_frames=False) and the batched measurement.simulate_frames, and
checks that both give the same log (every array but the wall-clock plan_compute_s).  --reference DIR
checks each run's log against DIR/<policy>.npz (written by --save-log, e.g. from an older tree put
first on PYTHONPATH), so a speed-up can be shown not to change any result.  --frames-only then
replays the run's frames through the per-camera and the batched simulation (CPU time, best of >= 3).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

WALL_CLOCK_FIELDS = {"plan_compute_s"}


def differing_fields(a, b) -> list[str]:
    """Names of the RunLog arrays (and track ids) that differ between two logs."""
    bad = [k for k in sorted(set(a.arrays) | set(b.arrays)) if k not in WALL_CLOCK_FIELDS
           and (k not in a.arrays or k not in b.arrays
                or not np.array_equal(a.arrays[k], b.arrays[k], equal_nan=a.arrays[k].dtype.kind == "f"))]
    if a.meta.get("track_ids") != b.meta.get("track_ids"):
        bad.append("meta.track_ids")
    return bad


def bench_frames(log, sc, repeat: int, seed: int) -> None:
    """Replay a run's frames (cameras, settings, exposure times from ``log``): time one simulate_frame
    per camera against simulate_frames per exposure instant, and the per-camera visibility against
    centre_in_view_and_visibility_many, interleaved ``repeat`` times; CPU time, best of the repeats."""
    from ptz_core.measurement import (
        centre_in_view_and_visibility,
        centre_in_view_and_visibility_many,
        frame_rng,
        simulate_frame,
        simulate_frames,
    )

    groups = []
    for t in np.unique(log.fr_t_s):
        rows = np.flatnonzero(log.fr_t_s == t)
        specs = [sc.cameras[int(log.fr_cam[r])] for r in rows]
        setts = [(float(log.fr_pan_rad[r]), float(log.fr_tilt_rad[r]), float(log.fr_zoom[r])) for r in rows]
        groups.append((float(t), specs, setts, sc.target_states_with_heights(float(t))))
    occ = (sc.static_occluders,)

    def per_camera() -> None:
        for t, specs, setts, (ids, pos, _v, h) in groups:
            for spec, st in zip(specs, setts, strict=True):
                simulate_frame(spec.model, spec.detection, *st, ids, pos, h, *occ,
                               frame_rng(seed, spec.id, round(t * spec.frame_rate_hz)))

    def batched() -> None:
        for t, specs, setts, (ids, pos, _v, h) in groups:
            simulate_frames([s.model for s in specs], [s.detection for s in specs], setts, ids, pos, h, *occ,
                            [frame_rng(seed, s.id, round(t * s.frame_rate_hz)) for s in specs])

    def vis_per_camera() -> None:
        for _t, specs, setts, (_ids, pos, _v, _h) in groups:
            for spec, st in zip(specs, setts, strict=True):
                centre_in_view_and_visibility(spec.model, *st, pos, *occ)

    def vis_batched() -> None:
        for _t, specs, setts, (_ids, pos, _v, _h) in groups:
            centre_in_view_and_visibility_many([s.model for s in specs], setts, pos, *occ)

    fns = (per_camera, batched, vis_per_camera, vis_batched)
    best = {f.__name__: float("inf") for f in fns}
    for _ in range(repeat):
        for f in fns:
            c0 = time.process_time()
            f()
            best[f.__name__] = min(best[f.__name__], time.process_time() - c0)
    n = len(log.fr_t_s)
    a, b = best["per_camera"], best["batched"]
    print(f"frames of the run replayed: {n} frames at {len(groups)} instants, best of {repeat} (CPU)")
    print(f"  simulate_frame per camera {a:6.3f} s ({1e6 * a / n:5.0f} us/frame)"
          f"   simulate_frames {b:6.3f} s ({1e6 * b / n:5.0f} us/frame)   ratio {a / b:.2f}")
    print(f"  visibility per camera     {best['vis_per_camera']:6.3f} s"
          f"   centre_in_view_and_visibility_many {best['vis_batched']:6.3f} s"
          f"   ratio {best['vis_per_camera'] / best['vis_batched']:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="exercise")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--duration", type=float, default=30.0, help="sim seconds per run")
    ap.add_argument("--policies", default=None, help="comma-separated; default: every policy")
    ap.add_argument("--repeat", type=int, default=1, help="runs per policy (and per frame path)")
    ap.add_argument("--frame-paths", action="store_true",
                    help="per-camera simulate_frame vs batched simulate_frames, interleaved; same log?")
    ap.add_argument("--save-log", type=Path, default=None, help="write DIR/<policy>.npz")
    ap.add_argument("--reference", type=Path, default=None, help="check against DIR/<policy>.npz")
    ap.add_argument("--frames-only", action="store_true",
                    help="after each policy's runs, replay its frames: per-camera vs batched simulation")
    args = ap.parse_args()

    from ptz_core.scenario import load_scenario
    from ptz_eval import metrics
    from ptz_eval.runlog import RunLog
    from ptz_eval.runner import RunConfig, available_policies, run_inprocess

    names = args.policies.split(",") if args.policies else available_policies()
    sc = load_scenario(args.scenario, seed=args.seed)
    has_paths = "batch_frames" in {f.name for f in dataclasses.fields(RunConfig)}
    if args.frame_paths and not has_paths:
        raise SystemExit("this tree's RunConfig has no batch_frames")
    paths: list[bool | None] = [False, True] if args.frame_paths else [None]
    run_inprocess(args.scenario, "static", args.seed, RunConfig(duration_s=1.0))  # imports, caches
    print(f"in-process run of '{sc.name}', {args.duration:.0f} s of sim time per policy, seed {args.seed}")
    print(f"{'policy':<22}{'frames':>9}{'wall s':>8}{'cpu s':>8}{'sim/wall':>10}{'sim/cpu':>10}{'plan ms':>9}"
          f"{'p50 ms':>8}{'p90 ms':>8}{'eval s':>8}  same log")
    for name in names:
        ref = RunLog.load(args.reference / f"{name}.npz") if args.reference else None
        first = None
        for _ in range(args.repeat):
            for batch in paths:
                cfg = RunConfig(duration_s=args.duration)
                if batch is not None:
                    cfg = dataclasses.replace(cfg, batch_frames=batch)
                label = {None: "default", False: "per-cam", True: "batched"}[batch]
                c0, w0 = time.process_time(), time.perf_counter()
                log = run_inprocess(args.scenario, name, args.seed, cfg)
                wall, cpu = time.perf_counter() - w0, time.process_time() - c0
                e0 = time.perf_counter()
                metrics.summarize(log, sc)
                ev = time.perf_counter() - e0
                ct = metrics.cycle_time(log)
                plan_ms, p50_ms, p90_ms = (1e3 * ct[k] for k in ("plan_compute_mean_s", "cycle_time_median_s",
                                                                  "cycle_time_p90_s"))
                checks = []
                if first is None:
                    first = log
                else:
                    bad = differing_fields(first, log)
                    checks.append("= first run" if not bad else f"DIFFERS from first run: {bad}")
                if ref is not None:
                    bad = differing_fields(ref, log)
                    checks.append("= reference" if not bad else f"DIFFERS from reference: {bad}")
                print(f"{name:<22}{label:>9}{wall:8.2f}{cpu:8.2f}{args.duration / wall:10.2f}"
                      f"{args.duration / cpu:10.2f}{plan_ms:9.1f}{p50_ms:8.1f}{p90_ms:8.1f}{ev:8.2f}  "
                      f"{', '.join(checks) or '-'}", flush=True)
        if args.frames_only:
            bench_frames(first, sc, max(3, args.repeat), args.seed)
        if args.save_log is not None:
            args.save_log.mkdir(parents=True, exist_ok=True)
            first.save(args.save_log / f"{name}.npz")


if __name__ == "__main__":
    main()
