"""The shared CLEAR-MOT scorer (ptz_eval.mot) on a hand-made sequence whose answers are worked out by hand,
and its two users (the run metrics and the tracker's own evaluation) scoring through it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptz_eval import metrics, tracker_eval
from ptz_eval.mot import CORE_METRICS, MotScorer

A, B = np.array([0.0, 0.0, 1.0]), np.array([10.0, 0.0, 1.0])


def _hand_made(max_distance_m: float) -> MotScorer:
    """Targets 0 (at A) and 1 (at B) over 5 frames: hypothesis 10 is 0.1 m from A in every frame, 20 is
    0.3 m from B in frames 0-1, nothing covers B in frame 2, 30 is 0.3 m from B in frames 3-4 (an
    identity switch) and 99 is far from everything in frame 4."""
    s = MotScorer(max_distance_m)
    for k in range(5):
        hyp = [(10, A + np.array([0.1, 0.0, 0.0]))]
        if k < 2:
            hyp.append((20, B + np.array([0.3, 0.0, 0.0])))
        elif k >= 3:
            hyp.append((30, B + np.array([0.0, 0.3, 0.0])))
        if k == 4:
            hyp.append((99, np.array([50.0, 50.0, 1.0])))
        s.add_frame([0, 1], np.array([A, B]), [h for h, _ in hyp], np.array([p for _, p in hyp]))
    return s


def test_scorer_on_hand_made_sequence():
    sc = _hand_made(1.0).score()
    assert (sc.num_objects, sc.num_matches, sc.fn, sc.fp, sc.idsw) == (10, 8, 1, 1, 1)
    assert sc.mota == pytest.approx(1.0 - (1 + 1 + 1) / 10)
    # matched distances (matches and the switch): 5 x 0.1 (A) + 4 x 0.3 (B)
    assert sc.motp_m == pytest.approx((5 * 0.1 + 4 * 0.3) / 9)
    assert sc.rmse_m == pytest.approx(math.sqrt((5 * 0.01 + 4 * 0.09) / 9))
    assert set(CORE_METRICS) <= set(sc.summary)
    # the matched pairs in event order: frame index, ground-truth id, distance
    assert len(sc.matched_frames) == len(sc.matched_gt_ids) == len(sc.matched_distances_m) == 9
    assert sorted(zip(sc.matched_frames.tolist(), sc.matched_gt_ids.astype(int).tolist(), strict=True)) == [
        (f, o) for f in range(5) for o in (0, 1) if (f, o) != (2, 1)
    ]
    switch = sc.events[sc.events.Type == "SWITCH"]
    assert [f for f, _ in switch.index] == [3]


def test_scorer_threshold_and_extra_metrics():
    sc = _hand_made(0.2).score(extra_metrics=("idf1", "num_fragmentations"))
    # B's hypotheses are 0.3 m off: every B frame is a miss and those hypotheses are false positives
    assert (sc.fn, sc.fp, sc.idsw, sc.num_matches) == (5, 1 + 4, 0, 5)
    assert sc.mota == pytest.approx(1.0 - (5 + 5) / 10)
    assert sc.rmse_m == pytest.approx(0.1)
    assert 0.0 < sc.summary["idf1"] < 1.0 and "num_fragmentations" in sc.summary


def test_empty_scorer_has_undefined_precision():
    s = MotScorer(1.0)
    s.add_frame([], np.zeros((0, 3)), [5], np.array([[0.0, 0.0, 0.0]]))
    sc = s.score()
    assert (sc.num_objects, sc.fp, sc.num_matches) == (0, 1, 0)
    assert math.isnan(sc.motp_m) and math.isnan(sc.rmse_m) and sc.matched_distances_m.size == 0


def test_run_metrics_and_the_tracker_evaluation_score_through_it(monkeypatch):
    """mot_metrics and tracker_eval.evaluate hand their frames to MotScorer (a recording stand-in here)."""
    calls: dict[str, list] = {"metrics": [], "tracker": []}

    def recorder(name):
        class Recording(MotScorer):
            def add_frame(self, gt_ids, gt_pos_m, hyp_ids, hyp_pos_m):
                calls[name].append((list(gt_ids), list(hyp_ids)))
                super().add_frame(gt_ids, gt_pos_m, hyp_ids, hyp_pos_m)

        return Recording

    from ptz_eval.runlog import STATUS_CONFIRMED, RunLogBuilder

    b = RunLogBuilder(["c1"], meta={"max_hfov_rad": [math.pi / 2]})
    for k in range(3):
        b.add_ground_truth(0.2 * k, ["A"], A[None], np.zeros((1, 3)), [[]])
        b.add_tracks(0.2 * k, ["t1"], (A + 0.1)[None], np.zeros((1, 3)), np.eye(6)[None], [STATUS_CONFIRMED],
                     [0.9], [""])
    monkeypatch.setattr(metrics, "MotScorer", recorder("metrics"))
    m = metrics.mot_metrics(b.finish(), metrics.EvalParams(max_distance_m=1.0, eval_period_s=0.2))
    assert calls["metrics"] == [([0], [0])] * 3 and m["num_matches"] == 3

    from ptz_core.scenario import load_scenario

    monkeypatch.setattr(tracker_eval, "MotScorer", recorder("tracker"))
    r = tracker_eval.evaluate(load_scenario("exercise"), use_cameras=False, duration_s=3.0, eval_rate_hz=2.0)
    assert len(calls["tracker"]) == len(r.eval_times_s) == 4
    assert r.n_gt == sum(len(g) for g, _ in calls["tracker"])
