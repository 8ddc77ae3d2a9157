"""Sweeps and the evaluation suite: a (scenario, parameter variant, policy, seed) grid of in-process runs,
run in parallel (ptz_eval.sweep) and merged into one report with the mean and 95 % t-interval over seeds.

Every run is scored by ptz_eval.metrics.summarize (the realised metric over the next cycle and over the
planner's horizon, the prediction calibration, MOTA and the rest); the merge only aggregates those rows,
so summary.json's numbers are the runs' numbers whatever process or host computed them.
"""

from __future__ import annotations

import itertools
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ptz_control.model import PlannerConfig
from ptz_control.registry import POLICIES
from ptz_core.scenario import BUILTIN_SCENARIOS
from ptz_eval import metrics, sweep
from ptz_eval.compare import TIMING_KEYS, Job, JobResult, format_cell, run_job
from ptz_eval.runner import RunConfig
from ptz_tracking.tracker import TrackerConfig

F3 = "{:.3f}"
# (row key, column header, format) of the suite's per-scenario tables, each cell "mean [lo, hi]"
SUITE_COLUMNS: list[tuple[str, str, str]] = [
    ("metric_mean", "metric, next cycle (m)", "{:.3f}"), ("metric_horizon_mean", "metric, horizon (m)", F3),
    ("mota", "MOTA", "{:.3f}"), ("idsw", "IDSW", "{:.1f}"), ("fp", "FP", "{:.0f}"), ("fn", "FN", "{:.0f}"),
    ("rmse_m", "RMSE (m)", "{:.3f}"), ("coverage2_gt", "coverage >=2 (gt)", "{:.3f}"),
    ("calibration_median_ratio", "realised / predicted", "{:.2f}"),
]
# every row key aggregated over seeds in summary.json
AGGREGATED = [k for k, _, _ in SUITE_COLUMNS] + [
    "metric_per_target_mean", "reported_metric_mean", "motp_m", "idf1", "coverage2_det", "resolution",
    "latency_s", "fragmentation", "cycle_time_median_s", "sim_per_wall",
]


def builtin_scenarios() -> list[str]:
    """The suite's scenarios: every built-in one (ptz_core.scenario.BUILTIN_SCENARIOS, which new sites
    join)."""
    return list(BUILTIN_SCENARIOS)


def planner_policy(name: str) -> bool:
    """Whether a policy is the Ilie-Welch planner (its reported metric is its prediction of the plan)."""
    entry = POLICIES[name]
    return entry.search_mode is not None or name == "ilie_welch"


def parse_variants(items: Sequence[str]) -> list[tuple[str, dict[str, Any], dict[str, Any]]]:
    """--vary planner.FIELD=V1,V2 / tracker.FIELD=V1,V2 (repeatable) -> the cartesian product as
    (label suffix, planner overrides, tracker overrides); [("", {}, {})] when none (ValueError if bad)."""
    axes: list[list[tuple[str, str, Any]]] = []
    for item in items:
        key, sep, values = item.partition("=")
        part, _, fld = key.partition(".")
        if not sep or part not in ("planner", "tracker") or not fld or not values:
            raise ValueError(f"bad --vary {item!r}: expected planner.FIELD=V1,V2 or tracker.FIELD=V1,V2")
        axes.append([(part, fld, yaml.safe_load(v)) for v in values.split(",")])
    out = []
    for combo in itertools.product(*axes):
        p = {f: v for part, f, v in combo if part == "planner"}
        t = {f: v for part, f, v in combo if part == "tracker"}
        suffix = ",".join(f"{part}.{f}={v}" for part, f, v in combo)
        out.append((f"[{suffix}]" if suffix else "", p, t))
    return out


