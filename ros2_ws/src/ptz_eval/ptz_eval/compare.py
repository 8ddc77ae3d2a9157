"""Policy comparison on the same scenario and seed: run (or read) each policy, log it, score it.

Every run's log is saved as ``<out>/runs/<policy>.npz``; the comparison's numbers are computed from
those logs by ptz_eval.metrics.summarize only, so anyone can recompute the table from the files.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ptz_core.scenario import Scenario, load_scenario
from ptz_eval import metrics, sweep
from ptz_eval.runlog import RunLog
from ptz_eval.runner import RunConfig, run_inprocess

# (key in the summary row, column header, format); the report's table shows these, in this order
TABLE_COLUMNS: list[tuple[str, str, str]] = [
    ("metric_mean", "metric (m)", "{:.4f}"),
    ("metric_per_target_mean", "metric / target (m)", "{:.4f}"),
    ("reported_metric_mean", "reported objective", "{:.4f}"),
    ("mota", "MOTA", "{:.4f}"),
    ("motp_m", "MOTP (m)", "{:.4f}"),
    ("idsw", "IDSW", "{:d}"),
    ("fp", "FP", "{:d}"),
    ("fn", "FN", "{:d}"),
    ("rmse_m", "RMSE (m)", "{:.4f}"),
    ("coverage2_gt", "coverage >=2 (gt)", "{:.4f}"),
    ("coverage2_det", "coverage >=2 (det)", "{:.4f}"),
    ("resolution", "resolution", "{:.4f}"),
    ("latency_s", "latency (s)", "{:.4f}"),
    ("fragmentation", "fragmentation", "{:.4f}"),
    ("cycle_time_median_s", "cycle time median (ms)", "ms"),
    ("cycle_time_p90_s", "cycle time p90 (ms)", "ms"),
    ("sim_per_wall", "sim s / wall s", "{:.2f}"),
]


@dataclass
class PolicyRun:
    """One policy's run: its log, its table row and its metric time series."""

    policy: str
    log: RunLog
    row: dict[str, float]
    series: dict[str, np.ndarray]
    log_path: Path | None = None


@dataclass
class Comparison:
    scenario: str
    seed: int
    duration_s: float
    params: metrics.EvalParams
    runs: dict[str, PolicyRun] = field(default_factory=dict)
    failures: dict[str, str] = field(default_factory=dict)  # policy -> error of a run that failed
    settings: dict[str, Any] = field(default_factory=dict)  # what the runs were given beyond the defaults

    @property
    def policies(self) -> list[str]:
        return list(self.runs)


def score(log: RunLog, scenario: Scenario | None, params: metrics.EvalParams, policy: str | None = None,
          log_path: Path | None = None) -> PolicyRun:
    """Summarise one log (the table row adds the run's speed when the log has it)."""
    row, series = metrics.summarize(log, scenario, params)
    if "sim_per_wall" in log.meta:
        row["sim_per_wall"] = float(log.meta["sim_per_wall"])
        row["wall_time_s"] = float(log.meta["wall_time_s"])
    return PolicyRun(policy or str(log.meta.get("policy", "run")), log, row, series, log_path)


def run_settings(rc: RunConfig) -> dict[str, Any]:
    """The RunConfig choices a report must state: config overrides and the clock start (empty: all
    defaults)."""
    out: dict[str, Any] = {}
    if rc.planner_overrides:
        out["planner"] = dict(rc.planner_overrides)
    if rc.tracker_overrides:
        out["tracker"] = dict(rc.tracker_overrides)
    if rc.clock_start_s is not None:
        out["clock_start_s"] = rc.clock_start_s
    return out


# row keys measured on the machine's clock: every other number of a run is fixed by its seed
TIMING_KEYS = ("wall_time_s", "sim_per_wall", "cycle_time_median_s", "cycle_time_p90_s", "cycle_time_max_s",
               "plan_compute_mean_s")


@dataclass(frozen=True)
class Job:
    """One run of an evaluation grid: a policy on a scenario and seed with a run configuration.

    ``label`` names the run in reports (the policy, or the policy and its parameter variant)."""

    scenario: str
    policy: str
    seed: int
    run_config: RunConfig
    params: metrics.EvalParams
    label: str = ""

    @property
    def name(self) -> str:
        return self.label or self.policy


@dataclass
class JobResult:
    """A job's scored run, or the error that stopped it (and where: the traceback's last frames)."""

    job: Job
    run: PolicyRun | None = None
    error: tuple[str, str] | None = None
    cpu_s: float = 0.0  # the process's CPU time for the job (run and score): what a sweep costs


def run_job(job: Job, progress: Callable[[float, float], None] | None = None) -> JobResult:
    """Run and score one job (in any process: everything it needs is in the job); a failure is returned,
    not raised, so that one broken run never loses the others."""
    cpu0 = time.process_time()
    try:
        run = run_inprocess(job.scenario, job.policy, job.seed, job.run_config, progress=progress)
        sc = load_scenario(job.scenario, seed=job.seed)
        return JobResult(job, score(run, sc, job.params, job.name), cpu_s=time.process_time() - cpu0)
    except Exception as exc:  # noqa: BLE001 - one broken policy must not lose the others' results
        return JobResult(job, error=(f"{type(exc).__name__}: {exc}", traceback.format_exc(limit=3)))


