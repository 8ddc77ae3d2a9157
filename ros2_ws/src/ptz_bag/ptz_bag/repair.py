"""What a bag holds and whether it was finished (`./scripts/ptz bag info`), and finishing an unfinished
one so that every tool reads it (`./scripts/ptz bag reindex`).

Reindexing does for each MCAP file without its summary (a killed recorder's last split) what
`mcap recover` does: the file's records are read in order (storage_mcap), copied into a new file
written by the mcap library's Writer (chunks, message indexes, summary, footer), which replaces it by
an atomic rename; then metadata.yaml is written again from what the storage files hold (files,
topics with their offered QoS, counts, times) and recorder.yaml, if any, says the bag is closed.
Every complete record is kept; an incomplete last record and records with an impossible log time
are not (the report says how many). A file that is corrupt rather than unfinished is left alone.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from .errors import BagError
from .metadata import (
    RECORDER_STATE,
    FileEntry,
    bag_information,
    find_layout,
    fsync_dir,
    read_recorder_state,
    write_yaml_atomic,
)
from .reader import Bag, open_bag
from .recording import CHUNK_BYTES, WRITER_LIBRARY, recorder_alive
from .storage_mcap import McapStorage

NS = 1_000_000_000


@dataclass
class FileRepair:
    """One MCAP file rewritten with its summary."""

    name: str
    messages: int  # messages copied (every complete one)
    impossible_times: int = 0  # records not copied: impossible log time


@dataclass
class ReindexReport:
    """What reindex() did to a bag."""

    path: Path
    rewritten: list[FileRepair] = field(default_factory=list)
    messages: int = 0
    topics: int = 0
    warnings: list[str] = field(default_factory=list)


def finish_mcap(path: Path) -> FileRepair | None:
    """Give an unfinished MCAP file its summary (rewritten, atomically replaced); None if it is
    finished already. BagError when it is corrupt (not merely unfinished): it is not touched then."""
    storage = McapStorage(path)
    try:
        ix = storage.index()
        corrupt = [p for p in ix.problems if "impossible log time" not in p]  # those records: dropped
        if corrupt:
            raise BagError(f"{path.name} is corrupt, not only unfinished ({'; '.join(corrupt)}); "
                           "not rewriting it")
        if not ix.unfinished and not ix.impossible_times:
            return None
        decl = storage.declarations
        tmp = path.with_name(path.name + ".reindex.tmp")
        with tmp.open("wb") as fh:
            writer = McapWriter(fh, chunk_size=CHUNK_BYTES, compression=CompressionType.NONE)
            writer.start(profile=decl.profile or "ros2", library=f"{WRITER_LIBRARY}, reindexed")
            schema_ids: dict[int, int] = {}
            channel_ids: dict[int, int] = {}
            for cid, ch in decl.channels.items():
                schema = decl.schemas.get(ch.schema_id)
                if schema is not None and ch.schema_id not in schema_ids:
                    schema_ids[ch.schema_id] = writer.register_schema(schema.name, schema.encoding,
                                                                      schema.data)
                channel_ids[cid] = writer.register_channel(ch.topic, ch.message_encoding,
                                                           schema_ids.get(ch.schema_id, 0), dict(ch.metadata))
            for cid, loc in zip(ix.topic_ids.tolist(), ix.locators.tolist(), strict=True):
                seq, log_t, pub_t, data = storage.fetch_record(loc)
                writer.add_message(channel_ids[cid], log_t, data, pub_t, seq)
            writer.finish()
            fh.flush()
            os.fsync(fh.fileno())
    finally:
        storage.close()
    os.replace(tmp, path)
    fsync_dir(path.parent)
    return FileRepair(path.name, ix.message_count, ix.impossible_times)


def _file_entries(bag: Bag) -> list[FileEntry]:
    out = []
    for k, f in enumerate(bag.files):
        t = bag.t_ns[bag.file_index == k]
        start = int(t.min()) if len(t) else 0
        out.append(FileEntry(f.name, start, int(t.max()) - start if len(t) else 0, len(t)))
    return out


def _topic_entries(bag: Bag) -> list[dict[str, Any]]:
    return [{"topic_metadata": {"name": t.name, "type": t.type,
                                "serialization_format": t.serialization_format,
                                "offered_qos_profiles": [q.to_v9() for q in t.offered_qos],
                                "type_description_hash": t.type_description_hash},
             "message_count": t.message_count} for t in bag.topics]


def reindex(path: str | Path) -> ReindexReport:
    """Finish the bag folder at `path`: its unfinished MCAP files get their summary, metadata.yaml is
    written from the storage files, recorder.yaml says closed. BagError when it cannot be done (not a
    folder, not MCAP, compressed, being recorded, a corrupt file)."""
    path = Path(path)
    if not path.is_dir():
        raise BagError(f"{path}: reindex works on a bag folder")
    state = read_recorder_state(path)
    if state is not None and recorder_alive(state):
        raise BagError(f"{path} is being recorded by process {state.get('pid')}; not reindexing it")
    layout = find_layout(path)
    if layout.compression_mode or any(f.suffix != ".mcap" for f in layout.storage_files):
        raise BagError(f"{path}: reindex handles uncompressed MCAP bags only")
    report = ReindexReport(path)
    for f in layout.storage_files:
        repaired = finish_mcap(f)
        if repaired is not None:
            report.rewritten.append(repaired)
    with open_bag(path) as bag:
        doc = bag_information(_file_entries(bag), _topic_entries(bag), bag.custom_data)
        report.messages, report.topics = bag.message_count, len(bag.topics)
        report.warnings = list(bag.warnings)
    write_yaml_atomic(path / "metadata.yaml", doc)
    if state is not None and state.get("state") != "closed":
        write_yaml_atomic(path / RECORDER_STATE, {**state, "state": "closed", "reindexed": True})
    return report


# --- info ----------------------------------------------------------------------------------------
@dataclass
class BagSummary:
    """What `ptz bag info` prints."""

    path: Path
    storage_id: str
    files: list[tuple[str, int, bool]]  # (name, messages, finished)
    topics: list[tuple[str, str, int]]  # (name, type, messages)
    messages: int
    start_ns: int
    end_ns: int
    finished: bool
    why_unfinished: list[str]
    recorder: dict[str, Any] | None
    warnings: list[str]
    problems: list[str]


def describe(path: str | Path) -> BagSummary:
    """Topics, counts, duration and whether the bag was finished (BagError when nothing is readable)."""
    path = Path(path)
    with open_bag(path) as bag:
        per_file = np.bincount(bag.file_index, minlength=len(bag.files))
        files = [(f.name, int(per_file[k]), f.name not in bag.unfinished) for k, f in enumerate(bag.files)]
        why = [f"{name} has no MCAP summary (recovered by a sequential read)" for name in bag.unfinished]
        state = read_recorder_state(path) if path.is_dir() else None
        if path.is_dir() and not (path / "metadata.yaml").exists():
            why.append("no metadata.yaml")
        if state is not None and state.get("state") != "closed":
            why.append(f"its recorder (pid {state.get('pid')}) "
                       f"{'is still recording' if recorder_alive(state) else 'did not close it'}")
        return BagSummary(path, bag.storage_id, files,
                          [(t.name, t.type, t.message_count) for t in bag.topics], bag.message_count,
                          bag.start_ns, bag.end_ns, not why, why, state, list(bag.warnings),
                          list(bag.problems))


def format_summary(s: BagSummary) -> str:
    """The text of `ptz bag info`."""
    lines = [f"bag:       {s.path}",
             f"storage:   {s.storage_id}, {len(s.files)} file(s)",
             f"messages:  {s.messages}",
             f"duration:  {(s.end_ns - s.start_ns) / NS:.3f} s (log time {s.start_ns} .. {s.end_ns} ns)",
             f"finished:  {'yes' if s.finished else 'no: ' + '; '.join(s.why_unfinished)}"]
    if s.recorder is not None:
        lost = s.recorder.get("lost")
        lines.append(f"recorder:  {s.recorder.get('state')}, {s.recorder.get('sessions', 1)} session(s)"
                     + ("" if lost is None else f", lost {lost} messages while recording"))
    lines.append("files:")
    lines += [f"  {name:<40} {n:>9} msgs  {'' if done else '(unfinished)'}".rstrip()
              for name, n, done in s.files]
    lines.append("topics:")
    width = max((len(n) for n, _, _ in s.topics), default=10)
    lines += [f"  {name:<{width}}  {n:>9} msgs  {typ}" for name, typ, n in s.topics]
    lines += [f"warning: {w}" for w in s.warnings]
    lines += [f"problem: {p}" for p in s.problems]
    if not s.finished:
        lines.append(f"(./scripts/ptz bag reindex {s.path} finishes it so that any tool reads it)")
    return "\n".join(lines)