def build_grid(scenarios: Sequence[str], policies: Sequence[str], seeds: Sequence[int],
               base: RunConfig, params: metrics.EvalParams,
               variants: Sequence[tuple[str, dict[str, Any], dict[str, Any]]] = (("", {}, {}),)) -> list[Job]:
    """Every (scenario, variant, policy, seed) job, in that order; each scored over the next cycle and
    over its planner's horizon (the run's horizon_steps)."""
    grid = []
    for sc, (suffix, p_over, t_over), pol, seed in itertools.product(scenarios, variants, policies, seeds):
        rc = replace(base, planner_overrides={**base.planner_overrides, **p_over},
                     tracker_overrides={**base.tracker_overrides, **t_over})
        try:  # a bad field or value stops the sweep before any run, not each run
            horizon = PlannerConfig().with_(**rc.planner_overrides).horizon_steps
            replace(TrackerConfig(), **rc.tracker_overrides)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"bad override {rc.planner_overrides} / {rc.tracker_overrides}: {exc}") from None
        grid.append(Job(sc, pol, int(seed), rc, replace(params, plan_horizon_steps=horizon), pol + suffix))
    return grid


@dataclass
class RunRecord:
    """What the suite keeps of one run: its numbers, its calibration pairs, where its log went."""

    scenario: str
    label: str
    policy: str
    seed: int
    row: dict[str, float] = field(default_factory=dict)
    predicted: np.ndarray | None = None
    realised: np.ndarray | None = None
    log_path: str | None = None
    error: str | None = None
    cpu_s: float = 0.0


def _clean(v: Any) -> Any:
    if isinstance(v, (float, np.floating)):
        return float(v) if np.isfinite(v) else None
    if isinstance(v, (int, np.integer)):
        return int(v)
    return v


@dataclass
class Suite:
    """The merged results of a grid."""

    scenarios: list[str]
    labels: list[str]
    seeds: list[int]
    duration_s: float | None
    params: metrics.EvalParams
    records: list[RunRecord]
    settings: dict[str, Any] = field(default_factory=dict)

    def values(self, scenario: str, label: str, key: str) -> list[float]:
        return [float(r.row[key]) for r in self.records
                if r.scenario == scenario and r.label == label and r.error is None
                and r.row.get(key) is not None]

    def aggregate(self) -> dict[str, dict[str, dict[str, dict[str, Any]]]]:
        """{scenario: {label: {key: {mean, lo, hi, std, n}}}}: the 95 % t-interval of each number's mean
        over the seeds that ran."""
        out: dict[str, dict[str, dict[str, dict[str, Any]]]] = {}
        for sc in self.scenarios:
            for label in self.labels:
                cells = {}
                for key in AGGREGATED:
                    v = self.values(sc, label, key)
                    mean, lo, hi, n = sweep.t_interval(v)
                    std = float(np.std(v, ddof=1)) if n > 1 else float("nan")
                    cells[key] = {k: _clean(x) for k, x in
                                  (("mean", mean), ("lo", lo), ("hi", hi), ("std", std), ("n", n))}
                out.setdefault(sc, {})[label] = cells
        return out

    def calibration(self) -> dict[str, dict[str, dict[str, Any]]]:
        """{scenario: {label: {median_ratio, cycles}}}: realised (planner horizon) / predicted metric over
        every cycle of every seed, for the policies that predict the Ilie-Welch metric."""
        out: dict[str, dict[str, dict[str, Any]]] = {}
        for sc in self.scenarios:
            for label in self.labels:
                recs = [r for r in self.records if r.scenario == sc and r.label == label
                        and r.predicted is not None and r.realised is not None]
                if not recs or not planner_policy(recs[0].policy):
                    continue
                pred = np.concatenate([r.predicted for r in recs if r.predicted is not None])
                real = np.concatenate([r.realised for r in recs if r.realised is not None])
                ratio = float(np.median(real / pred)) if pred.size else float("nan")
                out.setdefault(sc, {})[label] = {"median_ratio": _clean(ratio), "cycles": int(pred.size)}
        return out

    def summary(self) -> dict[str, Any]:
        return {
            "kind": "suite",
            "scenarios": self.scenarios,
            "policies": self.labels,
            "seeds": self.seeds,
            "duration_s": self.duration_s,
            "params": {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(self.params).items()},
            "settings": self.settings,
            "interval": "95 % Student t-interval of the mean over seeds",
            "timing_keys": list(TIMING_KEYS),  # machine-dependent: every other number is fixed by the seeds
            "aggregate": self.aggregate(),
            "calibration": self.calibration(),
            "runs": [{"scenario": r.scenario, "policy": r.label, "seed": r.seed, "log": r.log_path,
                      "row": {k: _clean(v) for k, v in r.row.items()}}
                     for r in self.records if r.error is None],
            "failures": [{"scenario": r.scenario, "policy": r.label, "seed": r.seed, "error": r.error}
                         for r in self.records if r.error is not None],
        }


