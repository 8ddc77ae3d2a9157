"""ptz_bag's storage plugins and streaming reader: the plugin mapping and protocol, payloads read on
demand with memory bounded whatever the bag's size, random access equal to the stream, no rclpy."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import yaml
from bagdata import payloads, raw_messages, require_resources, storage_files
from rosbags.rosbag2 import StoragePlugin as RosbagsStorage
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

import ptz_bag
import ptz_bag.storage_mcap
from ptz_bag import STORAGE_PLUGINS, BagError, StoragePlugin, UnknownStorageError, open_bag, storage_plugin

STRING_DEF = "string data\n"
STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
PACKAGE_DIR = Path(ptz_bag.__file__).resolve().parent
ROS_MODULES = {"record_node", "replay_node", "replay_delivery_node"}  # the ROS adapters; the rest: library
ROS_ROOTS = {"rclpy", "ptz_common", "ptz_msgs", "std_msgs", "std_srvs", "rosgraph_msgs", "builtin_interfaces"}


def cdr_string(s: str) -> bytes:
    b = s.encode() + b"\0"
    return b"\x00\x01\x00\x00" + len(b).to_bytes(4, "little") + b


def write_bag(path: Path, storage: str, n: int, size: int,
              compression: CompressionMode | None = None) -> list[tuple[str, int, bytes]]:
    """n std_msgs/String messages of about `size` bytes each, times not in write order."""
    w = Writer(path, version=9, storage_plugin=RosbagsStorage[storage.upper()])
    if compression is not None:
        w.set_compression(compression, CompressionFormat.ZSTD)
    w.open()
    conns = [w.add_connection(f"/t{k}", "std_msgs/msg/String", msgdef=STRING_DEF, rihs01=STRING_HASH)
             for k in range(2)]
    sent = []
    for i in range(n):
        t = 1_000_000 + (i * 7919) % (3 * n)  # out of order, with equal times
        d = cdr_string(f"{i:06d}" + "x" * size)
        w.write(conns[i % 2], t, d)
        sent.append((f"/t{i % 2}", t, d))
    w.close()
    return sent


# --- the plugin mapping and protocol ------------------------------------------------------------
def test_plugin_mapping_is_explicit_and_each_plugin_indexes_and_fetches():
    """STORAGE_PLUGINS names both rosbag2 plugins; each lists topics, indexes and fetches on demand."""
    root = require_resources()
    assert set(STORAGE_PLUGINS) == {"sqlite3", "mcap"}
    for storage_id, rel in (("sqlite3", "rosbag2_py/test/resources/sqlite3/wbag"),
                            ("mcap", "rosbag2_py/test/resources/mcap/wbag")):
        assert storage_plugin(storage_id) is STORAGE_PLUGINS[storage_id]
        f = storage_files(root / rel)[0]
        plugin = storage_plugin(storage_id)(f)
        assert isinstance(plugin, StoragePlugin)
        index = plugin.index()
        assert not index.problems and index.message_count > 0
        expected = raw_messages(f)  # (topic, log time, bytes) in file order
        got = [(index.topics[int(tid)].name, int(t), plugin.fetch(int(loc)))
               for tid, t, loc in zip(index.topic_ids, index.t_ns, index.locators, strict=True)]
        assert got == expected
        plugin.close()


def test_unknown_storage_id_errors_clearly(tmp_path):
    with pytest.raises(UnknownStorageError, match=r"'rosbag_v1' is not supported \(sqlite3, mcap\)"):
        storage_plugin("rosbag_v1")
    assert issubclass(UnknownStorageError, BagError)
    # in metadata.yaml: a problem that names it, and the files are read by their suffix
    root = require_resources()
    bag = tmp_path / "wbag"
    shutil.copytree(root / "rosbag2_py/test/resources/mcap/wbag", bag)
    meta = bag / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    doc["rosbag2_bagfile_information"]["storage_identifier"] = "rosbag_v1"
    meta.write_text(yaml.safe_dump(doc))
    b = open_bag(bag)
    assert any("'rosbag_v1' is not supported" in p for p in b.problems)
    assert b.storage_id == "mcap" and b.message_count == 6074


# --- streaming -----------------------------------------------------------------------------------
@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_stream_keeps_only_the_index(tmp_path, monkeypatch, storage):
    """Opening and streaming a 24 MB bag allocates a few MB at most (a reader holding the payloads
    would need the whole 24 MB): the index, one cached chunk, one message."""
    monkeypatch.setattr(ptz_bag.storage_mcap, "CHUNK_CACHE_BYTES", 2 * 2**20)
    n, size = 240, 100_000
    sent = write_bag(tmp_path / "big", storage, n, size)
    tracemalloc.start()
    try:
        bag = open_bag(tmp_path / "big")
        prev_t, count, total = -1, 0, 0
        for ti, t, data in bag.messages():
            assert t >= prev_t and bag.topics[ti].name == f"/t{int(data[8:14]) % 2}"
            prev_t, count, total = t, count + 1, total + len(data)
            del data
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert count == n and total >= n * size
    assert peak < 8 * 2**20, f"peak {peak / 2**20:.1f} MB while streaming {total / 2**20:.0f} MB"
    index_bytes = sum(a.nbytes for a in (bag.t_ns, bag.topic_index, bag.file_index, bag.locator))
    assert index_bytes == 24 * n  # per message: log time, topic, file, locator
    assert not any(isinstance(v, list | tuple) and v and isinstance(v[0], bytes) for v in vars(bag).values())
    # the stream is the stable (log time, write order) sort of what was written
    assert [(bag.topics[ti].name, t, d) for ti, t, d in bag.messages()] == sorted(sent, key=lambda m: m[1])


@pytest.mark.parametrize("compression", [None, CompressionMode.FILE, CompressionMode.MESSAGE])
@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_random_access_equals_stream(tmp_path, storage, compression):
    write_bag(tmp_path / "b", storage, 3000, 50, compression)
    with open_bag(tmp_path / "b") as bag:
        streamed = payloads(bag)
        assert len(streamed) == bag.message_count == 3000 and not bag.problems
        rng = np.random.default_rng(7)
        for i in rng.permutation(bag.message_count)[:500]:
            assert bag.payload(int(i)) == streamed[i]
        subset = sorted(int(i) for i in rng.choice(bag.message_count, 40, replace=False))
        assert [d for _, _, d in bag.messages(subset)] == [streamed[i] for i in subset]
        tmpdir = Path(bag.tmpdir.name) if bag.tmpdir is not None else None
        assert (tmpdir is not None) == (compression == CompressionMode.FILE)
    with pytest.raises(BagError, match="closed"):
        bag.payload(0)
    assert tmpdir is None or not tmpdir.exists()  # the decompressed file went with the bag


def test_fetch_error_while_streaming_is_a_problem(tmp_path):
    """A storage file damaged after it was indexed: the stream skips what it cannot read, noted."""
    write_bag(tmp_path / "b", "mcap", 2000, 2000)  # several chunks
    bag = open_bag(tmp_path / "b")
    assert not bag.problems
    f = bag.files[0]
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    got = payloads(bag)
    assert 0 < len(got) < bag.message_count
    assert bag.problems and all(f.name in p for p in bag.problems)


# --- ROS-free ------------------------------------------------------------------------------------
def test_library_modules_never_import_rclpy():
    """Every module but the nodes' is ROS-free: no rclpy, no ROS message package, even deferred."""
    library = [p for p in PACKAGE_DIR.glob("*.py") if p.stem not in ROS_MODULES]
    assert {p.stem for p in library} >= {"reader", "storage", "storage_mcap", "storage_sqlite3", "player",
                                         "delivery", "recording", "repair"}
    for p in library:
        for node in ast.walk(ast.parse(p.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(n.split(".")[0] in ROS_ROOTS for n in names), f"{p.name} imports {names}"
    code = ("import sys, ptz_bag, " + ", ".join(f"ptz_bag.{p.stem}" for p in library if p.stem != "__init__")
            + "; assert 'rclpy' not in sys.modules, 'rclpy imported'")
    subprocess.run([sys.executable, "-c", code], check=True)
