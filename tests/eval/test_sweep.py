"""Sweeps: the grid run on local processes or a Dask cluster gives the serial run's numbers; the merged
report's intervals are the t-intervals of the runs' numbers; the realised metric's two definitions."""

from __future__ import annotations

import io
import json
import math

import pytest

from ptz_core.scenario import BUILTIN_SCENARIOS
from ptz_eval import cli, compare, suite, sweep

DURATION = "6"


def deterministic(summary: dict) -> dict:
    """A summary without what the machine's clock or the output folder decides (the runs' timings, the
    log paths): what every serial or parallel run of the grid must give to the last bit."""
    timing = set(compare.TIMING_KEYS)
    s = json.loads(json.dumps(summary))
    s.pop("run_logs", None)
    rows = s["policies"] if isinstance(s["policies"], dict) else {}  # a comparison's rows (a suite's: labels)
    for row in rows.values():
        for k in timing:
            row.pop(k, None)
    for run in s.get("runs", []):
        run.pop("log", None)
        for k in timing:
            run["row"].pop(k, None)
    for per_sc in s.get("aggregate", {}).values():
        for cells in per_sc.values():
            for k in timing:
                cells.pop(k, None)
    return s


def _summary(out) -> dict:
    return json.loads((out / "summary.json").read_text())


def test_seed_specs():
    assert sweep.parse_seeds("0-9") == list(range(10))
    assert sweep.parse_seeds("0-2,7, 1") == [0, 1, 2, 7]
    assert sweep.parse_seeds("4") == [4]
    for bad in ("", "a", "3-1", "1-", "-2"):
        with pytest.raises(ValueError):
            sweep.parse_seeds(bad)


def test_t_interval():
    mean, lo, hi, n = sweep.t_interval([1.0, 2.0, 3.0, float("nan"), None])
    half = 4.302652729911275 / math.sqrt(3)  # t(0.975, 2 dof) x std 1 / sqrt(3)
    assert (mean, n) == (2.0, 3)
    assert lo == pytest.approx(2.0 - half, rel=1e-9) and hi == pytest.approx(2.0 + half, rel=1e-9)
    mean, lo, hi, n = sweep.t_interval([5.0])
    assert mean == 5.0 and n == 1 and math.isnan(lo) and math.isnan(hi)


def test_progress_bar_draws_one_line_on_a_tty_and_nothing_otherwise():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    quiet = io.StringIO()
    bar = sweep.ProgressBar(3, quiet)
    bar.step("a")
    bar.close()
    assert quiet.getvalue() == ""
    tty = Tty()
    bar = sweep.ProgressBar(2, tty)
    bar.step("first")
    bar.step("second")
    bar.close()
    text = tty.getvalue()
    assert text.count("\n") == 1 and text.endswith("\n")  # one line, redrawn in place
    assert "2/2 runs" in text and "second" in text and text.count("\r") == 3


def test_execute_keeps_the_items_order_on_processes():
    assert sweep.execute(math.sqrt, [9.0, 4.0, 1.0], jobs=2) == [3.0, 2.0, 1.0]


def test_suite_covers_every_builtin_scenario():
    assert suite.builtin_scenarios() == list(BUILTIN_SCENARIOS)


def test_variants_are_the_cartesian_product():
    v = suite.parse_variants(["planner.horizon_steps=5,10", "tracker.confirm_hits=3"])
    assert [s for s, _, _ in v] == ["[planner.horizon_steps=5,tracker.confirm_hits=3]",
                                    "[planner.horizon_steps=10,tracker.confirm_hits=3]"]
    assert v[1][1:] == ({"horizon_steps": 10}, {"confirm_hits": 3})
    with pytest.raises(ValueError):
        suite.parse_variants(["horizon_steps=5"])


def test_a_bad_variant_stops_the_sweep_before_any_run(tmp_path, capsys):
    rc = cli.main(["--policies", "static", "--seeds", "0-1", "--vary", "planner.no_such_field=1,2",
                   "--out", str(tmp_path), "--quiet"])
    assert rc == 2 and "no_such_field" in capsys.readouterr().err
    assert not (tmp_path / "summary.json").exists()


def test_parallel_comparison_equals_the_serial_one(tmp_path):
    args = ["--policies", "static,selective,fcfs", "--duration", DURATION, "--quiet"]
    assert cli.main([*args, "--jobs", "1", "--out", str(tmp_path / "serial")]) == 0
    assert cli.main([*args, "--jobs", "2", "--out", str(tmp_path / "par")]) == 0
    serial, par = _summary(tmp_path / "serial"), _summary(tmp_path / "par")
    assert list(par["policies"]) == ["static", "selective", "fcfs"]  # the grid's order
    assert deterministic(par) == deterministic(serial)
    assert (tmp_path / "par" / "runs" / "selective.npz").exists()


