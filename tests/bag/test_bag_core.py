"""Unit tests of the ROS-free bag core (ptz_bag): reading, ordering, QoS, playback timing, writing."""

from __future__ import annotations

import shutil
import sqlite3
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from bagdata import bag_id, metadata_version, payloads, raw_messages, require_resources, stock_bags
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

from ptz_bag import (
    BagError,
    PlaybackOptions,
    Player,
    QosSpec,
    SplitBagWriter,
    TopicFilter,
    TypeCatalog,
    open_bag,
    parse_offered_qos,
    parse_remaps,
    plan_indices,
    playback_qos,
    select_topics,
    to_rosbags_qos,
)

STRING_DEF = "string data\n"
STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"


def cdr_string(s: str) -> bytes:
    """CDR (little endian) of std_msgs/String, built by hand so the test needs no rclpy."""
    b = s.encode() + b"\0"
    return b"\x00\x01\x00\x00" + len(b).to_bytes(4, "little") + b


# --- stock rosbag2 bags ------------------------------------------------------------------------
@pytest.mark.parametrize("bag", stock_bags(), ids=bag_id)
def test_stock_bag_matches_storage_files(bag: Path):
    """Every message of every stock bag is read, bytes identical to the sqlite3 rows / MCAP records."""
    require_resources()
    b = open_bag(bag)
    expected = raw_messages(bag)
    assert b.message_count == len(expected) > 0 or "empty" in bag.name
    got = [(b.topics[ti].name, t, d) for ti, t, d in b.messages()]
    assert Counter(got) == Counter(expected)
    assert np.all(np.diff(b.t_ns) >= 0), "messages are not in log-time order"
    # Stable tie-break: equal times keep file order (and the file's own record order).
    assert got == sorted(expected, key=lambda m: m[1])  # Python's sort is stable
    if "wrong_rmw" not in str(bag):
        assert b.problems == []


def test_stock_bags_cover_both_storages_and_all_versions():
    require_resources()
    bags = [b for b in stock_bags() if b.is_dir()]
    versions = {(open_bag(b).storage_id, metadata_version(b)) for b in bags}
    assert {v for s, v in versions if s == "sqlite3"} >= {4, 5, 7, 8}
    assert {v for s, v in versions if s == "mcap"} >= {4, 5, 6, 7, 8}


@pytest.mark.parametrize("rel", ["rosbag2_py/test/resources/sqlite3/talker",
                                 "rosbag2_py/test/resources/mcap/convert_a",
                                 "rosbag2_transport/test/resources/sqlite3/rewriter_b"])
def test_reads_topics_rosbags_misses(rel: str):
    """rosbags' reader drops topics whose QoS differs between metadata.yaml and storage; we do not."""
    root = require_resources()
    bag = root / rel
    with Reader(bag) as r:
        rosbags_count = sum(1 for _ in r.messages())
    ours = open_bag(bag)
    assert rosbags_count < ours.message_count == len(raw_messages(bag))


def test_wrong_serialization_bags_fail_clearly():
    root = require_resources()
    for storage in ("sqlite3", "mcap"):
        b = open_bag(root / f"rosbag2_tests/resources/{storage}/wrong_rmw_test")
        assert b.problems and all("wrong_format" in p for p in b.problems)
        chosen, _ = select_topics(b, PlaybackOptions())
        assert chosen == []


def test_folder_without_metadata_plays_with_warning():
    root = require_resources()
    b = open_bag(root / "rosbag2_py/test/resources/mcap/reindex_test_bags/multiple_files")
    assert b.message_count == 3177 and not b.problems
    assert any("no metadata.yaml" in w for w in b.warnings)


def test_old_type_names_are_normalized():
    root = require_resources()
    b = open_bag(root / "rosbag2_transport/test/resources/sqlite3/test_bag_for_seek")
    assert b.topics[0].type == "test_msgs/msg/BasicTypes"


# --- corrupt / truncated bags -------------------------------------------------------------------
def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def test_truncated_mcap_plays_readable_prefix(tmp_path):
    root = require_resources()
    bag = _copy(root / "rosbag2_py/test/resources/mcap/wbag", tmp_path / "wbag")
    full = open_bag(bag)
    f = bag / "wbag_2.mcap"
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 4])  # cuts the data section
    b = open_bag(bag)
    assert b.problems and any("wbag_2.mcap" in p for p in b.problems)
    assert 0 < b.message_count < full.message_count
    assert Counter(payloads(b)) <= Counter(payloads(full))  # only real messages, none invented


