"""Tracker core: bad input (acceptance 4), out-of-order replay, births, association, ids, deletion."""

from __future__ import annotations

import copy
import uuid

import numpy as np
import pytest

from ptz_tracking.measurements import (
    COVARIANCE_TYPE_KNOWN,
    COVARIANCE_TYPE_UNKNOWN,
    NAVSAT_STATUS_NO_FIX,
    CameraFrame,
)
from ptz_tracking.synthetic import DATUM, SyntheticWorld, ring_cameras
from ptz_tracking.tracker import STATUS_CONFIRMED, STATUS_TENTATIVE, Tracker, TrackerConfig

DT = 1.0 / 15.0


def _world(n_targets=3, seed=0, n_cams=4, **kw):
    cams = ring_cameras(n_cams, radius_m=30.0)
    return cams, SyntheticWorld(cams, n_targets=n_targets, seed=seed, speed_m_s=0.8, extent_m=6.0, **kw)


def _run(tr, w, cams, steps, gps=False, now_offset_s=0.0):
    for _ in range(steps):
        w.step(DT)
        for c in cams:
            tr.add_camera_frame(w.frame(c), now_s=w.t + now_offset_s)
        if gps:
            for i in range(w.n_targets):
                tr.add_gps_fix(w.gps(i), now_s=w.t + now_offset_s)


def _snapshot(tr):
    return [(t.id, t.status, t.position_m.copy(), t.covariance.copy()) for t in tr.tracks()]


def _same(a, b):
    assert [x[0] for x in a] == [x[0] for x in b]
    for x, y in zip(a, b, strict=True):
        assert x[1] == y[1]
        np.testing.assert_array_equal(x[2], y[2])
        np.testing.assert_array_equal(x[3], y[3])


@pytest.fixture(scope="module")
def tracked():
    cams, w = _world()
    tr = Tracker(cams, TrackerConfig(seed=1), datum=DATUM)
    _run(tr, w, cams, 30, gps=True)
    return cams, w, tr


def test_tracks_all_targets_with_stable_ids(tracked):
    cams, w, tr = tracked
    tr, w = copy.deepcopy(tr), copy.deepcopy(w)
    confirmed = [t for t in tr.tracks() if t.status == STATUS_CONFIRMED]
    assert sorted(t.ground_truth_id for t in confirmed) == sorted(w.ids)
    ids_before = {t.ground_truth_id: t.id for t in confirmed}
    _run(tr, w, cams, 30, gps=True)
    for t in tr.tracks(include_tentative=False):
        i = w.ids.index(t.ground_truth_id)
        assert np.linalg.norm(t.position_m - w.x[i, :3]) < 0.2
        assert ids_before[t.ground_truth_id] == t.id
        uuid.UUID(t.id)  # canonical UUID text
    assert set(tr.tracks()[0].updated_by) <= {c.camera_id for c in cams} | {f"gps{i + 1}" for i in range(3)}


@pytest.mark.parametrize("case", ["nan_pixel", "unknown_camera", "bad_covariance", "gps_no_fix", "too_old",
                                  "future_stamp"])
def test_bad_input_rejected_counted_and_harmless(tracked, case):
    """Each bad input is rejected, counted under its reason, and leaves the tracks alone."""
    cams, w, tr = tracked
    tr = copy.deepcopy(tr)
    t_now = tr.filter_time_s
    before = _snapshot(tr)
    good = w.frame(cams[0])
    good.t_s = t_now  # same time: no prediction would change anything anyway
    if case == "nan_pixel":
        f = copy.deepcopy(good)
        f.uv_px[:] = np.nan
        reason = tr.add_camera_frame(f, now_s=t_now)
        assert reason is None  # frame-level fine; every detection rejected
    elif case == "unknown_camera":
        f = copy.deepcopy(good)
        f.camera_id = "cam_nobody"
        assert tr.add_camera_frame(f, now_s=t_now) == "unknown_camera"
    elif case == "bad_covariance":
        f = copy.deepcopy(good)
        f.cov_px2[:] = np.array([[1.0, 2.0], [2.0, 1.0]])  # symmetric, indefinite
        tr.add_camera_frame(f, now_s=t_now)
    elif case == "gps_no_fix":
        fix = w.gps(0)
        fix.t_s, fix.status = t_now, NAVSAT_STATUS_NO_FIX
        assert tr.add_gps_fix(fix, now_s=t_now) == "gps_no_fix"
    elif case == "too_old":
        f = copy.deepcopy(good)
        f.t_s = t_now - 10.0
        assert tr.add_camera_frame(f, now_s=t_now) == "too_old"
    elif case == "future_stamp":
        f = copy.deepcopy(good)
        f.t_s = t_now + 10.0
        assert tr.add_camera_frame(f, now_s=t_now) == "future_stamp"
    assert tr.rejections[case] >= 1
    after = _snapshot(tr)
    _same(before, after)
    assert tr.filter_time_s == t_now


