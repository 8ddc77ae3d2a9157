"""ROS-free part of the recorder: topic choice and split bags written with rosbags.

A recording is one rosbag2 folder (metadata version 9, MCAP storage) written with rosbags' Writer.
Splitting by size or duration: each split is written by its own Writer into a hidden sub-folder,
then its .mcap is moved up as `<name>_<k>.mcap` and one metadata.yaml describing all files (as
rosbag2 writes for split bags) replaces the per-split ones when the recording is closed.
"""

from __future__ import annotations

import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer

from .qos import QosSpec

_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's, when built with it

# Topics the ROS graph always has; recorded only when asked for by name.
HIDDEN_DEFAULT = ("/rosout", "/parameter_events")


@dataclass
class TopicFilter:
    """Which topics to record: exact names, a regex, or all (minus exclusions)."""

    names: list[str] = field(default_factory=list)
    regex: str = ""
    all_topics: bool = False
    exclude_regex: str = ""
    include_hidden: bool = False  # record /rosout, /parameter_events and hidden '_' topics with all

    def __post_init__(self) -> None:
        self._re = re.compile(self.regex) if self.regex else None
        self._ex = re.compile(self.exclude_regex) if self.exclude_regex else None

    def wants(self, topic: str) -> bool:
        if topic in self.names:
            return True
        if self._ex and self._ex.search(topic):
            return False
        if self._re and self._re.search(topic):
            return True
        if self.all_topics:
            hidden = topic in HIDDEN_DEFAULT or any(part.startswith("_") for part in topic.split("/"))
            return self.include_hidden or not hidden
        return False


def to_rosbags_qos(spec: QosSpec) -> Qos:
    """QosSpec -> rosbags' Qos (written to metadata v9 as names)."""

    def t(ns: int | None) -> QosTime:
        if ns is None:
            return QosTime(9223372036, 854775807)
        return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)

    return Qos(
        QosHistory[spec.history.upper()],
        spec.depth,
        QosReliability[spec.reliability.upper()],
        QosDurability[spec.durability.upper()],
        t(spec.deadline_ns),
        t(spec.lifespan_ns),
        QosLiveliness[spec.liveliness.upper()],
        t(spec.liveliness_lease_ns),
        spec.avoid_ros_namespace_conventions,
    )


@dataclass
class _Conn:
    topic: str
    msgtype: str
    msgdef: str
    rihs01: str
    qos: list[Qos]


@dataclass
class _Split:
    """One open split: its rosbags Writer and the connections added to it."""

    index: int
    writer: Writer
    wconns: dict[str, Any]
    start_ns: int | None = None
    nbytes: int = 0
    closing: bool = False  # its close began (and may have been interrupted)


