"""Open a rosbag2 bag (directory with metadata.yaml, or a single .mcap/.db3) into time-ordered messages.

Supports metadata versions 1-9 as written by rosbag2 (4: QoS as YAML string, 5: per-file info,
6: custom_data, 7: type hashes, 8: ros_distro, 9: QoS as YAML list), storage plugins sqlite3 and mcap,
file/message zstd compression, and split bags. Messages are read from the storage files themselves
(see storage.py) and ordered by log time, ties broken by file order then position in the file, so
playback is deterministic. Anything wrong (missing file, truncated/corrupt storage, counts below
what metadata.yaml declares, unsupported serialization) is collected in `Bag.problems`: the readable
part is still available, and a player reports the problems and exits non-zero at the end.
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path, PurePath
from typing import Any

import numpy as np
import yaml

from .qos import QosError, QosSpec, parse_offered_qos
from .storage import StorageContent, normalize_type, read_storage

SUPPORTED_FORMATS = ("cdr",)
STORAGE_SUFFIXES = {".db3": "sqlite3", ".mcap": "mcap"}


class BagError(Exception):
    """The bag cannot be opened at all (nothing to play)."""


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


@dataclass
class Bag:
    """A bag's readable content: topics, and messages sorted by (log time, file, position).

    t_ns: (M,) int64 log times [ns]; topic_index: (M,) int32 into `topics`; data: M raw CDR buffers.
    """

    path: Path
    storage_id: str
    version: int | None
    topics: list[TopicInfo]
    t_ns: np.ndarray
    topic_index: np.ndarray
    data: list[bytes]
    files: list[Path] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    custom_data: dict[str, str] = field(default_factory=dict)
    ros_distro: str = ""
    declared_start_ns: int | None = None
    declared_duration_ns: int | None = None

    @property
    def message_count(self) -> int:
        return len(self.data)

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


def _natural_key(p: Path) -> list[Any]:
    return [int(s) if s.isdigit() else s for s in re.split(r"(\d+)", p.name)]


def _decompress_file(src: Path, tmpdir: Path) -> Path:
    import zstandard

    dst = tmpdir / src.name.removesuffix(".zstd")
    with src.open("rb") as fin, dst.open("wb") as fout:
        zstandard.ZstdDecompressor().copy_stream(fin, fout)
    return dst


def _load_metadata(path: Path) -> dict[str, Any]:
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise BagError(f"{path}: cannot read metadata.yaml: {exc}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("rosbag2_bagfile_information"), dict):
        raise BagError(f"{path}: metadata.yaml has no 'rosbag2_bagfile_information' mapping")
    return doc["rosbag2_bagfile_information"]


def open_bag(path: str | Path) -> Bag:
    """Read a bag completely. Raises BagError only when nothing at all can be read."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"bag {path} does not exist")
    problems: list[str] = []
    warnings: list[str] = []
    meta: dict[str, Any] | None = None
    if path.is_dir():
        storage_files: list[Path]
        if (path / "metadata.yaml").exists():
            meta = _load_metadata(path / "metadata.yaml")
            rel = meta.get("relative_file_paths") or []
            if not isinstance(rel, list):
                raise BagError(f"{path}: metadata.yaml relative_file_paths is not a list")
            storage_files = []
            for r in rel:
                p = path / PurePath(str(r)).name
                if p.exists():
                    storage_files.append(p)
                else:
                    problems.append(f"storage file {p.name} listed in metadata.yaml is missing")
            if not rel:
                # Some v4 bags list no files; fall back to the folder's storage files.
                storage_files = sorted((p for p in path.iterdir() if p.suffix in STORAGE_SUFFIXES),
                                       key=_natural_key)
        else:
            storage_files = sorted((p for p in path.iterdir()
                                    if p.suffix in STORAGE_SUFFIXES or p.name.endswith((".db3.zstd",
                                                                                        ".mcap.zstd"))),
                                   key=_natural_key)
            if not storage_files:
                raise BagError(f"{path}: neither metadata.yaml nor .db3/.mcap storage files found")
            warnings.append("no metadata.yaml: playing the storage files found in the folder "
                            f"({', '.join(p.name for p in storage_files)})")
    elif path.suffix in STORAGE_SUFFIXES:
        storage_files = [path]
    else:
        raise BagError(f"{path}: not a rosbag2 folder nor a .mcap/.db3 file")

    version = None
    storage_id = None
    compression_mode = ""
    if meta is not None:
        version = meta.get("version")
        if not isinstance(version, int) or not 1 <= version <= 9:
            warnings.append(f"metadata version {version!r} is outside 1-9; reading it anyway")
        storage_id = meta.get("storage_identifier")
        if storage_id not in ("sqlite3", "mcap"):
            problems.append(f"storage_identifier {storage_id!r} is not supported (sqlite3, mcap); "
                            "guessing from file suffixes")
            storage_id = None
        compression_mode = str(meta.get("compression_mode") or "").lower()
        fmt = str(meta.get("compression_format") or "")
        if compression_mode in ("file", "message") and fmt != "zstd":
            raise BagError(f"{path}: compression format {fmt!r} is not supported (zstd only)")
    if not storage_files:
        raise BagError(f"{path}: no storage file to read ({'; '.join(problems)})")

    contents: list[StorageContent] = []
    with tempfile.TemporaryDirectory(prefix="ptz_bag_") as tmp:
        for f in storage_files:
            real = f
            if f.name.endswith(".zstd") or compression_mode == "file":
                try:
                    real = _decompress_file(f, Path(tmp))
                except Exception as exc:  # noqa: BLE001 - a corrupt compressed file is a bag problem
                    problems.append(f"{f.name}: cannot decompress ({exc})")
                    continue
            sid = storage_id or STORAGE_SUFFIXES.get(real.suffix)
            contents.append(read_storage(real, sid))
    for c in contents:
        problems.extend(c.problems)
    if compression_mode == "message":
        import zstandard

        dec = zstandard.ZstdDecompressor()
        for c in contents:
            good = []
            for tid, t, d in c.messages:
                try:
                    good.append((tid, t, dec.decompress(d)))
                except zstandard.ZstdError as exc:
                    problems.append(f"{c.path.name}: a message at t={t} ns cannot be decompressed ({exc})")
            c.messages = good

    # --- topics: metadata.yaml first (its order), then any topic only the storage declares -------
    topics: list[TopicInfo] = []
    by_name: dict[str, TopicInfo] = {}

    def qos_of(raw: Any, name: str) -> list[QosSpec]:
        try:
            return parse_offered_qos(raw)
        except QosError as exc:
            warnings.append(f"topic {name}: recorded QoS unreadable ({exc}); using defaults")
            return []

    if meta is not None:
        for entry in meta.get("topics_with_message_count") or []:
            try:
                tm = entry["topic_metadata"]
                name = str(tm["name"])
                info = TopicInfo(len(topics), name, normalize_type(str(tm["type"])),
                                 str(tm.get("serialization_format", "cdr")),
                                 qos_of(tm.get("offered_qos_profiles", ""), name),
                                 str(tm.get("type_description_hash", "") or ""),
                                 int(entry.get("message_count", 0)))
            except (KeyError, TypeError, ValueError) as exc:
                problems.append(f"metadata.yaml: malformed topic entry {entry!r} ({exc})")
                continue
            if name in by_name:
                warnings.append(f"metadata.yaml lists topic {name} twice; using the first entry")
                continue
            topics.append(info)
            by_name[name] = info
    id_maps: list[dict[int, int]] = []
    for c in contents:
        m: dict[int, int] = {}
        for sid, st in c.topics.items():
            info = by_name.get(st.name)
            if info is None:
                info = TopicInfo(len(topics), st.name, st.type, st.serialization_format,
                                 qos_of(st.offered_qos, st.name), st.type_description_hash)
                topics.append(info)
                by_name[st.name] = info
                if meta is not None:
                    warnings.append(f"topic {st.name} is in {c.path.name} but not in metadata.yaml")
            else:
                if st.type and st.type != info.type:
                    warnings.append(f"topic {st.name}: metadata.yaml type {info.type} but {c.path.name} "
                                    f"says {st.type}; using {info.type}")
                if st.serialization_format and st.serialization_format != info.serialization_format \
                        and info.serialization_format in SUPPORTED_FORMATS:
                    info.serialization_format = st.serialization_format
                if not info.offered_qos:
                    info.offered_qos = qos_of(st.offered_qos, st.name)
                if not info.type_description_hash:
                    info.type_description_hash = st.type_description_hash
            m[sid] = info.index
        id_maps.append(m)
    for info in topics:
        if info.serialization_format not in SUPPORTED_FORMATS:
            info.unplayable = (f"serialization format {info.serialization_format!r} is not supported "
                               f"(only {', '.join(SUPPORTED_FORMATS)})")

    # --- messages: flatten and order by (log time, file, position) -------------------------------
    n = sum(len(c.messages) for c in contents)
    t_ns = np.empty(n, dtype=np.int64)
    file_idx = np.empty(n, dtype=np.int32)
    seq = np.empty(n, dtype=np.int64)
    tix = np.empty(n, dtype=np.int32)
    data: list[bytes] = []
    k = 0
    for fi, (c, m) in enumerate(zip(contents, id_maps, strict=True)):
        for j, (sid, t, d) in enumerate(c.messages):
            t_ns[k], file_idx[k], seq[k], tix[k] = t, fi, j, m[sid]
            data.append(d)
            k += 1
    order = np.lexsort((seq, file_idx, t_ns))
    t_ns, tix = t_ns[order], tix[order]
    data = [data[i] for i in order]

    counts = np.bincount(tix, minlength=len(topics)) if len(topics) else np.zeros(0, int)
    for info in topics:
        info.message_count = int(counts[info.index])
        if info.declared_count is not None and info.message_count < info.declared_count:
            problems.append(f"topic {info.name}: metadata.yaml declares {info.declared_count} messages, "
                            f"only {info.message_count} are readable")
        if info.unplayable and info.message_count:
            problems.append(f"topic {info.name} ({info.message_count} messages) cannot be played: "
                            f"{info.unplayable}")
    custom: dict[str, str] = {}
    declared_start = declared_dur = None
    distro = ""
    if meta is not None:
        cd = meta.get("custom_data")
        if isinstance(cd, dict):
            custom = {str(a): str(b) for a, b in cd.items()}
        try:
            declared_start = int(meta["starting_time"]["nanoseconds_since_epoch"])
            declared_dur = int(meta["duration"]["nanoseconds"])
        except (KeyError, TypeError, ValueError):
            warnings.append("metadata.yaml has no valid starting_time/duration")
        distro = str(meta.get("ros_distro") or "")
        declared_total = meta.get("message_count")
        if isinstance(declared_total, int) and n < declared_total and not any(
                "declares" in p for p in problems):
            problems.append(f"metadata.yaml declares {declared_total} messages, only {n} are readable")
    if storage_id is None:
        kinds = {STORAGE_SUFFIXES.get(c.path.suffix, "?") for c in contents}
        storage_id = kinds.pop() if len(kinds) == 1 else "mixed"
    return Bag(path=path, storage_id=storage_id, version=version, topics=topics, t_ns=t_ns,
               topic_index=tix, data=data, files=list(storage_files), problems=problems,
               warnings=warnings, custom_data=custom, ros_distro=distro,
               declared_start_ns=declared_start, declared_duration_ns=declared_dur)
