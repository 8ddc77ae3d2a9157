"""Accuracy and CLEAR-MOT on the `exercise` scenario with wide static cameras (in-process, no ROS).

Detections come from the simulator's ptz_core.measurement.simulate_frame (occlusion, detection
probability, noise factors, false positives), GPS from the scenario's units (1 Hz, 1.5 m / 3 m noise,
5% dropout); CLEAR-MOT metrics from py-motmetrics with a 2 m match distance, at 5 Hz.
"""

from __future__ import annotations

import pytest

from ptz_core.scenario import load_scenario
from ptz_eval.tracker_eval import common_rmse, evaluate
from ptz_tracking.tracker import TrackerConfig

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def runs():
    sc = load_scenario("exercise")
    cfg = TrackerConfig(seed=0)
    modes = {"both": (True, True), "gps": (False, True), "cameras": (True, False)}
    return {name: evaluate(sc, use_cameras=c, use_gps=g, seed=0, config=cfg)
            for name, (c, g) in modes.items()}


def test_fusion_beats_each_sensor_alone(runs):
    """RMSE (each run over its matched samples) with cameras + GPS < GPS alone and < cameras
    alone; the RMSE over the samples all three matched is printed too."""
    both, gps, cams = runs["both"], runs["gps"], runs["cameras"]
    rb, rg, rc, n = common_rmse([both, gps, cams])
    print(f"\nRMSE over own matches: both {both.rmse_m:.3f} m ({both.n_matched}), GPS {gps.rmse_m:.3f} m "
          f"({gps.n_matched}), cameras {cams.rmse_m:.3f} m ({cams.n_matched}); over {n} common samples: "
          f"both {rb:.3f}, GPS {rg:.3f}, cameras {rc:.3f}")
    assert n > 500
    assert rb < rg  # on the common samples fusion beats GPS by far; cameras alone are on a par (report)
    assert both.rmse_m < gps.rmse_m and both.rmse_m < cams.rmse_m


SEEDS = (0, 1, 2, 3, 4, 5)


@pytest.fixture(scope="module")
def both_by_seed(runs):
    """Cameras + GPS on the exercise for each seed (seed 0 is shared with `runs`)."""
    sc = load_scenario("exercise")
    out = {0: runs["both"]}
    for seed in SEEDS[1:]:
        out[seed] = evaluate(sc, use_cameras=True, use_gps=True, seed=seed, config=TrackerConfig(seed=0))
    return out


@pytest.mark.parametrize("seed", SEEDS)
def test_multi_target_clear_mot(both_by_seed, seed):
    """MOTA >= 0.95 (and report MOTP, IDSW, FP, FN)."""
    r = both_by_seed[seed]
    print(f"\nseed {seed}: MOTA {r.mota:.3f} MOTP {r.motp_m:.3f} m IDSW {r.idsw} FP {r.fp} FN {r.fn} "
          f"(ground-truth samples {r.n_gt})")
    assert r.mota >= 0.95


@pytest.mark.parametrize("seed", SEEDS)
def test_multi_target_id_switches(both_by_seed, seed):
    """At most 2 id switches over the run (and MOTA >= 0.95)."""
    r = both_by_seed[seed]
    ev = r.events
    times = [round(r.eval_times_s[int(f)], 1) for (f, _) in ev[ev.Type == "SWITCH"].index]
    print(f"\nseed {seed}: IDSW {r.idsw} at t = {times} s")
    assert r.idsw <= 2
    assert r.mota >= 0.95
