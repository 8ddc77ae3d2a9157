"""Filter consistency (NEES) of the PV tracker with cameras only, GPS only, and both.

Truth follows the PV model with the same q the filter assumes (process noise drawn from Table I's Q),
pixel and GPS noise are known, so the position NEES (x - x^)^T P^-1 (x - x^) is chi-square with 3
dof.  The average over 200 steps (after a 50-step burn-in) is pooled over a few independent runs and
must lie inside the two-sided 95% interval of the mean of 200 chi2(3) samples.
The tracker runs its full path: birth, gating and association, not a bare filter.
"""

import numpy as np
import pytest
from scipy.stats import chi2

from ptz_core import kalman
from ptz_tracking.synthetic import DATUM, SyntheticWorld, ring_cameras
from ptz_tracking.tracker import Tracker, TrackerConfig

STEPS, BURN_IN, DT_S = 200, 50, 0.1
# GPS-only errors are strongly correlated in time (low filter bandwidth), so each run holds few
# independent samples: pool more (cheap) GPS runs than camera runs.
SEEDS = {"cameras": range(4), "gps": range(16), "both": range(4)}
Q = 0.02


def _run(mode: str, seed: int) -> tuple[float, float]:
    cams = ring_cameras(3, radius_m=30.0)
    w = SyntheticWorld(cams, n_targets=1, seed=seed, velocity_sigma_m_s=0.3, q_m2_s3=(Q, Q, 0.0),
                       extent_m=3.0, height_sigma_m=0.15, pixel_sigma_px=1.5, gps_sigma_m=2.0)
    # acceptance 1 is about PV: the synthetic truth is PV on every axis (a target may have a constant
    # vertical velocity), so the filter runs PV on z too, not the default vertical random walk
    cfg = TrackerConfig(q_horizontal_m2_s3=Q, q_vertical_m2_s3=0.0, initial_velocity_sigma_m_s=0.3,
                        center_height_sigma_m=0.15, seed=seed, vertical_model="same")
    tr = Tracker(cams, cfg, datum=DATUM)
    nees, err2 = [], []
    for k in range(BURN_IN + STEPS):
        w.step(DT_S)
        if mode in ("cameras", "both"):
            for c in cams:
                tr.add_camera_frame(w.frame(c))
        if mode in ("gps", "both"):
            tr.add_gps_fix(w.gps(0))
        if k >= BURN_IN:
            (t,) = tr.tracks(include_tentative=False)  # exactly one confirmed track, never lost
            nees.append(kalman.nees(w.x[0, :3], t.position_m, t.covariance[:3, :3]))
            err2.append(np.sum((w.x[0, :3] - t.position_m) ** 2))
    assert tr.stats["deleted"] == 0 or mode != "gps"
    return float(np.mean(nees)), float(np.sqrt(np.mean(err2)))


@pytest.mark.parametrize("mode", ["cameras", "gps", "both"])
def test_average_position_nees_inside_95_interval(mode):
    lo, hi = chi2.ppf([0.025, 0.975], 3 * STEPS) / STEPS
    runs = [_run(mode, s) for s in SEEDS[mode]]
    avg = float(np.mean([r[0] for r in runs]))
    rmse = np.mean([r[1] for r in runs])
    print(f"{mode}: average NEES {avg:.3f} in [{lo:.3f}, {hi:.3f}], RMSE {rmse:.3f} m")
    assert lo <= avg <= hi


def test_nees_detects_an_overconfident_filter():
    """The check can fail: a filter told the pixels are 10x more precise is inconsistent."""
    cams = ring_cameras(3, radius_m=30.0)
    w = SyntheticWorld(cams, n_targets=1, seed=0, velocity_sigma_m_s=0.3, q_m2_s3=(Q, Q, 0.0), extent_m=3.0,
                       pixel_sigma_px=1.5)
    tr = Tracker(cams, TrackerConfig(q_horizontal_m2_s3=Q, q_vertical_m2_s3=0.0, seed=0), datum=DATUM)
    nees = []
    for k in range(120):
        w.step(DT_S)
        for c in cams:
            f = w.frame(c)
            f.cov_px2 = f.cov_px2 / 100.0
            tr.add_camera_frame(f)
        ts = tr.tracks(include_tentative=False)
        if k >= 20 and ts:
            nees.append(kalman.nees(w.x[0, :3], ts[0].position_m, ts[0].covariance[:3, :3]))
    assert np.mean(nees) > chi2.ppf(0.975, 3 * len(nees)) / len(nees)
