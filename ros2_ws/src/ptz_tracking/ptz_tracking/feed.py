"""ROS-free deterministic input order of the tracker node: a reorder buffer and a publish grid.

The tracker core is fed in an order that does not depend on when messages arrive: every input is
buffered with its stamp and released, once the clock has passed ``stamp + input_delay``, sorted by
(stamp, kind, source rank, arrival sequence per source). Outputs are computed at the grid stamps
t_k = k * period (k integer, times in ns since the clock's epoch), each from the inputs stamped
<= t_k - input_delay. Two runs that receive the same messages (a live run and the replay of its bag)
therefore give the same outputs, as long as every input arrives within input_delay of its stamp.
"""

from __future__ import annotations

import heapq
from typing import Any

KIND_FRAME = 0  # camera frames first at equal stamps (as the in-process runner orders them)
KIND_GPS = 1


class OrderedFeed:
    """Reorder buffer: push(stamp_ns, kind, source, item); pop_until(horizon_ns) -> items in order."""

    def __init__(self, source_rank: dict[str, int] | None = None, max_items: int = 200_000) -> None:
        self.source_rank = dict(source_rank or {})
        self.max_items = int(max_items)
        self._heap: list[tuple[int, int, int, str, int, Any]] = []
        self._seq: dict[str, int] = {}
        self.overflowed = 0

    def __len__(self) -> int:
        return len(self._heap)

    def _rank(self, source: str) -> int:
        return self.source_rank.get(source, len(self.source_rank))

    def push(self, stamp_ns: int, kind: int, source: str, item: Any) -> None:
        """Buffer one input; the oldest is dropped (counted in ``overflowed``) beyond max_items."""
        seq = self._seq.get(source, 0)
        self._seq[source] = seq + 1
        heapq.heappush(self._heap, (int(stamp_ns), int(kind), self._rank(source), source, seq, item))
        if len(self._heap) > self.max_items:
            heapq.heappop(self._heap)
            self.overflowed += 1

    def pop_until(self, horizon_ns: int) -> list[Any]:
        """Every buffered item stamped <= horizon_ns, in (stamp, kind, rank, source, sequence) order."""
        out = []
        while self._heap and self._heap[0][0] <= horizon_ns:
            out.append(heapq.heappop(self._heap)[-1])
        return out

    def next_stamp_ns(self) -> int | None:
        return self._heap[0][0] if self._heap else None


class PublishGrid:
    """Grid stamps k * period_ns due at a clock reading: due(now_ns) -> new grid stamps (ns)."""

    def __init__(self, rate_hz: float, max_catch_up: int = 100) -> None:
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
        self.period_ns = round(1e9 / rate_hz)
        self.max_catch_up = int(max_catch_up)
        self.last_k: int | None = None
        self.skipped = 0
        self.jumps_back = 0

    def due(self, now_ns: int) -> list[int]:
        """Grid stamps in (last published, now_ns]; the first call gives only the latest one.

        A clock that jumps back restarts the grid there; more than max_catch_up pending stamps
        (the clock jumped ahead) are skipped but the newest (counted in ``skipped``).
        """
        k_now = int(now_ns) // self.period_ns
        if self.last_k is not None and k_now < self.last_k:
            self.jumps_back += 1
            self.last_k = None
        if self.last_k is None:
            self.last_k = k_now - 1
        if k_now - self.last_k > self.max_catch_up:
            self.skipped += k_now - self.last_k - 1
            self.last_k = k_now - 1
        out = [k * self.period_ns for k in range(self.last_k + 1, k_now + 1)]
        self.last_k = max(self.last_k, k_now)
        return out