def test_corrupt_sqlite_reports_and_keeps_rest(tmp_path):
    root = require_resources()
    bag = _copy(root / "rosbag2_py/test/resources/sqlite3/wbag", tmp_path / "wbag")
    full = open_bag(bag)
    f = bag / "wbag_1.db3"
    f.write_bytes(f.read_bytes()[:4096])  # only the first page survives
    b = open_bag(bag)
    assert any("wbag_1.db3" in p for p in b.problems)
    assert any("declares" in p for p in b.problems)  # counts below metadata.yaml are reported
    assert 0 < b.message_count < full.message_count
    assert Counter(payloads(b)) <= Counter(payloads(full))


def test_missing_storage_file_is_a_problem(tmp_path):
    root = require_resources()
    bag = _copy(root / "rosbag2_py/test/resources/sqlite3/wbag", tmp_path / "wbag")
    (bag / "wbag_4.db3").unlink()
    b = open_bag(bag)
    assert any("wbag_4.db3" in p and "missing" in p for p in b.problems)
    assert b.message_count == 6074 - 1108


def test_unreadable_bags_raise(tmp_path):
    with pytest.raises(BagError, match="does not exist"):
        open_bag(tmp_path / "nope")
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "metadata.yaml").write_text("{{{ not yaml")
    with pytest.raises(BagError, match=r"metadata\.yaml"):
        open_bag(tmp_path / "bad")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    b = open_bag(junk)
    assert b.message_count == 0 and b.problems


# --- compression, ordering, custom data (bags written here) --------------------------------------
@pytest.mark.parametrize("mode", [CompressionMode.FILE, CompressionMode.MESSAGE])
@pytest.mark.parametrize("plugin", [StoragePlugin.SQLITE3, StoragePlugin.MCAP])
def test_compressed_bags(tmp_path, mode, plugin):
    path = tmp_path / "c"
    with Writer(path, version=9, storage_plugin=plugin) as w:
        pass
    shutil.rmtree(path)
    w = Writer(path, version=9, storage_plugin=plugin)
    w.set_compression(mode, CompressionFormat.ZSTD)
    w.open()
    c = w.add_connection("/s", "std_msgs/msg/String", msgdef=STRING_DEF, rihs01=STRING_HASH)
    sent = [cdr_string(f"m{i}" * (i % 7)) for i in range(50)]
    for i, d in enumerate(sent):
        w.write(c, 1000 + i, d)
    w.close()
    b = open_bag(path)
    assert payloads(b) == sent and not b.problems


def test_equal_times_tie_break_is_file_then_position(tmp_path):
    w = SplitBagWriter(tmp_path / "t", max_bytes=1)  # every message starts a new file
    w.add_topic("/a", "std_msgs/msg/String", STRING_DEF, STRING_HASH, [])
    w.add_topic("/b", "std_msgs/msg/String", STRING_DEF, STRING_HASH, [])
    order = [("/b", 5, "b0"), ("/a", 5, "a0"), ("/a", 3, "a1"), ("/b", 5, "b1")]
    for topic, t, s in order:
        w.write(topic, t, cdr_string(s))
    w.close()
    b = open_bag(tmp_path / "t")
    assert len(b.files) == 4
    assert payloads(b) == [cdr_string(s) for s in ("a1", "b0", "a0", "b1")]


# --- QoS ----------------------------------------------------------------------------------------
def test_qos_forms_of_all_versions():
    v4 = ("- history: 3\n  depth: 0\n  reliability: 1\n  durability: 1\n  deadline:\n    sec: 2147483647\n"
          "    nsec: 4294967295\n  lifespan:\n    sec: 10\n    nsec: 0\n  liveliness: 1\n"
          "  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n  avoid_ros_namespace_conventions: false")
    [q] = parse_offered_qos(v4)
    assert (q.reliability, q.durability, q.history, q.liveliness) == (
        "reliable", "transient_local", "unknown", "automatic")
    assert q.deadline_ns is None and q.lifespan_ns == 10_000_000_000
    v9 = [QosSpec(depth=5, reliability="best_effort", durability="transient_local").to_v9()]
    [q9] = parse_offered_qos(v9)
    assert (q9.depth, q9.reliability, q9.durability) == (5, "best_effort", "transient_local")
    assert parse_offered_qos("") == [] and parse_offered_qos(None) == []
    with pytest.raises(ValueError):
        parse_offered_qos("- history: 1\n  reliability: 77\n")


def test_playback_qos_keeps_latched_and_applies_overrides():
    latched = [QosSpec(depth=1, durability="transient_local"), QosSpec(depth=3, durability="transient_local")]
    spec, note = playback_qos(latched)
    assert (spec.durability, spec.depth, note) == ("transient_local", 3, "")
    mixed = [QosSpec(reliability="best_effort"),
             QosSpec(reliability="reliable", durability="transient_local")]
    spec, note = playback_qos(mixed)
    assert (spec.reliability, spec.durability) == ("reliable", "volatile") and note
    spec, _ = playback_qos(latched, {"durability": "volatile", "depth": 50, "reliability": 2})
    assert (spec.durability, spec.depth, spec.reliability) == ("volatile", 50, "best_effort")
    assert playback_qos([])[0] == QosSpec()
    with pytest.raises(ValueError):
        playback_qos([], {"lifespan": 3})