def test_gps_edge_cases():
    cams, w = _world(n_targets=1)
    tr = Tracker(cams, TrackerConfig(seed=0), datum=DATUM)
    w.step(DT)
    fix = w.gps(0)
    nan = copy.deepcopy(fix)
    nan.lat_deg = float("nan")
    assert tr.add_gps_fix(nan) == "gps_nan"
    bad = copy.deepcopy(fix)
    bad.covariance_type, bad.cov_enu_m2 = COVARIANCE_TYPE_KNOWN, -np.eye(3)
    assert tr.add_gps_fix(bad) == "bad_covariance"
    assert tr.n_tracks == 0
    # unknown covariance type: accepted with the configured default sigma
    unk = copy.deepcopy(fix)
    unk.covariance_type, unk.cov_enu_m2 = COVARIANCE_TYPE_UNKNOWN, np.zeros((3, 3))
    assert tr.add_gps_fix(unk) is None
    (t,) = tr.tracks()
    sig = np.sqrt(np.diag(t.covariance)[:3])
    np.testing.assert_allclose(sig[:2], TrackerConfig().gps_default_sigma_m)
    # gps_altitude ground (default): z from the centre-height prior, not the altitude
    assert sig[2] == pytest.approx(TrackerConfig().center_height_sigma_m)
    # a 2D fix (NaN altitude) updates x, y only
    w.step(1.0)
    twod = w.gps(0)
    twod.alt_m = float("nan")
    z_before = tr.tracks()[0].position_m[2]
    assert tr.add_gps_fix(twod) is None
    (t,) = tr.tracks()
    assert t.position_m[2] == pytest.approx(z_before, abs=1e-9)
    assert tr.stats["gps_updates"] == 1


@pytest.mark.parametrize("mode", ["3d", "ground"])
def test_datum_from_first_fix(mode):
    cams, w = _world(n_targets=1)
    tr = Tracker(cams, TrackerConfig(seed=0, gps_altitude=mode))  # no datum
    w.step(DT)
    fix = w.gps(0)
    tr.add_gps_fix(fix)
    assert tr.datum == pytest.approx((fix.lat_deg, fix.lon_deg, fix.alt_m))
    p = tr.tracks()[0].position_m
    np.testing.assert_allclose(p[:2], 0.0, atol=1e-6)  # the fix is the origin of the map
    h = TrackerConfig().target_center_height_m
    if mode == "3d":  # z: GPS altitude 0 (the datum) fused with the centre-height prior, by their variances
        vh, vg = TrackerConfig().center_height_sigma_m ** 2, w.gps_sigma_m**2
        assert p[2] == pytest.approx(h * vg / (vh + vg), abs=1e-6)
    else:  # the altitude is not used: the prior alone
        assert p[2] == h


def test_out_of_order_within_lag_equals_in_order():
    """Buffer and replay: a shuffled stream (within the lag) gives the in-order result exactly."""
    cams, w = _world(n_targets=2, seed=4)
    frames = []
    for _ in range(40):
        w.step(DT)
        for k, c in enumerate(cams):
            f = w.frame(c)
            f.t_s += 1e-3 * k  # distinct exposure times: the time order is unambiguous
            frames.append(f)
    a = Tracker(cams, TrackerConfig(seed=3), datum=DATUM)
    for f in frames:
        a.add_camera_frame(f)
    b = Tracker(cams, TrackerConfig(seed=3), datum=DATUM)
    rng = np.random.default_rng(0)
    order = np.argsort(np.arange(len(frames)) + rng.uniform(0, 12, len(frames)))  # delays up to ~0.2 s
    seen: set[str] = set()
    for i in order:
        b.add_camera_frame(frames[i])
        seen |= {t.id for t in b.tracks(include_tentative=False)}
    assert b.stats["replays"] > 0 and b.rejections["too_old"] == 0
    ta = sorted(a.tracks(), key=lambda t: t.ground_truth_id)
    tb = sorted(b.tracks(), key=lambda t: t.ground_truth_id)
    assert [t.ground_truth_id for t in ta] == [t.ground_truth_id for t in tb] == sorted(w.ids)
    # a replay re-runs births, but a published id is kept, not replaced by a new one
    assert seen == {t.id for t in tb}
    for x, y in zip(ta, tb, strict=True):
        np.testing.assert_allclose(x.position_m, y.position_m, atol=1e-9)
        np.testing.assert_allclose(x.covariance, y.covariance, atol=1e-12)


def test_older_than_lag_dropped_and_counted():
    cams, w = _world(n_targets=1)
    tr = Tracker(cams, TrackerConfig(seed=0, max_lag_s=0.3), datum=DATUM)
    _run(tr, w, cams, 20)
    late = w.frame(cams[0])
    late.t_s = tr.filter_time_s - 0.31
    assert tr.add_camera_frame(late) == "too_old"
    late.t_s = tr.filter_time_s - 0.29
    assert tr.add_camera_frame(late) is None
    assert tr.stats["replays"] == 1


