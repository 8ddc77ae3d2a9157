#!/usr/bin/env python3
"""Where a large in-process run spends its time, and how the simulator's cost grows with people.

    source scripts/env.sh && python bench/bench_scale.py [--scenario campus] [--duration 20]
    python bench/bench_scale.py --skip-run --people 25,50,100,200     # the scaling table only

1. The in-process run (ptz_eval.runner.InProcessRun, policy --policy) of --scenario for --duration sim
   seconds: sim s per wall s (and per CPU s of this process), and the CPU time of each part: the
   evaluation-only visibility (World.visible_from at the log's ground-truth rate), the cameras' frames
   (measurement.simulate_frames), the tracker feed (receive + due), GPS, the planner cycle, the rest
   (ground truth, states, logging).
2. The simulator's per-frame cost against the number of people (--people): the scenario's cameras and
   static occluders with N people (the scenario's first N, then its people again walking their paths
   backwards), every camera aimed at a random person at zoom 1-3 at --instants instants: CPU time of
   one simulate_frames call for all cameras (per camera-frame) and of centre_in_view_and_visibility_many
   (the world's visible_from), with the mean number of (person, occluder) pairs that reach the exact
   segment test per camera-frame.  ``per person`` = cost / N: flat when the cost is linear in people.
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from dataclasses import replace

import numpy as np


def bench_run(scenario: str, policy: str, duration_s: float, seed: int) -> None:
    from ptz_core.scenario import load_scenario
    from ptz_eval.runner import InProcessRun, RunConfig

    sc = load_scenario(scenario, seed=seed)
    run = InProcessRun(sc, policy, seed, RunConfig(duration_s=duration_s))
    spent: dict[str, float] = defaultdict(float)  # CPU time (the machine is shared)

    def timed(obj, name: str, label: str) -> None:
        fn = getattr(obj, name)

        def wrapper(*a, **kw):
            t0 = time.process_time()
            try:
                return fn(*a, **kw)
            finally:
                spent[label] += time.process_time() - t0

        setattr(obj, name, wrapper)

    import ptz_eval.runner as runner_mod

    timed(run.world, "visible_from", "visibility (evaluation only)")
    timed(run.tracker, "receive", "tracker")
    timed(run.tracker, "due", "tracker")
    timed(run.planner, "step", "planner")
    timed(run, "_gps", "gps")
    orig = runner_mod.simulate_frames

    def sim_frames(*a, **kw):
        t0 = time.process_time()
        try:
            return orig(*a, **kw)
        finally:
            spent["frames (simulate_frames)"] += time.process_time() - t0

    runner_mod.simulate_frames = sim_frames
    try:
        c0, w0 = time.process_time(), time.perf_counter()
        run.run()
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    finally:
        runner_mod.simulate_frames = orig
    print(f"in-process run: '{sc.name}', {len(sc.cameras)} cameras, {len(sc.targets)} people, "
          f"{len(sc.occluders)} occluders, policy {policy}, {duration_s:g} sim s")
    print(f"  wall {wall:.2f} s, CPU {cpu:.2f} s: {duration_s / wall:.2f} sim s per wall s "
          f"({duration_s / cpu:.2f} per CPU s)")
    rest = cpu - sum(spent.values())
    print("  CPU time of each part:")
    for label, s in [*sorted(spent.items(), key=lambda kv: -kv[1]), ("rest (truth, states, log)", rest)]:
        print(f"  {label:<32}{s:8.2f} s  {100 * s / cpu:5.1f} %  {1e3 * s / duration_s:7.1f} ms per sim s")


def scaled_people(sc, n: int):
    """The scenario with n people: its first n, then its people walking their paths backwards."""
    from ptz_core.scenario import TargetSpec

    base = list(sc.targets)
    out = base[:n]
    k = 0
    while len(out) < n:
        t = base[k % len(base)]
        wp = t.waypoints.copy()
        wp[:, 1:] = wp[::-1, 1:]
        out.append(TargetSpec(f"{t.id}_back{k // len(base)}", t.height_m, wp, t.role, t.leaves_at_end))
        k += 1
    return replace(sc, targets=out, gps_units=[])


def _groups(sc, cams, instants: int, seed: int) -> list[tuple]:
    """(t, ids, positions, heights, settings) at ``instants`` times, every camera aimed at a random person."""
    rng = np.random.default_rng(seed)
    groups = []
    for t in np.linspace(5.0, sc.duration_s - 5.0, instants):
        ids, pos, _v, h = sc.target_states_with_heights(float(t))
        if not ids:
            continue
        setts = []
        for c in cams:
            pan, tilt = c.look_at(pos[rng.integers(len(ids))])
            p, ti, z = c.clip_setting(pan, tilt, rng.uniform(1.0, 3.0))
            setts.append((float(p), float(ti), float(z)))
        groups.append((float(t), ids, pos, h, setts))
    return groups


def _occluder_args(sc) -> tuple:
    """The static occluders as the simulator takes them (a tree before StaticOccluders: two arrays)."""
    if hasattr(sc, "static_occluders"):
        return (sc.static_occluders,)
    return (sc.occluder_min_m, sc.occluder_max_m)


def _frames(sc, cams, models, groups, seed: int) -> None:
    from ptz_core.measurement import frame_rng, simulate_frames

    occ = _occluder_args(sc)
    for t, ids, pos, h, setts in groups:
        simulate_frames(cams, models, setts, ids, pos, h, *occ,
                        [frame_rng(seed, c.camera_id, round(t * 15)) for c in cams])


def _visible(sc, cams, groups) -> None:
    from ptz_core.measurement import centre_in_view_and_visibility_many

    occ = _occluder_args(sc)
    for _t, _ids, pos, _h, setts in groups:
        centre_in_view_and_visibility_many(cams, setts, pos, *occ)


def bench_scaling(scenario: str, people: list[int], instants: int, seed: int) -> None:
    from ptz_core.scenario import load_scenario

    sc0 = load_scenario(scenario, seed=seed)
    cams = [c.model for c in sc0.cameras]
    models = [c.detection for c in sc0.cameras]
    print(f"\nsimulator cost per frame: '{sc0.name}', {len(cams)} cameras, {len(sc0.occluders)} occluders, "
          f"{instants} instants, CPU time, best of 3")
    print(f"{'people':>7}{'frames ms':>11}{'per cam-frame ms':>18}{'per person us':>15}"
          f"{'visible_from ms':>17}{'per person us':>15}")
    for n in people:
        sc = scaled_people(sc0, n)
        groups = _groups(sc, cams, instants, seed)
        fr = min(_cpu(lambda: _frames(sc, cams, models, groups, seed)) for _ in range(3))  # noqa: B023
        vf = min(_cpu(lambda: _visible(sc, cams, groups)) for _ in range(3))  # noqa: B023
        G = len(groups)
        fr_ms, vf_ms = 1e3 * fr / G, 1e3 * vf / G
        print(f"{n:7d}{fr_ms:11.2f}{fr_ms / len(cams):18.3f}{1e3 * fr_ms / n:15.1f}"
              f"{vf_ms:17.2f}{1e3 * vf_ms / n:15.1f}", flush=True)


def _cpu(fn) -> float:
    c0 = time.process_time()
    fn()
    return time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="campus")
    ap.add_argument("--policy", default="ilie_welch")
    ap.add_argument("--duration", type=float, default=20.0, help="sim seconds of the in-process run")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--people", default="25,50,100,200")
    ap.add_argument("--instants", type=int, default=40)
    ap.add_argument("--skip-run", action="store_true")
    ap.add_argument("--skip-scaling", action="store_true")
    args = ap.parse_args()
    if not args.skip_run:
        bench_run(args.scenario, args.policy, args.duration, args.seed)
    if not args.skip_scaling:
        bench_scaling(args.scenario, [int(v) for v in args.people.split(",")], args.instants, args.seed)


if __name__ == "__main__":
    main()
