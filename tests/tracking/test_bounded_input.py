"""Issue 15, the tracker's part, on the ROS-free core and feed: bounded work per input (frame size,
births, tracks, buffer), plausibility gates (pixels off the image, GPS far from the datum), track
management on the clock when no input comes, and late input classified as late, not future."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ptz_core import geodesy
from ptz_tracking.feed import KIND_FRAME, KIND_GPS, FeedCounts, SequenceGaps, TrackerFeed
from ptz_tracking.measurements import CameraFrame, GpsFix
from ptz_tracking.synthetic import DATUM, SyntheticWorld, ring_cameras
from ptz_tracking.tracker import STATUS_COASTING, STATUS_CONFIRMED, Tracker, TrackerConfig

RATE_HZ = 10.0
DELAY_S = 0.3
CAMS = ring_cameras(3, radius_m=20.0)


def _world(n_targets: int = 2) -> SyntheticWorld:
    return SyntheticWorld(CAMS, n_targets=n_targets, seed=1, speed_m_s=0.5, extent_m=4.0)


def _feed(**cfg) -> TrackerFeed:
    return TrackerFeed(CAMS, TrackerConfig(seed=3, **cfg), DATUM, RATE_HZ, DELAY_S, seed=None)


def _ns(t_s: float) -> int:
    return round(t_s * 1e9)


def _run(feed: TrackerFeed, w: SyntheticWorld, t_end_s: float, inject=None) -> list:
    """Cameras at 10 Hz and a GPS fix per target each second, every input arriving at its stamp; the
    clock in 50 ms steps; inject(t_s) may return extra (stamp_ns, kind, source, item) inputs.  Returns
    every (grid stamp, tracks)."""
    out = []
    k = 0
    while w.t < t_end_s - 1e-9:
        w.step(0.05)
        k += 1
        now = w.t
        if k % 2 == 0:
            for c in CAMS:
                feed.receive(_ns(now), KIND_FRAME, c.camera_id, w.frame(c), now_s=now)
            if k % 20 == 0:
                for i in range(w.n_targets):
                    feed.receive(_ns(now), KIND_GPS, f"gps{i + 1}", w.gps(i), now_s=now)
        for extra in (inject(now) if inject else ()):
            feed.receive(*extra, now_s=now)
        out += feed.due(_ns(now))
    return out


def _confirmed(tracks) -> list:
    return [t for t in tracks if t.status == STATUS_CONFIRMED]


def _junk_frame(cam_id: str, t_s: float, n: int, seed: int = 0) -> CameraFrame:
    """n valid detections spread over the whole image (each starts a track unless capped)."""
    cam = next(c for c in CAMS if c.camera_id == cam_id)
    rng = np.random.default_rng(seed)
    uv = rng.uniform([0.0, 0.0], [cam.width_px, cam.height_px], (n, 2))
    cov = np.broadcast_to(np.eye(2), (n, 2, 2)).copy()
    pan, tilt, zoom = _world().poses[cam_id]
    return CameraFrame(cam_id, t_s, pan, tilt, zoom, uv, cov)


# ------------------------------------------------------------------ bounded work
def test_a_frame_of_10000_detections_is_refused_whole_at_receipt_and_tracking_goes_on():
    feed = _feed()
    w = _world()

    def flood(t_s):
        at_2s = abs(t_s - 2.0) < 1e-9
        return [(_ns(t_s), KIND_FRAME, "cam1", _junk_frame("cam1", t_s, 10_000))] if at_2s else []

    out = _run(feed, w, 4.0, inject=flood)
    assert feed.health.rejections["too_many_detections"] == 1
    assert feed.tracker.stats["detections"] < 1000  # none of the 10,000 reached the core
    assert len(_confirmed(out[-1][1])) == 2  # the two people are still tracked
    assert feed.tracker.n_tracks <= 4
    # the cap is the parameter: one detection fewer than it is taken
    at_cap = _feed(max_detections_per_frame=50)
    at_cap.receive(_ns(0.1), KIND_FRAME, "cam1", _junk_frame("cam1", 0.1, 50), now_s=0.1)
    at_cap.receive(_ns(0.1), KIND_FRAME, "cam2", _junk_frame("cam2", 0.1, 51), now_s=0.1)
    assert len(at_cap.inputs) == 1 and at_cap.health.rejections["too_many_detections"] == 1
    assert at_cap.refuses_frame_size(51, "test") and not at_cap.refuses_frame_size(50, "test")


def test_births_are_capped_per_frame_and_in_all_and_counted_once():
    per_frame = Tracker(CAMS, TrackerConfig(seed=1, max_births_per_frame=20, birth_triangulation=False))
    per_frame.add_camera_frame(_junk_frame("cam1", 1.0, 200))
    assert 0 < per_frame.n_tracks <= 20 and per_frame.rejections["too_many_births"] == 180
    tr = Tracker(CAMS, TrackerConfig(seed=1, max_tracks=5, birth_triangulation=False))
    tr.add_camera_frame(_junk_frame("cam1", 1.0, 200))
    assert 0 < tr.n_tracks <= 5 and tr.rejections["too_many_tracks"] == 195
    tr.add_camera_frame(_junk_frame("cam2", 1.02, 200, seed=1))
    assert tr.n_tracks <= 5
    # an out-of-order frame replays the log: the refusals of the re-applied frames are not counted again
    before = tr.rejections["too_many_tracks"]
    tr.add_camera_frame(_junk_frame("cam3", 1.01, 5, seed=2))
    assert tr.stats["replays"] == 1 and before <= tr.rejections["too_many_tracks"] <= before + 5


def test_a_flooding_source_is_refused_beyond_its_share_and_the_others_still_get_in():
    feed = _feed(max_buffered_per_source=40, max_buffered_inputs=100)
    w = _world()
    for k in range(200):  # a clock that stands still at 0.05 s: nothing is applied, everything waits
        feed.receive(_ns(0.05 + 1e-4 * k), KIND_FRAME, "cam1", w.frame(CAMS[0]), now_s=0.05)
    assert len(feed.inputs) == 40 and feed.health.rejections["source_queue_full"] == 160
    for c in CAMS[1:]:
        feed.receive(_ns(0.05), KIND_FRAME, c.camera_id, w.frame(c), now_s=0.05)
    assert len(feed.inputs) == 42
    assert feed.diagnostics()["buffer_overflows"] == 160
    assert feed.diagnostics()["buffered_most_by_one_source"] == 40


# ------------------------------------------------------------------ plausibility
def test_pixels_off_the_image_are_rejected_per_detection_within_the_margin_taken():
    tr = Tracker(CAMS, TrackerConfig(seed=1, off_image_margin_px=50.0))
    cam = CAMS[0]
    fr = _junk_frame("cam1", 1.0, 5)
    fr.uv_px[0] = (-49.0, 300.0)  # inside the margin
    fr.uv_px[1] = (cam.width_px + 51.0, 300.0)
    fr.uv_px[2] = (600.0, -1e6)
    assert tr.add_camera_frame(fr) is None
    assert tr.rejections["off_image"] == 2 and tr.stats["detections"] == 3


def test_gps_fixes_far_from_the_datum_are_rejected_and_near_ones_taken():
    tr = Tracker(CAMS, TrackerConfig(seed=1, gps_max_distance_m=5000.0), datum=DATUM)

    def fix(east_m: float, t_s: float) -> GpsFix:
        lat, lon, alt = geodesy.enu_to_wgs84(np.array([east_m, 0.0, 0.0]), DATUM)
        return GpsFix("gps1", t_s, float(lat), float(lon), float(alt), np.eye(3), 2, 0)

    assert tr.add_gps_fix(fix(1e7, 1.0)) == "gps_too_far"  # 10,000 km
    assert tr.add_gps_fix(fix(5100.0, 1.1)) == "gps_too_far"
    assert tr.add_gps_fix(fix(4900.0, 1.2)) is None
    assert tr.rejections["gps_too_far"] == 2 and tr.n_tracks == 1
    feed = _feed()  # the feed refuses it at receipt, not buffered
    feed.receive(_ns(1.0), KIND_GPS, "gps1", fix(1e7, 1.0), now_s=1.0)
    assert feed.health.rejections["gps_too_far"] == 1 and len(feed.inputs) == 0


# ------------------------------------------------------------------ track management on the clock
@pytest.mark.parametrize("hold_s", [None, 3.0])
def test_with_all_input_cut_tracks_coast_and_are_deleted_on_schedule(hold_s):
    """The people carry GPS units: their tracks are held gps_hold_s (default 30 s) through the silence,
    or delete_after_s when the hold is that short."""
    cfg = TrackerConfig() if hold_s is None else TrackerConfig(gps_hold_s=hold_s)
    feed = _feed() if hold_s is None else _feed(gps_hold_s=hold_s)
    w = _world()
    out = _run(feed, w, 3.0)
    assert len(_confirmed(out[-1][1])) == 2
    last_input_s = w.t  # the last frames were stamped at 3.0 s; nothing comes after
    coast_at, gone_at = {}, None
    period = 1.0 / RATE_HZ
    for k in range(1, round((cfg.gps_hold_s + 3.0) / 0.05)):  # only the clock runs: 3 s past the hold
        now = last_input_s + 0.05 * k
        for t_ns, tracks in feed.due(_ns(now)):
            for t in tracks:
                if t.status == STATUS_COASTING:
                    coast_at.setdefault(t.id, t_ns / 1e9)
            if not tracks and gone_at is None:
                gone_at = t_ns / 1e9
    # the published tracks at t_k hold the inputs <= t_k - delay: their silence is measured there
    slack = period + cfg.housekeeping_period_s + 1e-6
    expect_coast = last_input_s + cfg.coast_after_s + DELAY_S
    expect_gone = last_input_s + max(cfg.gps_hold_s, cfg.delete_after_s) + DELAY_S
    assert len(coast_at) == 2
    assert all(expect_coast <= t <= expect_coast + slack for t in coast_at.values()), coast_at
    assert gone_at is not None and expect_gone <= gone_at <= expect_gone + slack, gone_at
    assert feed.tracker.n_tracks == 0 and feed.tracker.stats["clock_ticks"] > 0


def test_clock_ticks_are_logged_so_a_late_input_replays_them_in_order():
    feed = _feed()
    w = _world()
    _run(feed, w, 2.0)
    t_last = w.t
    feed.due(_ns(t_last + 1.0))  # input stopped: the core's clock moves on to the horizon
    assert feed.tracker.filter_time_s >= t_last + 1.0 - DELAY_S - 1e-9
    ids = set(feed.tracker.state_arrays()[0])
    # a frame stamped before the horizon arrives now: late, applied through the replay, no track lost
    late = w.frame(CAMS[0])
    late.t_s = t_last + 0.5
    feed.receive(_ns(late.t_s), KIND_FRAME, "cam1", late, now_s=t_last + 1.0)
    assert feed.health.counters["late_input"] == 1 and not feed.health.rejections
    assert feed.tracker.stats["replays"] == 1 and set(feed.tracker.state_arrays()[0]) == ids


# ------------------------------------------------------------------ late is late, not future
def test_input_behind_the_clock_is_late_or_too_old_never_future():
    feed = _feed()
    w = _world()
    _run(feed, w, 2.0)
    now = w.t
    frame = w.frame(CAMS[0])
    for lag_s in (0.4, 1.5, 10.0):  # late, beyond max_lag_s of the filter, beyond max_age_s
        fr = dataclasses.replace(frame, t_s=now - lag_s)
        feed.receive(_ns(fr.t_s), KIND_FRAME, "cam1", fr, now_s=now)
    assert feed.health.counters["late_input"] == 1  # applied through the replay
    assert feed.health.rejections == {"too_old": 2}  # beyond max_lag_s of the filter, or max_age_s
    fresh = dataclasses.replace(frame, t_s=now + 0.1)  # a fresh input a little ahead: buffered
    n = len(feed.inputs)
    feed.receive(_ns(fresh.t_s), KIND_FRAME, "cam1", fresh, now_s=now)
    assert "future_stamp" not in feed.health.rejections and len(feed.inputs) == n + 1
    ahead = dataclasses.replace(frame, t_s=now + 10.0)
    feed.receive(_ns(ahead.t_s), KIND_FRAME, "cam1", ahead, now_s=now)
    assert feed.health.rejections["future_stamp"] == 1


def test_sequence_gaps_count_lost_messages_of_single_publishers_only():
    g = SequenceGaps()
    assert g.missed("cam:cam1", 5) == 0  # not known to have a single publisher
    g.set_single("cam:cam1", True)
    assert [g.missed("cam:cam1", s) for s in (1, 2, 5, 6, 2, 3)] == [0, 0, 2, 0, 0, 0]  # 2: a restart
    g.set_single("cam:cam1", False)
    assert g.missed("cam:cam1", 10) == 0
    assert isinstance(FeedCounts().rejections, dict)

