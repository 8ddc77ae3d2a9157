"""Direct readers of rosbag2 storage files (sqlite3 .db3 and MCAP), independent of metadata.yaml.

Why not rosbags' reader: it matches storage connections to metadata.yaml topics by QoS too, so a
topic whose QoS string differs between the two (common in the stock rosbag2 test bags) yields no
messages. Here every message row / MCAP Message record is read as stored. A read error (truncated or
corrupt file) stops that file: what was read before it is kept, the error is returned as a problem.
"""

from __future__ import annotations

import sqlite3
import struct
import zlib
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, Message, Metadata, Schema, Statistics
from mcap.stream_reader import CRCValidationError, StreamReader

_RECORD_HEAD = struct.Struct("<BQ")  # opcode, length
_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE = 0x03, 0x04, 0x05


@dataclass
class StorageTopic:
    """A topic as one storage file declares it."""

    name: str
    type: str
    serialization_format: str
    offered_qos: object = ""  # raw offered_qos_profiles value (YAML string), parsed later
    type_description_hash: str = ""


@dataclass
class StorageContent:
    """Everything read from one storage file: topics by storage id and messages in file order."""

    path: Path
    topics: dict[int, StorageTopic] = field(default_factory=dict)
    # (storage topic id, log time ns, data) in file order (sqlite: by row id; MCAP: by record order)
    messages: list[tuple[int, int, bytes]] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    declared_count: int | None = None  # message count the file itself claims (MCAP statistics)
    embedded_metadata: str | None = None  # MCAP 'rosbag2' metadata record (serialized metadata.yaml)


def normalize_type(type_name: str) -> str:
    """'pkg/Type' (old bags) -> 'pkg/msg/Type'; 'pkg/msg/Type' and 'pkg/srv/X_Event' unchanged."""
    parts = type_name.strip().split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return type_name.strip()


def read_sqlite3(path: Path) -> StorageContent:
    """Read a rosbag2 sqlite3 file (schema versions without and with metadata/definitions tables)."""
    out = StorageContent(path)
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro&immutable=1", uri=True)
    except sqlite3.Error as exc:
        out.problems.append(f"{path.name}: cannot open as sqlite3: {exc}")
        return out
    try:
        try:
            cols = {r[1] for r in con.execute("PRAGMA table_info(topics)")}
            if not cols:
                out.problems.append(f"{path.name}: not a rosbag2 sqlite3 file (no 'topics' table)")
                return out
            sel = ["id", "name", "type", "serialization_format"]
            sel.append("offered_qos_profiles" if "offered_qos_profiles" in cols else "''")
            sel.append("type_description_hash" if "type_description_hash" in cols else "''")
            for tid, name, typ, fmt, qos, thash in con.execute(f"SELECT {', '.join(sel)} FROM topics"):
                out.topics[int(tid)] = StorageTopic(name, normalize_type(typ), fmt, qos or "", thash or "")
        except sqlite3.Error as exc:
            out.problems.append(f"{path.name}: cannot read the topics table: {exc}")
            return out
        last_id = None
        try:
            cur = con.execute("SELECT id, topic_id, timestamp, data FROM messages ORDER BY id")
            for row_id, topic_id, t_ns, data in cur:
                out.messages.append((int(topic_id), int(t_ns), bytes(data)))
                last_id = row_id
        except sqlite3.Error as exc:
            where = f"after row id {last_id}" if last_id is not None else "before the first row"
            out.problems.append(f"{path.name}: messages table unreadable {where} ({exc}); "
                                f"{len(out.messages)} messages read")
        unknown = {t for t, _, _ in out.messages if t not in out.topics}
        if unknown:
            out.problems.append(f"{path.name}: messages reference unknown topic ids {sorted(unknown)}")
            out.messages = [m for m in out.messages if m[0] in out.topics]
    finally:
        con.close()
    return out