def run_suite(grid: Sequence[Job], out_dir: str | Path, jobs: int = 1, cluster: str | None = None,
              settings: dict[str, Any] | None = None, log: Callable[[str], None] = print) -> Suite:
    """Run the grid (in parallel unless jobs == 1 and no cluster), save each run's log as
    ``runs/<scenario>/<label>_seed<S>.npz``, and merge the numbers."""
    out = Path(out_dir)
    bar = sweep.ProgressBar(len(grid))

    def keep(_i: int, res: JobResult) -> RunRecord:
        j = res.job
        rec = RunRecord(j.scenario, j.name, j.policy, j.seed, error=res.error[0] if res.error else None,
                        cpu_s=res.cpu_s)
        if res.run is not None:
            d = out / "runs" / Path(j.scenario).stem
            d.mkdir(parents=True, exist_ok=True)
            rec.log_path = str(res.run.log.save(d / f"{j.name}_seed{j.seed}.npz"))
            rec.row = dict(res.run.row)
            rec.predicted = res.run.series.get("calibration_predicted")
            rec.realised = res.run.series.get("calibration_realised")
        bar.step(f"{j.scenario} {j.name} seed {j.seed} {'ok' if res.run else 'FAILED'}")
        return rec  # the log itself is dropped once saved: a long grid must not hold every run

    where = f"the cluster at {cluster}" if cluster else (
        f"{min(jobs, len(grid))} processes" if jobs > 1 else "this process")
    log(f"running {len(grid)} runs on {where}")
    wall0 = time.perf_counter()
    try:
        records = sweep.execute(run_job, grid, jobs, cluster, on_done=keep)
    finally:
        bar.close()
    cpu_s, wall_s = sum(r.cpu_s for r in records), time.perf_counter() - wall0
    log(f"{len(grid)} runs: {cpu_s:.0f} s of CPU in {wall_s:.0f} s")
    for r in records:
        if r.error is not None:
            log(f"  {r.scenario} {r.label} seed {r.seed}: FAILED: {r.error}")
    first = grid[0] if grid else None
    return Suite(
        scenarios=list(dict.fromkeys(j.scenario for j in grid)),
        labels=list(dict.fromkeys(j.name for j in grid)),
        seeds=sorted({j.seed for j in grid}),
        duration_s=first.run_config.duration_s if first else None,
        params=replace(first.params, plan_horizon_steps=0) if first else metrics.EvalParams(),
        records=records,
        settings=settings or {},
    )


def _cell(c: dict[str, Any], fmt: str) -> str:
    """'mean [lo, hi]' (just the mean from one seed; n/a without any)."""
    mean = format_cell(c["mean"], fmt if fmt != "{:d}" else "{:.1f}")
    if c["lo"] is None or c["hi"] is None:
        return mean
    return f"{mean} [{format_cell(c['lo'], fmt)}, {format_cell(c['hi'], fmt)}]"


