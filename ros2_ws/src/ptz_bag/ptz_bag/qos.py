"""Offered QoS profiles as rosbag2 records them, and the one profile a replay publishes with.

rosbag2 stores each topic's offered profiles (one per recorded publisher) as a YAML *string* with
integer enums (metadata versions 4-8, rmw enum numbering) or as a YAML *list* with lower-case names
(version 9). Both parse to `QosSpec`. Times use the durations `sec`/`nsec`; the legacy "infinite"
(2147483647 s, 4294967295 ns) and the current one (9223372036 s, 854775807 ns) both map to None.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from .errors import QosError

# rmw enum numbering (rmw/types.h), used by metadata versions <= 8.
HISTORY_NAMES = {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"}
RELIABILITY_NAMES = {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown", 4: "best_available"}
DURABILITY_NAMES = {
    0: "system_default",
    1: "transient_local",
    2: "volatile",
    3: "unknown",
    4: "best_available",
}
LIVELINESS_NAMES = {
    0: "system_default",
    1: "automatic",
    2: "manual_by_node",
    3: "manual_by_topic",
    4: "unknown",
    5: "best_available",
}
_INFINITE_S = {2147483647, 9223372036}
DEFAULT_DEPTH = 10


@dataclass(frozen=True)
class QosSpec:
    """One QoS profile, ROS-free (names as in rclpy's policy enums, lower case)."""

    history: str = "keep_last"
    depth: int = DEFAULT_DEPTH
    reliability: str = "reliable"
    durability: str = "volatile"
    deadline_ns: int | None = None
    lifespan_ns: int | None = None
    liveliness: str = "system_default"
    liveliness_lease_ns: int | None = None
    avoid_ros_namespace_conventions: bool = False

    def to_v9(self) -> dict[str, Any]:
        """The metadata-version-9 dict form (names, sec/nsec durations)."""

        def dur(ns: int | None) -> dict[str, int]:
            if ns is None:
                return {"sec": 9223372036, "nsec": 854775807}
            return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}

        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": dur(self.deadline_ns),
            "lifespan": dur(self.lifespan_ns),
            "liveliness": self.liveliness,
            "liveliness_lease_duration": dur(self.liveliness_lease_ns),
            "avoid_ros_namespace_conventions": self.avoid_ros_namespace_conventions,
        }


def _enum(value: Any, names: dict[int, str], field: str) -> str:
    if isinstance(value, bool):
        raise QosError(f"{field}: {value!r} is not a QoS policy value")
    if isinstance(value, int):
        if value not in names:
            raise QosError(f"{field}: unknown enum value {value}")
        return names[value]
    if isinstance(value, str):
        name = value.strip().lower()
        if name.startswith("rmw_qos_policy_"):  # e.g. RMW_QOS_POLICY_RELIABILITY_RELIABLE
            name = name.split("_", 4)[-1]
        if name not in names.values():
            raise QosError(f"{field}: unknown value {value!r}")
        return name
    raise QosError(f"{field}: {value!r} is not a QoS policy value")


def _duration_ns(value: Any, field: str) -> int | None:
    if value is None:
        return None
    if not isinstance(value, dict) or "sec" not in value or "nsec" not in value:
        raise QosError(f"{field}: expected {{sec, nsec}}, got {value!r}")
    sec, nsec = int(value["sec"]), int(value["nsec"])
    if sec in _INFINITE_S or (sec == 0 and nsec == 0):
        return None  # infinite / "default" (0 means unset in rmw)
    return sec * 1_000_000_000 + nsec


