"""ROS-free part of a replay that never drops silently: at rate 0 it paces itself on a consumer's
output (Pacer), and at the end it checks the consumers' own counts against what it played
(CountCheck, check_results) and says per topic what it delivered."""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass

NS = 1_000_000_000


def stamp_from_cdr(data: bytes) -> int | None:
    """header.stamp (ns) of a CDR message whose first field is a std_msgs/Header (or a Time), e.g. a
    TrackArray; None when the bytes are too short or not little-endian CDR."""
    if len(data) < 12 or data[:2] != b"\x00\x01":  # encapsulation CDR_LE (what rmw publishes)
        return None
    sec = int.from_bytes(data[4:8], "little", signed=True)
    nanosec = int.from_bytes(data[8:12], "little")
    return sec * NS + nanosec if sec >= 0 and nanosec < NS else None


class Pacer:
    """At rate 0, hold the next message back while a consumer's output (its latest header stamp on
    a topic, e.g. the tracker's /tracks) is more than `lag_ns` of bag time behind it.

    Why: a reliable keep-last subscriber acknowledges a sample once it is in its queue, not once its
    node took it, so acknowledgements alone let a fast replay overwrite the queue of a slow node;
    the consumer's own output says how far it has really got. A consumer that falls silent for
    `timeout_s` (wall) is not waited for until it publishes again (counted in `timeouts`); while
    `active` is False (no consumer), nothing is held. Before the consumer's first output the
    reference is `start_ns` (the playback's start): the first `lag_ns` of bag time go out, so a
    consumer whose output follows its input gets input to answer.
    """

    def __init__(self, lag_ns: int, timeout_s: float, start_ns: int = 0) -> None:
        self.lag_ns = lag_ns
        self.timeout_s = timeout_s
        self.start_ns = start_ns
        self.latest_ns: int | None = None  # the consumer's latest output stamp
        self.active = True  # the consumer exists (its output topic has a publisher)
        self.timeouts = 0
        self.waited_s = 0.0  # wall time spent held back
        self._given_up = False
        self._since: float | None = None  # wall s the current hold began

    def on_output(self, stamp_ns: int) -> None:
        self.latest_ns = stamp_ns if self.latest_ns is None else max(self.latest_ns, stamp_ns)
        self._given_up = False

    def hold(self, next_ns: int, now_s: float) -> bool:
        """Whether the message at bag time next_ns must wait (now_s: wall monotonic seconds)."""
        reference = self.start_ns if self.latest_ns is None else self.latest_ns
        if not self.active or self._given_up or next_ns - reference <= self.lag_ns:
            if self._since is not None:
                self.waited_s += now_s - self._since
            self._since = None
            return False
        if self._since is None:
            self._since = now_s
        elif now_s - self._since >= self.timeout_s:
            self.timeouts += 1
            self._given_up = True
            self.waited_s += now_s - self._since
            self._since = None
            return False
        return True


@dataclass(frozen=True)
class CountCheck:
    """After playing, a node's diagnostics counter must reach the messages played on some topics:
    'NODE KEY REGEX', e.g. 'tracker count.detection_arrays /detections$' (NODE relative to the
    replay's namespace unless absolute; REGEX searched in the published topic names)."""

    node: str
    key: str
    topics: re.Pattern[str]

    def expected(self, published: dict[str, int]) -> int:
        return sum(n for topic, n in published.items() if self.topics.search(topic))


def parse_count_checks(items: Iterable[str], namespace: str = "/") -> list[CountCheck]:
    """'NODE KEY REGEX' strings -> CountChecks (NODE made absolute in `namespace`); ValueError on a
    malformed item."""
    out = []
    for item in items:
        if not item.strip():
            continue
        parts = item.split(None, 2)
        if len(parts) != 3:
            raise ValueError(f"check {item!r} is not 'NODE KEY TOPIC_REGEX'")
        node, key, rx = parts
        if not node.startswith("/"):
            node = namespace.rstrip("/") + "/" + node
        try:
            out.append(CountCheck(node, key, re.compile(rx)))
        except re.error as exc:
            raise ValueError(f"check {item!r}: bad regex ({exc})") from None
    return out


@dataclass(frozen=True)
class CheckResult:
    """One CountCheck at the end: what was played on its topics, what its node reported (None: no
    report)."""

    check: CountCheck
    expected: int
    reported: int | None

    @property
    def ok(self) -> bool:
        """Every message played reached the node; nothing played needs no report (a node counts a kind
        of input from its first one: a bag without GPS gives a tracker no count.gps_fixes)."""
        return self.expected == 0 or (self.reported is not None and self.reported >= self.expected)

    def text(self, timeout_s: float) -> str:
        c = self.check
        if self.expected == 0:
            return f"delivery check: {c.node} {c.key}: nothing played on its topics: ok"
        if self.reported is None:
            return (f"delivery check: no {c.key} from {c.node} in /diagnostics within {timeout_s:g} s "
                    f"(expected {self.expected})")
        if self.reported < self.expected:
            return (f"delivery check: {c.node} {c.key} = {self.reported}, but {self.expected} messages "
                    f"were played on its topics ({self.expected - self.reported} not received)")
        return f"delivery check: {c.node} {c.key} = {self.reported} of {self.expected} played: ok"


def check_results(checks: Iterable[CountCheck], published: dict[str, int],
                  reported: Callable[[CountCheck], int | None]) -> list[CheckResult]:
    """Each check against `published` (topic -> messages played) and its node's `reported` value."""
    return [CheckResult(c, c.expected(published), reported(c)) for c in checks]


def delivery_stats(published: dict[str, int], pacer: Pacer | None, ack_wait_s: float) -> dict[str, object]:
    """The replay's /diagnostics values of delivery: published.<topic>, the waits of rate 0."""
    stats: dict[str, object] = {"ack_wait_s": round(ack_wait_s, 3)}
    if pacer is not None:
        stats.update({"pace_timeouts": pacer.timeouts, "pace_wait_s": round(pacer.waited_s, 3)})
    stats.update({f"published.{topic}": n for topic, n in sorted(published.items())})
    return stats
