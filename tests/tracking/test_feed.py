"""The tracker's deterministic input order (ptz_tracking.feed): reorder buffer, publish grid and the
TrackerFeed that the node and the in-process runner share."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from ptz_tracking.feed import KIND_FRAME, KIND_GPS, OrderedFeed, PublishGrid, TrackerFeed, seeded_id_seed
from ptz_tracking.synthetic import DATUM, SyntheticWorld, ring_cameras
from ptz_tracking.tracker import STATUS_TENTATIVE, TrackerConfig
from ptz_tracking.tracker_config import chi2_quantile


def test_items_come_out_in_stamp_kind_rank_sequence_order_whatever_the_arrival_order():
    items = [(100, KIND_GPS, "gpsA", "g100"), (100, KIND_FRAME, "cam2", "c2-100"),
             (100, KIND_FRAME, "cam1", "c1-100a"), (100, KIND_FRAME, "cam1", "c1-100b"),
             (50, KIND_FRAME, "cam2", "c2-50"), (200, KIND_FRAME, "zz", "unknown-200"),
             (200, KIND_FRAME, "cam9", "cam9-200")]
    rank = {"cam1": 0, "cam2": 1, "gpsA": 0}
    orders = []
    rng = np.random.default_rng(3)
    for _ in range(20):
        perm = rng.permutation(len(items))
        feed = OrderedFeed(rank)
        for i in perm:  # a source's messages arrive in order: c1-100b right after c1-100a
            if items[i][3] == "c1-100b":
                continue
            feed.push(*items[i][:3], items[i][3])
            if items[i][3] == "c1-100a":
                feed.push(*items[3][:3], items[3][3])
        orders.append([*feed.pop_until(150), "|", *feed.pop_until(10**9)])
        assert len(feed) == 0
    assert all(o == orders[0] for o in orders)
    assert orders[0] == ["c2-50", "c1-100a", "c1-100b", "c2-100", "g100", "|", "cam9-200", "unknown-200"]


def test_overflow_refuses_the_newest_by_reason_and_a_flooding_source_leaves_room_for_the_others():
    feed = OrderedFeed(max_items=4, max_per_source=3)
    assert [feed.push(t, KIND_FRAME, "cam1", t) for t in (5, 1, 4, 2)] == [None, None, None,
                                                                           "source_queue_full"]
    assert feed.push(3, KIND_FRAME, "cam2", "c2") is None
    assert feed.push(6, KIND_FRAME, "cam3", "c3") == "queue_full"
    assert feed.overflows == {"source_queue_full": 1, "queue_full": 1} and feed.overflowed == 2
    assert feed.most_held() == 3 and feed.pop_until(4) == [1, "c2", 4]
    assert feed.push(2, KIND_FRAME, "cam1", 2) is None  # room again once popped
    assert feed.pop_until(10) == [2, 5] and len(feed) == 0 and feed.most_held() == 0


def test_grid_publishes_each_stamp_once_catches_up_and_restarts_after_a_jump_back():
    g = PublishGrid(10.0, max_catch_up=5)
    assert g.period_ns == 100_000_000
    assert g.due(1_050_000_000) == [1_000_000_000]  # the first call: only the latest grid stamp
    assert g.due(1_099_000_000) == []
    assert g.due(1_330_000_000) == [1_100_000_000, 1_200_000_000, 1_300_000_000]
    assert g.due(3_000_000_000) == [3_000_000_000] and g.skipped == 16
    assert g.due(2_000_000_000) == [2_000_000_000] and g.jumps_back == 1
    with pytest.raises(ValueError):
        PublishGrid(0.0)


# ------------------------------------------------------------------ TrackerFeed
DELAY_S = 0.3


def _inputs(steps: int = 30) -> tuple[list, list[tuple[int, int, str, object]]]:
    """Three cameras at 10 Hz and two GPS units at 1 Hz seeing two walking people: the cameras and
    [(stamp ns, kind, source, item)]."""
    cams = ring_cameras(3, radius_m=20.0)
    w = SyntheticWorld(cams, n_targets=2, seed=1, speed_m_s=0.8, extent_m=5.0)
    out = []
    for k in range(steps):
        w.step(0.1)
        out += [(round(w.t * 1e9), KIND_FRAME, c.camera_id, w.frame(c)) for c in cams]
        if k % 10 == 0:
            out += [(round(w.t * 1e9), KIND_GPS, f"gps{i + 1}", w.gps(i)) for i in range(2)]
    return cams, out


def _feed(cams, seed: int | None = 5, **kw) -> TrackerFeed:
    return TrackerFeed(cams, TrackerConfig(), DATUM, 10.0, DELAY_S, seed=seed, **kw)


def _published(feed: TrackerFeed, inputs, arrival_delay_s: np.ndarray, end_s: float = 3.5) -> list:
    """Run a clock in 50 ms steps; each input arrives arrival_delay_s after its stamp; every grid output."""
    arrive = [stamp + round(d * 1e9) for (stamp, *_), d in zip(inputs, arrival_delay_s, strict=True)]
    order = sorted(range(len(inputs)), key=lambda i: arrive[i])
    out, k = [], 0
    for now_ns in range(0, round(end_s * 1e9), 50_000_000):
        while k < len(order) and arrive[order[k]] <= now_ns:
            feed.receive(*inputs[order[k]], now_s=now_ns / 1e9)
            k += 1
        for t_ns, tracks in feed.due(now_ns):
            out.append((t_ns, [(t.id, t.status, t.position_m.tobytes(), t.covariance.tobytes())
                               for t in tracks]))
    return out


def test_feed_output_does_not_depend_on_the_arrival_order():
    cams, inputs = _inputs()
    rng = np.random.default_rng(0)
    runs = []
    for spread in (0.0, 0.1, 0.25):  # every input within the input delay
        feed = _feed(cams)
        runs.append(_published(feed, inputs, rng.uniform(0.0, spread, len(inputs))))
        assert feed.health.counters["late_input"] == 0 and not feed.health.rejections
    assert runs[0] == runs[1] == runs[2]
    assert sum(len(tracks) for _, tracks in runs[0]) > 0  # confirmed tracks were published
    assert [t for t, _ in runs[0]] == list(range(0, 3_500_000_000, 100_000_000))  # one output per grid stamp


def test_late_input_goes_to_the_core_at_once_and_is_counted():
    cams, inputs = _inputs(10)
    feed = _feed(cams)
    for stamp, kind, source, item in inputs[:-3]:
        feed.receive(stamp, kind, source, item, now_s=None)
    feed.due(1_400_000_000)  # horizon 1.1 s: every input so far applied
    frames = feed.tracker.stats["frames"]
    stamp, kind, source, item = inputs[-1]  # a frame stamped 1.0 s arriving now
    feed.receive(stamp, kind, source, item, now_s=1.45)
    assert feed.health.counters["late_input"] == 1
    assert feed.tracker.stats["frames"] == frames + 1 and len(feed.inputs) == 0


def test_future_stamps_are_rejected_on_arrival():
    cams, inputs = _inputs(1)
    feed = _feed(cams)
    stamp, kind, source, item = inputs[0]
    item.t_s += 10.0
    feed.receive(stamp + 10_000_000_000, kind, source, item, now_s=0.1)
    assert feed.health.rejections["future_stamp"] == 1 and len(feed.inputs) == 0


def test_core_rejections_are_reported_and_tentative_tracks_published_only_when_asked():
    cams, inputs = _inputs(1)
    inputs = inputs[:2]  # frames of two cameras: tracks born (one hit each) but not confirmed (3 of 5)
    stranger = copy.deepcopy(inputs[0][3])
    stranger.camera_id = "cam_nobody"
    plain, tentative = _feed(cams), _feed(cams, include_tentative=True)
    for feed in (plain, tentative):
        for stamp, kind, source, item in inputs:
            feed.receive(stamp, kind, source, item, now_s=None)
        feed.receive(inputs[0][0], KIND_FRAME, "cam_nobody", stranger, now_s=None)
    ((_, shown),) = plain.due(500_000_000)
    ((_, everything),) = tentative.due(500_000_000)
    assert plain.health.rejections["unknown_camera"] == 1
    assert not shown and everything and all(t.status == STATUS_TENTATIVE for t in everything)


def test_seeded_ids_depend_on_the_seed_and_the_first_stamp_only():
    cams, inputs = _inputs(12)

    def ids(seed: int, skip: int = 0) -> set[str]:
        feed = _feed(cams, seed=seed)
        for stamp, kind, source, item in inputs[skip:]:
            feed.receive(stamp, kind, source, item, now_s=None)
        feed.due(1_500_000_000)
        return set(feed.tracker.state_arrays()[0])

    first = ids(5)
    assert first and ids(5) == first
    assert not ids(6) & first  # another seed
    assert not ids(5, skip=5) & first  # the first input one step later (a restart)
    assert seeded_id_seed(5, 0.1) == seeded_id_seed(5, 0.1) != seeded_id_seed(5, 0.2)


# ------------------------------------------------------------------ run-time reconfiguration
def test_the_grid_goes_on_at_a_new_rate_after_its_last_stamp():
    g = PublishGrid(10.0)
    assert g.due(1_000_000_000) == [1_000_000_000]
    g.retime(20.0)
    assert g.due(1_120_000_000) == [1_050_000_000, 1_100_000_000]  # none repeated, none before 1.0 s
    g.retime(4.0)
    assert g.due(1_600_000_000) == [1_250_000_000, 1_500_000_000]  # the first after 1.1 s
    fresh = PublishGrid(10.0)
    fresh.retime(20.0)  # nothing published yet: the first call gives the latest stamp of the new grid
    assert fresh.due(1_120_000_000) == [1_100_000_000]
    with pytest.raises(ValueError):
        g.retime(0.0)


def test_a_reconfigured_feed_keeps_its_tracks_and_uses_the_new_gates_rate_and_delay():
    cams, inputs = _inputs()
    feed = _feed(cams)
    for stamp, kind, source, item in inputs[:60]:
        feed.receive(stamp, kind, source, item, now_s=None)
    feed.due(2_000_000_000)
    ids_before = set(feed.tracker.state_arrays()[0])
    seed_before = feed.tracker.config.seed
    cfg = TrackerConfig(gate_probability=0.99, confirm_hits=2, gps_gate_probability=0.999)
    feed.reconfigure(cfg, 20.0, 0.1, include_tentative=True)
    assert feed.tracker.config.gate_probability == 0.99 and feed.tracker.config.seed == seed_before
    assert feed.tracker.associator.gate2 == pytest.approx(chi2_quantile(2, 0.99))
    assert feed.tracker.binder.gate2[3] == pytest.approx(chi2_quantile(3, 0.999))
    assert feed.tracker.manager.config.confirm_hits == 2
    assert set(feed.tracker.state_arrays()[0]) == ids_before  # the tracks stay
    assert [t for t, _ in feed.due(2_120_000_000)] == [2_050_000_000, 2_100_000_000]
    assert feed.delay_ns == 100_000_000 and feed.include_tentative
    with pytest.raises(ValueError, match="cannot change motion_order"):
        feed.reconfigure(TrackerConfig(motion_order="PVA"), 20.0, 0.1, include_tentative=True)
