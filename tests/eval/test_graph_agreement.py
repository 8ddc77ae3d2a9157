"""The ROS-graph run and the in-process run of `exercise` with the selective policy are the same run,
to the last bit: identical plans (cycle times, metrics, agencies, every camera's planned steps),
detections, camera states, track states and track ids, and so the same realised metric and MOTA;
the speed ratio is printed.

Runs the whole graph in lockstep (`./scripts/ptz sim --lockstep ... --record BAG`) on a sim clock:
the drivers expose on their frame grids from the scenario's exact ground truth with the counter-based
noise of ptz_core.measurement.frame_rng, commands act at their cycle's time, the tracker applies its
inputs in stamp order with its fixed input delay, the planner plans on the tracks and head states of
each cycle stamp, and the world's clock waits for each cycle's plan. That is the in-process runner's
event order (the driver's grids and command times, the tracker feed and the planner are the same
objects in both), so for one seed both give the same run. The graph's clock reads T0_S at scenario
time 0 and its stamps are whole nanoseconds; the in-process run is told so (RunConfig.clock_start_s)
and computes its times as the nodes do. The bag is read back with ptz_eval.bag and both logs are
compared array by array (rows of one stamp from several cameras in camera order: the bag has them in
arrival order) and scored over [0, DURATION_S] with the same metric code. Slow (about two minutes).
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


GT_RATE_HZ = 30.0  # the world node's ground_truth_rate_hz (config/world.yaml): the same ground-truth rows


def _first_difference(g, ip) -> str:
    """Where the two runs part: the first planning cycle whose metric differs (for the failure text)."""
    n = min(g.plan_t_s.size, ip.plan_t_s.size)
    for k in range(n):
        if g.plan_t_s[k] != ip.plan_t_s[k] or g.plan_metric[k] != ip.plan_metric[k]:
            return (f"first differing plan: #{k} graph t={g.plan_t_s[k]:.9f} m={g.plan_metric[k]:.12f}, "
                    f"in-process t={ip.plan_t_s[k]:.9f} m={ip.plan_metric[k]:.12f}")
    sizes = ", ".join(f"{k} {getattr(g, k).size}/{getattr(ip, k).size}"
                      for k in ("gt_t_s", "trk_t_s", "st_row", "cs_t_s", "fr_t_s", "det_frame"))
    return (f"plans agree over {n} cycles (graph {g.plan_t_s.size}, in-process {ip.plan_t_s.size}); "
            f"rows graph/in-process: {sizes}")


def _by_camera(log) -> dict[str, np.ndarray]:
    """The log's frame, detection and camera-state arrays with each stamp's rows in camera order."""
    out = {}
    fo = np.lexsort((log.fr_cam, log.fr_t_s))
    for f in ("fr_t_s", "fr_cam", "fr_pan_rad", "fr_tilt_rad", "fr_zoom", "fr_hfov_rad", "fr_n"):
        out[f] = getattr(log, f)[fo]
    new_index = np.empty_like(fo)
    new_index[fo] = np.arange(fo.size)
    do = np.lexsort((np.arange(log.det_frame.size), new_index[log.det_frame]))
    out["det_frame"] = new_index[log.det_frame][do]
    for f in ("det_gt", "det_uv_px", "det_height_px", "det_width_px"):
        out[f] = getattr(log, f)[do]
    co = np.lexsort((log.cs_cam, log.cs_t_s))
    for f in ("cs_t_s", "cs_cam", "cs_pan_rad", "cs_tilt_rad", "cs_zoom", "cs_hfov_rad", "cs_mode"):
        out[f] = getattr(log, f)[co]
    return out


def _names(ids: list[str], index: np.ndarray) -> np.ndarray:
    """Target indices (-1: none) -> target ids."""
    return np.array([*ids, ""], dtype=object)[index]


def _assert_same_run(g, ip) -> None:
    """Every array of the two logs (ground truth, tracks, plans with agencies and steps, camera states,
    frames and detections) is equal, and the tracks have the same ids; not compared: the cycles' wall
    times and which cameras see each target (ground truth's visible_from, see below)."""
    ga, ia = _by_camera(g), _by_camera(ip)
    for f in sorted(ip.arrays):
        # each run's own wall time; the world node's visible_from (evaluation only) is recomputed at 5 Hz
        # from the heads' latest ptz/state messages, not at every ground-truth sample from the heads
        if f in ("plan_compute_s", "gt_visible"):
            continue
        a, b = ga.get(f, g.arrays[f]), ia.get(f, ip.arrays[f])
        if f in ("gt_target", "trk_gt", "det_gt"):  # target indices: each log numbers the targets itself
            a, b = _names(g.target_ids, a), _names(ip.target_ids, b)
        assert a.shape == b.shape, f"{f}: {a.shape} rows in the graph, {b.shape} in process"
        np.testing.assert_array_equal(a, b, err_msg=f)
    assert g.track_ids == ip.track_ids and set(g.target_ids) <= set(ip.target_ids)


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.skipif(not all(p.exists() for p in NODES), reason="the whole node graph is not there yet")
def test_graph_and_inprocess_runs_agree(ros, tmp_path):
    bag = tmp_path / "bag"
    # the in-process run has no wall-clock budget: --lockstep gives the graph's planner the largest there is
    cmd = [sys.executable, str(ROOT / "scripts/ptz_network.py"), "sim", "--scenario", "exercise",
           "--seed", "0", "--policy", "ilie_welch", "--search-mode", "selective", "--rate", str(RATE),
           "--lockstep", "--duration", str(DURATION_S + TAIL_S), "--record", str(bag), "--quiet",
           "--run-dir", str(tmp_path / "run"), "--set", f"world.clock_start_s={T0_S}"]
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
                       RunConfig(duration_s=DURATION_S, ground_truth_rate_hz=GT_RATE_HZ, clock_start_s=T0_S))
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
    for k in ("metric_mean", "mota", "motp_m", "idsw", "fp", "fn", "num_matches", "rmse_m"):
        assert rg[k] == ri[k], (k, rg[k], ri[k])
