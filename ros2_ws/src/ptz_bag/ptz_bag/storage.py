"""What every storage plugin shares: the protocol, the topics a file declares, its message index.

A plugin (storage_sqlite3, storage_mcap) reads one storage file directly, independently of
metadata.yaml. Why not rosbags' reader: it matches storage connections to metadata.yaml topics by QoS
too, so a topic whose QoS string differs between the two (common in the stock rosbag2 test bags)
yields no messages; here every message row / MCAP Message record is read as stored.

`index()` reads the file once from start to end and keeps, per message in file order, only its
storage topic id, log time and a locator (a plugin-specific int64: sqlite3 row id, MCAP chunk and
offset); `fetch(locator)` reads that message's bytes again on demand. A read error (truncated or
corrupt file) stops the index: what was indexed before it is kept, the error becomes a problem.
"""

from __future__ import annotations

from array import array
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass
class StorageTopic:
    """A topic as one storage file declares it."""

    name: str
    type: str
    serialization_format: str
    offered_qos: object = ""  # raw offered_qos_profiles value (YAML string), parsed later
    type_description_hash: str = ""


MAX_LOG_TIME_NS = 2**63 - 1  # log times are int64 ns (rosbag2, numpy); a record beyond is impossible


@dataclass
class FileIndex:
    """One storage file's topics (by storage id) and message index, in file order.

    topic_ids: (K,) int64 storage topic ids; t_ns: (K,) int64 log times [ns]; locators: (K,) int64.
    """

    path: Path
    topics: dict[int, StorageTopic]
    topic_ids: np.ndarray
    t_ns: np.ndarray
    locators: np.ndarray
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    unfinished: bool = False  # its writer did not finish it (an MCAP without summary/footer)
    impossible_times: int = 0  # records skipped: log time negative or >= 2^63 ns

    @property
    def message_count(self) -> int:
        return len(self.t_ns)


@runtime_checkable
class StoragePlugin(Protocol):
    """A reader of one storage file (rosbags' ReaderProtocol, split into index and fetch)."""

    path: Path

    def index(self) -> FileIndex:
        """Topics and message index of the whole file; read errors are FileIndex.problems."""
        ...

    def fetch(self, locator: int) -> bytes:
        """The stored bytes of one indexed message; BagError when they cannot be read."""
        ...

    def close(self) -> None:
        """Release the file (idempotent)."""
        ...


class IndexBuilder:
    """Compact append-only message index (three machine-int arrays) of one file being read."""

    def __init__(self) -> None:
        self.topic_ids = array("q")
        self.t_ns = array("q")
        self.locators = array("q")

        self.impossible_times = 0  # records skipped by add(): log time outside [0, 2^63)

    def __len__(self) -> int:
        return len(self.t_ns)

    def add(self, topic_id: int, t_ns: int, locator: int) -> None:
        """One message; a log time no bag can hold (negative, >= 2^63 ns) is skipped and counted."""
        if not 0 <= t_ns <= MAX_LOG_TIME_NS:
            self.impossible_times += 1
            return
        self.topic_ids.append(topic_id)
        self.t_ns.append(t_ns)
        self.locators.append(locator)

    def finish(self, path: Path, topics: dict[int, StorageTopic], problems: list[str],
               unknown_what: str) -> FileIndex:
        """The FileIndex; messages of topic ids the file does not declare are dropped (a problem), as
        are records with an impossible log time (counted, a problem)."""
        if self.impossible_times:
            problems.append(f"{path.name}: {self.impossible_times} record(s) with an impossible log time "
                            "(negative or >= 2^63 ns) skipped")
        ids = np.frombuffer(self.topic_ids, dtype=np.int64).copy()
        t_ns = np.frombuffer(self.t_ns, dtype=np.int64).copy()
        loc = np.frombuffer(self.locators, dtype=np.int64).copy()
        known = np.isin(ids, np.fromiter(topics, dtype=np.int64, count=len(topics)))
        if not known.all():
            unknown = sorted({int(i) for i in ids[~known]})
            problems.append(f"{path.name}: {unknown_what} {unknown}")
            ids, t_ns, loc = ids[known], t_ns[known], loc[known]
        return FileIndex(path, topics, ids, t_ns, loc, problems, impossible_times=self.impossible_times)


def normalize_type(type_name: str) -> str:
    """'pkg/Type' (old bags) -> 'pkg/msg/Type'; 'pkg/msg/Type' and 'pkg/srv/X_Event' unchanged."""
    parts = type_name.strip().split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return type_name.strip()
