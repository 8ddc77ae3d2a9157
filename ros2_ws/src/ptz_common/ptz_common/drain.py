"""Take the messages already queued on a subscription without going through the executor."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from ptz_common.diagnostics import NodeHealth


def take_queued(sub: Any, limit: int, health: NodeHealth, what: str) -> Iterator[tuple[Any, Any]]:
    """Yield up to ``limit`` (message, message_info) pairs queued on ``sub`` (an rclpy Subscription,
    raw or not, as it was created), oldest first, until its queue is empty.

    Why: rclpy's executor costs ~0.1-0.5 ms per callback, and a node that must see every message
    queued before it acts (a grid stamp, a cycle's /plan, the end of a recording) cannot wait for the
    executor to deliver them. A failing take (e.g. the subscription being destroyed) is counted as
    ``take_failed`` under ``what`` and ends the draining; the executor takes what is left.
    """
    for _ in range(limit):
        try:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
        except Exception as exc:  # noqa: BLE001 - reported, never fatal
            health.reject("take_failed", f"{what}: {exc!r}")
            return
        if taken is None:
            return
        yield taken
