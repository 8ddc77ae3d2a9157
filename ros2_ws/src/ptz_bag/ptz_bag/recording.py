"""ROS-free part of the recorder: topic choice and the crash-safe split bag writer.

A recording is one rosbag2 folder (metadata version 9, MCAP storage) that any reader can open at any
moment, so a SIGKILL or a power loss costs at most the last flush period:

- each split is written straight to its final name `<bag>_<k>.mcap` by the mcap library's Writer; the
  chunk being filled goes to the file at least every `flush_period_s` (wall) and the file is
  fsync'd every `fsync_period_s` and when the split closes;
- metadata.yaml and the recorder's own recorder.yaml (owner, state, the losses it reports at close)
  are written when the bag is created, whenever a split starts and at close, each through a
  temporary file renamed over it; metadata.yaml counts only finished splits;
- a split whose writer was killed lacks only its MCAP summary: the readers recover its records in
  order (storage_mcap), `ptz_bag.repair.reindex` gives it its summary back.

`resume`: a recorder restarted into its own bag (the orchestrator restarts a failed node) finishes
the unfinished splits and continues in a new split instead of refusing because the folder exists.
"""

from __future__ import annotations

import contextlib
import os
import re
import socket
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2.metadata import dump_qos_v9

from .errors import BagError
from .metadata import (
    RECORDER_STATE,
    FileEntry,
    bag_information,
    file_entries,
    read_recorder_state,
    write_yaml_atomic,
)
from .qos import QosSpec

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


RESUME_MODES = ("never", "own", "any")
WRITER_LIBRARY = "ptz_bag recorder (mcap-python)"
CHUNK_BYTES = 1 << 20  # a chunk is written out when it exceeds this, or at the flush period
_SPLIT_RE = re.compile(r"_(\d+)\.mcap$")


def qos_v9(qos: QosSpec | Qos) -> dict[str, Any]:
    """A publisher's offered profile, as metadata version 9 (and MCAP channel metadata) store it."""
    return qos.to_v9() if isinstance(qos, QosSpec) else dict(dump_qos_v9([qos])[0])


def session_owner() -> str:
    """Who may resume a bag with resume='own': this host's parent process (pid and start time), i.e.
    the ./scripts/ptz run that restarts its recorder, never another run that reuses the folder."""
    ppid = os.getppid()
    start = ""
    with contextlib.suppress(OSError, IndexError):  # field 22 of /proc/<pid>/stat: its start time
        start = Path(f"/proc/{ppid}/stat").read_text().rsplit(")", 1)[1].split()[19]
    return f"{socket.gethostname()}:{ppid}:{start}"


def recorder_alive(state: dict[str, Any]) -> bool:
    """The process recorder.yaml names is still running on this host (then nobody else may write)."""
    pid = state.get("pid")
    if state.get("state") != "recording" or state.get("host") != socket.gethostname() \
            or not isinstance(pid, int) or pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@dataclass
class _Topic:
    topic: str
    msgtype: str
    msgdef: str
    rihs01: str
    qos: list[dict[str, Any]]  # offered profiles, version-9 dicts

    def metadata(self) -> dict[str, Any]:
        """Its topic_metadata entry of metadata.yaml."""
        return {"name": self.topic, "type": self.msgtype, "serialization_format": "cdr",
                "offered_qos_profiles": self.qos, "type_description_hash": self.rihs01}


@dataclass
class _Split:
    """One open split: its file, the mcap Writer and the ids registered in it."""

    index: int
    name: str
    fh: IO[bytes]
    writer: McapWriter
    schemas: dict[str, int] = field(default_factory=dict)
    channels: dict[str, int] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int = 0
    nbytes: int = 0
    unflushed_since: float | None = None  # monotonic s of the oldest message not written out yet
    finished: bool = False  # its summary is written (a close interrupted after it resumes past it)


