"""The ROS-graph run and the in-process run of `exercise` with the selective policy are the same run:
identical plans (cycle times, agencies, every camera's steps), the same detections, track states
equal to 1e-9, the same realised metric and MOTA; the speed ratio is printed.

Runs the whole graph in lockstep (`./scripts/ptz sim --lockstep ... --record BAG`) on a sim clock:
the drivers expose on their frame grids from the scenario's exact ground truth with the counter-based
noise of ptz_core.measurement.frame_rng, commands act at their cycle's time, the tracker applies its
inputs in stamp order with its fixed input delay, the planner plans on the tracks and head states of
each cycle stamp, and the world's clock waits for each cycle's plan. That is the in-process runner's
event order (the driver's grids and command times, the tracker feed and the planner are the same
objects in both), so for one seed both give the same run. The bag is read back with ptz_eval.bag and
both logs are compared row by row and scored over [0, DURATION_S] with the same metric code. The graph's
clock reads T0_S at scenario time 0 and its stamps are whole nanoseconds, so times and the states
computed from them agree to about 1e-9, not to the last bit. Slow (about two minutes).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ptz_core.scenario import load_scenario
from ptz_eval import metrics
from ptz_eval.bag import read_bag, read_diagnostics, shift_times
from ptz_eval.runner import RunConfig, run_inprocess

ROOT = Path(__file__).resolve().parents[2]
NODES = [
    ROOT / "ros2_ws/src/ptz_sim/ptz_sim/world_node.py",
    ROOT / "ros2_ws/src/ptz_sim/ptz_sim/camera_driver_node.py",
    ROOT / "ros2_ws/src/ptz_tracking/ptz_tracking/tracker_node.py",
    ROOT / "ros2_ws/src/ptz_control/ptz_control/planner_node.py",
    ROOT / "ros2_ws/src/ptz_bag/ptz_bag/record_node.py",
]
DURATION_S = 40.0
RATE = 0.5
T0_S = 1000.0
TAIL_S = 2.0
# Diagnostics counters that mean an input missed its lockstep slot (the run is then not the
# in-process run's): late tracker inputs, late driver commands, clock barrier / start timeouts, a
# planning cycle without every camera's state, grid stamps skipped or a clock that jumped.
LOCKSTEP_BREAKERS = ("late_input", "future_stamp", "late_command", "frames_skipped_clock_jump",
                     "barrier_timeout", "start_timeout", "start_unmatched", "cycle_states_missing",
                     "state_not_on_cycle", "grid_stamps_skipped", "clock_jumps_back", "buffer_overflows",
                     "plan_wait_timeout", "dropped")


# Agreement of the two runs' numbers: |graph - in-process| <= TOL (1 + |in-process|).  The graph's
# stamps are whole nanoseconds of a clock at T0_S + t, the in-process times are t: exposures half a
# nanosecond apart see a person walking 1.5 m/s 1e-9 m apart, and the tracks follow (about 1e-10 of
# their values), so the runs agree to that, never more coarsely.
TOL = 1e-9
GT_RATE_HZ = 30.0  # the world node's ground_truth_rate_hz (config/world.yaml): the same ground-truth rows


def _first_difference(g, ip) -> str:
    """Where the two runs part: the first planning cycle whose metric differs (for the failure text)."""
    n = min(g.plan_t_s.size, ip.plan_t_s.size)
    for k in range(n):
        tol = TOL * max(1.0, abs(ip.plan_metric[k]))
        if abs(g.plan_t_s[k] - ip.plan_t_s[k]) > TOL or abs(g.plan_metric[k] - ip.plan_metric[k]) > tol:
            return (f"first differing plan: #{k} graph t={g.plan_t_s[k]:.9f} m={g.plan_metric[k]:.12f}, "
                    f"in-process t={ip.plan_t_s[k]:.9f} m={ip.plan_metric[k]:.12f}")
    sizes = ", ".join(f"{k} {getattr(g, k).size}/{getattr(ip, k).size}"
                      for k in ("gt_t_s", "trk_t_s", "st_row", "cs_t_s", "fr_t_s", "det_frame"))
    return (f"plans agree over {n} cycles (graph {g.plan_t_s.size}, in-process {ip.plan_t_s.size}); "
            f"rows graph/in-process: {sizes}")


def _same(g, ip, fields: tuple[str, ...], atol: float | None = TOL) -> None:
    """The fields of both logs are equal (exactly when atol is None), row for row."""
    for f in fields:
        a, b = getattr(g, f), getattr(ip, f)
        assert a.shape == b.shape, f"{f}: {a.shape} rows in the graph, {b.shape} in process"
        if atol is None:
            np.testing.assert_array_equal(a, b, err_msg=f)
        else:
            np.testing.assert_allclose(a, b, rtol=atol, atol=atol, err_msg=f)


def _assert_same_run(g, ip) -> None:
    """Plans, detections and tracks of the two logs, field by field."""
    _same(g, ip, ("plan_t_s", "ag_centroid_m", "ag_diameter_m", "st_transition_start_s", "st_dwell_start_s",
                  "st_dwell_end_s", "st_pan_rad", "st_tilt_rad", "st_zoom"))
    np.testing.assert_allclose(g.plan_metric, ip.plan_metric, rtol=TOL, atol=TOL, err_msg="plan_metric")
    _same(g, ip, ("plan_mode_used", "plan_budget_fallback", "plan_n_agencies", "ag_row", "ag_cameras",
                  "ag_n_members", "st_row", "st_cam", "st_purpose"), atol=None)
    _same(g, ip, ("fr_t_s", "fr_pan_rad", "fr_tilt_rad", "fr_zoom"))
    _same(g, ip, ("fr_cam", "fr_n", "det_frame", "det_gt"), atol=None)
    _same(g, ip, ("det_uv_px",), atol=1e-6)  # px: exposures of the same ground truth to ~1e-13 m
    _same(g, ip, ("trk_t_s", "trk_pos_m", "trk_vel_m_s", "trk_cov", "trk_existence"))
    # the same tracks in the same rows (ids are random UUIDs: compared by order of appearance)
    _same(g, ip, ("trk_row", "trk_track", "trk_status", "trk_gt"), atol=None)
    assert len(g.track_ids) == len(ip.track_ids)


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.skipif(not all(p.exists() for p in NODES), reason="the whole node graph is not there yet")
def test_graph_and_inprocess_runs_agree(ros, tmp_path):
    bag = tmp_path / "bag"
    # the in-process run has no wall-clock budget: the graph's planner gets the largest one there is
    cmd = [sys.executable, str(ROOT / "scripts/ptz_network.py"), "sim", "--scenario", "exercise",
           "--seed", "0", "--policy", "ilie_welch", "--search-mode", "selective", "--rate", str(RATE),
           "--lockstep", "--duration", str(DURATION_S + TAIL_S), "--record", str(bag), "--quiet",
           "--run-dir", str(tmp_path / "run"), "--set", f"world.clock_start_s={T0_S}",
           "--set", "planner.budget_s=60.0"]
    w0 = time.perf_counter()
    proc = subprocess.run(cmd, env=ros.env, capture_output=True, text=True,
                          timeout=(DURATION_S + TAIL_S) / RATE + 180)
    graph_wall = time.perf_counter() - w0
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    sc = load_scenario("exercise")
    g = read_bag(bag, sc.camera_ids, meta={"max_hfov_rad": [float(c.model.max_hfov_rad) for c in sc.cameras]})
    assert g.gt_t_s.size and g.trk_t_s.size and g.plan_t_s.size, "bag lacks ground truth, tracks or plans"
    diag = read_diagnostics(bag)
    broken = {f"{node} {key}": v for node, vals in diag.items() for key, v in vals.items()
              if key.split(".")[-1] in LOCKSTEP_BREAKERS and v not in ("0", "0.0")}
    w0 = time.perf_counter()
    ip = run_inprocess("exercise", "selective", 0,
                       RunConfig(duration_s=DURATION_S, ground_truth_rate_hz=GT_RATE_HZ))
    ip_wall = time.perf_counter() - w0
    shift_times(g, T0_S)  # the sim clock reads T0_S at scenario time 0
    # the graph ran TAIL_S longer so that its delayed outputs (tracks, frames) cover [0, DURATION_S]
    g = g.window(0.0, DURATION_S)
    rg, _ = metrics.summarize(g, sc)
    ri, _ = metrics.summarize(ip, sc)
    print(f"graph: metric {rg['metric_mean']:.4f} MOTA {rg['mota']:.4f} wall {graph_wall:.1f} s; "
          f"in-process: metric {ri['metric_mean']:.4f} MOTA {ri['mota']:.4f} wall {ip_wall:.1f} s; "
          f"speed ratio {graph_wall / ip_wall:.1f}")
    print(_first_difference(g, ip))
    # lockstep promises every input in its slot; when one missed it, say which before comparing
    assert not broken, f"inputs missed their lockstep slots: {broken}; {_first_difference(g, ip)}"
    _assert_same_run(g, ip)
    assert rg["metric_mean"] == pytest.approx(ri["metric_mean"], rel=TOL, abs=0.0), _first_difference(g, ip)
    for k in ("mota", "idsw", "fp", "fn", "num_matches"):
        assert rg[k] == ri[k], (k, rg[k], ri[k])