def plot_calibration(suite: Suite, scenario: str, path: Path) -> Path | None:
    """Realised (planner horizon) against predicted metric per cycle, every seed, each planner policy."""
    recs = [r for r in suite.records if r.scenario == scenario and r.predicted is not None
            and r.realised is not None and r.predicted.size and planner_policy(r.policy)]
    if not recs:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 5))
    top = 0.0
    for k, label in enumerate(dict.fromkeys(r.label for r in recs)):
        x = np.concatenate([r.predicted for r in recs if r.label == label and r.predicted is not None])
        y = np.concatenate([r.realised for r in recs if r.label == label and r.realised is not None])
        ax.plot(x, y, ".", ms=3, alpha=0.5, color=f"C{k % 10}",
                label=f"{label} (median ratio {np.median(y / x):.2f})")
        top = max(top, float(np.max(x)), float(np.max(y)))
    ax.plot([0, top], [0, top], "k-", lw=0.8, label="realised = predicted")
    ax.set_xlabel("predicted metric of the chosen plan (m)")
    ax.set_ylabel("realised metric, planner horizon (m)")
    ax.set_title(f"Prediction calibration, {scenario}", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_suite_report(suite: Suite, out_dir: str | Path) -> Path:
    """report.md (a table per scenario, the calibration) and summary.json (every number) in out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = suite.summary()
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    agg, cal = summary["aggregate"], summary["calibration"]
    dur = f"{suite.duration_s:.0f} s" if suite.duration_s else "the scenario's duration"
    seeds = ", ".join(map(str, suite.seeds))
    lines = [
        "# Evaluation suite",
        "",
        f"{len(suite.scenarios)} scenarios x {len(suite.labels)} policies x {len(suite.seeds)} seeds "
        f"({seeds}), {dur} of simulated time per run. Each cell: mean over seeds [95 % t-interval of the "
        "mean]. Every number is in [summary.json](summary.json) (per run and aggregated); each run's log is "
        "in runs/<scenario>/.",
        "",
        "**metric, next cycle**: the realised Ilie-Welch metric (m, smaller is better) of the tracker's "
        "estimates under the settings the cameras executed in the next cycle; **metric, planner horizon**: "
        "the same over the planner's horizon (horizon_steps cycles of executed settings), the horizon the "
        "planner optimises; **realised / predicted**: per run the median over cycles of the horizon metric "
        "divided by the metric the policy predicted for its chosen plan (static and fixed predict it too; "
        "other policies report their own objective, so their ratio means nothing).",
        "",
    ]
    if suite.settings:
        lines += [f"Settings other than the defaults: `{json.dumps(suite.settings)}`.", ""]
    head = "| policy | " + " | ".join(h for _, h, _ in SUITE_COLUMNS) + " |"
    sep = "|---|" + "|".join("---:" for _ in SUITE_COLUMNS) + "|"
    for sc in suite.scenarios:
        lines += [f"## {sc}", "", head, sep]
        for label in suite.labels:
            cells = agg[sc][label]
            if not cells["metric_mean"]["n"] and not cells["mota"]["n"]:
                continue
            lines.append(f"| {label} | " + " | ".join(_cell(cells[k], f) for k, _, f in SUITE_COLUMNS) + " |")
        plot = plot_calibration(suite, sc, out / f"calibration_{Path(sc).stem}.png")
        if sc in cal:
            ratios = ", ".join(f"{label} {format_cell(c['median_ratio'], '{:.2f}')} ({c['cycles']} cycles)"
                               for label, c in cal[sc].items())
            lines += ["", f"Prediction calibration, median realised / predicted over every cycle: {ratios}."]
        if plot is not None:
            lines += ["", f"![calibration]({plot.name})"]
        lines.append("")
    fails = summary["failures"]
    if fails:
        lines += ["## Failed runs", ""] + [f"- {f['scenario']} {f['policy']} seed {f['seed']}: {f['error']}"
                                           for f in fails]
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