def parse_offered_qos(value: Any) -> list[QosSpec]:
    """Parse offered_qos_profiles in any recorded form: '' / None / YAML string / list of dicts."""
    if value is None or value == "" or value == []:
        return []
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise QosError(f"offered_qos_profiles is not valid YAML: {exc}") from None
        if value is None:
            return []
    if isinstance(value, dict):
        value = [value]
    if not isinstance(value, list):
        raise QosError(f"offered_qos_profiles: expected a list, got {type(value).__name__}")
    out = []
    for item in value:
        if not isinstance(item, dict):
            raise QosError(f"offered_qos_profiles: expected a mapping, got {item!r}")
        try:
            out.append(
                QosSpec(
                    history=_enum(item.get("history", 1), HISTORY_NAMES, "history"),
                    depth=int(item.get("depth", 0)),
                    reliability=_enum(item.get("reliability", 1), RELIABILITY_NAMES, "reliability"),
                    durability=_enum(item.get("durability", 2), DURABILITY_NAMES, "durability"),
                    deadline_ns=_duration_ns(item.get("deadline"), "deadline"),
                    lifespan_ns=_duration_ns(item.get("lifespan"), "lifespan"),
                    liveliness=_enum(item.get("liveliness", 0), LIVELINESS_NAMES, "liveliness"),
                    liveliness_lease_ns=_duration_ns(
                        item.get("liveliness_lease_duration"), "liveliness_lease_duration"
                    ),
                    avoid_ros_namespace_conventions=bool(item.get("avoid_ros_namespace_conventions", False)),
                )
            )
        except (TypeError, ValueError) as exc:
            if isinstance(exc, QosError):
                raise
            raise QosError(f"offered_qos_profiles: {exc}") from None
    return out


def playback_qos(offered: list[QosSpec], override: dict[str, Any] | None = None) -> tuple[QosSpec, str]:
    """The profile a replay publishes a topic with, and a note when the offers disagreed.

    Like `ros2 bag play`: when every recorded publisher offered the same reliability/durability, those
    are kept, so a latched (transient_local) topic stays latched; mixed offers fall back to reliable /
    volatile. Depth is the largest recorded keep_last depth (at least 1; 0 / unknown -> 10).
    Deadline, liveliness and lifespan are not applied (a replay republishes old data).
    `override` (keys of QosSpec, names as strings) wins over the recorded values.
    """
    note = ""
    spec = QosSpec()
    if offered:
        rel = {q.reliability for q in offered}
        dur = {q.durability for q in offered}
        reliability = rel.pop() if len(rel) == 1 else "reliable"
        durability = dur.pop() if len(dur) == 1 else "volatile"
        if len({q.reliability for q in offered}) > 1 or len({q.durability for q in offered}) > 1:
            note = "publishers offered different reliability/durability; using reliable/volatile"
        if reliability not in ("reliable", "best_effort"):
            reliability = "reliable"
        if durability not in ("transient_local", "volatile"):
            durability = "volatile"
        keep_all = any(q.history == "keep_all" for q in offered)
        depth = max((q.depth for q in offered if q.history != "keep_all"), default=0)
        spec = QosSpec(
            history="keep_all" if keep_all else "keep_last",
            depth=depth if depth > 0 else DEFAULT_DEPTH,
            reliability=reliability,
            durability=durability,
        )
    if override:
        clean: dict[str, Any] = {}  # QosSpec fields by name
        for key, val in override.items():
            if key == "depth":
                clean[key] = int(val)
            elif key in ("history", "reliability", "durability"):
                names = {
                    "history": HISTORY_NAMES,
                    "reliability": RELIABILITY_NAMES,
                    "durability": DURABILITY_NAMES,
                }[key]
                clean[key] = _enum(val, names, key)
            else:
                raise QosError(
                    f"QoS override: unsupported key {key!r} (history, depth, reliability, durability)"
                )
        spec = replace(spec, **clean)
    return spec, note


def parse_qos_overrides(path: str, text: str) -> tuple[dict[str, dict[str, Any]], list[str]]:
    """QoS overrides {topic: {policy: value}} from a YAML file and/or inline YAML (inline wins), and
    the errors met (a missing file, malformed YAML) as messages naming the parameter."""
    out: dict[str, dict[str, Any]] = {}
    errors: list[str] = []
    for src, content in (
        ("qos_overrides_path", Path(path).read_text() if path and Path(path).exists() else None),
        ("qos_overrides_yaml", text or None),
    ):
        if src == "qos_overrides_path" and path and content is None:
            errors.append(f"qos_overrides_path {path} does not exist")
        if not content:
            continue
        try:
            doc = yaml.safe_load(content) or {}
            if not isinstance(doc, dict) or not all(isinstance(v, dict) for v in doc.values()):
                raise ValueError("expected {topic: {policy: value}}")
            out.update({str(k): v for k, v in doc.items()})
        except (yaml.YAMLError, ValueError) as exc:
            errors.append(f"{src}: {exc}")
    return out, errors
