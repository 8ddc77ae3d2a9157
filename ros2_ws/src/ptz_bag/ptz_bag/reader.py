"""Open a rosbag2 bag (folder with metadata.yaml, folder of storage files, or one .mcap/.db3) as a
time-ordered message index whose payloads are read on demand.

Supports metadata versions 1-9, storage plugins sqlite3 and mcap (plugins.STORAGE_PLUGINS), file and
message zstd compression (a compressed file is decompressed to a temporary folder that lives as long
as the Bag), and split bags. Messages are ordered by log time, ties broken by file order then
position in the file, so playback is deterministic. In memory stays only the index: per message its
log time, topic, file and locator (24 bytes); `payload(i)` / `messages()` read the bytes from the
storage file when asked, so memory does not grow with the payload size. Anything wrong (missing file,
truncated/corrupt storage, counts below what metadata.yaml declares, unsupported serialization) is
collected in `Bag.problems`: the readable part is still available, and a player reports the problems
and exits non-zero at the end. An *unfinished* bag (a recorder killed, the power lost: an MCAP file
without its summary, metadata.yaml counting only the finished splits) opens with a warning naming
what was recovered (`Bag.unfinished`); it is a problem only when metadata.yaml declares more messages
than were recovered. Records with an impossible log time (negative, >= 2^63 ns) are skipped and
counted (`Bag.impossible_times`, a problem); the rest plays.
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from tempfile import TemporaryDirectory

import numpy as np

from .errors import BagError, UnknownStorageError
from .metadata import BagLayout, declared_info, file_entries, find_layout
from .plugins import STORAGE_SUFFIXES, storage_plugin
from .storage import FileIndex, StoragePlugin
from .topics import TopicInfo, TopicTable


@dataclass(eq=False)
class Bag:
    """A bag's readable content: topics, and the index of its messages sorted by (log time, file,
    position). t_ns: (M,) int64 log times [ns]; topic_index: (M,) int32 into `topics`; file_index:
    (M,) int32 into the storage files read; locator: (M,) int64, where the file's plugin finds it.

    Payloads are read on demand (`payload`, `messages`); thread-safe. `close()` (or `with`) releases
    the files and the temporary folder; the garbage collector does it too.
    """

    path: Path
    storage_id: str
    version: int | None
    topics: list[TopicInfo]
    t_ns: np.ndarray
    topic_index: np.ndarray
    file_index: np.ndarray
    locator: np.ndarray
    files: list[Path] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    custom_data: dict[str, str] = field(default_factory=dict)
    ros_distro: str = ""
    declared_start_ns: int | None = None
    declared_duration_ns: int | None = None
    unfinished: list[str] = field(default_factory=list)  # storage files without their summary
    impossible_times: int = 0  # records skipped for a log time no bag can hold
    storages: list[StoragePlugin | None] = field(default_factory=list, repr=False)
    decompress: Callable[[bytes], bytes] | None = field(default=None, repr=False)  # message compression
    tmpdir: TemporaryDirectory | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self._lock = threading.Lock()
        self._release = weakref.finalize(self, _release, list(self.storages), self.tmpdir)

    @property
    def message_count(self) -> int:
        return len(self.t_ns)

    @property
    def finished(self) -> bool:
        """Every storage file has its summary (nothing had to be recovered by a sequential read)."""
        return not self.unfinished

    @property
    def start_ns(self) -> int:
        """First message's log time (or metadata's starting time for an empty bag)."""
        if len(self.t_ns):
            return int(self.t_ns[0])
        return int(self.declared_start_ns or 0)

    @property
    def end_ns(self) -> int:
        """Last message's log time."""
        return int(self.t_ns[-1]) if len(self.t_ns) else self.start_ns

    def topic(self, name: str) -> TopicInfo:
        for t in self.topics:
            if t.name == name:
                return t
        raise KeyError(name)

    def payload(self, i: int) -> bytes:
        """Raw (CDR) bytes of message i of the time order; BagError when they cannot be read."""
        with self._lock:
            if not self._release.alive:
                raise BagError(f"bag {self.path} is closed")
            storage = self.storages[int(self.file_index[i])]
            if storage is None:
                raise BagError(f"message {i} has no storage plugin")
            data = storage.fetch(int(self.locator[i]))
            return self.decompress(data) if self.decompress is not None else data

    def messages(self, indices: Iterable[int] | None = None) -> Iterator[tuple[int, int, bytes]]:
        """(topic index, log time ns, bytes) of the messages at `indices` (default: all, in time
        order), read one by one; a message that cannot be read is skipped and added to problems."""
        for i in range(self.message_count) if indices is None else indices:
            try:
                data = self.payload(i)
            except BagError as exc:
                self.problems.append(str(exc))
                continue
            yield int(self.topic_index[i]), int(self.t_ns[i]), data

    def close(self) -> None:
        """Close the storage files and remove the temporary folder (idempotent)."""
        with self._lock:
            self._release()

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _release(storages: list[StoragePlugin | None], tmpdir: TemporaryDirectory | None) -> None:
    for s in storages:
        if s is not None:
            s.close()
    if tmpdir is not None:
        tmpdir.cleanup()