# --- topic selection and window -----------------------------------------------------------------
def test_select_and_window():
    root = require_resources()
    b = open_bag(root / "rosbag2_py/test/resources/sqlite3/wbag")
    names = lambda o: sorted(b.topics[i].name for i in select_topics(b, o)[0])  # noqa: E731
    assert names(PlaybackOptions()) == ["AAA", "BBB", "CCC", "DDD", "EEE", "FFF", "GGG", "HHH"]
    assert names(PlaybackOptions(topics=["AAA"], topics_regex="^[BC]")) == ["AAA", "BBB", "CCC"]
    assert names(PlaybackOptions(exclude_regex="A|B", exclude_topics=["HHH"])) == [
        "CCC", "DDD", "EEE", "FFF", "GGG"]
    chosen, notes = select_topics(b, PlaybackOptions(topics=["nope"]))
    assert chosen == [] and "nope" in notes[0]
    b = open_bag(root / "rosbag2_py/test/resources/sqlite3/talker")  # 4.5 s of real time
    opts = PlaybackOptions(start_offset_s=1.0, duration_s=2.0)
    idx = plan_indices(b, range(len(b.topics)), opts)
    t = b.t_ns[idx]
    assert t.min() >= b.start_ns + 1_000_000_000 and t.max() <= b.start_ns + 3_000_000_000
    expected = np.sum((b.t_ns >= b.start_ns + 1e9) & (b.t_ns <= b.start_ns + 3e9))
    assert 0 < len(idx) == expected < b.message_count
    until = int(b.t_ns[12])
    idx = plan_indices(b, range(len(b.topics)), PlaybackOptions(until_ns=until))
    assert b.t_ns[idx].max() <= until and len(idx) == np.sum(b.t_ns <= until)
    assert parse_remaps(["/a:=/b", "c:d", ""]) == {"/a": "/b", "c": "d"}
    with pytest.raises(ValueError):
        parse_remaps(["/a:="])


# --- player timing (fake wall clock) ------------------------------------------------------------
class FakeClock:
    def __init__(self) -> None:
        self.t = 1_000_000

    def __call__(self) -> int:
        return self.t


def drain(p: Player, clock: FakeClock, limit: int = 1000) -> list[tuple[int, int]]:
    """Run the player to the end, jumping the fake clock to each due time; (position, wall ns)."""
    out = []
    for _ in range(limit):
        w = p.wait_s()
        if w is None:
            break
        if w > 0:
            clock.t += round(w * 1e9)
            continue
        out.append((p.pop(), clock.t))
    return out


def test_player_rate_scales_gaps():
    t = np.array([0, 100, 100, 350, 1000], dtype=np.int64) * 1_000_000
    for rate in (1.0, 2.0, 0.5):
        clock = FakeClock()
        p = Player(t, rate=rate, now_ns=clock)
        got = drain(p, clock)
        assert [i for i, _ in got] == [0, 1, 2, 3, 4]
        walls = np.array([w for _, w in got]) - got[0][1]
        np.testing.assert_allclose(walls, (t - t[0]) / rate, atol=2)
    clock = FakeClock()
    got = drain(Player(t, rate=0.0, now_ns=clock), clock)
    assert len(got) == 5 and all(w == got[0][1] for _, w in got)


def test_player_pause_resume_seek_rate_loop_next():
    t = np.arange(10, dtype=np.int64) * 100_000_000  # every 100 ms
    clock = FakeClock()
    p = Player(t, rate=1.0, paused=True, now_ns=clock)
    assert p.wait_s() is None
    assert p.play_next() == 0 and p.play_next() == 1
    assert p.bag_now_ns() == t[1]
    clock.t += 5_000_000_000  # paused: bag time frozen
    assert p.bag_now_ns() == t[1]
    p.resume()
    assert p.wait_s() == pytest.approx(0.1)
    clock.t += 50_000_000
    p.pause()
    clock.t += 1_000_000_000
    p.resume()
    assert p.wait_s() == pytest.approx(0.05)  # the remaining half gap, not more
    p.seek(int(t[7]) - 1)
    assert p.cursor == 7 and p.wait_s() == pytest.approx(1e-9, abs=1e-6)
    p.set_rate(4.0)
    clock.t += 1
    assert p.pop() == 7
    assert p.wait_s() == pytest.approx(0.025, abs=1e-6)
    with pytest.raises(ValueError):
        p.set_rate(-1)
    clock = FakeClock()
    p = Player(t[:3], rate=0.0, loop=True, now_ns=clock)
    got = [i for i, _ in drain(p, clock, limit=7)]
    assert got == [0, 1, 2, 0, 1, 2, 0] and p.loops_done == 2