def run_comparison(scenario_name: str, seed: int, policies: list[str], out_dir: str | Path,
                   duration_s: float | None = None, params: metrics.EvalParams | None = None,
                   run_config: RunConfig | None = None, log: Callable[[str], None] = print,
                   jobs: int = 1, cluster: str | None = None) -> Comparison:
    """Run every policy in-process on the same scenario and seed; save each log; score each.

    ``jobs`` > 1 (or a Dask ``cluster`` address) runs the policies in parallel (ptz_eval.sweep), with the
    same numbers; 1 runs them here, one after another."""
    params = params or metrics.EvalParams()
    sc = load_scenario(scenario_name, seed=seed)
    rc = run_config or RunConfig()
    if duration_s is not None:
        rc.duration_s = float(duration_s)
    dur = float(rc.duration_s if rc.duration_s is not None else sc.duration_s)
    out = Path(out_dir)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    comp = Comparison(sc.name, seed, dur, params, settings=run_settings(rc))
    grid = [Job(scenario_name, name, seed, rc, params) for name in policies]

    def keep(res: JobResult) -> None:
        name = res.job.name
        if res.error is not None or res.run is None:
            comp.failures[name], trace = res.error or ("no result", "")
            log(f"  {name}: FAILED: {comp.failures[name]}\n{trace}")
            return
        res.run.log_path = res.run.log.save(out / "runs" / f"{name}.npz")
        comp.runs[name] = res.run

    if jobs <= 1 and cluster is None:
        for job in grid:
            log(f"running {job.name} on {sc.name} (seed {seed}, {dur:.0f} s of sim time)")

            def progress(t, total, name=job.name):
                log(f"  {name}: {t:5.0f}/{total:.0f} s")

            res = run_job(job, progress)
            keep(res)
            if res.run is not None:
                meta = res.run.log.meta
                log(f"  {job.name}: done in {meta['wall_time_s']:.1f} s wall "
                    f"(x{meta['sim_per_wall']:.1f} real time)")
        return comp
    where = f"the cluster at {cluster}" if cluster else f"{min(jobs, len(grid))} processes"
    log(f"running {len(grid)} policies on {sc.name} (seed {seed}, {dur:.0f} s of sim time) on {where}")
    bar = sweep.ProgressBar(len(grid))

    def tick(_i: int, res: JobResult) -> JobResult:
        bar.step(f"{res.job.name} {'ok' if res.run else 'FAILED'}")
        return res

    try:
        results = sweep.execute(run_job, grid, jobs, cluster, on_done=tick)
    finally:
        bar.close()
    for res in results:  # in the grid's order, whatever order they finished in
        keep(res)
    return comp


def compare_logs(scenario_name: str, seed: int, logs: dict[str, RunLog],
                 params: metrics.EvalParams | None = None,
                 paths: dict[str, Path] | None = None) -> Comparison:
    """A Comparison of already recorded logs (e.g. read from bags)."""
    params = params or metrics.EvalParams()
    sc = load_scenario(scenario_name, seed=seed)
    dur = max((float(lg.gt_t_s.max()) if lg.gt_t_s.size else 0.0) for lg in logs.values()) if logs else 0.0
    comp = Comparison(sc.name, seed, dur, params)
    for name, lg in logs.items():
        comp.runs[name] = score(lg, sc, params, name, (paths or {}).get(name))
    return comp


def format_cell(value: float | int | str | None, fmt: str) -> str:
    """A table cell: NaN / missing as 'n/a', integers and floats per the column's format."""
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "n/a"
    if fmt == "{:d}":
        return str(int(value))
    if fmt == "ms":  # a value in seconds shown in milliseconds
        return f"{1000.0 * float(value):.1f}"
    return fmt.format(float(value))


def markdown_table(comp: Comparison) -> str:
    """The comparison table (Markdown), one row per policy, TABLE_COLUMNS as columns."""
    head = "| policy | " + " | ".join(h for _, h, _ in TABLE_COLUMNS) + " |"
    sep = "|---|" + "|".join("---:" for _ in TABLE_COLUMNS) + "|"
    lines = [head, sep]
    for name, run in comp.runs.items():
        cells = [format_cell(run.row.get(k), f) for k, _, f in TABLE_COLUMNS]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def parse_markdown_table(text: str) -> dict[str, dict[str, str]]:
    """Inverse of markdown_table on a report's text: {policy: {column key: cell text}}."""
    keys = [k for k, _, _ in TABLE_COLUMNS]
    header = "| policy | " + " | ".join(h for _, h, _ in TABLE_COLUMNS) + " |"
    lines = text.splitlines()
    start = lines.index(header)
    out = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        out[cells[0]] = dict(zip(keys, cells[1:], strict=True))
    return out
