"""Storage plugin 'sqlite3': rosbag2 .db3 files (schemas without and with metadata/definitions tables).

The locator of a message is its row id; a payload is one `SELECT data ... WHERE id = ?`.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

from .errors import BagError
from .storage import FileIndex, IndexBuilder, StorageTopic, normalize_type


class Sqlite3Storage:
    """Reads one rosbag2 sqlite3 file (StoragePlugin)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._con: sqlite3.Connection | None = None

    def _connect(self) -> sqlite3.Connection:
        if self._con is None:
            # read only, never locked; fetched from the replay's playback thread and its services
            # (the Bag serialises the calls)
            self._con = sqlite3.connect(f"file:{self.path}?mode=ro&immutable=1", uri=True,
                                        check_same_thread=False)
        return self._con

    def index(self) -> FileIndex:
        """Topics and every message row (data read, to find corrupt pages, then dropped)."""
        problems: list[str] = []
        builder = IndexBuilder()
        topics: dict[int, StorageTopic] = {}
        try:
            con = self._connect()
        except sqlite3.Error as exc:
            problems.append(f"{self.path.name}: cannot open as sqlite3: {exc}")
            return builder.finish(self.path, topics, problems, "")
        if self._read_topics(con, topics, problems):
            self._read_rows(con, builder, problems)
        return builder.finish(self.path, topics, problems, "messages reference unknown topic ids")

    def _read_topics(self, con: sqlite3.Connection, topics: dict[int, StorageTopic],
                     problems: list[str]) -> bool:
        """Fill `topics` from the topics table; False (with a problem) when there is none."""
        try:
            cols = {r[1] for r in con.execute("PRAGMA table_info(topics)")}
            if not cols:
                problems.append(f"{self.path.name}: not a rosbag2 sqlite3 file (no 'topics' table)")
                return False
            sel = ["id", "name", "type", "serialization_format"]
            sel.append("offered_qos_profiles" if "offered_qos_profiles" in cols else "''")
            sel.append("type_description_hash" if "type_description_hash" in cols else "''")
            for tid, name, typ, fmt, qos, thash in con.execute(f"SELECT {', '.join(sel)} FROM topics"):
                topics[int(tid)] = StorageTopic(name, normalize_type(typ), fmt, qos or "", thash or "")
        except sqlite3.Error as exc:
            problems.append(f"{self.path.name}: cannot read the topics table: {exc}")
            return False
        return True

    def _read_rows(self, con: sqlite3.Connection, builder: IndexBuilder, problems: list[str]) -> None:
        last_id = None
        try:
            cur = con.execute("SELECT id, topic_id, timestamp, data FROM messages ORDER BY id")
            for row_id, topic_id, t_ns, _data in cur:
                try:
                    t = int(t_ns)  # a REAL beyond 2^63 becomes an int the builder skips and counts
                except (TypeError, ValueError, OverflowError):  # NULL, text, inf/nan
                    t = -1
                builder.add(int(topic_id), t, int(row_id))
                last_id = row_id
        except sqlite3.Error as exc:
            where = f"after row id {last_id}" if last_id is not None else "before the first row"
            problems.append(f"{self.path.name}: messages table unreadable {where} ({exc}); "
                            f"{len(builder)} messages read")

    def fetch(self, locator: int) -> bytes:
        try:
            cur = self._connect().execute("SELECT data FROM messages WHERE id = ?", (int(locator),))
            row = cur.fetchone()
        except sqlite3.Error as exc:
            raise BagError(f"{self.path.name}: row {locator} cannot be read ({exc})") from None
        if row is None:
            raise BagError(f"{self.path.name}: row {locator} is gone")
        return bytes(row[0])

    def close(self) -> None:
        if self._con is not None:
            self._con.close()
            self._con = None