# --- recording core -----------------------------------------------------------------------------
def test_topic_filter():
    f = TopicFilter(names=["/rosout"], regex="^/cam", exclude_regex="raw$")
    assert f.wants("/rosout") and f.wants("/cam1/dets") and not f.wants("/cam1/raw") and not f.wants("/x")
    a = TopicFilter(all_topics=True)
    assert a.wants("/x") and not a.wants("/parameter_events") and not a.wants("/a/_hidden")
    assert TopicFilter(all_topics=True, include_hidden=True).wants("/rosout")


def test_type_catalog_hashes_match_rosbag2():
    """Hashes computed for installed types equal the ones rosbag2 recorded in the stock bags."""
    root = require_resources()
    cat = TypeCatalog()
    b = open_bag(root / "rosbag2_tests/resources/sqlite3/bag_with_topics_and_service_events")
    t = b.topic("/test_topic1")
    pytest.importorskip("test_msgs")
    assert cat.definition(t.type)[1] == t.type_description_hash
    msgdef, h = cat.definition("ptz_msgs/msg/TrackArray")
    assert h.startswith("RIHS01_") and "ptz_msgs/Track" in msgdef


def test_split_writer_by_size_and_duration(tmp_path):
    qos = [to_rosbags_qos(QosSpec(depth=1, durability="transient_local"))]
    sent = [cdr_string("x" * i) for i in range(40)]
    for kw, expect_files in (({"max_bytes": 400}, None), ({"max_duration_ns": 10_000}, 4)):
        path = tmp_path / f"s{len(kw)}{next(iter(kw))}"
        w = SplitBagWriter(path, custom_data={"scenario": "exercise"}, **kw)
        w.add_topic("/s", "std_msgs/msg/String", STRING_DEF, STRING_HASH, qos)
        for i, d in enumerate(sent):
            w.write("/s", 1_000_000 + i * 1_000, d)
        w.close()
        meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
        assert meta["custom_data"] == {"scenario": "exercise"} and meta["message_count"] == 40
        assert len(meta["files"]) == len(meta["relative_file_paths"]) > 1
        if expect_files:
            assert len(meta["files"]) == expect_files
        b = open_bag(path)
        assert payloads(b) == sent and not b.problems and b.custom_data["scenario"] == "exercise"
        assert b.topic("/s").offered_qos[0].durability == "transient_local"
        with Reader(path) as r:  # rosbags reads it as well
            assert [d for _, _, d in r.messages()] == sent
    with pytest.raises(FileExistsError):
        SplitBagWriter(path)


def test_sqlite_rows_with_unknown_topic_are_reported(tmp_path):
    src = require_resources() / "rosbag2_tests/resources/sqlite3/cdr_test"
    bag = _copy(src, tmp_path / "cdr")
    con = sqlite3.connect(bag / "cdr_test_0.db3")
    con.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (99, 1, x'00')")
    con.commit()
    con.close()
    b = open_bag(bag)
    assert any("unknown topic ids [99]" in p for p in b.problems) and b.message_count == 7


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_mcap_chunk_compressions_match_mcap_library(tmp_path, compression):
    """The struct-based chunk splitter agrees with the mcap library on compressed chunks."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType
    from mcap.writer import Writer as McapWriter

    path = tmp_path / "c.mcap"
    with path.open("wb") as fh:
        w = McapWriter(fh, chunk_size=700, compression=CompressionType[compression.upper()],
                       enable_data_crcs=True)
        w.start(profile="ros2", library="test")
        sid = w.register_schema("std_msgs/msg/String", "ros2msg", STRING_DEF.encode())
        chans = [w.register_channel(f"/t{k}", "cdr", sid, {"offered_qos_profiles": ""}) for k in range(3)]
        for i in range(300):
            w.add_message(chans[i % 3], log_time=10_000 - i * 7 % 500, data=cdr_string("z" * (i % 40)),
                          publish_time=0, sequence=i)
        w.finish()
    b = open_bag(path)
    with path.open("rb") as fh:
        ref = [(c.topic, m.log_time, m.data)
               for _, c, m in make_reader(fh).iter_messages(log_time_order=False)]
    got = [(b.topics[ti].name, t, d) for ti, t, d in b.messages()]
    assert not b.problems and got == sorted(ref, key=lambda m: m[1])
    # A flipped byte in the data section is caught (data-section CRC, or zstd's own check): reported.
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 3] ^= 0xFF
    path.write_bytes(bytes(raw))
    bad = open_bag(path)
    assert bad.problems and bad.message_count <= 300
