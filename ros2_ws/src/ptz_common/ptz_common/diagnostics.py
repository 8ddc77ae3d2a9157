"""Input-health bookkeeping: count rejected input by kind, log once per kind, publish diagnostics, and a
heartbeat the orchestrator's watchdog follows."""

from __future__ import annotations

import time
from collections.abc import Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile


class NodeHealth:
    """Counts rejections and events of one node and publishes them on ``diagnostics``.

    The topic is relative, so it moves with the node's namespace (a network in NS reports on
    NS/diagnostics); a camera driver in NS/<camera_id> passes its network's absolute name.

    `reject(kind, detail)` logs a warning at most once per kind per `log_period_s` (with the number of
    further rejections since the last log) and never raises, so a node survives any bad input.

    Heartbeat: the message goes out every `period_s` of wall (steady) time, whatever the node's clock
    does (a sim clock held or stopped, a node idle without input), with `heartbeat` (1, 2, 3, ... per
    message of this process) and `stamp_s` (the node's clock); a node whose executor is frozen or stuck
    in a callback falls silent, which is what the orchestrator's watchdog restarts it for.
    """

    def __init__(self, node: Node, name: str | None = None, period_s: float = 1.0,
                 log_period_s: float = 10.0, hardware_id: str = "", topic: str = "diagnostics") -> None:
        self._node = node
        self.name = name or node.get_fully_qualified_name()
        self.hardware_id = hardware_id
        self.rejections: dict[str, int] = {}
        self.counters: dict[str, int] = {}
        self.values: dict[str, str] = {}
        self._last_log: dict[str, float] = {}
        self._unlogged: dict[str, int] = {}
        self._log_period_s = log_period_s
        self._rejections_at_last_publish = 0
        self._pub = node.create_publisher(DiagnosticArray, topic, QoSProfile(depth=10))
        self._extra: list[Callable[[], dict[str, object]]] = []
        self.heartbeat = 0
        steady = Clock(clock_type=ClockType.STEADY_TIME) if period_s > 0 else None
        self._timer = node.create_timer(period_s, self.publish, clock=steady) if steady else None

    def reject(self, kind: str, detail: str = "") -> None:
        """Count one rejected input of `kind`; warn once per kind per log period."""
        self.rejections[kind] = self.rejections.get(kind, 0) + 1
        now = time.monotonic()
        last = self._last_log.get(kind)
        if last is None or now - last >= self._log_period_s:
            more = self._unlogged.pop(kind, 0)
            extra = f" (+{more} more since the last report)" if more else ""
            self._node.get_logger().warning(f"rejected input [{kind}]: {detail}{extra}")
            self._last_log[kind] = now
        else:
            self._unlogged[kind] = self._unlogged.get(kind, 0) + 1

    def count(self, key: str, n: int = 1) -> None:
        """Count an ordinary event (messages in, cycles run, ...)."""
        self.counters[key] = self.counters.get(key, 0) + n

    def set_value(self, key: str, value: object) -> None:
        """Report a current value (cycle time, mode, ...) in the next diagnostics message."""
        self.values[key] = str(value)

    def add_provider(self, provider: Callable[[], dict[str, object]]) -> None:
        """Add a callable whose key/values are merged into each diagnostics message."""
        self._extra.append(provider)

    @property
    def total_rejections(self) -> int:
        return sum(self.rejections.values())

    def status(self) -> DiagnosticStatus:
        """The current DiagnosticStatus: WARN when input was rejected since the last publish."""
        total = self.total_rejections
        level = DiagnosticStatus.OK
        message = "ok"
        if total > self._rejections_at_last_publish:
            level = DiagnosticStatus.WARN
            message = f"rejected {total - self._rejections_at_last_publish} inputs in the last period"
        values = [KeyValue(key=f"rejected.{k}", value=str(v)) for k, v in sorted(self.rejections.items())]
        values += [KeyValue(key=f"count.{k}", value=str(v)) for k, v in sorted(self.counters.items())]
        values += [KeyValue(key=k, value=v) for k, v in sorted(self.values.items())]
        for provider in self._extra:
            values += [KeyValue(key=str(k), value=str(v)) for k, v in provider().items()]
        return DiagnosticStatus(level=level, name=self.name, message=message,
                                hardware_id=self.hardware_id, values=values)

    def publish(self) -> None:
        """Publish one DiagnosticArray now (one heartbeat)."""
        msg = DiagnosticArray()
        now = self._node.get_clock().now()
        msg.header.stamp = now.to_msg()
        self.heartbeat += 1
        status = self.status()
        status.values += [KeyValue(key="heartbeat", value=str(self.heartbeat)),
                          KeyValue(key="stamp_s", value=f"{now.nanoseconds * 1e-9:.3f}")]
        msg.status = [status]
        self._rejections_at_last_publish = self.total_rejections
        self._pub.publish(msg)
