"""Recorder node: writes chosen topics as raw CDR to a Jazzy rosbag2 bag (metadata v9, MCAP).

Topics by exact names, a regex, or all; new topics are discovered periodically. Each topic is
subscribed raw (`raw=True`, no deserialisation) with a QoS compatible with every publisher found, and
its real offered QoS profiles (node.get_publishers_info_by_topic) go into the bag's metadata, so a
replay re-offers them (latched topics stay latched). The scenario and any custom key=value pairs are
stored in metadata custom_data. Splits by size or duration on request. The bag is crash-safe
(ptz_bag.recording): a SIGKILL loses at most the last flush_period_s. Never loses messages silently:
a message is counted lost once (per topic the larger of the middleware's message-lost events and
the publisher's sequence-number gaps, which see the same losses, plus write failures and messages
that waited in vain for a first /clock), in /diagnostics (`count.lost`), in recorder.yaml, in the
last line of the log (`lost N messages`) and in the exit code (3). At close, every message still
queued on a subscription is taken and written first (diagnostics `drained_at_close`). The process
(main()) stops on SIGINT/SIGTERM between two callbacks, never with an exception inside a bag write.
Restarted into its bag (resume), it continues it in a new split.
"""

from __future__ import annotations

import functools
import threading
import time
from collections import deque
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ptz_bag.qos import QosSpec
from ptz_bag.recording import SplitBagWriter, TopicFilter, to_rosbags_qos
from ptz_bag.replay_node import run_bag_node
from ptz_bag.typestore import TypeCatalog, load_msg_type
from ptz_common.diagnostics import NodeHealth
from ptz_common.drain import take_queued
from ptz_common.params import declare_params
from ptz_core.parameters import load_schema

_INFINITE_NS = 2**62
EXIT_LOST = 3  # exit code of a run that ended cleanly but lost messages (1: the recorder failed)


def _ns(duration: Any) -> int | None:
    ns = int(getattr(duration, "nanoseconds", 0))
    return None if ns <= 0 or ns >= _INFINITE_NS else ns