class SplitBagWriter:
    """Writes raw CDR messages to a (possibly split) Jazzy MCAP bag folder, crash-safe.

    max_bytes / max_duration_ns: start a new file when the current one exceeds either (0 = never).
    flush_period_s: the chunk being filled is written to the file once its oldest message is this old
    (0 = after every message; flush_if_due() also does it between messages); fsync_period_s: at most
    this long between fsyncs while messages come (0 = only when a split closes). The first split is
    opened at construction; a split becomes current only once complete (file created, every declared
    topic registered), in one attribute store: an exception raised anywhere (even KeyboardInterrupt)
    leaves the writer on its previous state, and the next write or close() carries on.

    resume: what to do when `path` exists: "never" refuses (FileExistsError); "own" continues a bag
    whose recorder.yaml names this owner (session_owner(): the same ./scripts/ptz run); "any" continues
    any bag ptz_bag's recorder wrote. Continuing finishes its unfinished splits (repair.reindex) and
    adds a new split; a bag another live process is recording is never touched.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        max_bytes: int = 0,
        max_duration_ns: int = 0,
        custom_data: dict[str, str] | None = None,
        resume: str = "never",
        owner: str | None = None,
        flush_period_s: float = 0.2,
        fsync_period_s: float = 1.0,
        monotonic: Callable[[], float] = time.monotonic,
    ) -> None:
        if resume not in RESUME_MODES:
            raise ValueError(f"resume {resume!r}: one of {', '.join(RESUME_MODES)}")
        self.path = Path(path)
        self.max_bytes = max_bytes
        self.max_duration_ns = max_duration_ns
        self.flush_period_s = flush_period_s
        self.fsync_period_s = fsync_period_s
        self._now = monotonic
        self.owner = owner or session_owner()
        self.custom_data = dict(custom_data or {})
        self.topics: dict[str, _Topic] = {}
        self.counts: dict[str, int] = {}  # messages written by this writer, per topic
        self.total = 0
        self.closed = False
        self._split: _Split | None = None
        self._done: list[FileEntry] = []  # finished files: the resumed bag's, then this writer's
        self._done_counts: dict[str, int] = {}  # messages per topic in this writer's finished splits
        self._old_topics: dict[str, dict[str, Any]] = {}  # the resumed bag's topic entries
        self._n_old = 0
        self._first_index = 0
        self._sessions = 1
        self._last_sync = self._now()
        self._unsynced = False
        self._metadata_stale = False  # a topic was added since metadata.yaml was written
        self.resumed: Any = None  # repair.ReindexReport of the bag this writer continues, if any
        if self.path.exists():
            self._resume(resume)
        else:
            self.path.mkdir(parents=True)
        self._write_state("recording")
        self._open_split()

    # --- resume ----------------------------------------------------------------------------
    def _resume(self, mode: str) -> None:
        """Continue the bag at self.path (see the class docstring) or raise FileExistsError."""
        from .repair import reindex  # import cycle: repair reads bags with the reader, as this module

        if mode == "never":
            raise FileExistsError(f"{self.path} exists already; the recorder never overwrites a bag")
        state = read_recorder_state(self.path)
        if state is None:
            raise FileExistsError(f"{self.path} exists and is not a bag of ptz_bag's recorder (no "
                                  f"{RECORDER_STATE}); not touching it")
        if mode == "own" and state.get("owner") != self.owner:
            raise FileExistsError(f"{self.path} exists, recorded by another run (owner {state.get('owner')}, "
                                  f"this one {self.owner}); resume:=any continues it")
        if recorder_alive(state):
            raise FileExistsError(f"{self.path} is being recorded by process {state.get('pid')}")
        try:
            self.resumed = reindex(self.path)
        except BagError as exc:
            raise FileExistsError(f"{self.path} exists and cannot be continued: {exc}") from None
        doc = yaml.safe_load((self.path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        self._done = file_entries(doc)
        self._n_old = len(self._done)
        topics = doc.get("topics_with_message_count") or []
        self._old_topics = {e["topic_metadata"]["name"]: e for e in topics}
        self.custom_data = {**(doc.get("custom_data") or {}), **self.custom_data}
        indices = [int(m.group(1)) for f in self._done if (m := _SPLIT_RE.search(f.path))]
        self._first_index = max(indices, default=len(self._done) - 1) + 1
        self._sessions = int(state.get("sessions", 1)) + 1

    # --- state -----------------------------------------------------------------------------
    @property
    def files(self) -> list[str]:
        """Names of the finished storage files (in the bag folder)."""
        return [f.path for f in self._done]

    @property
    def file_count(self) -> int:
        """Storage files of the bag: finished ones and the one being written."""
        return len(self._done) + (1 if self._split is not None and not self._split.finished else 0)

    @property
    def split_index(self) -> int:
        """Index of the current split (the last one once closed; -1 before any)."""
        if self._split is not None:
            return self._split.index
        return self._first_index + len(self._done) - self._n_old - 1

    def _write_state(self, state: str, status: dict[str, Any] | None = None) -> None:
        doc = {"recorder": "ptz_bag record_node", "owner": self.owner, "host": socket.gethostname(),
               "pid": os.getpid(), "state": state, "sessions": self._sessions, **(status or {})}
        write_yaml_atomic(self.path / RECORDER_STATE, doc)

    def _write_metadata(self) -> None:
        """metadata.yaml over the finished files (and the open one, counted 0 until it is finished)."""
        entries = {n: {"topic_metadata": e["topic_metadata"], "message_count": int(e["message_count"])}
                   for n, e in self._old_topics.items()}
        for name, t in self.topics.items():
            n = self._done_counts.get(name, 0)
            if name in entries:
                entries[name]["message_count"] += n
            else:
                entries[name] = {"topic_metadata": t.metadata(), "message_count": n}
        files = list(self._done)
        split = self._split
        if split is not None and not split.finished and (not files or files[-1].path != split.name):
            files.append(FileEntry(split.name, 0, 0, 0))
        write_yaml_atomic(self.path / "metadata.yaml",
                          bag_information(files, list(entries.values()), self.custom_data))
        self._metadata_stale = False

    # --- topics ----------------------------------------------------------------------------
    def add_topic(self, topic: str, msgtype: str, msgdef: str, rihs01: str,
                  qos: Sequence[QosSpec | Qos]) -> None:
        """Declare a topic (before or between messages); it is added to the current and later splits."""
        if self.closed:
            raise RuntimeError(f"bag {self.path} is closed")
        if topic in self.topics:
            return
        t = _Topic(topic, msgtype, msgdef, rihs01, [qos_v9(q) for q in qos])
        split = self._current_split()
        if split is not None:
            self._register(split, t)
        self.counts.setdefault(topic, 0)
        self.topics[topic] = t
        self._metadata_stale = True  # listed at the next flush_if_due (not one fsync'd write per topic)

    @staticmethod
    def _register(split: _Split, t: _Topic) -> int:
        """The channel id of topic t in split (its schema and channel registered when new)."""
        sid = split.schemas.get(t.msgtype)
        if sid is None:
            encoding = "ros2idl" if t.msgdef.startswith("=" * 80 + "\nIDL: ") else "ros2msg"
            sid = split.schemas[t.msgtype] = split.writer.register_schema(t.msgtype, encoding,
                                                                          t.msgdef.encode())
        cid = split.channels.get(t.topic)
        if cid is None:
            meta = {"offered_qos_profiles": yaml.safe_dump(t.qos, sort_keys=False).strip(),
                    "topic_type_hash": t.rihs01}
            cid = split.channels[t.topic] = split.writer.register_channel(t.topic, "cdr", sid, meta)
        return cid

    # --- splits ----------------------------------------------------------------------------
    def _next_name(self) -> tuple[int, str]:
        """Index and file name of the next split (indices only grow)."""
        index = self._first_index + len(self._done) - self._n_old
        return index, f"{self.path.name}_{index}.mcap"

    def _open_split(self) -> _Split:
        index, name = self._next_name()
        # "wb": at most a file of an earlier, interrupted open of this same split
        fh = (self.path / name).open("wb")
        writer = McapWriter(fh, chunk_size=CHUNK_BYTES, compression=CompressionType.NONE)
        writer.start(profile="ros2", library=WRITER_LIBRARY)
        split = _Split(index, name, fh, writer)
        for t in list(self.topics.values()):
            self._register(split, t)
        self._split = split  # published complete, in one store
        self._write_metadata()
        return split

    def _current_split(self) -> _Split | None:
        """The open split; a split whose close was interrupted is closed first (-> None)."""
        if self._split is not None and self._split.finished:
            self._close_split()
        return self._split

    def _close_split(self) -> None:
        # Each step is skipped once done, so a close interrupted part-way resumes at the next call.
        split = self._split
        if split is None:
            return
        if not split.finished:
            split.finished = split.writer.finish() or True  # one statement: never finished twice
        if not split.fh.closed:
            self._sync(split)
            split.fh.close()
        if not self._done or self._done[-1].path != split.name:
            start = split.start_ns if split.start_ns is not None else 0
            self._done.append(FileEntry(split.name, start, split.end_ns - start, sum(split.counts.values())))
            for topic, n in split.counts.items():
                self._done_counts[topic] = self._done_counts.get(topic, 0) + n
        self._split = None

    def _sync(self, split: _Split) -> None:
        split.fh.flush()
        os.fsync(split.fh.fileno())
        self._last_sync, self._unsynced = self._now(), False

    # --- messages --------------------------------------------------------------------------
    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        """Append one message (topic must have been added); t_ns a log time in [0, 2^63) ns."""
        if self.closed:
            raise RuntimeError(f"bag {self.path} is closed")
        t = self.topics.get(topic)
        if t is None:
            raise KeyError(f"topic {topic} was not added to the bag")
        if not 0 <= t_ns < 2**63:
            raise ValueError(f"log time {t_ns} ns is outside [0, 2^63)")
        split = self._current_split()
        if split is None:  # the open of this split was interrupted: start it again
            split = self._open_split()
        elif split.start_ns is not None and (
            (self.max_bytes and split.nbytes >= self.max_bytes)
            or (self.max_duration_ns and t_ns - split.start_ns >= self.max_duration_ns)
        ):
            self._close_split()
            split = self._open_split()
        cid = self._register(split, t)
        split.writer.add_message(cid, t_ns, data, t_ns)
        split.counts[topic] = split.counts.get(topic, 0) + 1
        split.start_ns = t_ns if split.start_ns is None else min(split.start_ns, t_ns)
        split.end_ns = max(split.end_ns, t_ns)
        split.nbytes += len(data) + 31  # + MCAP message record header
        if split.unflushed_since is None:
            split.unflushed_since = self._now()
        self.counts[topic] += 1
        self.total += 1
        self.flush_if_due()

    def flush_if_due(self) -> None:
        """Write the chunk being filled out once its oldest message is flush_period_s old; fsync at
        most every fsync_period_s. Call it between messages too (the recorder's timer does)."""
        split = self._split
        if split is None or split.finished:
            return
        now = self._now()
        if split.unflushed_since is not None and now - split.unflushed_since >= self.flush_period_s:
            self.flush()
        if self._unsynced and self.fsync_period_s > 0 and now - self._last_sync >= self.fsync_period_s:
            self._sync(split)
        if self._metadata_stale:
            self._write_metadata()

    def flush(self) -> None:
        """Write the chunk being filled to the file now (a SIGKILL then loses none of it)."""
        split = self._split
        if split is None or split.finished or split.unflushed_since is None:
            return
        split.writer.flush()  # finishes the chunk, writes it, flushes the stream (no fsync)
        split.unflushed_since, self._unsynced = None, True

    def close(self, status: dict[str, Any] | None = None) -> Path:
        """Finish the last split and write metadata.yaml (version 9) and recorder.yaml (state closed,
        plus `status`, e.g. the recorder's losses). Returns the path.

        Idempotent; after an interrupted close, calling it again finishes the bag.
        """
        if self.closed:
            return self.path
        if self._split is None and len(self._done) == self._n_old:
            self._open_split()  # an empty recording still gets a valid (empty) storage file
        self._close_split()
        (self.path / self._next_name()[1]).unlink(missing_ok=True)  # left by an interrupted open
        self._write_metadata()
        self._write_state("closed", status)
        self.closed = True  # last: a close interrupted before this point is done again by the next one
        return self.path