class SplitBagWriter:
    """Writes raw CDR messages to a (possibly split) Jazzy MCAP bag folder with rosbags' Writer.

    max_bytes / max_duration_ns: start a new file when the current one exceeds either (0 = never).
    The first split is opened at construction (as `ros2 bag record` creates its bag at start), and a
    split is only made current once it is complete (opened, every declared topic added), in one
    attribute store: an exception raised anywhere in an open (even KeyboardInterrupt) leaves the
    writer on its previous state, and the next write or close() starts that split again.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        max_bytes: int = 0,
        max_duration_ns: int = 0,
        custom_data: dict[str, str] | None = None,
    ) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(f"{self.path} exists already; the recorder never overwrites a bag")
        self.path.mkdir(parents=True)
        self.max_bytes = max_bytes
        self.max_duration_ns = max_duration_ns
        self.custom_data = dict(custom_data or {})
        self.conns: dict[str, _Conn] = {}
        self._split: _Split | None = None
        self._done: list[tuple[str, dict[str, Any]]] = []  # (file name, split metadata) per closed split
        self.counts: dict[str, int] = {}
        self.total = 0
        self.closed = False
        self._open_split()

    @property
    def files(self) -> list[str]:
        """Names of the finished storage files (in the bag folder)."""
        return [name for name, _ in self._done]

    @property
    def split_index(self) -> int:
        """Index of the current split (the last one once closed; -1 before any)."""
        return self._split.index if self._split is not None else len(self._done) - 1

    def add_topic(self, topic: str, msgtype: str, msgdef: str, rihs01: str, qos: list[Qos]) -> None:
        """Declare a topic (before or between messages); it is added to the current and later splits."""
        if self.closed:
            raise RuntimeError(f"bag {self.path} is closed")
        if topic in self.conns:
            return
        c = _Conn(topic, msgtype, msgdef, rihs01, list(qos))
        split = self._current_split()
        if split is not None:
            split.wconns[topic] = self._add_conn(split.writer, c)
        self.counts.setdefault(topic, 0)
        self.conns[topic] = c

    @staticmethod
    def _add_conn(writer: Writer, c: _Conn) -> Any:
        for have in writer.connections:  # already there (an add interrupted before it was noted)
            if have.topic == c.topic:
                return have
        return writer.add_connection(
            c.topic, c.msgtype, msgdef=c.msgdef, rihs01=c.rihs01, offered_qos_profiles=c.qos
        )

    def _open_split(self) -> _Split:
        index = len(self._done)
        sub = self.path / f".split_{index}"
        if sub.exists():  # left by an open interrupted (e.g. Ctrl-C) before it completed
            shutil.rmtree(sub)
        writer = Writer(sub, version=9, storage_plugin=StoragePlugin.MCAP)
        for k, v in self.custom_data.items():
            writer.set_custom_data(k, v)
        writer.open()
        wconns = {c.topic: self._add_conn(writer, c) for c in list(self.conns.values())}
        split = _Split(index, writer, wconns)
        self._split = split  # published complete, in one store
        return split

    def _current_split(self) -> _Split | None:
        """The open split; a split whose close was interrupted is closed first (-> None)."""
        if self._split is not None and self._split.closing:
            self._close_split()
        return self._split

    def _close_split(self) -> None:
        # Each step is skipped once done, so a close interrupted part-way resumes at the next call.
        split = self._split
        if split is None:
            return
        split.closing = True
        sub = split.writer.path
        if split.writer.storage is not None:  # rosbags sets storage to None once closed
            split.writer.close()
        name = f"{self.path.name}_{split.index}.mcap"
        if not (self.path / name).exists():
            shutil.move(str(next(sub.glob("*.mcap"))), self.path / name)
        if not self._done or self._done[-1][0] != name:
            doc = yaml.load((sub / "metadata.yaml").read_text(), Loader=_YAML_LOADER)
            meta = doc["rosbag2_bagfile_information"]
            self._done.append((name, meta))
        self._split = None
        shutil.rmtree(sub)

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        """Append one message (topic must have been added)."""
        if self.closed:
            raise RuntimeError(f"bag {self.path} is closed")
        c = self.conns.get(topic)
        if c is None:
            raise KeyError(f"topic {topic} was not added to the bag")
        split = self._current_split()
        if split is None:  # the open of this split was interrupted: start it again
            split = self._open_split()
        elif split.start_ns is not None and (
            (self.max_bytes and split.nbytes >= self.max_bytes)
            or (self.max_duration_ns and t_ns - split.start_ns >= self.max_duration_ns)
        ):
            self._close_split()
            split = self._open_split()
        wconn = split.wconns.get(topic)
        if wconn is None:  # declared while an add to this split was interrupted
            wconn = split.wconns[topic] = self._add_conn(split.writer, c)
        split.writer.write(wconn, t_ns, data)
        if split.start_ns is None:
            split.start_ns = t_ns
        split.nbytes += len(data) + 32  # + MCAP message record header
        self.counts[topic] += 1
        self.total += 1

    def close(self) -> Path:
        """Finish the last split and write the folder's metadata.yaml (version 9). Returns the path.

        Idempotent; after an interrupted close, calling it again finishes the bag.
        """
        if self.closed:
            return self.path
        if self._split is None and not self._done:
            self._open_split()  # an empty bag still gets a valid (empty) storage file
        self._close_split()
        for leftover in self.path.glob(".split_*"):
            shutil.rmtree(leftover, ignore_errors=True)
        metas = [m for _, m in self._done]
        topics: dict[str, dict[str, Any]] = {}
        for m in metas:
            for entry in m["topics_with_message_count"]:
                name = entry["topic_metadata"]["name"]
                if name in topics:
                    topics[name]["message_count"] += entry["message_count"]
                else:
                    topics[name] = {
                        "topic_metadata": entry["topic_metadata"],
                        "message_count": entry["message_count"],
                    }
        files = []
        for name, m in self._done:
            f = dict(m["files"][0])
            f["path"] = name
            files.append(f)
        nonempty = [m for m in metas if m["message_count"]]
        start = min((m["starting_time"]["nanoseconds_since_epoch"] for m in nonempty), default=0)
        end = max(
            (m["starting_time"]["nanoseconds_since_epoch"] + m["duration"]["nanoseconds"] for m in nonempty),
            default=0,
        )
        info = {
            "version": 9,
            "storage_identifier": "mcap",
            "relative_file_paths": list(self.files),
            "duration": {"nanoseconds": max(0, end - start)},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(m["message_count"] for m in metas),
            "topics_with_message_count": list(topics.values()),
            "compression_format": "",
            "compression_mode": "",
            "files": files,
            "custom_data": self.custom_data or None,
            "ros_distro": "jazzy",
        }
        tmp = self.path / "metadata.yaml.tmp"
        tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False))
        tmp.replace(self.path / "metadata.yaml")
        self.closed = True  # last: a close interrupted before this point is done again by the next one
        return self.path
