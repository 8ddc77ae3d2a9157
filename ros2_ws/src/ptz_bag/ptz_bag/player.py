"""ROS-free playback logic: which messages to play (topics, window) and when (rate, pause, seek, loop).

Timing model: while playing, bag time advances as b(w) = b0 + rate * (w - w0), with an anchor
(w0 wall ns, b0 bag ns) reset on every resume / seek / rate change / loop, so inter-message gaps in
the bag are reproduced divided by `rate` without drift. rate == 0 means as fast as possible (every
message is due at once). Paused: bag time is frozen; `play_next` hands out exactly one message.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from ptz_core.names import move_namespace, normalize_namespace

from .reader import Bag

NS = 1_000_000_000


@dataclass
class PlaybackOptions:
    """What to play. Times in seconds relative to the bag start unless named `_ns` (bag clock)."""

    topics: list[str] = field(default_factory=list)  # exact names; empty + no regex = all topics
    topics_regex: str = ""
    exclude_topics: list[str] = field(default_factory=list)
    exclude_regex: str = ""
    remap: dict[str, str] = field(default_factory=dict)  # bag topic -> published topic
    namespace: str = ""  # non-empty: topics under bag_namespace are published under this one instead
    bag_namespace: str = "/"  # the namespace the bag was recorded in (custom_data 'namespace')
    start_offset_s: float = 0.0
    duration_s: float = 0.0  # 0 = to the end
    until_ns: int = 0  # 0 = no bag-time limit
    loop: bool = False
    rate: float = 1.0  # 0 = as fast as possible
    start_paused: bool = False


def parse_remaps(items: Iterable[str]) -> dict[str, str]:
    """'from:=to' (or 'from:to') strings -> dict; ValueError on a malformed item."""
    out = {}
    for item in items:
        if not item:
            continue
        sep = ":=" if ":=" in item else ":"
        src, _, dst = item.partition(sep)
        if not src or not dst:
            raise ValueError(f"remap {item!r} is not 'from:=to'")
        out[src.strip()] = dst.strip()
    return out


def recorded_namespace(bag: Bag) -> str:
    """The namespace a bag was recorded in (its custom_data 'namespace', as ./scripts/ptz record
    stores it), "/" when it does not say; ValueError when the recorded value is not a namespace."""
    return normalize_namespace(bag.custom_data.get("namespace", "/"))


def published_name(name: str, opts: PlaybackOptions) -> str:
    """The name a bag topic is published on: its remap, else moved from the bag's namespace to
    ``opts.namespace`` ("/a/cam1/detections" recorded in /a, namespace /b -> "/b/cam1/detections"),
    else unchanged."""
    if name in opts.remap:
        return opts.remap[name]
    return move_namespace(name, opts.bag_namespace, opts.namespace) if opts.namespace else name


def select_topics(bag: Bag, opts: PlaybackOptions) -> tuple[list[int], list[str]]:
    """Indices of topics to play, and notes about requested names that are not in the bag."""
    notes = []
    names = {t.name for t in bag.topics}
    inc_re = re.compile(opts.topics_regex) if opts.topics_regex else None
    exc_re = re.compile(opts.exclude_regex) if opts.exclude_regex else None
    for n in opts.topics:
        if n not in names:
            notes.append(f"requested topic {n} is not in the bag")
    chosen = []
    for t in bag.topics:
        included = (
            (not opts.topics and inc_re is None)
            or t.name in opts.topics
            or bool(inc_re and inc_re.search(t.name))
        )
        excluded = t.name in opts.exclude_topics or bool(exc_re and exc_re.search(t.name))
        if included and not excluded and t.unplayable is None:
            chosen.append(t.index)
    return chosen, notes


def plan_indices(bag: Bag, topic_indices: Iterable[int], opts: PlaybackOptions) -> np.ndarray:
    """Indices (into bag messages, time-ordered) of the messages to play: topics x time window."""
    topic_mask = np.zeros(max(len(bag.topics), 1), dtype=bool)
    topic_mask[list(topic_indices)] = True
    begin_ns, end_ns = window_ns(bag, opts)
    keep = topic_mask[bag.topic_index] & (bag.t_ns >= begin_ns)
    if end_ns is not None:
        keep &= bag.t_ns <= end_ns
    return np.flatnonzero(keep)


def window_ns(bag: Bag, opts: PlaybackOptions) -> tuple[int, int | None]:
    """Bag-time window [begin, end] (ns) of the playback; end None = to the bag end."""
    begin = bag.start_ns + round(opts.start_offset_s * NS)
    end = None
    if opts.duration_s > 0:
        end = begin + round(opts.duration_s * NS)
    if opts.until_ns > 0:
        end = opts.until_ns if end is None else min(end, opts.until_ns)
    return begin, end


class Player:
    """Scheduler over a fixed, time-ordered list of message times (ns); thread-unsafe, lock outside.

    t_ns: (K,) int64 bag times of the planned messages. `now_ns` is the wall clock (monotonic).
    """

    def __init__(
        self,
        t_ns: np.ndarray,
        *,
        rate: float = 1.0,
        loop: bool = False,
        paused: bool = False,
        begin_ns: int | None = None,
        now_ns: Callable[[], int] | None = None,
    ) -> None:
        self.t_ns = np.asarray(t_ns, dtype=np.int64)
        self._now = now_ns or time.monotonic_ns
        self.rate = float(rate)
        self.loop = loop
        self.paused = paused
        self.cursor = 0
        self.loops_done = 0
        self.begin_ns = int(begin_ns if begin_ns is not None else (self.t_ns[0] if len(self.t_ns) else 0))
        self._bag_anchor = self.begin_ns
        self._wall_anchor = self._now()

    # --- time -------------------------------------------------------------------------------
    def bag_now_ns(self) -> int:
        """Current bag time (frozen while paused; at the next message when rate is 0)."""
        if self.paused:
            return self._bag_anchor
        if self.rate <= 0:
            if self.cursor < len(self.t_ns):
                return max(self._bag_anchor, int(self.t_ns[self.cursor]))
            return self._bag_anchor
        return self._bag_anchor + int((self._now() - self._wall_anchor) * self.rate)

    def _reanchor(self, bag_ns: int) -> None:
        self._bag_anchor = int(bag_ns)
        self._wall_anchor = self._now()

    @property
    def anchor(self) -> tuple[int, int]:
        """(wall ns, bag ns) of the current timing anchor: message k is due at
        wall + (t_k - bag) / rate."""
        return self._wall_anchor, self._bag_anchor

    @property
    def finished(self) -> bool:
        return self.cursor >= len(self.t_ns) and not self.loop

    # --- scheduling -------------------------------------------------------------------------
    def wait_s(self) -> float | None:
        """Seconds until the next message is due (<= 0: due now); None when paused or finished."""
        if self.paused or len(self.t_ns) == 0:
            return None
        if self.cursor >= len(self.t_ns):
            if not self.loop:
                return None
            self._restart()
        if self.rate <= 0:
            return 0.0
        due_wall = self._wall_anchor + (int(self.t_ns[self.cursor]) - self._bag_anchor) / self.rate
        return (due_wall - self._now()) / NS

    def _restart(self) -> None:
        self.cursor = 0
        self.loops_done += 1
        self._reanchor(self.begin_ns)

    def pop(self) -> int:
        """Take the due message (call when wait_s() <= 0); returns its position in the plan."""
        i = self.cursor
        self.cursor += 1
        if self.rate <= 0:
            self._bag_anchor = int(self.t_ns[i])
        return i

    def pause(self) -> None:
        if not self.paused:
            self._bag_anchor = self.bag_now_ns()
            self.paused = True

    def resume(self) -> None:
        if self.paused:
            self.paused = False
            self._reanchor(self._bag_anchor)

    def play_next(self) -> int | None:
        """While paused: take the next message now (bag time jumps to it). None if at the end."""
        if self.cursor >= len(self.t_ns):
            if not self.loop or len(self.t_ns) == 0:
                return None
            self._restart()
        i = self.cursor
        self.cursor += 1
        self._reanchor(int(self.t_ns[i]))
        return i

    def seek(self, bag_ns: int) -> None:
        """Continue from the first message at or after `bag_ns` (clamped to the plan's window)."""
        bag_ns = max(int(bag_ns), self.begin_ns)
        self.cursor = int(np.searchsorted(self.t_ns, bag_ns, side="left"))
        self._reanchor(bag_ns)

    def set_rate(self, rate: float) -> None:
        if rate < 0 or not np.isfinite(rate):
            raise ValueError(f"rate {rate} must be >= 0 (0 = as fast as possible)")
        now_bag = self.bag_now_ns()
        self.rate = float(rate)
        self._reanchor(now_bag)