def _chunk_bytes(chunk: Chunk) -> bytes:
    """Decompressed content of a chunk, CRC-checked when the writer stored a CRC."""
    if chunk.compression == "zstd":
        import zstandard

        data = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        import lz4.frame

        data = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "":
        data = bytes(chunk.data)
    else:
        raise McapError(f"unsupported chunk compression {chunk.compression!r}")
    if chunk.uncompressed_crc != 0 and zlib.crc32(data) != chunk.uncompressed_crc:
        raise CRCValidationError(chunk.uncompressed_crc, zlib.crc32(data), chunk)
    return data


def read_mcap(path: Path) -> StorageContent:
    """Read an MCAP file record by record (no summary needed, so truncated files still give data).

    Chunks are split with struct over the decompressed bytes (the mcap library parses each record
    in Python, ~3x slower); schema and channel records inside chunks use the library's parsers.
    """
    out = StorageContent(path)
    schemas: dict[int, str] = {}
    messages = out.messages

    def on_record(rec: object) -> None:
        if isinstance(rec, Message):
            messages.append((rec.channel_id, rec.log_time, rec.data))
        elif isinstance(rec, Channel):
            typ = schemas.get(rec.schema_id, "")
            out.topics[rec.id] = StorageTopic(
                rec.topic, normalize_type(typ), rec.message_encoding,
                rec.metadata.get("offered_qos_profiles", ""), rec.metadata.get("topic_type_hash", ""))
        elif isinstance(rec, Schema):
            schemas[rec.id] = rec.name
        elif isinstance(rec, Statistics):
            out.declared_count = rec.message_count
        elif isinstance(rec, Metadata) and rec.name == "rosbag2":
            out.embedded_metadata = rec.metadata.get("serialized_metadata")

    try:
        with path.open("rb") as fh:
            reader = StreamReader(fh, emit_chunks=True, validate_crcs=True)
            for rec in reader.records:
                if not isinstance(rec, Chunk):
                    on_record(rec)
                    continue
                data = _chunk_bytes(rec)
                pos, n = 0, len(data)
                while pos < n:
                    op, length = _RECORD_HEAD.unpack_from(data, pos)
                    pos += 9
                    end = pos + length
                    if end > n:
                        raise McapError(f"a record overruns its chunk ({end} > {n} bytes)")
                    if op == _OP_MESSAGE:
                        channel_id, _, log_time, _ = _MESSAGE_HEAD.unpack_from(data, pos)
                        messages.append((channel_id, log_time, data[pos + 22:end]))
                    elif op == _OP_CHANNEL:
                        on_record(Channel.read(ReadDataStream(BytesIO(data[pos:end]))))
                    elif op == _OP_SCHEMA:
                        on_record(Schema.read(ReadDataStream(BytesIO(data[pos:end]))))
                    pos = end
    except (McapError, ValueError, EOFError, OSError, MemoryError, KeyError) as exc:
        what = type(exc).__name__
        detail = str(exc) or "unexpected end of file"
        out.problems.append(f"{path.name}: MCAP read stopped ({what}: {detail}); "
                            f"{len(out.messages)} messages read before it")
    except Exception as exc:  # noqa: BLE001 - any decoder failure on a corrupt file is a bag problem
        out.problems.append(f"{path.name}: MCAP read stopped ({type(exc).__name__}: {exc}); "
                            f"{len(out.messages)} messages read before it")
    unknown = {c for c, _, _ in out.messages if c not in out.topics}
    if unknown:
        out.problems.append(f"{path.name}: messages on undeclared channel ids {sorted(unknown)}")
        out.messages = [m for m in out.messages if m[0] in out.topics]
    if out.declared_count is not None and out.declared_count != len(out.messages) and not out.problems:
        out.problems.append(f"{path.name}: statistics record says {out.declared_count} messages, "
                            f"{len(out.messages)} found")
    return out


def read_storage(path: Path, storage_id: str | None = None) -> StorageContent:
    """Read one storage file; the plugin comes from `storage_id` or the file's suffix."""
    kind = storage_id or {".db3": "sqlite3", ".mcap": "mcap"}.get(path.suffix)
    if kind == "sqlite3":
        return read_sqlite3(path)
    if kind == "mcap":
        return read_mcap(path)
    out = StorageContent(path)
    out.problems.append(f"{path.name}: unsupported storage {kind or path.suffix!r} (sqlite3 or mcap)")
    return out