# --- opening -------------------------------------------------------------------------------------
@dataclass
class _Files:
    """The storage files being read: their indexes, plugins and the temporary folder."""

    indexes: list[FileIndex] = field(default_factory=list)
    plugins: list[StoragePlugin | None] = field(default_factory=list)
    tmpdir: TemporaryDirectory | None = None

    def decompressed(self, src: Path) -> Path:
        import zstandard  # import cost: only file-compressed bags need it

        if self.tmpdir is None:
            self.tmpdir = TemporaryDirectory(prefix="ptz_bag_")
        dst = Path(self.tmpdir.name) / src.name.removesuffix(".zstd")
        with src.open("rb") as fin, dst.open("wb") as fout:
            zstandard.ZstdDecompressor().copy_stream(fin, fout)
        return dst


def _index_files(layout: BagLayout) -> _Files:
    """Index every storage file (decompressing file-compressed ones); their problems in file order."""
    out = _Files()
    for f in layout.storage_files:
        real = f
        if f.name.endswith(".zstd") or layout.compression_mode == "file":
            try:
                real = out.decompressed(f)
            except Exception as exc:  # noqa: BLE001 - a corrupt compressed file is a bag problem
                layout.problems.append(f"{f.name}: cannot decompress ({exc})")
                continue
        kind = layout.storage_id or STORAGE_SUFFIXES.get(real.suffix)
        try:
            opened = storage_plugin(kind or real.suffix)(real)
        except UnknownStorageError as exc:
            plugin: StoragePlugin | None = None
            empty = np.zeros(0, dtype=np.int64)
            out.indexes.append(FileIndex(real, {}, empty, empty, empty, [f"{real.name}: {exc}"]))
        else:
            plugin = opened
            out.indexes.append(opened.index())
        out.plugins.append(plugin)
    for ix in out.indexes:
        layout.problems.extend(ix.problems)
        layout.warnings.extend(ix.warnings)
    return out


def _message_decompressor() -> Callable[[bytes], bytes]:
    import zstandard  # import cost: only message-compressed bags need it

    return zstandard.ZstdDecompressor().decompress


def _drop_undecompressable(files: _Files, decompress: Callable[[bytes], bytes], problems: list[str]) -> None:
    """Message compression: read every message once; those that do not decompress are dropped."""
    import zstandard  # import cost: only message-compressed bags need it

    for k, (ix, plugin) in enumerate(zip(files.indexes, files.plugins, strict=True)):
        if plugin is None or not ix.message_count:
            continue
        keep = np.ones(ix.message_count, dtype=bool)
        for j, (t, loc) in enumerate(zip(ix.t_ns.tolist(), ix.locators.tolist(), strict=True)):
            try:
                decompress(plugin.fetch(loc))
            except (zstandard.ZstdError, BagError) as exc:
                problems.append(f"{ix.path.name}: a message at t={t} ns cannot be decompressed ({exc})")
                keep[j] = False
        if not keep.all():
            files.indexes[k] = FileIndex(ix.path, ix.topics, ix.topic_ids[keep], ix.t_ns[keep],
                                         ix.locators[keep], ix.problems)


def _bag_topic_ids(storage_ids: np.ndarray, id_map: dict[int, int]) -> np.ndarray:
    """Storage topic ids of one file -> bag topic indices (every id is in id_map)."""
    if not len(storage_ids):
        return np.zeros(0, dtype=np.int32)
    keys = np.array(sorted(id_map), dtype=np.int64)
    values = np.array([id_map[int(k)] for k in keys], dtype=np.int32)
    return values[np.searchsorted(keys, storage_ids)]