@pytest.fixture(scope="module")
def seed_sweep(tmp_path_factory):
    """A two-policy, three-seed sweep run serially (the reference of the parallel ones)."""
    out = tmp_path_factory.mktemp("sweep") / "serial"
    args = ["--policies", "static,selective", "--seeds", "0-2", "--duration", DURATION, "--quiet"]
    assert cli.main([*args, "--jobs", "1", "--out", str(out)]) == 0
    return args, _summary(out)


def test_seed_sweep_on_processes_equals_the_serial_one(seed_sweep, tmp_path):
    args, serial = seed_sweep
    assert cli.main([*args, "--jobs", "2", "--out", str(tmp_path)]) == 0
    assert deterministic(_summary(tmp_path)) == deterministic(serial)


@pytest.mark.slow
def test_seed_sweep_on_a_two_worker_dask_cluster_equals_the_serial_one(seed_sweep, tmp_path):
    from distributed import LocalCluster

    args, serial = seed_sweep
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        assert cli.main([*args, "--cluster", cl.scheduler_address, "--out", str(tmp_path)]) == 0
    assert deterministic(_summary(tmp_path)) == deterministic(serial)


def test_merged_numbers_are_the_runs_numbers_with_t_intervals(seed_sweep):
    _, s = seed_sweep
    assert s["seeds"] == [0, 1, 2] and s["policies"] == ["static", "selective"]
    for pol in s["policies"]:
        for key in ("metric_mean", "metric_horizon_mean", "mota", "idsw"):
            vals = [r["row"][key] for r in s["runs"] if r["policy"] == pol]
            assert len(vals) == 3
            mean, lo, hi, n = sweep.t_interval(vals)
            cell = s["aggregate"]["exercise"][pol][key]
            assert cell["n"] == n == 3 and cell["mean"] == pytest.approx(mean, rel=1e-12)
            if cell["lo"] is not None:
                assert cell["lo"] == pytest.approx(lo) and cell["hi"] == pytest.approx(hi)
                assert cell["lo"] <= cell["mean"] <= cell["hi"]
    cal = s["calibration"]["exercise"]
    assert "selective" in cal and "static" not in cal  # the planner's prediction only
    assert cal["selective"]["cycles"] > 0 and cal["selective"]["median_ratio"] > 0


@pytest.mark.slow
def test_the_suite_report_has_a_table_per_scenario_and_the_calibration(tmp_path):
    out = tmp_path / "suite"
    rc = cli.main(["--suite", "--scenarios", "exercise,lab", "--policies", "static,selective", "--seeds",
                   "0-1", "--duration", "4", "--jobs", "2", "--out", str(out), "--quiet"])
    assert rc == 0
    text = (out / "report.md").read_text()
    s = _summary(out)
    assert s["scenarios"] == ["exercise", "lab"] and len(s["runs"]) == 8
    for sc in ("exercise", "lab"):
        assert f"## {sc}" in text
        assert (out / f"calibration_{sc}.png").exists()
        assert (out / "runs" / sc / "selective_seed1.npz").exists()
    assert "95 % t-interval" in text and "realised / predicted" in text


def test_one_implementation_of_the_realised_metric():
    """Over a one-cycle horizon the second definition is the first (the same ilie_welch_series)."""
    from ptz_core.scenario import load_scenario
    from ptz_eval import metrics
    from ptz_eval.runner import RunConfig, run_inprocess

    log = run_inprocess("exercise", "selective", 0, RunConfig(duration_s=float(DURATION)))
    row, series = metrics.summarize(log, load_scenario("exercise"), metrics.EvalParams(plan_horizon_steps=1))
    assert row["metric_horizon_mean"] == row["metric_mean"]
    assert (series["metric_horizon"] == series["metric"]).all()
    row20, _ = metrics.summarize(log, load_scenario("exercise"), metrics.EvalParams(plan_horizon_steps=20))
    assert row20["metric_horizon_mean"] != row["metric_mean"]


def test_the_readmes_eval_commands_parse():
    """Every `./scripts/ptz eval ...` and `ptz_eval ...` line of the README and its reference pages
    (docs/*.md) parses with its options."""
    import importlib.util
    import re
    import shlex
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("ptz_network", root / "scripts" / "ptz_network.py")
    assert spec is not None and spec.loader is not None
    network_cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(network_cli)  # the `ptz` command's parser (a script, not a package)

    text = "\n".join(p.read_text() for p in [root / "README.md", *sorted((root / "docs").glob("*.md"))])
    blocks = "\n".join(re.findall(r"```bash\n(.*?)```", text, flags=re.S))
    lines = re.findall(r"^(?:\./scripts/ptz eval|ptz_eval)\b[^\n#]*", blocks, flags=re.M)
    assert any("--cluster" in ln for ln in lines) and any("--suite" in ln for ln in lines)
    for line in lines:
        argv = shlex.split(line)
        if argv[0] == "ptz_eval":
            cli.build_parser().parse_args(argv[1:])
        else:
            network_cli.build_parser().parse_args(argv[1:])
