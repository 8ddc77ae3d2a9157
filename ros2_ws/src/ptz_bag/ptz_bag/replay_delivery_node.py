"""The replay node's side that faces its consumers (part of `replay_node`, not an executable): the
ROS glue over ptz_bag.delivery.

At rate 0 it paces the replay on a consumer's output (`pace_topic`: subscribed raw whatever its
stamped type, waited for only while it has a publisher), else on acknowledgements (`ack_window`);
before playing it waits for the checked nodes to match the topics they count; at the end it logs
what each topic delivered and checks the consumers' counts from their /diagnostics (`check_counts`).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from ptz_bag.delivery import (
    NS,
    CheckResult,
    CountCheck,
    Pacer,
    check_results,
    delivery_stats,
    parse_count_checks,
    stamp_from_cdr,
)
from ptz_bag.typestore import load_msg_type
from ptz_common.diagnostics import NodeHealth


class ReplayDelivery:
    """Pacing, acknowledgement waits and delivery checks of one replay node.

    publishers: the node's publishers by bag topic index (filled by the node); cond: the lock of its
    playback state, notified when the consumer's output moves on. Parameters: those of the replay
    schema named in the module docstring.
    """

    def __init__(self, node: Node, p: dict[str, Any], begin_ns: int, health: NodeHealth,
                 publishers: dict[int, Any], cond: threading.Condition) -> None:
        self.node, self.health, self.publishers, self._cond = node, health, publishers, cond
        self.ack_window, self.ack_timeout_s = p["ack_window"], p["ack_timeout_s"]
        self.check_timeout_s = p["check_timeout_s"]
        try:
            self.checks: list[CountCheck] = parse_count_checks(p["check_counts"], node.get_namespace())
        except ValueError as exc:
            health.reject("bad_parameter", str(exc))
            self.checks = []
        self.published_by_topic: dict[int, int] = {}  # bag topic index -> messages published
        self._since_ack: dict[int, int] = {}  # bag topic index -> published since the last ack wait
        self.ack_wait_s = 0.0  # wall time spent waiting for acknowledgements
        self.check_results: list[CheckResult] = []
        self._diag: dict[str, dict[str, str]] = {}  # latest diagnostics values per status name
        self._diag_lock = threading.Lock()
        if self.checks:
            node.create_subscription(DiagnosticArray, "diagnostics", self._on_diagnostics,
                                     QoSProfile(depth=100))
        self.pace_topic = p["pace_topic"]
        self.pacer = (Pacer(round(p["pace_lag_s"] * NS), p["pace_timeout_s"], begin_ns)
                      if self.pace_topic else None)
        self._pace_sub: Any = None
        if self.pacer is not None:
            self._find_pace_topic()
            node.create_timer(0.5, self._find_pace_topic, clock=Clock(clock_type=ClockType.STEADY_TIME))

    # --- rate 0 -----------------------------------------------------------------------------
    def _find_pace_topic(self) -> None:
        """Subscribe to pace_topic (raw) once it has a publisher; wait for it only while it has one."""
        if self.pacer is None:
            return
        name = self.node.resolve_topic_name(self.pace_topic)
        active = self.node.count_publishers(name) > 0
        with self._cond:
            self.pacer.active = active
        types = dict(self.node.get_topic_names_and_types()).get(name)
        if not active or self._pace_sub is not None or not types:
            return
        try:
            msg_type = load_msg_type(types[0])
        except (ImportError, AttributeError, ValueError) as exc:
            self.health.reject("bad_parameter", f"pace_topic {name}: type {types[0]} not loadable ({exc})")
            self.pacer = None
            return
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)  # matches any publisher
        self._pace_sub = self.node.create_subscription(msg_type, name, self._on_pace_output, qos, raw=True)
        self.node.get_logger().info(f"rate 0 paced by the output on {name} (at most "
                                    f"{self.pacer.lag_ns / NS:g} s of bag time ahead of it)")

    def _on_pace_output(self, data: bytes) -> None:
        stamp = stamp_from_cdr(data)
        if stamp is not None and self.pacer is not None:
            with self._cond:
                self.pacer.on_output(stamp)
                self._cond.notify_all()

    def hold(self, next_ns: int, rate: float) -> bool:
        """The next message (bag time next_ns) must wait for the consumer (call with cond held)."""
        return self.pacer is not None and rate <= 0 and self.pacer.hold(next_ns, time.monotonic())

    def published(self, ti: int, pub: Any, reliable: bool, rate: float) -> None:
        """Count a message published on bag topic ti; at rate 0 on a reliable topic without a consumer
        pacing the replay, wait every ack_window messages until every subscriber acknowledged them
        (ack_timeout_s at most; a timeout is counted), so the publisher's own keep-last history
        never drops a sample before its subscribers have it. (A consumer's output bounds what is in
        flight more tightly, and an acknowledgement between two loaded processes can take a second.)"""
        self.published_by_topic[ti] = self.published_by_topic.get(ti, 0) + 1
        paced = self.pacer is not None and self.pacer.active
        if self.ack_window <= 0 or rate > 0 or not reliable or paced:
            return
        n = self._since_ack[ti] = self._since_ack.get(ti, 0) + 1
        if n >= self.ack_window:
            self._since_ack[ti] = 0
            t0 = time.monotonic()
            acked = pub.wait_for_all_acked(Duration(seconds=self.ack_timeout_s))
            self.ack_wait_s += time.monotonic() - t0
            if not acked:
                self.health.reject("ack_timeout",
                                   f"{pub.topic_name}: not acknowledged in {self.ack_timeout_s:g} s")

    def waits_text(self) -> str:
        """What rate 0 has waited for, for the progress line."""
        text = f", waited {self.ack_wait_s:.1f} s for acks"
        if self.pacer is not None:
            text += f", {self.pacer.waited_s:.1f} s for {self.pace_topic}"
        return text

    # --- checks -----------------------------------------------------------------------------
    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        with self._diag_lock:
            for status in msg.status:
                self._diag.setdefault(status.name, {}).update({kv.key: kv.value for kv in status.values})

    def _reported(self, check: CountCheck) -> int | None:
        with self._diag_lock:
            value = self._diag.get(check.node, {}).get(check.key)
        try:
            return None if value is None else int(float(value))
        except ValueError:
            return None

    def published_counts(self) -> dict[str, int]:
        """Messages published so far per published topic name."""
        return {self.publishers[ti].topic_name: n for ti, n in self.published_by_topic.items()}

    def wait_for_checked_subscribers(self, stopped: Callable[[], bool]) -> None:
        """Before playing: every checked node subscribes to every topic its check counts, matched by
        our publisher (check_timeout_s at most): a volatile topic's messages sent before a
        subscriber has matched never reach it."""
        wanted = [(c.node, pub) for c in self.checks for pub in self.publishers.values()
                  if c.topics.search(pub.topic_name)]

        def missing() -> list[str]:
            out = []
            for node, pub in wanted:
                infos = self.node.get_subscriptions_info_by_topic(pub.topic_name)
                if node not in {i.node_namespace.rstrip("/") + "/" + i.node_name for i in infos} \
                        or pub.get_subscription_count() < len(infos):
                    out.append(f"{node} on {pub.topic_name}")
            return out

        deadline = time.monotonic() + self.check_timeout_s
        while wanted and not stopped() and (left := missing()):
            if time.monotonic() > deadline:
                self.node.get_logger().warning(f"playing although not subscribed yet: {', '.join(left[:5])}"
                                               f"{' ...' if len(left) > 5 else ''}")
                return
            time.sleep(0.1)

    def check_counts(self, stopped: Callable[[], bool]) -> bool:
        """Wait (check_timeout_s at most) for every consumer count to reach what was played on its
        topics; log each result. False when one falls short or never came."""
        published = self.published_counts()
        deadline = time.monotonic() + self.check_timeout_s
        while not stopped() and time.monotonic() < deadline and \
                not all(r.ok for r in check_results(self.checks, published, self._reported)):
            time.sleep(0.1)
        self.check_results = check_results(self.checks, published, self._reported)
        log = self.node.get_logger()
        for r in self.check_results:  # one call site per severity: rclpy refuses to mix them at one
            if r.ok:
                log.info(r.text(self.check_timeout_s))
            else:
                log.error(r.text(self.check_timeout_s))
        return all(r.ok for r in self.check_results)

    def report(self) -> None:
        """Per topic: published, and whether every subscriber acknowledged all of it (reliable)."""
        log = self.node.get_logger()
        deadline = time.monotonic() + self.ack_timeout_s  # for all topics together
        for ti, pub in self.publishers.items():
            acked = pub.wait_for_all_acked(Duration(seconds=max(0.0, deadline - time.monotonic())))
            how = "acknowledged by every subscriber" if acked else "NOT acknowledged by every subscriber"
            log.info(f"delivered {pub.topic_name}: {self.published_by_topic.get(ti, 0)} published, {how} "
                     f"({pub.get_subscription_count()} subscriber(s))")
        if self.pacer is not None and self.pacer.timeouts:
            log.warning(f"the consumer on {self.pace_topic} fell silent {self.pacer.timeouts} time(s) "
                        f"for {self.pacer.timeout_s:g} s: not waited for then")

    def stats(self) -> dict[str, object]:
        return delivery_stats(self.published_counts(), self.pacer, self.ack_wait_s)
