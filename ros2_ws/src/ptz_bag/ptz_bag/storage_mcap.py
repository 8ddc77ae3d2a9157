"""Storage plugin 'mcap': MCAP files read record by record (no summary needed, so truncated files
still give their data), with the checks of the mcap library's StreamReader (magic, chunk CRCs,
data-section CRC).

A file that ends before its footer is *unfinished* (its writer was killed, or the power went): every
complete record is recovered, an incomplete last one dropped, and that is a warning, not a problem
(the reader decides, against metadata.yaml, whether messages are missing). Any other read error
(bad CRC, bad length, garbage) is a problem that stops the file.

Locator of a message: inside chunk k at byte offset p of the decompressed chunk, k << 32 | p; a
message record outside any chunk, -1 - (its file offset). A payload fetch decompresses its chunk
again; the last chunks used stay in a small cache (CHUNK_CACHE_BYTES), so playing in log-time order
decompresses each chunk about once while memory stays bounded whatever the file's size.
"""

from __future__ import annotations

import contextlib
import struct
import zlib
from collections import OrderedDict
from io import BytesIO
from pathlib import Path
from typing import IO

from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile, McapError, RecordLengthLimitExceeded
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, DataEnd, Header, Schema, Statistics
from mcap.stream_reader import CRCValidationError, read_magic

from .errors import BagError
from .storage import FileIndex, IndexBuilder, StorageTopic, normalize_type

_RECORD_HEAD = struct.Struct("<BQ")  # opcode, length
_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_MESSAGE_HEAD_BYTES = _MESSAGE_HEAD.size  # 22
RECORD_SIZE_LIMIT = 4 * 2**30  # as the mcap library's StreamReader: larger means a corrupt length
CHUNK_CACHE_BYTES = 16 * 2**20  # decompressed chunks kept for fetches (at least the last one)
_OFFSET_BITS = 32
_OP_MESSAGE, _OP_DECLARATIONS = int(Opcode.MESSAGE), (int(Opcode.CHANNEL), int(Opcode.SCHEMA))


def _read_body(stream: ReadDataStream, length: int) -> bytes:
    body = stream.read(length)
    if len(body) < length:
        raise EndOfFile()
    return body


def chunk_bytes(chunk: Chunk) -> bytes:
    """Decompressed content of a chunk, CRC-checked when the writer stored a CRC."""
    if chunk.compression == "zstd":
        import zstandard  # import cost: only zstd chunks need it

        data = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        import lz4.frame  # import cost: only lz4 chunks need it

        data = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "":
        data = bytes(chunk.data)
    else:
        raise McapError(f"unsupported chunk compression {chunk.compression!r}")
    if chunk.uncompressed_crc != 0 and zlib.crc32(data) != chunk.uncompressed_crc:
        raise CRCValidationError(chunk.uncompressed_crc, zlib.crc32(data), chunk)
    return data


class _Declarations:
    """Header, schemas, channels and the statistics record met while indexing a file."""

    def __init__(self) -> None:
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.topics: dict[int, StorageTopic] = {}
        self.declared_count: int | None = None
        self.profile = ""

    def add(self, op: int, body: bytes) -> None:
        if op == Opcode.SCHEMA:
            schema = Schema.read(ReadDataStream(BytesIO(body)))
            self.schemas[schema.id] = schema
        elif op == Opcode.CHANNEL:
            rec = Channel.read(ReadDataStream(BytesIO(body)))
            self.channels[rec.id] = rec
            schema = self.schemas.get(rec.schema_id)
            typ = schema.name if schema is not None else ""
            self.topics[rec.id] = StorageTopic(
                rec.topic, normalize_type(typ), rec.message_encoding,
                rec.metadata.get("offered_qos_profiles", ""), rec.metadata.get("topic_type_hash", ""))
        elif op == Opcode.STATISTICS:
            self.declared_count = Statistics.read(ReadDataStream(BytesIO(body))).message_count
        elif op == Opcode.HEADER:
            self.profile = Header.read(ReadDataStream(BytesIO(body))).profile


