"""ptz_common's helpers on their own: stamp and covariance conversions, and NodeHealth's counting,
throttled logging and diagnostics status (on a stand-in node: no ROS graph needed)."""

from __future__ import annotations

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus

from ptz_common.conversions import (
    matrix_to_row_major,
    ns_to_stamp,
    row_major_to_matrix,
    s_to_stamp,
    stamp_to_ns,
    stamp_to_s,
)
from ptz_common.diagnostics import NodeHealth


def test_stamps_round_trip_to_the_nanosecond():
    assert stamp_to_ns(ns_to_stamp(12_345_678_901)) == 12_345_678_901
    stamp = s_to_stamp(3.25)
    assert (stamp.sec, stamp.nanosec) == (3, 250_000_000)
    assert stamp_to_s(Time(sec=7, nanosec=500_000_000)) == 7.5


def test_a_negative_time_is_clamped_to_zero():
    stamp = ns_to_stamp(-5)
    assert (stamp.sec, stamp.nanosec) == (0, 0)


def test_covariances_flatten_row_major_and_back():
    m = np.arange(9.0).reshape(3, 3)
    flat = matrix_to_row_major(m)
    assert flat == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
    assert np.array_equal(row_major_to_matrix(flat, 3), m)
    with pytest.raises(ValueError, match="expected 9"):
        row_major_to_matrix(flat[:-1], 3)


class _Logger:
    def __init__(self) -> None:
        self.warnings: list[str] = []

    def warning(self, text: str) -> None:
        self.warnings.append(text)


class _Publisher:
    def __init__(self) -> None:
        self.sent: list[object] = []

    def publish(self, msg: object) -> None:
        self.sent.append(msg)


class _Clock:
    nanoseconds = 1_000_000_000

    def now(self) -> _Clock:
        return self

    def to_msg(self) -> Time:
        return Time(sec=1)


class _Node:
    """The slice of rclpy.node.Node that NodeHealth uses."""

    def __init__(self) -> None:
        self.logger = _Logger()
        self.publisher = _Publisher()

    def get_fully_qualified_name(self) -> str:
        return "/probe"

    def create_publisher(self, *args: object) -> _Publisher:
        return self.publisher

    def get_logger(self) -> _Logger:
        return self.logger

    def get_clock(self) -> _Clock:
        return _Clock()


def test_rejections_are_counted_every_time_and_logged_once_per_period():
    node = _Node()
    health = NodeHealth(node, period_s=0.0, log_period_s=3600.0)
    for _ in range(3):
        health.reject("nan_pose", "pan is NaN")
    health.reject("stale", "2 s old")
    assert health.rejections == {"nan_pose": 3, "stale": 1} and health.total_rejections == 4
    logged = [w.split("]")[0] for w in node.logger.warnings]
    assert logged == ["rejected input [nan_pose", "rejected input [stale"]


def test_the_status_warns_only_for_rejections_since_the_last_publish():
    node = _Node()
    health = NodeHealth(node, period_s=0.0)
    health.count("frames", 2)
    health.set_value("cycle_ms", 12)
    health.reject("bad_frame")
    status = health.status()
    assert status.level == DiagnosticStatus.WARN and status.name == "/probe"
    assert {kv.key: kv.value for kv in status.values} == {
        "rejected.bad_frame": "1", "count.frames": "2", "cycle_ms": "12"}
    health.publish()
    assert len(node.publisher.sent) == 1
    assert health.status().level == DiagnosticStatus.OK
    sent = {kv.key: kv.value for kv in node.publisher.sent[0].status[0].values}
    assert (sent["heartbeat"], sent["stamp_s"]) == ("1", "1.000")  # and one heartbeat per message
    health.publish()
    assert {kv.key: kv.value for kv in node.publisher.sent[1].status[0].values}["heartbeat"] == "2"
