"""The tracker node's deterministic input order (ptz_tracking.feed): reorder buffer and publish grid."""

from __future__ import annotations

import numpy as np
import pytest

from ptz_tracking.feed import KIND_FRAME, KIND_GPS, OrderedFeed, PublishGrid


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


def test_overflow_drops_the_oldest_and_counts():
    feed = OrderedFeed(max_items=3)
    for t in (5, 1, 4, 2):
        feed.push(t, KIND_FRAME, "cam1", t)
    assert feed.overflowed == 1 and feed.pop_until(10) == [2, 4, 5]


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