def _ordered_index(indexes: list[FileIndex], id_maps: list[dict[int, int]]) -> tuple[np.ndarray, ...]:
    """(t_ns, topic_index, file_index, locator) of every message, by (log time, file, position)."""
    if not indexes:
        return (np.zeros(0, np.int64), np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0, np.int64))
    t_ns = np.concatenate([ix.t_ns for ix in indexes])
    file_index = np.concatenate([np.full(ix.message_count, k, dtype=np.int32)
                                 for k, ix in enumerate(indexes)])
    seq = np.concatenate([np.arange(ix.message_count, dtype=np.int64) for ix in indexes])
    tix = np.concatenate([_bag_topic_ids(ix.topic_ids, m) for ix, m in zip(indexes, id_maps, strict=True)])
    loc = np.concatenate([ix.locators for ix in indexes])
    order = np.lexsort((seq, file_index, t_ns))
    return t_ns[order], tix[order].astype(np.int32), file_index[order], loc[order]


def _storage_id(layout: BagLayout, indexes: list[FileIndex]) -> str:
    if layout.storage_id is not None:
        return layout.storage_id
    kinds = {STORAGE_SUFFIXES.get(ix.path.suffix, "?") for ix in indexes}
    return kinds.pop() if len(kinds) == 1 else "mixed"


def _check_total(declared_total: int | None, n: int, problems: list[str]) -> None:
    """Fewer messages than metadata.yaml's total (unless a topic's shortfall is reported already)."""
    if declared_total is not None and n < declared_total and not any("declares" in p for p in problems):
        problems.append(f"metadata.yaml declares {declared_total} messages, only {n} are readable")


def _check_files(layout: BagLayout, indexes: list[FileIndex], problems: list[str]) -> list[str]:
    """Per-file counts below metadata.yaml's `files` entries are problems; unfinished files are named
    as a problem too when metadata.yaml declares messages that are missing (a finished bag cut short),
    else they stay warnings (a killed recording: metadata.yaml counts only its finished splits).
    Returns the unfinished files' names."""
    declared = {e.path: e.message_count for e in file_entries(layout.meta)}
    for ix in indexes:
        n = declared.get(ix.path.name)
        if n is not None and ix.message_count + ix.impossible_times < n:
            problems.append(f"{ix.path.name}: metadata.yaml declares {n} messages in it, only "
                            f"{ix.message_count} are readable")
    unfinished = [ix.path.name for ix in indexes if ix.unfinished]
    if unfinished and any("declares" in p for p in problems):
        problems.append(f"unfinished storage file(s) {', '.join(unfinished)} although metadata.yaml "
                        "declares more messages: the bag was cut short")
    return unfinished


def open_bag(path: str | Path) -> Bag:
    """Index a bag (its payloads stay on disk). Raises BagError only when nothing at all can be read."""
    layout = find_layout(Path(path))
    files = _index_files(layout)
    decompress = _message_decompressor() if layout.compression_mode == "message" else None
    if decompress is not None:
        _drop_undecompressable(files, decompress, layout.problems)
    table = TopicTable(layout.problems, layout.warnings)
    if layout.meta is not None:
        table.add_metadata(layout.meta)
    id_maps = [table.add_storage(ix, layout.meta is not None) for ix in files.indexes]
    table.mark_unplayable()
    t_ns, tix, file_index, locator = _ordered_index(files.indexes, id_maps)
    table.count(tix)
    declared = declared_info(layout.meta, layout.warnings)
    impossible = sum(ix.impossible_times for ix in files.indexes)
    _check_total(None if declared.message_count is None else declared.message_count - impossible,
                 len(t_ns), layout.problems)
    unfinished = _check_files(layout, files.indexes, layout.problems)
    return Bag(path=layout.path, storage_id=_storage_id(layout, files.indexes), version=layout.version,
               topics=table.topics, t_ns=t_ns, topic_index=tix, file_index=file_index, locator=locator,
               files=list(layout.storage_files), problems=layout.problems, warnings=layout.warnings,
               custom_data=declared.custom_data, ros_distro=declared.ros_distro,
               declared_start_ns=declared.start_ns, declared_duration_ns=declared.duration_ns,
               unfinished=unfinished, impossible_times=impossible, storages=files.plugins,
               decompress=decompress, tmpdir=files.tmpdir)
