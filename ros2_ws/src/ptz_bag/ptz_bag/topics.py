"""A bag's topics, merged from metadata.yaml (its order first) and the storage files' own declarations."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import QosError
from .qos import QosSpec, parse_offered_qos
from .storage import FileIndex, StorageTopic, normalize_type

SUPPORTED_FORMATS = ("cdr",)


@dataclass
class TopicInfo:
    """One topic of the bag, merged from metadata.yaml and the storage files."""

    index: int
    name: str
    type: str
    serialization_format: str = "cdr"
    offered_qos: list[QosSpec] = field(default_factory=list)
    type_description_hash: str = ""
    declared_count: int | None = None  # message_count in metadata.yaml
    message_count: int = 0  # messages actually readable
    unplayable: str | None = None  # why this topic cannot be played (e.g. serialization format)


class TopicTable:
    """Topics by index and name while a bag is opened; problems and warnings go to the given lists."""

    def __init__(self, problems: list[str], warnings: list[str]) -> None:
        self.topics: list[TopicInfo] = []
        self.by_name: dict[str, TopicInfo] = {}
        self.problems = problems
        self.warnings = warnings

    def _qos(self, raw: Any, name: str) -> list[QosSpec]:
        try:
            return parse_offered_qos(raw)
        except QosError as exc:
            self.warnings.append(f"topic {name}: recorded QoS unreadable ({exc}); using defaults")
            return []

    def add_metadata(self, meta: dict[str, Any]) -> None:
        """The topics_with_message_count entries, in their order (a name listed twice: first wins)."""
        for entry in meta.get("topics_with_message_count") or []:
            try:
                tm = entry["topic_metadata"]
                name = str(tm["name"])
                info = TopicInfo(len(self.topics), name, normalize_type(str(tm["type"])),
                                 str(tm.get("serialization_format", "cdr")),
                                 self._qos(tm.get("offered_qos_profiles", ""), name),
                                 str(tm.get("type_description_hash", "") or ""),
                                 int(entry.get("message_count", 0)))
            except (KeyError, TypeError, ValueError) as exc:
                self.problems.append(f"metadata.yaml: malformed topic entry {entry!r} ({exc})")
                continue
            if name in self.by_name:
                self.warnings.append(f"metadata.yaml lists topic {name} twice; using the first entry")
                continue
            self.topics.append(info)
            self.by_name[name] = info

    def add_storage(self, index: FileIndex, has_metadata: bool) -> dict[int, int]:
        """Merge one file's declared topics; returns its storage topic id -> bag topic index."""
        out: dict[int, int] = {}
        for sid, st in index.topics.items():
            info = self.by_name.get(st.name)
            if info is None:
                info = TopicInfo(len(self.topics), st.name, st.type, st.serialization_format,
                                 self._qos(st.offered_qos, st.name), st.type_description_hash)
                self.topics.append(info)
                self.by_name[st.name] = info
                if has_metadata:
                    self.warnings.append(f"topic {st.name} is in {index.path.name} but not in metadata.yaml")
            else:
                self._complete(info, st, index)
            out[sid] = info.index
        return out

    def _complete(self, info: TopicInfo, st: StorageTopic, index: FileIndex) -> None:
        """What metadata.yaml left out (QoS, hash, a serialization format it got wrong) from storage."""
        if st.type and st.type != info.type:
            self.warnings.append(f"topic {st.name}: metadata.yaml type {info.type} but {index.path.name} "
                                 f"says {st.type}; using {info.type}")
        if st.serialization_format and st.serialization_format != info.serialization_format \
                and info.serialization_format in SUPPORTED_FORMATS:
            info.serialization_format = st.serialization_format
        if not info.offered_qos:
            info.offered_qos = self._qos(st.offered_qos, st.name)
        if not info.type_description_hash:
            info.type_description_hash = st.type_description_hash

    def mark_unplayable(self) -> None:
        for info in self.topics:
            if info.serialization_format not in SUPPORTED_FORMATS:
                info.unplayable = (f"serialization format {info.serialization_format!r} is not supported "
                                   f"(only {', '.join(SUPPORTED_FORMATS)})")

    def count(self, topic_index: np.ndarray) -> None:
        """Readable messages per topic; fewer than declared, or unplayable ones, are problems."""
        counts = np.bincount(topic_index, minlength=len(self.topics)) if self.topics else np.zeros(0, int)
        for info in self.topics:
            info.message_count = int(counts[info.index])
            if info.declared_count is not None and info.message_count < info.declared_count:
                self.problems.append(f"topic {info.name}: metadata.yaml declares {info.declared_count} "
                                     f"messages, only {info.message_count} are readable")
            if info.unplayable and info.message_count:
                self.problems.append(f"topic {info.name} ({info.message_count} messages) cannot be played: "
                                     f"{info.unplayable}")

