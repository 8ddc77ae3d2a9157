"""Evaluation metrics on hand-made run logs whose answers are worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptz_eval import metrics
from ptz_eval.runlog import (
    MODE_DWELLING,
    MODE_TRANSITIONING,
    STATUS_CONFIRMED,
    STATUS_TENTATIVE,
    RunLog,
    RunLogBuilder,
)

EYE6 = np.eye(6)


def _tracks(b: RunLogBuilder, t: float, items: list[tuple[str, tuple[float, float, float]]]) -> None:
    """One tracker output; ids starting with "tent" are tentative, the others confirmed."""
    n = len(items)
    status = [STATUS_TENTATIVE if i.startswith("tent") else STATUS_CONFIRMED for i, _ in items]
    b.add_tracks(t, [i for i, _ in items], np.array([p for _, p in items]).reshape(n, 3), np.zeros((n, 3)),
                 np.tile(EYE6, (n, 1, 1)), status, [0.9] * n, [""] * n)


def _mot_log() -> RunLog:
    """2 still targets A (0,0,1) and B (10,0,1) over 5 frames, 0.2 s apart.

    Track "t1" follows A 0.1 m off in every frame; "t2" follows B 0.3 m off in frames 0-1, nothing
    covers B in frame 2, "t3" follows B 0.3 m off in frames 3-4 (an identity switch); "fp" sits far
    from everything in frame 4 and a tentative track (not evaluated) sits on B in frame 2.
    """
    b = RunLogBuilder(["c1"], meta={"max_hfov_rad": [math.pi / 2]})
    A, B = (0.0, 0.0, 1.0), (10.0, 0.0, 1.0)
    for k in range(5):
        t = 0.2 * k
        b.add_ground_truth(t, ["A", "B"], np.array([A, B]), np.zeros((2, 3)), [[], []])
        items = [("t1", (0.1, 0.0, 1.0))]
        if k < 2:
            items.append(("t2", (10.3, 0.0, 1.0)))
        elif k >= 3:
            items.append(("t3", (10.0, 0.3, 1.0)))
        if k == 4:
            items.append(("fp", (50.0, 50.0, 1.0)))
        if k == 2:
            items.append(("tent", B))
        _tracks(b, t, items)
    return b.finish()


def test_mot_metrics_on_hand_made_sequence():
    m = metrics.mot_metrics(_mot_log(), metrics.EvalParams(max_distance_m=1.0, eval_period_s=0.2))
    assert m["eval_frames"] == 5
    assert m["num_objects"] == 10
    assert m["fn"] == 1  # B in frame 2 (the tentative track does not count)
    assert m["fp"] == 1
    assert m["idsw"] == 1  # B: t2 -> t3
    assert m["num_matches"] == 8
    assert m["mota"] == pytest.approx(1.0 - (1 + 1 + 1) / 10)
    # matched distances: 5 x 0.1 (A) + 4 x 0.3 (B)
    assert m["motp_m"] == pytest.approx((5 * 0.1 + 4 * 0.3) / 9)
    assert m["rmse_m"] == pytest.approx(math.sqrt((5 * 0.01 + 4 * 0.09) / 9))


def test_mot_threshold_turns_far_matches_into_misses_and_false_positives():
    m = metrics.mot_metrics(_mot_log(), metrics.EvalParams(max_distance_m=0.2, eval_period_s=0.2))
    # B's tracks are 0.3 m off: every B frame is a miss, t2/t3 frames are false positives
    assert m["fn"] == 5
    assert m["fp"] == 1 + 4
    assert m["idsw"] == 0
    assert m["mota"] == pytest.approx(1.0 - (5 + 5) / 10)


def test_tracks_are_extrapolated_to_the_grid_and_ground_truth_interpolated():
    b = RunLogBuilder(["c1"], meta={"max_hfov_rad": [math.pi / 2]})
    # target moves at 1 m/s along x; GT at 1 s, tracks only at t=0 with the right velocity
    for t in (0.0, 1.0, 2.0):
        b.add_ground_truth(t, ["A"], np.array([[t, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]), [[]])
    b.add_tracks(0.0, ["t1"], np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]), EYE6[None],
                 [STATUS_CONFIRMED], [1.0], [""])
    log = b.finish()
    present, pos = metrics.gt_on_grid(log, np.array([0.5, 1.5, 2.5]))
    assert present[:, 0].tolist() == [True, True, False]
    np.testing.assert_allclose(pos[:2, 0, 0], [0.5, 1.5])
    ids, p = metrics.tracks_on_grid(log, 0.6, metrics.EvalParams(max_track_age_s=1.0))
    np.testing.assert_allclose(p, [[0.6, 0.0, 1.0]])
    ids, p = metrics.tracks_on_grid(log, 1.5, metrics.EvalParams(max_track_age_s=1.0))
    assert ids.size == 0  # too old


def test_coverage_from_visible_from_and_detections():
    b = RunLogBuilder(["c1", "c2", "c3"], meta={"max_hfov_rad": [math.pi / 2] * 3})
    vis = [["c1", "c2"], ["c1"], [], ["c1", "c2", "c3"]]
    for k, v in enumerate(vis):
        b.add_ground_truth(float(k), ["A"], np.array([[0.0, 0.0, 1.0]]), np.zeros((1, 3)), [v])
    # detections: t=0 by c1 and c2, t=1 by c1 only, t=3 by c3 only
    for t, cams in ((0.0, ["c1", "c2"]), (1.0, ["c1"]), (3.0, ["c3"])):
        for c in cams:
            b.add_frame(t, c, 0.0, 0.0, 1.0, math.pi / 2, ["A"], np.zeros((1, 2)), [100.0], [40.0])
    cov = metrics.coverage(b.finish(), metrics.EvalParams(seen_hold_s=0.5))
    assert cov["target_seconds"] == pytest.approx(4.0)
    assert cov["coverage2_gt"] == pytest.approx(2 / 4)
    assert cov["coverage1_gt"] == pytest.approx(3 / 4)
    assert cov["coverage2_det"] == pytest.approx(1 / 4)
    assert cov["coverage1_det"] == pytest.approx(3 / 4)


def test_coverage_is_time_weighted():
    b = RunLogBuilder(["c1", "c2"], meta={"max_hfov_rad": [math.pi / 2] * 2})
    # instants 0, 3, 4, 5: row 0 stands for 3 s (seen by two), the others for 1 s each (the last one
    # for the median spacing), unseen
    for t, v in ((0.0, ["c1", "c2"]), (3.0, []), (4.0, []), (5.0, [])):
        b.add_ground_truth(t, ["A"], np.zeros((1, 3)), np.zeros((1, 3)), [v])
    cov = metrics.coverage(b.finish())
    assert cov["target_seconds"] == pytest.approx(6.0)
    assert cov["coverage2_gt"] == pytest.approx(3 / 6)


def test_latency_to_first_detection():
    b = RunLogBuilder(["c1"], meta={"max_hfov_rad": [math.pi / 2]})
    for k in range(11):
        t = float(k)
        ids = ["A"] + (["B"] if 2 <= t <= 6 else [])
        b.add_ground_truth(t, ids, np.zeros((len(ids), 3)), np.zeros((len(ids), 3)), [[]] * len(ids))
    b.add_frame(1.0, "c1", 0, 0, 1, math.pi / 2, ["A"], np.zeros((1, 2)), [1.0], [1.0])  # A found after 1 s
    b.add_frame(4.0, "c1", 0, 0, 1, math.pi / 2, ["A", ""], np.zeros((2, 2)), [1, 1], [1, 1])  # B never
    b.add_tracks(2.5, ["t1"], np.zeros((1, 3)), np.zeros((1, 3)), EYE6[None], [STATUS_CONFIRMED], [1.0],
                 ["A"])
    lat = metrics.latency(b.finish())
    assert lat["latency_s"] == pytest.approx(1.0)
    assert lat["never_detected"] == 1
    assert lat["latency_censored_s"] == pytest.approx((1.0 + 4.0) / 2)
    assert lat["track_latency_s"] == pytest.approx(2.5)


def test_count_segments():
    assert metrics.count_segments(np.array([], dtype=bool)) == 0
    assert metrics.count_segments(np.array([0, 0, 0], dtype=bool)) == 0
    assert metrics.count_segments(np.array([1, 1, 1], dtype=bool)) == 1
    assert metrics.count_segments(np.array([1, 0, 1, 1, 0, 0, 1], dtype=bool)) == 3
    assert metrics.count_segments(np.array([0, 1, 0, 1], dtype=bool)) == 2


def test_fragmentation_counts_reacquisitions_after_a_gap():
    b = RunLogBuilder(["c1"], meta={"max_hfov_rad": [math.pi / 2]})
    ts = np.round(np.arange(0, 41) * 0.1, 10)
    for t in ts:
        vis = [["c1"]] if (t <= 1.0 or t >= 3.0) else [[]]
        b.add_ground_truth(float(t), ["A", "B"], np.zeros((2, 3)), np.zeros((2, 3)), [*vis, []])
    # A detected every 0.1 s in [0, 1] and [3, 4], with one missed frame at 0.5 (inside the hold)
    for t in ts:
        if (t <= 1.0 and not np.isclose(t, 0.5)) or t >= 3.0:
            b.add_frame(float(t), "c1", 0, 0, 1, math.pi / 2, ["A"], np.zeros((1, 2)), [1.0], [1.0])
    fr = metrics.fragmentation(b.finish(), metrics.EvalParams(seen_hold_s=0.25))
    assert fr["fragmentation"] == pytest.approx(2.0)  # B never seen: not averaged in
    assert fr["reacquisitions"] == pytest.approx(1.0)
    assert fr["fragmentation_gt"] == pytest.approx(2.0)


def test_resolution_is_area_gain_over_all_present_targets():
    b = RunLogBuilder(["c1"], meta={"max_hfov_rad": [math.pi / 2]})
    for t in (0.0, 1.0):
        b.add_ground_truth(t, ["A", "B"], np.zeros((2, 3)), np.zeros((2, 3)), [[], []])
    hfov_x2 = 2 * math.atan(0.5)  # focal length doubled -> area x4
    b.add_frame(0.0, "c1", 0, 0, 1, math.pi / 2, ["A"], np.zeros((1, 2)), [10.0], [4.0])
    b.add_frame(1.0, "c1", 0, 0, 2, hfov_x2, ["A", "B", ""], np.zeros((3, 2)), [20, 20, 5], [8, 8, 2])
    res = metrics.resolution(b.finish())
    assert res["resolution"] == pytest.approx((1 + 4 + 4) / 4)
    assert res["resolution_detected"] == pytest.approx((1 + 4 + 4) / 3)
    assert metrics.area_gain(np.array([math.pi / 2]), np.array([math.pi / 2]))[0] == pytest.approx(1.0)


def test_executed_timeline_holds_settings_and_marks_transitions():
    b = RunLogBuilder(["c1", "c2"], meta={"max_hfov_rad": [math.pi / 2] * 2})
    b.add_camera_state(0.0, "c1", 0.1, 0.0, 1.0, 1.0, MODE_DWELLING)
    b.add_camera_state(1.5, "c1", 0.2, 0.0, 2.0, 0.5, MODE_TRANSITIONING)
    b.add_camera_state(2.5, "c1", 0.3, 0.0, 3.0, 0.3, MODE_DWELLING)
    b.add_camera_state(0.5, "c2", -0.1, 0.1, 1.0, 1.0, MODE_DWELLING)
    st, cap = metrics.executed_timeline(b.finish(), 0.0, 4, 1.0)  # ticks 1, 2, 3, 4
    assert st.shape == (2, 4, 3)
    np.testing.assert_allclose(st[0, :, 0], [0.1, 0.2, 0.3, 0.3])
    assert cap[0].tolist() == [True, False, True, True]
    assert cap[1].tolist() == [True] * 4


def test_runlog_save_load_roundtrip(tmp_path):
    log = _mot_log()
    path = log.save(tmp_path / "run.npz")
    back = RunLog.load(path)
    assert back.meta == log.meta
    for k, v in log.arrays.items():
        np.testing.assert_array_equal(back.arrays[k], v)
    assert metrics.mot_metrics(back) == metrics.mot_metrics(log)


def _one_camera_log(mode: int, pan_rad: float, gt_id: str = "") -> RunLog:
    """A camera at (0, 0, 0.9) and one confirmed track at (10, 0, 0.9), still, covariance I."""
    b = RunLogBuilder(["c1"], meta={"max_hfov_rad": [math.pi / 2]})
    b.add_tracks(0.0, ["t1"], np.array([[10.0, 0.0, 0.9]]), np.zeros((1, 3)), EYE6[None], [STATUS_CONFIRMED],
                 [1.0], [gt_id])
    b.add_plan(0.0, 1.0, 1, False, 0.0, [])
    for t in (0.0, 0.5, 1.0, 1.5):
        b.add_camera_state(t, "c1", pan_rad, 0.0, 1.0, math.pi / 2, mode)
    if gt_id:
        b.add_ground_truth(0.0, [gt_id], np.array([[10.0, 0.0, 0.9]]), np.zeros((1, 3)), [[]])
    return b.finish()


def _one_camera_scenario(gps_units=()):
    from types import SimpleNamespace

    from ptz_core.camera import PtzCamera

    cam = PtzCamera("c1", np.array([0.0, 0.0, 0.9]))
    return SimpleNamespace(cameras=[SimpleNamespace(model=cam)], occluders=[], gps_units=list(gps_units))


def _predicted_position_sigma(gps_sigma_m: float | None = None) -> float:
    """sqrt(max diag) of the position block after one 1 s prediction from P = I (and a GPS update)."""
    from ptz_control.model import PlannerConfig

    motion = PlannerConfig().motion
    F, Q = motion.F(1.0), motion.Q(1.0)
    P = F @ np.eye(6) @ F.T + Q
    pp = P[:3, :3]
    if gps_sigma_m is not None:
        pp = pp - pp @ np.linalg.inv(pp + gps_sigma_m**2 * np.eye(3)) @ pp
    return float(np.sqrt(np.max(np.diag(pp))))


def test_realised_metric_without_a_measurement_is_the_predicted_uncertainty():
    sc = _one_camera_scenario()
    want = _predicted_position_sigma()  # both cubes share the track's covariance
    for mode, pan in ((MODE_TRANSITIONING, 0.0), (MODE_DWELLING, math.pi)):  # moving, or looking away
        s = metrics.ilie_welch_series(_one_camera_log(mode, pan), sc)
        assert s["n_rois"].tolist() == [1]
        assert s["metric"][0] == pytest.approx(want, rel=1e-9)
    # one dwelling camera that sees the track measures it in its image plane only (depth stays uncertain)
    one = metrics.ilie_welch_series(_one_camera_log(MODE_DWELLING, 0.0), sc)["metric"][0]
    assert one < want - 1e-3
    # a second camera at right angles measures that depth: the uncertainty collapses
    from types import SimpleNamespace

    from ptz_core.camera import PtzCamera

    c2 = SimpleNamespace(model=PtzCamera("c2", np.array([10.0, -10.0, 0.9])))
    sc2 = SimpleNamespace(cameras=[*sc.cameras, c2], occluders=[], gps_units=[])
    b = RunLogBuilder(["c1", "c2"], meta={"max_hfov_rad": [math.pi / 2] * 2})
    b.add_tracks(0.0, ["t1"], np.array([[10.0, 0.0, 0.9]]), np.zeros((1, 3)), EYE6[None], [STATUS_CONFIRMED],
                 [1.0], [""])
    b.add_plan(0.0, 1.0, 1, False, 0.0, [])
    b.add_camera_state(0.0, "c1", 0.0, 0.0, 1.0, math.pi / 2, MODE_DWELLING)
    b.add_camera_state(0.0, "c2", math.pi / 2, 0.0, 1.0, math.pi / 2, MODE_DWELLING)
    two = metrics.ilie_welch_series(b.finish(), sc2)["metric"][0]
    assert two < 0.5 * one


def test_realised_metric_includes_the_targets_gps():
    from types import SimpleNamespace

    gps = SimpleNamespace(id="g1", target_id="A", rate_hz=1.0, noise_std_m=1.5)
    sc = _one_camera_scenario([gps])
    s = metrics.ilie_welch_series(_one_camera_log(MODE_TRANSITIONING, 0.0, gt_id="A"), sc)
    assert s["metric"][0] == pytest.approx(_predicted_position_sigma(1.5), rel=1e-9)


def test_window_keeps_only_the_data_in_the_span():
    log = _mot_log()  # 5 frames at 0, 0.2, ..., 0.8 s
    w = log.window(0.3, 0.8)
    np.testing.assert_allclose(w.gt_t_s, [0.4, 0.6, 0.8])
    assert w.gt_row.tolist() == [0, 0, 1, 1, 2, 2]
    assert w.trk_row.max() == 2 and w.trk_t_s.size == 3
    m = metrics.mot_metrics(w, metrics.EvalParams(eval_period_s=0.2))
    # frames 2-4 of the full sequence: B missed in frame 2, t3 takes B over from frame 3 (a new id in
    # this window, not a switch), the far track in frame 4
    assert (m["num_objects"], m["fn"], m["fp"], m["idsw"]) == (6, 1, 1, 0)


def test_cycle_time_is_the_median_and_p90_of_the_logged_compute_times():
    b = RunLogBuilder(["c1"], meta={"max_hfov_rad": [math.pi / 2]})
    # 10 timed cycles 1..10 ms and one untimed cycle (0: a policy that reports nothing) left out
    for k, c in enumerate([0.0, 0.004, 0.001, 0.010, 0.002, 0.009, 0.003, 0.008, 0.005, 0.007, 0.006]):
        b.add_plan(float(k), 1.0, 0, False, c, [])
    ct = metrics.cycle_time(b.finish())
    assert ct["cycles_timed"] == 10
    assert ct["cycle_time_median_s"] == pytest.approx(0.0055)
    assert ct["cycle_time_p90_s"] == pytest.approx(0.0091)  # linear interpolation between 9 and 10 ms
    assert ct["cycle_time_max_s"] == pytest.approx(0.010)
    assert ct["plan_compute_mean_s"] == pytest.approx(0.0055)
    empty = metrics.cycle_time(RunLogBuilder(["c1"], meta={"max_hfov_rad": [1.0]}).finish())
    assert empty["cycles_timed"] == 0 and math.isnan(empty["cycle_time_median_s"])


def test_default_mot_threshold_is_the_tracker_evaluations():
    import inspect

    from ptz_eval import tracker_eval

    default = inspect.signature(tracker_eval.evaluate).parameters["match_distance_m"].default
    assert metrics.EvalParams().max_distance_m == default == 2.0


def test_mot_metrics_do_not_depend_on_the_logs_target_numbering():
    """A bag numbers the targets by first appearance, the in-process run by the scenario: scored in the
    scenario's order (summarize passes it) the same run scores the same to the last bit (MOTP and RMSE
    sum the matched distances in that order)."""
    rng = np.random.default_rng(0)
    names = [f"p{i}" for i in range(7)]
    truth = {n: np.array([5.0 * i, 0.0, 0.9]) for i, n in enumerate(names)}
    off = {n: rng.normal(0.0, 0.3, (6, 3)) for n in names}

    def log(order: list[str]) -> RunLog:
        b = RunLogBuilder(["c1"], meta={"max_hfov_rad": [math.pi / 2]})
        for k in range(6):
            pos = np.array([truth[n] for n in order])
            b.add_ground_truth(0.2 * k, order, pos, np.zeros((7, 3)), [[]] * 7)
            _tracks(b, 0.2 * k, [(f"t_{n}", tuple(truth[n] + off[n][k])) for n in names])
        return b.finish()

    a, b = log(names), log(names[::-1])
    assert a.target_ids != b.target_ids
    ma, mb = metrics.mot_metrics(a, target_order=names), metrics.mot_metrics(b, target_order=names)
    assert ma == mb and ma["num_matches"] == 42


def test_a_log_without_cameras_holds_its_tracks():
    """A bag of /tracks and /plan only (a compute host's recording) has no camera: its per-camera columns
    are empty rows, not an error."""
    b = RunLogBuilder([])
    _tracks(b, 0.0, [("a", (1.0, 2.0, 0.9))])
    _tracks(b, 0.2, [("a", (1.1, 2.0, 0.9))])
    b.add_ground_truth(0.0, ["t1"], np.array([[1.0, 2.0, 0.9]]), np.zeros((1, 3)), [[]])
    log = b.finish()
    assert log.trk_pos_m.shape == (2, 3) and log.gt_visible.shape == (1, 0)
