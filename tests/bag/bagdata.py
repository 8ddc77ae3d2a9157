"""Shared helpers of the bag tests: where the stock rosbag2 bags are, and an independent reader.

The independent reader uses only sqlite3 and the mcap library's own reader (not ptz_bag), so
tests compare the replay against the storage files themselves.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path
from typing import Any

import pytest
import yaml
from mcap.reader import make_reader

from ptz_testing import shared_dir

RESOURCES = shared_dir() / "data" / "rosbag2-test-resources"


def require_resources() -> Path:
    if not RESOURCES.is_dir():
        pytest.skip(f"stock rosbag2 bags not found at {RESOURCES} (set PTZ_SHARED_DIR to the shared/ folder)")
    return RESOURCES


def stock_bags() -> list[Path]:
    """Every stock bag: folders with metadata.yaml, folders of bare storage files, single files."""
    if not RESOURCES.is_dir():
        return []
    dirs = {p.parent for p in RESOURCES.rglob("metadata.yaml")}
    dirs |= {p.parent for p in RESOURCES.rglob("multiple_files_0.*")}
    singles = set(RESOURCES.glob("rosbag2_cpp/test/rosbag2_cpp/bags/*.*"))
    return sorted(dirs) + sorted(singles)


def bag_id(p: Path) -> str:
    return str(p.relative_to(RESOURCES)) if RESOURCES in p.parents else p.name


def storage_files(bag: Path) -> list[Path]:
    if bag.is_file():
        return [bag]
    meta = bag / "metadata.yaml"
    if meta.exists():
        info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
        rel = info.get("relative_file_paths") or []
        if rel:
            return [bag / Path(r).name for r in rel]
    return sorted(p for p in bag.iterdir() if p.suffix in (".db3", ".mcap"))


def raw_messages(bag: Path) -> list[tuple[str, int, bytes]]:
    """(topic, log time ns, data) of every message in the storage files, in file order."""
    out = []
    for f in storage_files(bag):
        if f.suffix == ".db3":
            con = sqlite3.connect(f"file:{f}?mode=ro&immutable=1", uri=True)
            try:
                out += [(n, int(t), bytes(d)) for n, t, d in con.execute(
                    "SELECT topics.name, messages.timestamp, messages.data FROM messages "
                    "JOIN topics ON messages.topic_id = topics.id ORDER BY messages.id")]
            finally:
                con.close()
        else:
            with f.open("rb") as fh:
                reader = make_reader(fh)
                out += [(ch.topic, m.log_time, bytes(m.data))
                        for _, ch, m in reader.iter_messages(log_time_order=False)]
    return out


def payloads(bag, topic: str | None = None) -> list[bytes]:
    """Every payload of an opened ptz_bag Bag (of one topic), streamed in its time order."""
    return [d for ti, _, d in bag.messages() if topic is None or bag.topics[ti].name == topic]


def metadata_version(bag: Path) -> int | None:
    meta = bag / "metadata.yaml" if bag.is_dir() else None
    if meta is None or not meta.exists():
        return None
    return yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]["version"]


def diagnostic_value(msg: Any, name: str, key: str) -> str | None:
    """The value of `key` in the status `name` of a DiagnosticArray, None if absent."""
    for status in msg.status:
        if status.name == name:
            for kv in status.values:
                if kv.key == key:
                    return kv.value
    return None