def test_two_camera_triangulation_birth():
    cams, w = _world(n_targets=1, n_cams=4, height_sigma_m=0.0)  # cams[0], cams[1]: 90 deg apart
    w.x[0, 2] = 1.7  # far from the ground-plane height: only triangulation gets z right
    tr = Tracker(cams, TrackerConfig(seed=0, birth_ground_plane=False), datum=DATUM)
    w.step(DT)
    tr.add_camera_frame(w.frame(cams[0]))
    assert tr.n_tracks == 0  # one ray alone starts nothing
    tr.add_camera_frame(w.frame(cams[1]))
    (t,) = tr.tracks()
    assert tr.stats["births_triangulation"] == 1
    err = t.position_m - w.x[0, :3]
    assert np.linalg.norm(err) < 0.3
    assert np.all(np.abs(err) < 3.0 * np.sqrt(np.diag(t.covariance)[:3]))
    assert t.status == STATUS_TENTATIVE


def test_triangulation_births_of_several_targets():
    """Several pending rays at once (ghost intersections need the M-of-N test to die)."""
    cams, w = _world(n_targets=3, n_cams=4, seed=3)
    w.x[:, :2] = [[-5.0, -4.0], [0.0, 5.0], [6.0, -1.0]]
    tr = Tracker(cams, TrackerConfig(seed=0, birth_ground_plane=False), datum=DATUM)
    _run(tr, w, cams, 10)
    confirmed = tr.tracks(include_tentative=False)
    assert sorted(t.ground_truth_id for t in confirmed) == sorted(w.ids)
    assert tr.stats["births_triangulation"] >= 3 and tr.stats["births_ground_plane"] == 0
    for t in confirmed:
        assert np.linalg.norm(t.position_m - w.x[w.ids.index(t.ground_truth_id), :3]) < 0.2


def test_ground_plane_birth_and_confirmation_m_of_n():
    cams, w = _world(n_targets=1, n_cams=1, height_sigma_m=0.0)
    cfg = TrackerConfig(seed=0, confirm_hits=3, confirm_window=5)
    tr = Tracker(cams, cfg, datum=DATUM)
    statuses = []
    for _ in range(3):
        w.step(DT)
        tr.add_camera_frame(w.frame(cams[0]))
        statuses.append(tr.tracks()[0].status)
    assert statuses == [STATUS_TENTATIVE, STATUS_TENTATIVE, STATUS_CONFIRMED]
    assert tr.stats["births_ground_plane"] == 1
    assert np.linalg.norm(tr.tracks()[0].position_m[:2] - w.x[0, :2]) < 0.3


def test_clutter_never_confirms_and_dies():
    cams = ring_cameras(2, radius_m=30.0)
    tr = Tracker(cams, TrackerConfig(seed=0), datum=DATUM)
    rng = np.random.default_rng(1)
    for k in range(60):
        for c in cams:
            pan, tilt = c.look_at(np.array([0.0, 0.0, 0.85]))
            uv = rng.uniform([0, 0], [c.width_px, c.height_px], (1, 2))
            tr.add_camera_frame(CameraFrame(c.camera_id, k * DT, float(pan), float(tilt), 1.0, uv,
                                            np.eye(2)[None] * 2.0))
    assert not tr.tracks(include_tentative=False)
    assert tr.stats["births"] > 10 and tr.n_tracks <= 4


def test_coasting_then_deletion_and_no_id_reuse():
    cams, w = _world(n_targets=1)
    cfg = TrackerConfig(seed=0, coast_after_s=0.3, delete_after_s=1.0)
    tr = Tracker(cams, cfg, datum=DATUM)
    _run(tr, w, cams, 10)
    (t0,) = tr.tracks()
    first_id = t0.id
    # silence: predict-only frames from a camera that no longer sees the target
    empty = CameraFrame(cams[0].camera_id, 0.0, *w.poses[cams[0].camera_id], np.zeros((0, 2)),
                        np.zeros((0, 2, 2)))
    empty.t_s = tr.filter_time_s + 0.5
    tr.add_camera_frame(empty)
    assert tr.tracks()[0].status == 2  # coasting
    e2 = copy.deepcopy(empty)
    e2.t_s = empty.t_s + 0.6
    tr.add_camera_frame(e2)
    assert tr.n_tracks == 0 and tr.stats["deleted"] == 1
    # the same target seen again gets a new, never used id
    w.t = e2.t_s
    _run(tr, w, cams, 5)
    ids = {t.id for t in tr.tracks()}
    assert first_id not in ids and len(ids) == 1


def test_gps_unit_binding_survives_close_targets():
    """Two GPS-only targets 3 m apart keep their unit -> track binding (no swaps)."""
    cams, w = _world(n_targets=2, seed=2)
    w.x[:, :2] = [[0.0, 0.0], [3.0, 0.0]]
    w.x[:, 3:5] = [[0.5, 0.0], [0.5, 0.0]]
    w.gps_sigma_m = 1.0
    tr = Tracker(cams, TrackerConfig(seed=0), datum=DATUM)
    for _ in range(60):
        w.step(1.0)
        for i in range(2):
            tr.add_gps_fix(w.gps(i))
    assert tr.n_tracks == 2
    for t in tr.tracks():
        assert t.updated_by == [f"gps{w.ids.index(t.ground_truth_id) + 1}"]
        assert t.ground_truth_id in w.ids