def spec_from_profile(q: QoSProfile) -> QosSpec:
    """An rclpy QoSProfile (as a publisher offers it) -> QosSpec."""

    def name(policy: Any, default: str) -> str:
        n = getattr(policy, "name", "") or default
        return n.lower()

    return QosSpec(
        history=name(q.history, "keep_last"),
        depth=int(q.depth),
        reliability=name(q.reliability, "reliable"),
        durability=name(q.durability, "volatile"),
        deadline_ns=_ns(q.deadline),
        lifespan_ns=_ns(q.lifespan),
        liveliness=name(q.liveliness, "system_default"),
        liveliness_lease_ns=_ns(q.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(q.avoid_ros_namespace_conventions),
    )


def subscription_qos(offers: list[QosSpec], depth: int) -> QoSProfile:
    """A request every offer satisfies: reliable/transient_local only when all publishers offer it.

    depth 0 = KEEP_ALL: with reliable publishers the middleware then holds samples back (flow
    control) instead of overwriting the oldest when the recorder falls behind.
    """
    reliable = bool(offers) and all(o.reliability == "reliable" for o in offers)
    latched = bool(offers) and all(o.durability == "transient_local" for o in offers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if depth == 0 else HistoryPolicy.KEEP_LAST,
        depth=max(depth, 1),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


EARLY_KEEP_S = 10.0  # messages received this long (wall) before the first /clock are kept (written at it)
# ... and those of latched (transient_local) topics whatever their age: a state, not a moment


class RecordNode(Node):
    """Records topics to a bag; see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("record", **kwargs)
        self.health = h = NodeHealth(self, period_s=1.0)
        p = declare_params(self, load_schema("ptz_bag", "record"), h)
        names, regex, all_topics = [t for t in p["topics"] if t], p["topics_regex"], p["all_topics"]
        exclude, include_hidden = p["exclude_regex"], p["include_hidden"]
        self.depth = p["queue_depth"]
        try:
            self.filter = TopicFilter(names, regex, all_topics, exclude, include_hidden)
        except Exception as exc:  # noqa: BLE001 - a bad regex must not kill the node
            h.reject("bad_parameter", f"topic regex: {exc}")
            self.filter = TopicFilter(names, "", all_topics, "", include_hidden)
        if not (names or regex or all_topics):
            self.get_logger().warning(
                "no topics chosen (topics, topics_regex or all_topics): recording nothing"
            )
        custom_data = {}
        if p["scenario"]:
            custom_data["scenario"] = p["scenario"]
        for item in (c for c in p["custom_data"] if c):
            k, sep, v = item.partition("=")
            if not sep or not k:
                h.reject("bad_parameter", f"custom_data item {item!r} is not key=value")
                continue
            custom_data[k.strip()] = v
        path = Path(p["output"]) if p["output"] else Path(f"record_{datetime.now(UTC):%Y%m%d_%H%M%S}")
        self.writer = SplitBagWriter(
            path.expanduser(),
            max_bytes=p["max_bag_size_bytes"],
            max_duration_ns=round(p["max_bag_duration_s"] * 1e9),
            custom_data=custom_data,
            resume=p["resume"],
            flush_period_s=p["flush_period_s"],
            fsync_period_s=p["fsync_period_s"],
        )
        if self.writer.resumed is not None:
            r = self.writer.resumed
            fixed = ", ".join(f"{f.name} ({f.messages} messages)" for f in r.rewritten) or "none"
            self.get_logger().warning(
                f"continuing bag {path} in a new split (split {self.writer.split_index}): it held "
                f"{r.messages} messages; unfinished splits given their summary: {fixed}")
        self.catalog = TypeCatalog()
        self.subs: dict[str, Any] = {}
        self.ignored: dict[str, str] = {}
        self.lost_events: dict[str, int] = {}
        self.seq_gaps: dict[str, int] = {}
        self.write_errors = 0
        self.unclocked = 0  # messages still waiting for a first /clock that never came, at close
        self.drain_max = 10_000  # messages taken per callback beyond the first
        self.drained = 0  # messages taken by draining (not through the executor)
        self.drained_at_close = 0  # messages still queued at close, taken and written by close()
        self.close_drain_max = 100_000  # per topic; beyond that close() stops draining and reports it
        self.undrained: list[str] = []  # topics that still had messages queued after close_drain_max
        # One lock for discovery, message callbacks and close: an in-process node may be closed from
        # another thread than the executor's.
        self._lock = threading.RLock()
        self._last_seq: dict[str, int] = {}
        self._single_pub: set[str] = set()
        self._latched: set[str] = set()  # topics subscribed transient_local
        self.received = 0
        self.before_clock = 0  # messages received on use_sim_time before the first /clock (skipped)
        self._early: deque = deque()  # (monotonic s, topic, data, info) received before the first /clock
        h.add_provider(self._stats)
        self._discover()
        # steady clock: on use_sim_time, topics must be found before the first /clock (a sim-clock
        # timer would first fire after the clock has run and miss the start of the data)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p["discovery_period_s"], self._discover, clock=steady)
        # the chunk being filled reaches the file within flush_period_s even when no message comes
        self.create_timer(max(p["flush_period_s"] / 2, 0.02), self._flush, clock=steady)
        self.get_logger().info(f"recording to {self.writer.path}")

    # --- discovery --------------------------------------------------------------------------
    def _discover(self) -> None:
        with self._lock:
            if not self.writer.closed:
                self._discover_locked()

    def _discover_locked(self) -> None:
        for topic in self.subs:
            if self.count_publishers(topic) == 1:
                self._single_pub.add(topic)
            else:
                self._single_pub.discard(topic)
                self._last_seq.pop(topic, None)
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subs or topic in self.ignored or not self.filter.wants(topic):
                continue
            if len(types) != 1:
                self.get_logger().warning(f"topic {topic} has several types {types}; recording {types[0]}")
            msgtype = types[0]
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue  # subscribers only so far; look again next period
            offers = [spec_from_profile(i.qos_profile) for i in infos]
            try:
                msg_cls = load_msg_type(msgtype)
                msgdef, rihs01 = self.catalog.definition(msgtype)
            except Exception as exc:  # noqa: BLE001 - an unknown type is skipped, never fatal
                self.ignored[topic] = f"type {msgtype} unavailable ({exc})"
                self.get_logger().warning(f"not recording {topic}: type {msgtype} unavailable ({exc})")
                self.health.count("skipped_topics")
                continue
            self.writer.add_topic(topic, msgtype, msgdef, rihs01, [to_rosbags_qos(o) for o in offers])
            events = SubscriptionEventCallbacks(message_lost=functools.partial(self._on_lost, topic))
            qos = subscription_qos(offers, self.depth)
            if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL:
                self._latched.add(topic)
            self.subs[topic] = self.create_subscription(
                msg_cls,
                topic,
                functools.partial(self._on_msg_and_drain, topic),  # (data, MessageInfo): rclpy passes both
                qos,
                raw=True,
                event_callbacks=events,
            )
            if len(infos) == 1:
                self._single_pub.add(topic)
            self.get_logger().info(f"recording {topic} [{msgtype}] from {len(infos)} publisher(s)")

    def _flush(self) -> None:
        with self._lock:
            if not self.writer.closed:
                try:
                    self.writer.flush_if_due()
                except Exception as exc:  # noqa: BLE001 - e.g. disk full: counted, the recording goes on
                    self.health.reject("flush_failed", repr(exc))

    # --- messages ---------------------------------------------------------------------------
    def _on_msg_and_drain(self, topic: str, data: bytes, info: Any) -> None:
        """Handle one message, then take what else is queued on that subscription right away.

        rclpy's executor adds an overhead to every callback; taking queued messages directly (as the
        executor itself does, `handle.take_message`) lets a burst be written without that overhead,
        so the middleware queue does not overflow (which would lose messages).
        """
        with self._lock:
            self._on_msg_and_drain_locked(topic, data, info)

    def _on_msg_and_drain_locked(self, topic: str, data: bytes, info: Any) -> None:
        self._on_msg(topic, data, info)
        sub = self.subs.get(topic)
        if sub is None:
            return
        for data, info in take_queued(sub, self.drain_max, self.health, topic):
            self.drained += 1
            self._on_msg(topic, data, info)

    def _on_msg(self, topic: str, data: bytes, info: Any) -> None:
        t_ns = self.get_clock().now().nanoseconds
        self.received += 1
        if t_ns == 0:
            # On use_sim_time before the first /clock the node clock reads 0: such a message has no
            # place of its own on the bag's time line. Those received in the last EARLY_KEEP_S (wall)
            # before the first /clock, and latched ones (e.g. /tf_static), are written at its time (the
            # nodes that got the first /clock a moment before this one already publish on it); older
            # ones are skipped and reported.
            self._early.append((time.monotonic(), topic, data, info))
            return
        if self._early:
            self._flush_early(t_ns)
        self._write(topic, t_ns, data, info)

    def _flush_early(self, t_ns: int) -> None:
        keep_from = time.monotonic() - EARLY_KEEP_S
        early, self._early = self._early, deque()
        for mono, topic, data, info in early:
            if mono < keep_from and topic not in self._latched:
                self.before_clock += 1
                self.health.reject("before_clock", f"{topic}: received before the first /clock; not recorded")
            else:
                self.health.count("written_at_first_clock")
                self._write(topic, t_ns, data, info)

    def _write(self, topic: str, t_ns: int, data: bytes, info: Any) -> None:
        # Sequence numbers are per publisher and rclpy gives no publisher id, so gaps are only
        # meaningful on topics with a single publisher (checked at each discovery period).
        seq = info.get("publication_sequence_number", 0) if isinstance(info, dict) else 0
        if topic in self._single_pub and isinstance(seq, int) and 0 < seq < 2**63:
            last = self._last_seq.get(topic)
            if last is not None and seq > last + 1:
                self.seq_gaps[topic] = self.seq_gaps.get(topic, 0) + (seq - last - 1)
                self.health.reject("dropped", f"{topic}: {seq - last - 1} messages missed (sequence gap)")
            self._last_seq[topic] = seq
        try:
            self.writer.write(topic, t_ns, data)
        except Exception as exc:  # noqa: BLE001 - counted and reported, the recording goes on
            self.write_errors += 1
            self.health.reject("write_failed", f"{topic}: {exc!r}")

    def _on_lost(self, topic: str, info: Any) -> None:
        n = int(getattr(info, "total_count_change", 1) or 1)
        self.lost_events[topic] = self.lost_events.get(topic, 0) + n
        self.health.reject("dropped", f"{topic}: middleware reports {n} lost message(s)")

    @property
    def lost(self) -> int:
        """Messages known lost, each counted once: per topic the larger of the middleware's
        message-lost events and the sequence gaps (on a single-publisher topic both see the same lost
        samples; neither sees all of them always: the gaps miss a lost tail, the events losses in the
        subscription's own queue), plus write failures and the messages still waiting at close for a
        first /clock that never came."""
        topics = set(self.lost_events) | set(self.seq_gaps)
        per_topic = sum(max(self.lost_events.get(t, 0), self.seq_gaps.get(t, 0)) for t in topics)
        return per_topic + self.write_errors + self.unclocked

    dropped = lost  # the name before issue 15

    @property
    def exit_code(self) -> int:
        """The process's exit code after a clean run: EXIT_LOST when messages were lost or left undrained."""
        return EXIT_LOST if self.lost or self.undrained else 0

    def _stats(self) -> dict[str, object]:
        with self._lock:
            return self._stats_locked()

    def _stats_locked(self) -> dict[str, object]:
        stats: dict[str, object] = {
            "recorded": self.writer.total,
            "topics": len(self.subs),
            "count.lost": self.lost,
            "skipped_before_clock": self.before_clock,
            "drained_at_close": self.drained_at_close,
            "files": self.writer.file_count,
            "path": str(self.writer.path),
        }
        stats.update({f"recorded.{t}": n for t, n in sorted(self.writer.counts.items())})
        return stats

    def _drain_at_close(self) -> None:
        """Take and write every message still queued on each subscription.

        Messages received after close() began are past the end of the recording: draining a topic
        stops at the first such message (written, as it is taken), so a busy publisher cannot hold
        the close up. More than close_drain_max queued messages on one topic are reported as lost.
        """
        end_ns = time.time_ns()
        for topic, sub in list(self.subs.items()):
            n, past_end = 0, False
            for data, info in take_queued(sub, self.close_drain_max, self.health, f"{topic} at close"):
                n += 1
                self.drained_at_close += 1
                self._on_msg(topic, data, info)
                received = info.get("received_timestamp") if isinstance(info, dict) else None
                if isinstance(received, int) and received > end_ns:
                    past_end = True
                    break
            if n >= self.close_drain_max and not past_end:
                self.health.reject(
                    "dropped",
                    f"{topic}: still more than {self.close_drain_max} messages queued at close; "
                    "the rest are not recorded",
                )
                self.undrained.append(topic)

    def close(self) -> None:
        """Write what is still queued, finish the bag (idempotent), report counts and drops."""
        with self._lock:
            self._close_locked()

    def _close_locked(self) -> None:
        if self.writer.closed:
            return
        self._drain_at_close()
        if self._early:  # the clock never came: received, never recorded
            self.unclocked = len(self._early)
            self._early.clear()
            self.get_logger().error(f"{self.unclocked} message(s) received while waiting for the first "
                                    "/clock (which never came) were not recorded")
        for s in list(self.subs.values()):
            self.destroy_subscription(s)
        path = self.writer.close({"lost": self.lost, "recorded": self.writer.total,
                                  "undrained_topics": list(self.undrained)})
        log = self.get_logger()
        log.info(
            f"bag {path}: {self.writer.total} messages on {len(self.writer.counts)} topics in "
            f"{len(self.writer.files)} file(s) ({self.drained_at_close} of them still queued at close)"
        )
        if self.lost:
            log.error(
                f"{self.lost} message(s) were lost: middleware {self.lost_events}, sequence gaps "
                f"{self.seq_gaps}, write failures {self.write_errors}"
            )
        if self.undrained:
            log.error(f"messages still queued at close were lost (more than {self.close_drain_max} "
                      f"on one topic): {self.undrained}")
        for topic, why in self.ignored.items():
            log.warning(f"topic {topic} was not recorded: {why}")
        # the last line, for the orchestrator's summary
        if self.lost:  # one call site per severity (rclpy refuses to mix them at one)
            log.error(f"lost {self.lost} messages")
        else:
            log.info("lost 0 messages")

    def destroy_node(self) -> None:
        try:
            self.close()
        finally:
            super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point (console script record_node); exit code EXIT_LOST (3) when messages were lost, 1
    when the recorder failed."""
    # stop_on_signal: Ctrl-C / SIGTERM end the spin between callbacks, so no KeyboardInterrupt lands
    # inside a bag write; destroy_node() then drains the subscriptions and closes the bag.
    return run_bag_node(RecordNode, args, stop_on_signal=True)


if __name__ == "__main__":
    raise SystemExit(main())
