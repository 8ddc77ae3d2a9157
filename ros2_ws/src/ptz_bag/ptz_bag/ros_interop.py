"""The rclpy side of ptz_bag's types: message classes by type name, QoS profiles <-> QosSpec.

Shared by the record and replay nodes (the library itself never imports rclpy).
"""

from __future__ import annotations

import importlib
from typing import Any

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ptz_bag.qos import QosSpec


def load_msg_type(type_name: str) -> Any:
    """'pkg/msg/Type' (or 'pkg/srv/Type_Event', 'pkg/Type') -> the installed Python message class."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ImportError(f"malformed type name {type_name!r}")
    pkg, kind, name = parts
    module = importlib.import_module(f"{pkg}.{kind}")
    if hasattr(module, name):
        return getattr(module, name)
    base, _, suffix = name.rpartition("_")
    if base and hasattr(module, base) and hasattr(getattr(module, base), suffix):
        return getattr(getattr(module, base), suffix)  # e.g. test_msgs.srv.BasicTypes.Event
    raise ImportError(f"{pkg}.{kind} has no {name}")


def qos_profile(spec: QosSpec) -> QoSProfile:
    """QosSpec (names) -> rclpy QoSProfile."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if spec.history == "keep_all" else HistoryPolicy.KEEP_LAST,
        depth=max(1, spec.depth),
        reliability=(
            ReliabilityPolicy.BEST_EFFORT if spec.reliability == "best_effort" else ReliabilityPolicy.RELIABLE
        ),
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL
            if spec.durability == "transient_local"
            else DurabilityPolicy.VOLATILE
        ),
    )


_INFINITE_NS = 2**62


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
