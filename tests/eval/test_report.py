"""The report's table and summary are the numbers of the logged runs."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from ptz_core.scenario import load_scenario
from ptz_eval import cli, compare, metrics, report
from ptz_eval.runlog import RunLog

POLICIES = ["static", "selective"]
DURATION_S = 12.0


@pytest.fixture(scope="module")
def eval_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("eval")
    rc = cli.main(["--scenario", "exercise", "--seed", "0", "--policies", ",".join(POLICIES),
                   "--duration", str(DURATION_S), "--out", str(out), "--quiet"])
    assert rc == 0
    return out


def test_report_files_exist(eval_dir):
    text = (eval_dir / "report.md").read_text()
    for png in ["metric_over_time.png", "metric_differences.png"] + [f"snapshots_{p}.png" for p in POLICIES]:
        data = (eval_dir / png).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, png
        assert png in text  # the report links every plot
    for p in POLICIES:
        assert (eval_dir / "runs" / f"{p}.npz").exists()


def test_table_and_summary_match_numbers_recomputed_from_the_logs(eval_dir):
    summary = json.loads((eval_dir / "summary.json").read_text())
    table = compare.parse_markdown_table((eval_dir / "report.md").read_text())
    assert list(table) == POLICIES
    sc = load_scenario("exercise")
    params = metrics.EvalParams(**{k: tuple(v) if isinstance(v, list) else v
                                   for k, v in summary["params"].items()})
    for p in POLICIES:
        log = RunLog.load(eval_dir / "runs" / f"{p}.npz")
        row, _ = metrics.summarize(log, sc, params)
        row["sim_per_wall"] = log.meta["sim_per_wall"]
        got = summary["policies"][p]
        for key, _, fmt in compare.TABLE_COLUMNS:
            want = row[key]
            if isinstance(want, float) and not math.isfinite(want):
                assert got[key] is None and table[p][key] == "n/a"
                continue
            assert got[key] == pytest.approx(want, rel=1e-12, abs=1e-12), (p, key)
            assert table[p][key] == compare.format_cell(want, fmt), (p, key)


def test_some_numbers_against_direct_computations_on_the_raw_arrays(eval_dir):
    summary = json.loads((eval_dir / "summary.json").read_text())
    table = compare.parse_markdown_table((eval_dir / "report.md").read_text())
    for p in POLICIES:
        log = RunLog.load(eval_dir / "runs" / f"{p}.npz")
        got = summary["policies"][p]
        # reported objective: plain mean of the logged NetworkPlan metrics
        assert got["reported_metric_mean"] == pytest.approx(float(np.mean(log.plan_metric)))
        # coverage >= 2 cameras: GT rows are equally spaced (10 Hz), so a plain share of rows
        assert np.allclose(np.diff(log.gt_t_s), 0.1)
        assert got["coverage2_gt"] == pytest.approx(float(np.mean(log.gt_visible.sum(axis=1) >= 2)))
        # every ground-truth object on the grid is missed, matched or matched under a new id; MOTA from them
        assert got["fn"] + got["num_matches"] + got["idsw"] == got["num_objects"]
        assert got["mota"] == pytest.approx(1 - (got["fn"] + got["fp"] + got["idsw"]) / got["num_objects"])
        # cycle time: median and p90 of the logged per-cycle decision times, shown in ms
        c = np.sort(log.plan_compute_s[log.plan_compute_s > 0])
        assert c.size == log.plan_t_s.size == int(DURATION_S) + 1  # every cycle timed
        assert got["cycle_time_median_s"] == pytest.approx(0.5 * (c[(c.size - 1) // 2] + c[c.size // 2]))
        assert got["cycle_time_median_s"] <= got["cycle_time_p90_s"] <= c[-1]
        assert got["cycle_time_p90_s"] >= c[int(np.floor(0.9 * (c.size - 1)))]
        cells = table[p]
        assert cells["cycle_time_median_s"] == f"{1000 * got['cycle_time_median_s']:.1f}"
        assert cells["cycle_time_p90_s"] == f"{1000 * got['cycle_time_p90_s']:.1f}"


def test_report_states_the_mot_conventions(eval_dir):
    text = (eval_dir / "report.md").read_text()
    summary = json.loads((eval_dir / "summary.json").read_text())
    d = summary["params"]["max_distance_m"]
    assert d == 2.0
    assert f"3D Euclidean distance threshold {d} m" in text
    assert "tentative tracks are never reported" in text
    assert "| cycle time median (ms) | cycle time p90 (ms) |" in text


def test_difference_plot_data_is_zero_for_the_reference(eval_dir):
    sc = load_scenario("exercise")
    logs = {p: RunLog.load(eval_dir / "runs" / f"{p}.npz") for p in POLICIES}
    comp = compare.compare_logs("exercise", 0, logs)
    ref = report.reference_policy(comp)
    assert ref == "selective"
    diffs = report.metric_differences(comp)
    _t, d = diffs[ref]
    assert np.all((d == 0) | np.isnan(d))
    m_static = comp.runs["static"].series["metric"]
    m_ref = comp.runs[ref].series["metric"]
    ok = np.isfinite(diffs["static"][1])
    np.testing.assert_allclose(diffs["static"][1][ok], (m_static - m_ref)[ok])
    assert sc.name == "exercise"


def test_unknown_policy_is_refused(tmp_path, capsys):
    assert cli.main(["--policies", "static,no_such_policy", "--out", str(tmp_path), "--quiet"]) == 2
    assert "no_such_policy" in capsys.readouterr().err


def test_a_failing_policy_is_reported_and_the_others_kept(tmp_path, monkeypatch):
    real = compare.run_inprocess

    def flaky(scenario, policy, *a, **kw):
        if policy == "selective":
            raise RuntimeError("planner exploded")
        return real(scenario, policy, *a, **kw)

    monkeypatch.setattr(compare, "run_inprocess", flaky)
    comp = compare.run_comparison("exercise", 0, ["static", "selective"], tmp_path, duration_s=2.0,
                                  log=lambda _m: None)
    assert list(comp.runs) == ["static"]
    assert "planner exploded" in comp.failures["selective"]
    report.write_report(comp, tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert list(summary["policies"]) == ["static"]
    assert "planner exploded" in summary["failures"]["selective"]
    assert "planner exploded" in (tmp_path / "report.md").read_text()


def test_config_overrides_reach_the_run_and_bad_ones_are_refused(tmp_path, capsys):
    assert cli.main(["--policies", "static", "--planner-set", "no_such_field=1", "--out", str(tmp_path),
                     "--quiet"]) == 2
    assert "no_such_field" in capsys.readouterr().err
    # a tracker that may not start tracks: no track at all, so nothing is matched
    births = [f"birth_{kind}=false" for kind in ("from_gps", "triangulation", "ground_plane")]
    assert cli.main(["--policies", "static", "--duration", "2", "--out", str(tmp_path), "--quiet",
                     *[a for b in births for a in ("--tracker-set", b)]]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["policies"]["static"]["num_matches"] == 0
    assert summary["policies"]["static"]["fn"] == summary["policies"]["static"]["num_objects"] > 0
    assert RunLog.load(tmp_path / "runs" / "static.npz").trk_row.size == 0
    # the overrides are stated where the numbers are
    assert summary["settings"] == {"tracker": {f"birth_{k}": False for k in ("from_gps", "triangulation",
                                                                             "ground_plane")}}
    text = (tmp_path / "report.md").read_text()
    assert "Settings other than the defaults: `tracker.birth_from_gps=False`" in text


def test_without_out_overrides_write_beside_the_main_jobs_report_never_over_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["--policies", "static", "--duration", "1", "--quiet", "--planner-set",
                     "horizon_steps=5"]) == 0
    assert not (tmp_path / "runs" / "eval").exists()
    out = tmp_path / "runs" / "eval_planner.horizon_steps=5"
    assert json.loads((out / "summary.json").read_text())["settings"] == {"planner": {"horizon_steps": 5}}
    assert cli.default_out([], []) == "runs/eval"


def test_a_single_policy_report_has_no_difference_plot(tmp_path):
    (tmp_path / "metric_differences.png").write_bytes(b"an earlier report's")
    comp = compare.run_comparison("hallway", 0, ["static"], tmp_path, duration_s=1.0, log=lambda _m: None)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # matplotlib's "No artists with labels found" among them
        report.write_report(comp, tmp_path)
    assert not (tmp_path / "metric_differences.png").exists()
    assert "metric_differences" not in (tmp_path / "report.md").read_text()
    assert (tmp_path / "metric_over_time.png").exists()


def test_clock_start_runs_on_the_graphs_clock_and_a_negative_one_is_refused(tmp_path, capsys):
    assert cli.main(["--policies", "static", "--duration", "2", "--clock-start", "1000",
                     "--out", str(tmp_path), "--quiet"]) == 0
    log = RunLog.load(tmp_path / "runs" / "static.npz")
    assert log.meta["clock_start_s"] == 1000.0 and log.trk_t_s.size > 0
    assert log.trk_t_s.min() >= 0.0 and log.trk_t_s.max() <= 2.0  # logged in scenario time
    assert cli.main(["--policies", "static", "--clock-start", "-1", "--out", str(tmp_path), "--quiet"]) == 2
    assert "--clock-start" in capsys.readouterr().err


def test_list_policies_gives_each_a_one_line_description(capsys):
    from ptz_control.registry import POLICIES

    assert cli.main(["--list-policies"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(POLICIES)
    for line in lines:
        name, _, description = line.partition(" ")
        assert name in POLICIES and len(description.strip()) > 10, line


def test_snapshot_panels_label_their_axes_and_draw_cameras_in_points(eval_dir):
    """Issue 22 item 7: a camera is a marker of a size in points (a 2.4 m square covered a small room's
    people), every panel names its axes."""
    import matplotlib.pyplot as plt

    log = RunLog.load(eval_dir / "runs" / "selective.npz")
    fig = report.snapshot_figure(log, load_scenario("exercise"))
    try:
        assert len(fig.axes) == 3
        for ax in fig.axes:
            assert (ax.get_xlabel(), ax.get_ylabel()) == ("x east, m", "y north, m")
            assert not any(type(p).__name__ == "Rectangle" for p in ax.patches)
            cams = [ln for ln in ax.lines if ln.get_marker() == "s"]
            assert len(cams) == 6 and all(ln.get_markersize() <= 6 for ln in cams)
    finally:
        plt.close(fig)