class _UnfinishedError(Exception):
    """The file ends before its footer (offset: where the incomplete record began, or the end)."""

    def __init__(self, offset: int, partial: bool) -> None:
        super().__init__(offset)
        self.offset = offset
        self.partial = partial  # an incomplete record at the end was dropped


class McapStorage:
    """Reads one MCAP file (StoragePlugin)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._chunk_offsets: list[int] = []  # file offset of chunk record k
        self._fh: IO[bytes] | None = None
        self._cache: OrderedDict[int, bytes] = OrderedDict()
        self._cache_bytes = 0
        self.declarations = _Declarations()  # filled by index(): schemas, channels, profile

    # --- index ------------------------------------------------------------------------------
    def index(self) -> FileIndex:
        """Topics and every message record; a read error stops the file (what was read is kept), a
        missing footer makes it unfinished (a warning, every complete record recovered)."""
        builder = IndexBuilder()
        decl = self.declarations = _Declarations()
        problems: list[str] = []
        warnings: list[str] = []
        unfinished = False
        try:
            with self.path.open("rb") as fh:
                self._scan(fh, builder, decl)
        except _UnfinishedError as end:
            unfinished = True
            tail = ", an incomplete record at its end dropped" if end.partial else ""
            warnings.append(f"{self.path.name}: unfinished (no MCAP summary/footer: its writer did not close "
                            f"it); recovered {len(builder)} messages on {len(decl.topics)} topics by reading "
                            f"its records in order{tail}")
        except (McapError, ValueError, EOFError, OSError, MemoryError, KeyError) as exc:
            detail = str(exc) or "unexpected end of file"
            problems.append(f"{self.path.name}: MCAP read stopped ({type(exc).__name__}: {detail}); "
                            f"{len(builder)} messages read before it")
        except Exception as exc:  # noqa: BLE001 - any decoder failure on a corrupt file is a bag problem
            problems.append(f"{self.path.name}: MCAP read stopped ({type(exc).__name__}: {exc}); "
                            f"{len(builder)} messages read before it")
        out = builder.finish(self.path, decl.topics, problems, "messages on undeclared channel ids")
        out.warnings, out.unfinished = warnings, unfinished
        found = out.message_count + builder.impossible_times
        if decl.declared_count is not None and decl.declared_count != found and not problems:
            problems.append(f"{self.path.name}: statistics record says {decl.declared_count} messages, "
                            f"{out.message_count} found")
        return out

    def _scan(self, fh: IO[bytes], builder: IndexBuilder, decl: _Declarations) -> None:
        """The mcap library's StreamReader loop, noting where each message is; _UnfinishedError at an
        end of file before the footer."""
        stream = ReadDataStream(fh, calculate_crc=True)
        try:
            read_magic(stream)
        except EndOfFile:  # killed right after it was created
            raise _UnfinishedError(0, stream.count > 0) from None
        while True:
            crc_before = stream.checksum()
            offset = stream.count
            try:
                op = stream.read1()
                length = stream.read8()
                if length > RECORD_SIZE_LIMIT:
                    raise RecordLengthLimitExceeded(op, length, RECORD_SIZE_LIMIT)
                body = _read_body(stream, length)
            except (EndOfFile, struct.error):  # struct.error: a record head cut short
                raise _UnfinishedError(offset, stream.count > offset) from None
            if op == Opcode.CHUNK:
                self._index_chunk(Chunk.read(ReadDataStream(BytesIO(body))), offset, builder, decl)
            elif op == Opcode.MESSAGE:
                channel_id, _, log_time, _ = _MESSAGE_HEAD.unpack_from(body, 0)
                builder.add(channel_id, log_time, -1 - offset)
            elif op == Opcode.DATA_END:
                end = DataEnd.read(ReadDataStream(BytesIO(body)))
                if end.data_section_crc not in (0, crc_before):
                    raise CRCValidationError(end.data_section_crc, crc_before, end)
            elif op == Opcode.FOOTER:
                with contextlib.suppress(EndOfFile):  # the summary is whole: a cut closing magic is harmless
                    read_magic(stream)
                return
            else:
                decl.add(op, body)

    def _index_chunk(self, chunk: Chunk, offset: int, builder: IndexBuilder, decl: _Declarations) -> None:
        """Split a chunk with struct over its decompressed bytes (the library's per-record parsing
        in Python is slower); schema and channel records use the library's parsers."""
        data = chunk_bytes(chunk)
        k = len(self._chunk_offsets)
        self._chunk_offsets.append(offset)
        base = k << _OFFSET_BITS
        pos, n = 0, len(data)
        if n >= 1 << _OFFSET_BITS:
            raise McapError(f"a chunk of {n} bytes is too large to index")
        while pos < n:
            op, length = _RECORD_HEAD.unpack_from(data, pos)
            end = pos + 9 + length
            if end > n:
                raise McapError(f"a record overruns its chunk ({end} > {n} bytes)")
            if op == _OP_MESSAGE:
                channel_id, _, log_time, _ = _MESSAGE_HEAD.unpack_from(data, pos + 9)
                builder.add(channel_id, log_time, base | pos)
            elif op in _OP_DECLARATIONS:
                decl.add(op, data[pos + 9:end])
            pos = end

    # --- fetch ------------------------------------------------------------------------------
    def _file(self) -> IO[bytes]:
        if self._fh is None:
            self._fh = self.path.open("rb")
        return self._fh

    def _read_record(self, offset: int) -> tuple[int, bytes]:
        fh = self._file()
        fh.seek(offset)
        head = fh.read(_RECORD_HEAD.size)
        if len(head) < _RECORD_HEAD.size:
            raise EndOfFile()
        op, length = _RECORD_HEAD.unpack(head)
        body = fh.read(length)
        if len(body) < length:
            raise EndOfFile()
        return op, body

    def _chunk(self, k: int) -> bytes:
        data = self._cache.get(k)
        if data is not None:
            self._cache.move_to_end(k)
            return data
        _, body = self._read_record(self._chunk_offsets[k])
        data = chunk_bytes(Chunk.read(ReadDataStream(BytesIO(body))))
        self._cache[k] = data
        self._cache_bytes += len(data)
        while self._cache_bytes > CHUNK_CACHE_BYTES and len(self._cache) > 1:
            _, old = self._cache.popitem(last=False)
            self._cache_bytes -= len(old)
        return data

    def fetch(self, locator: int) -> bytes:
        return self.fetch_record(locator)[3]

    def fetch_record(self, locator: int) -> tuple[int, int, int, bytes]:
        """(sequence, log time, publish time, data) of the Message record at `locator`."""
        try:
            if locator < 0:
                _, body = self._read_record(-1 - locator)
                _, seq, log_t, pub_t = _MESSAGE_HEAD.unpack_from(body, 0)
                return seq, log_t, pub_t, body[_MESSAGE_HEAD_BYTES:]
            data = self._chunk(locator >> _OFFSET_BITS)
            pos = locator & ((1 << _OFFSET_BITS) - 1)
            _, length = _RECORD_HEAD.unpack_from(data, pos)
            _, seq, log_t, pub_t = _MESSAGE_HEAD.unpack_from(data, pos + 9)
            return seq, log_t, pub_t, data[pos + 9 + _MESSAGE_HEAD_BYTES:pos + 9 + length]
        except (McapError, ValueError, OSError, EOFError, struct.error) as exc:
            raise BagError(f"{self.path.name}: a message cannot be read any more "
                           f"({type(exc).__name__}: {exc})") from None

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        self._cache.clear()
        self._cache_bytes = 0
