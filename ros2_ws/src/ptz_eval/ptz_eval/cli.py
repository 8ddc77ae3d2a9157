"""`ptz_eval`: run a scenario per policy in-process (or read a bag) and write the comparison report.

ptz_eval --scenario exercise --seed 0 --policies static,selective --out runs/eval [--duration S]
ptz_eval --scenario exercise --bag runs/bag1 --out runs/eval_bag          # a recorded graph run
ptz_eval --policies selective --clock-start 1000       # = ptz sim --lockstep --set world.clock_start_s=1000
ptz_eval --list-policies
ptz_eval --seeds 0-9 --jobs 2 --out runs/sweep                 # every policy x ten seeds, merged (sweep)
ptz_eval --suite --seeds 0-2 --duration 60                    # every built-in scenario x policy x seed
ptz_eval --suite --cluster tcp://10.0.0.5:8786                # the same grid on a Dask cluster
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import yaml

from ptz_control.model import PlannerConfig
from ptz_control.registry import POLICIES, comparison_policies, policy_names
from ptz_core.scenario import Scenario, load_scenario
from ptz_eval import compare, metrics, report, runner, suite, sweep
from ptz_eval.bag import read_bag, shift_times
from ptz_tracking.tracker import TrackerConfig

DEFAULT_OUT = "runs/eval"  # the main job's report (`./scripts/ptz eval`)
SWEEP_OUT = "runs/sweep"  # a merged report over seeds / scenarios (never over the main job's)
SUITE_OUT = "runs/suite"  # the suite's report (`--suite`)


def default_out(planner_set: Sequence[str], tracker_set: Sequence[str], base: str = DEFAULT_OUT) -> str:
    """The output folder when --out is not given: ``base`` (runs/eval), or one named after the overrides
    (a run with other settings must not replace the main job's report)."""
    items = [f"planner.{s}" for s in planner_set] + [f"tracker.{s}" for s in tracker_set]
    if not items:
        return base
    slug = re.sub(r"[^A-Za-z0-9._=-]+", "-", "_".join(items)).strip("-")[:120]
    return f"{base}_{slug}"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ptz_eval", description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="exercise", help="built-in scenario name or YAML path")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--seeds",
        default=None,
        metavar="SPEC",
        help="several seeds, e.g. 0-9, 0,3,5 or 0-2,7: one merged report with the mean and 95 %% "
        f"interval over them (default --out {SWEEP_OUT}); one seed is the same as --seed",
    )
    p.add_argument(
        "--suite",
        action="store_true",
        help="every built-in scenario x every compared policy x seeds (default 0-9) into one report "
        f"(default --out {SUITE_OUT}); narrow it with --scenarios, --policies, --seeds, --duration",
    )
    p.add_argument(
        "--scenarios",
        default=None,
        help="comma-separated scenarios (names or YAML paths) of a sweep or the suite (default with "
        "--suite: every built-in one)",
    )
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="PART.FIELD=V1,V2",
        help="a parameter axis of the grid (planner.FIELD or tracker.FIELD; repeatable: every "
        "combination), each value its own row in the merged report",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="local worker processes for the runs (default: the cores, here "
        f"{sweep.default_jobs()}; 1: one after another in this process)",
    )
    p.add_argument(
        "--cluster",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run the grid on a Dask distributed cluster (the scheduler's address; `dask scheduler`, "
        "`dask worker tcp://HOST:PORT` on each host, from scripts/env.sh)",
    )
    p.add_argument(
        "--policies",
        default=None,
        help="comma-separated policy names; default (or 'all'): static, fixed, heuristic, selective, "
        "exhaustive and every registered policy",
    )
    p.add_argument(
        "--out",
        default=None,
        help=f"output directory (report.md, summary.json, plots, runs/); default {DEFAULT_OUT}, or "
        f"{DEFAULT_OUT}_<overrides> with --planner-set / --tracker-set (never over the main job's)",
    )
    p.add_argument(
        "--duration", type=float, default=None, help="sim seconds per run (default: the scenario's)"
    )
    p.add_argument(
        "--bag",
        action="append",
        default=None,
        help="evaluate a recorded bag instead of running (repeatable; NAME=PATH to name it)",
    )
    p.add_argument(
        "--bag-namespace",
        default=None,
        metavar="NS",
        help="with --bag: read the network in this namespace (default: the one the bag was recorded "
        "in, from its custom_data, else every topic)",
    )
    p.add_argument(
        "--time-offset",
        type=float,
        default=None,
        help="with --bag: the clock's reading at scenario time 0, s (default: the first "
        "recorded ground-truth stamp)",
    )
    p.add_argument(
        "--window",
        default=None,
        metavar="T0,T1",
        help="with --bag: score only [T0, T1] s (after the time offset), e.g. to skip start-up",
    )
    p.add_argument(
        "--max-distance",
        type=float,
        default=2.0,
        help="MOT matching threshold, m (> 0; 3D, as ptz_eval.tracker_eval)",
    )
    p.add_argument("--eval-period", type=float, default=0.2, help="MOT evaluation grid period, s (> 0)")
    p.add_argument(
        "--metric-horizon",
        type=int,
        default=1,
        help="cycles of executed settings the realised metric looks ahead (>= 1)",
    )
    p.add_argument(
        "--horizon-metric",
        action="store_true",
        help="also the realised metric over the planner's horizon and the prediction calibration (always "
        "in a sweep or the suite; off in one comparison, which it makes a little slower)",
    )
    p.add_argument(
        "--seen-hold",
        type=float,
        default=0.5,
        help="a detection makes its target count as seen for this long, s (> 0)",
    )
    p.add_argument(
        "--planner-set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override a PlannerConfig field for every run (e.g. horizon_steps=10; repeatable)",
    )
    p.add_argument(
        "--tracker-set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override a TrackerConfig field for every run (repeatable)",
    )
    p.add_argument(
        "--clock-start",
        type=float,
        default=None,
        metavar="S",
        help="run on a lockstep graph's clock: its world's clock_start_s (>= 0), to reproduce "
        "`ptz sim --lockstep --set world.clock_start_s=S` to the last bit",
    )
    p.add_argument(
        "--list-policies",
        action="store_true",
        help="print every policy name with a one-line description and exit",
    )
    p.add_argument("--quiet", action="store_true")
    return p


def _overrides(items: list[str], config_type: type) -> dict[str, Any]:
    """FIELD=VALUE strings (VALUE parsed as YAML) checked against a config dataclass's fields."""
    names = {f.name for f in dataclasses.fields(config_type)}
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or key not in names:
            raise ValueError(
                f"bad {config_type.__name__} override {item!r}; fields: {', '.join(sorted(names))}"
            )
        out[key] = yaml.safe_load(value)
    return out


def _range_error(args: argparse.Namespace) -> str | None:
    """The first option out of its range, as a message (None when all are fine)."""
    for name, v, ok in (
        ("--max-distance", args.max_distance, args.max_distance > 0),
        ("--eval-period", args.eval_period, args.eval_period > 0),
        ("--metric-horizon", args.metric_horizon, args.metric_horizon >= 1),
        ("--seen-hold", args.seen_hold, args.seen_hold > 0),
        ("--duration", args.duration, args.duration is None or args.duration > 0),
        ("--clock-start", args.clock_start, args.clock_start is None or args.clock_start >= 0),
        ("--jobs", args.jobs, args.jobs is None or args.jobs >= 1),
    ):
        if not ok:
            return f"{name} out of range: {v}"
    return None


def _window(text: str) -> tuple[float, float]:
    try:
        t0, t1 = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--window expects T0,T1, got {text!r}") from None
    return t0, t1


def _compare_bags(
    args: argparse.Namespace, sc: Scenario, params: metrics.EvalParams, out: Path, log: Callable[[str], None]
) -> compare.Comparison:
    """Score recorded bags (NAME=PATH or PATH) on the scenario."""
    logs, paths = {}, {}
    window = _window(args.window) if args.window else None
    for item in args.bag:
        name, _, path = item.rpartition("=") if "=" in item else ("", "", item)
        lg = read_bag(
            path,
            sc.camera_ids,
            meta={
                "scenario": sc.name,
                "seed": args.seed,
                "max_hfov_rad": [float(c.model.max_hfov_rad) for c in sc.cameras],
            },
            namespace=args.bag_namespace,
        )
        if args.time_offset is not None:
            shift_times(lg, args.time_offset)
        elif lg.gt_t_s.size:
            shift_times(lg, float(lg.gt_t_s.min()))
        if window is not None:
            lg = lg.window(*window)
        name = name or lg.meta.get("reported_policy") or Path(path).name
        (out / "runs").mkdir(parents=True, exist_ok=True)
        paths[name] = lg.save(out / "runs" / f"{name}.npz")
        logs[name] = lg
        log(
            f"read {path}: {lg.gt_t_s.size} ground-truth, {lg.trk_t_s.size} track, "
            f"{lg.plan_t_s.size} plan messages"
        )
    return compare.compare_logs(args.scenario, args.seed, logs, params, paths)


def _policy_names(args: argparse.Namespace) -> list[str]:
    """The chosen policies (ValueError for unknown names)."""
    if args.policies in (None, "", "all"):
        names = comparison_policies()
    else:
        names = [s.strip() for s in args.policies.split(",") if s.strip()]
    bad = [n for n in names if n not in POLICIES]
    if bad:
        raise ValueError(f"unknown policies {bad}; known: {', '.join(policy_names())}")
    return names


def _run_config(args: argparse.Namespace) -> runner.RunConfig:
    """The runs' configuration from the overrides (ValueError for bad ones)."""
    return runner.RunConfig(
        planner_overrides=_overrides(args.planner_set, PlannerConfig),
        tracker_overrides=_overrides(args.tracker_set, TrackerConfig),
        clock_start_s=args.clock_start,
        duration_s=args.duration,
    )


def _jobs(args: argparse.Namespace) -> int:
    return args.jobs if args.jobs is not None else sweep.default_jobs()


def _run_policies(
    args: argparse.Namespace, params: metrics.EvalParams, out: Path, log: Callable[[str], None]
) -> compare.Comparison:
    """Run the chosen policies in process (ValueError for unknown names or overrides)."""
    names = _policy_names(args)
    rc = _run_config(args)
    return compare.run_comparison(args.scenario, args.seed, names, out, args.duration, params, rc, log=log,
                                  jobs=_jobs(args), cluster=args.cluster)


def _grid_scenarios(args: argparse.Namespace) -> list[str]:
    if args.scenarios:
        return [s.strip() for s in args.scenarios.split(",") if s.strip()]
    return suite.builtin_scenarios() if args.suite else [args.scenario]


def _is_sweep(args: argparse.Namespace) -> bool:
    """A merged report over a grid (the suite, several seeds or scenarios, a --vary axis) rather than
    one scenario and seed's comparison."""
    seeds = sweep.parse_seeds(args.seeds) if args.seeds else [args.seed]
    return bool(args.suite or len(seeds) > 1 or len(_grid_scenarios(args)) > 1 or args.vary)


def _run_sweep(args: argparse.Namespace, params: metrics.EvalParams, log: Callable[[str], None]) -> int:
    """The grid of --suite / --seeds / --scenarios / --vary, merged into one report."""
    scenarios = _grid_scenarios(args)
    for name in scenarios:
        try:
            load_scenario(name, seed=0)
        except (ValueError, OSError, KeyError) as exc:
            print(f"ptz_eval: cannot load scenario {name!r}: {exc}", file=sys.stderr)
            return 2
    try:
        seeds = sweep.parse_seeds(args.seeds) if args.seeds else ([*range(10)] if args.suite else [args.seed])
        rc = _run_config(args)
        grid = suite.build_grid(scenarios, _policy_names(args), seeds, rc, params,
                                suite.parse_variants(args.vary))
    except ValueError as exc:
        print(f"ptz_eval: {exc}", file=sys.stderr)
        return 2
    base = SUITE_OUT if args.suite else SWEEP_OUT
    out = Path(args.out or default_out(args.planner_set, args.tracker_set, base))
    settings = compare.run_settings(rc)
    if args.vary:
        settings["vary"] = list(args.vary)
    result = suite.run_suite(grid, out, _jobs(args), args.cluster, settings, log)
    path = suite.write_suite_report(result, out)
    log(f"report: {path}")
    fails = [r for r in result.records if r.error is not None]
    if fails:
        print(f"ptz_eval: {len(fails)} of {len(grid)} runs failed (see {path})", file=sys.stderr)
        return 1
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    log = (lambda _m: None) if args.quiet else (lambda m: print(f"[ptz_eval] {m}", flush=True))
    if args.list_policies:
        for name in policy_names():
            print(f"{name:20s} {POLICIES[name].description}")
        return 0
    why = _range_error(args)
    if why is not None:
        print(f"ptz_eval: {why}", file=sys.stderr)
        return 2
    params = metrics.EvalParams(
        max_distance_m=args.max_distance,
        eval_period_s=args.eval_period,
        metric_horizon_steps=args.metric_horizon,
        seen_hold_s=args.seen_hold,
    )
    if args.horizon_metric:  # a sweep's grid sets it per run (its planner's horizon_steps)
        try:
            horizon = PlannerConfig().with_(**_overrides(args.planner_set, PlannerConfig)).horizon_steps
        except ValueError as exc:
            print(f"ptz_eval: {exc}", file=sys.stderr)
            return 2
        params = dataclasses.replace(params, plan_horizon_steps=horizon)
    try:
        if not args.bag and _is_sweep(args):
            return _run_sweep(args, params, log)
        if args.seeds:
            args.seed = sweep.parse_seeds(args.seeds)[0]
        if args.scenarios:
            args.scenario = _grid_scenarios(args)[0]
    except ValueError as exc:
        print(f"ptz_eval: {exc}", file=sys.stderr)
        return 2
    try:
        sc = load_scenario(args.scenario, seed=args.seed)
    except (ValueError, OSError, KeyError) as exc:  # a bad scenario name or file: say so, exit non-zero
        print(f"ptz_eval: cannot load scenario {args.scenario!r}: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out or default_out(args.planner_set, args.tracker_set))
    if args.out is None and out != Path(DEFAULT_OUT):
        log(f"writing to {out} (--out not given; {DEFAULT_OUT} is the main job's)")
    try:
        comp = (
            _compare_bags(args, sc, params, out, log) if args.bag else _run_policies(args, params, out, log)
        )
    except ValueError as exc:
        print(f"ptz_eval: {exc}", file=sys.stderr)
        return 2
    path = report.write_report(comp, out, sc)
    log(f"report: {path}")
    if not args.quiet:
        print(compare.markdown_table(comp))
    if comp.failures:
        print(f"ptz_eval: {len(comp.failures)} policies failed: {', '.join(comp.failures)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
