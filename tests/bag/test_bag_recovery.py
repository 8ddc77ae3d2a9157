"""Crash-safe bags without ROS: a writer killed mid-recording leaves a bag every reader opens (with a
warning naming what was recovered), `reindex` finishes it for any tool, a recorder restarted into it
continues in a new split; records with impossible log times are skipped and counted; the rate-0
pacing and delivery-check logic of the replay."""

from __future__ import annotations

import signal
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml
from bagdata import payloads
from mcap.reader import make_reader
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2 import Reader

from ptz_bag import SplitBagWriter, open_bag
from ptz_bag.delivery import Pacer, check_results, parse_count_checks, stamp_from_cdr
from ptz_bag.errors import BagError
from ptz_bag.metadata import read_recorder_state
from ptz_bag.repair import describe, format_summary, reindex

STRING_DEF = "string data\n"
STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
NS = 1_000_000_000


def cdr_string(s: str) -> bytes:
    b = s.encode() + b"\0"
    return b"\x00\x01\x00\x00" + len(b).to_bytes(4, "little") + b


# A writer process that records, flushes, records more without a flush, then is SIGKILLed.
KILLED_WRITER = textwrap.dedent("""
    import os, signal, sys
    from ptz_bag import SplitBagWriter
    def cdr(s):
        b = s.encode() + b"\\0"
        return b"\\x00\\x01\\x00\\x00" + len(b).to_bytes(4, "little") + b
    path, max_bytes, flushed, unflushed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
    w = SplitBagWriter(path, max_bytes=max_bytes, owner="test-owner", flush_period_s=3600.0)
    w.add_topic("/a", "std_msgs/msg/String", "string data\\n", "RIHS01_" + "0" * 64, [])
    for i in range(flushed):
        w.write("/a", 1_000_000 + i, cdr(f"m{i}"))
    w.flush()  # what a flush period reaches: on disk (the page cache) from here on
    for i in range(unflushed):
        w.write("/a", 2_000_000 + i, cdr(f"late{i}"))
    os.kill(os.getpid(), signal.SIGKILL)
""")


def killed_recording(path: Path, *, flushed: int, unflushed: int = 5, max_bytes: int = 0) -> list[bytes]:
    """Run KILLED_WRITER; the payloads it had flushed (what the bag must hold)."""
    proc = subprocess.run([sys.executable, "-c", KILLED_WRITER, str(path), str(max_bytes), str(flushed),
                           str(unflushed)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    return [cdr_string(f"m{i}") for i in range(flushed)]


@pytest.mark.parametrize("max_bytes", [0, 2000], ids=["one_file", "split"])
def test_a_killed_recording_opens_with_a_warning_and_every_flushed_message(tmp_path, max_bytes):
    bag = tmp_path / "bag"
    flushed = killed_recording(bag, flushed=300, max_bytes=max_bytes)
    names = sorted(p.name for p in bag.iterdir())
    assert "metadata.yaml" in names and not [n for n in names if n.startswith(".")], names
    listed = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert listed["relative_file_paths"] == [n for n in listed["relative_file_paths"] if n in names]
    b = open_bag(bag)
    assert b.problems == []
    assert payloads(b, "/a") == flushed  # the unflushed tail is the only loss
    assert len(b.unfinished) == 1 and not b.finished
    last = b.unfinished[0]
    assert any(last in w and "unfinished" in w and "recovered" in w for w in b.warnings), b.warnings
    if max_bytes:  # the finished splits are whole MCAP files, the last lacks only its summary
        assert len(b.files) > 2
        for f in b.files[:-1]:
            with f.open("rb") as fh:
                assert make_reader(fh).get_summary() is not None
    info = describe(bag)
    assert not info.finished and info.messages == 300
    assert "did not close it" in " ".join(info.why_unfinished) and "reindex" in format_summary(info)


def test_reindex_gives_every_tool_the_killed_recording(tmp_path):
    bag = tmp_path / "bag"
    flushed = killed_recording(bag, flushed=200)
    with pytest.raises(Exception), Reader(bag) as r:  # noqa: B017 - rosbags needs the MCAP summary
        list(r.messages())
    report = reindex(bag)
    assert [r.name for r in report.rewritten] == ["bag_0.mcap"] and report.messages == 200
    b = open_bag(bag)
    assert b.finished and not b.problems and not b.warnings and payloads(b, "/a") == flushed
    with Reader(bag) as r:  # rosbags, which reads only through the summary and metadata.yaml
        assert [d for _, _, d in r.messages()] == flushed
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == 200 and meta["topics_with_message_count"][0]["message_count"] == 200
    assert read_recorder_state(bag)["state"] == "closed" and describe(bag).finished
    assert reindex(bag).rewritten == []  # idempotent


def test_a_restarted_recorder_continues_its_bag_in_a_new_split(tmp_path):
    bag = tmp_path / "bag"
    flushed = killed_recording(bag, flushed=100)
    with pytest.raises(FileExistsError, match="never overwrites"):
        SplitBagWriter(bag)  # resume="never"
    with pytest.raises(FileExistsError, match="another run"):
        SplitBagWriter(bag, resume="own", owner="someone else")
    w = SplitBagWriter(bag, resume="own", owner="test-owner")
    assert w.resumed is not None and [r.name for r in w.resumed.rewritten] == ["bag_0.mcap"]
    w.add_topic("/a", "std_msgs/msg/String", STRING_DEF, STRING_HASH, [])
    again = [cdr_string(f"again{i}") for i in range(50)]
    for i, d in enumerate(again):
        w.write("/a", 3_000_000 + i, d)
    w.close({"lost": 0})
    b = open_bag(bag)
    assert b.finished and not b.problems and [f.name for f in b.files] == ["bag_0.mcap", "bag_1.mcap"]
    assert payloads(b, "/a") == flushed + again
    state = read_recorder_state(bag)
    assert state["state"] == "closed" and state["sessions"] == 2 and state["lost"] == 0
    with Reader(bag) as r:
        assert sum(1 for _ in r.messages()) == 150
    # "any" continues a finished bag of this recorder too; a folder that is no bag of ours never
    w = SplitBagWriter(bag, resume="any", owner="a third run")
    w.close()
    assert [f.name for f in open_bag(bag).files] == ["bag_0.mcap", "bag_1.mcap", "bag_2.mcap"]
    (tmp_path / "theirs").mkdir()
    with pytest.raises(FileExistsError, match="not a bag of ptz_bag's recorder"):
        SplitBagWriter(tmp_path / "theirs", resume="any")


def test_an_mcap_cut_inside_a_record_is_recovered_up_to_it(tmp_path):
    """The power went while a chunk was being written: the complete records before it are kept."""
    w = SplitBagWriter(tmp_path / "bag")
    w.add_topic("/a", "std_msgs/msg/String", STRING_DEF, STRING_HASH, [])
    sent = [cdr_string(f"x{i}" * 20) for i in range(400)]
    for i, d in enumerate(sent):
        w.write("/a", 1_000 + i, d)
        if i in (99, 199):
            w.flush()  # three chunks: 0-99, 100-199, 200-399
    w.close()
    f = tmp_path / "bag" / "bag_0.mcap"
    data = f.read_bytes()
    with f.open("rb") as fh:
        chunks = sorted(c.chunk_start_offset for c in make_reader(fh).get_summary().chunk_indexes)
    f.write_bytes(data[:chunks[2] + 100])  # into the third chunk's record
    meta = tmp_path / "bag" / "metadata.yaml"
    doc = yaml.safe_load(meta.read_text())
    doc["rosbag2_bagfile_information"].update(message_count=0, files=[], topics_with_message_count=[])
    meta.write_text(yaml.safe_dump(doc))  # as at the start of the recording
    b = open_bag(tmp_path / "bag")
    assert payloads(b, "/a") == sent[:200] and not b.problems
    assert any("incomplete record at its end dropped" in x for x in b.warnings), b.warnings
    assert [r.messages for r in reindex(tmp_path / "bag").rewritten] == [200]
    with Reader(tmp_path / "bag") as r:
        assert [d for _, _, d in r.messages()] == sent[:200]


def test_a_bag_that_says_it_is_complete_but_is_cut_short_is_a_problem(tmp_path):
    w = SplitBagWriter(tmp_path / "bag")
    w.add_topic("/a", "std_msgs/msg/String", STRING_DEF, STRING_HASH, [])
    for i in range(100):
        w.write("/a", 1_000 + i, cdr_string(str(i)))
        if i == 49:
            w.flush()
    w.close()  # metadata.yaml: 100 messages
    f = tmp_path / "bag" / "bag_0.mcap"
    with f.open("rb") as fh:
        second = sorted(c.chunk_start_offset for c in make_reader(fh).get_summary().chunk_indexes)[1]
    f.write_bytes(f.read_bytes()[:second])
    b = open_bag(tmp_path / "bag")
    assert b.message_count == 50
    assert any("bag_0.mcap" in p and "declares 100" in p for p in b.problems), b.problems
    assert any("cut short" in p for p in b.problems), b.problems


# --- impossible log times --------------------------------------------------------------------------
def _mcap_with_times(path: Path, times: list[int]) -> list[bytes]:
    with path.open("wb") as fh:
        w = McapWriter(fh, compression=CompressionType.NONE)
        w.start(profile="ros2", library="test")
        sid = w.register_schema("std_msgs/msg/String", "ros2msg", STRING_DEF.encode())
        cid = w.register_channel("/a", "cdr", sid, {"offered_qos_profiles": ""})
        sent = []
        for i, t in enumerate(times):
            d = cdr_string(f"t{i}")
            w.add_message(cid, t, d, 0)
            sent.append(d)
        w.finish()
    return sent


def test_a_record_with_a_log_time_of_2_to_the_63_is_skipped_and_counted(tmp_path):
    times = [NS + i for i in range(10)]
    times[3] = 2**63  # an impossible int64 time (numpy, rosbag2 and the player use int64 ns)
    times[7] = 2**64 - 1
    sent = _mcap_with_times(tmp_path / "odd.mcap", times)
    b = open_bag(tmp_path / "odd.mcap")
    assert payloads(b) == [d for i, d in enumerate(sent) if i not in (3, 7)]
    assert b.impossible_times == 2 and any("2 record(s) with an impossible log time" in p for p in b.problems)
    assert b.start_ns == NS and b.end_ns == NS + 9


def test_sqlite_rows_with_impossible_timestamps_are_skipped(tmp_path):
    src = tmp_path / "src"
    w = SplitBagWriter(src)
    w.add_topic("/a", "std_msgs/msg/String", STRING_DEF, STRING_HASH, [])
    w.close()
    db = tmp_path / "odd.db3"
    con = sqlite3.connect(db)
    con.executescript("""
        CREATE TABLE topics (id INTEGER PRIMARY KEY, name TEXT, type TEXT, serialization_format TEXT,
                             offered_qos_profiles TEXT);
        CREATE TABLE messages (id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);
        INSERT INTO topics VALUES (1, '/a', 'std_msgs/msg/String', 'cdr', '');
    """)
    for i, t in enumerate([5, -1, 9.3e18, 7]):  # 9.3e18 > 2^63: sqlite keeps it as a REAL
        con.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (1, ?, ?)",
                    (t, cdr_string(str(i))))
    con.commit()
    con.close()
    b = open_bag(db)
    assert payloads(b) == [cdr_string("0"), cdr_string("3")] and b.impossible_times == 2


# --- rate 0: pacing and delivery checks ------------------------------------------------------------
def test_pacer_holds_until_the_consumer_catches_up_and_gives_up_on_a_silent_one():
    p = Pacer(lag_ns=500, timeout_s=2.0, start_ns=100)
    assert not p.hold(600, now_s=0.0)  # before its first output: the first lag_ns of bag time go out
    assert p.hold(1_000, now_s=0.0)  # ... then the consumer, which has produced nothing yet, is waited for
    p.on_output(600)
    assert not p.hold(1_000, now_s=0.1)  # 400 ns ahead of it: within the lag
    assert p.hold(1_200, now_s=0.2) and p.hold(1_200, now_s=1.0)
    assert not p.hold(1_200, now_s=2.3) and p.timeouts == 1  # silent for 2 s: not waited for
    assert not p.hold(5_000, now_s=2.4)  # ... until it publishes again
    p.on_output(4_000)
    assert p.hold(5_000, now_s=2.5)
    p.active = False  # its output topic lost its publisher
    assert not p.hold(9_000, now_s=2.6)
    assert p.waited_s == pytest.approx(0.1 + 2.1 + 0.1)


def test_stamp_of_a_header_first_message():
    # TrackArray-like: CDR_LE encapsulation, header.stamp.sec, header.stamp.nanosec, then the rest
    data = b"\x00\x01\x00\x00" + (12).to_bytes(4, "little") + (345).to_bytes(4, "little") + b"rest"
    assert stamp_from_cdr(data) == 12 * NS + 345
    assert stamp_from_cdr(b"\x01\x00\x00\x00" + data[4:]) is None  # big-endian CDR: not read
    assert stamp_from_cdr(data[:10]) is None


def test_count_checks():
    checks = parse_count_checks(["tracker count.gps_fixes /gps/[^/]+/fix$", "/abs/node k /x$", ""], "/a")
    assert [c.node for c in checks] == ["/a/tracker", "/abs/node"]
    published = {"/a/gps/u1/fix": 3, "/a/gps/u2/fix": 4, "/a/cam1/detections": 9}
    assert checks[0].expected(published) == 7
    # a bag without GPS: nothing played on the check's topics needs no report of the node's counter
    none = check_results(checks[:1], {"/a/cam1/detections": 9}, lambda c: None)[0]
    assert none.expected == 0 and none.ok and "nothing played" in none.text(10.0)
    short = check_results(checks[:1], published, lambda c: 5)[0]
    assert not short.ok and "2 not received" in short.text(10.0)
    missing = check_results(checks[:1], published, lambda c: None)[0]
    assert not missing.ok and "no count.gps_fixes from /a/tracker" in missing.text(10.0)
    with pytest.raises(ValueError, match="NODE KEY TOPIC_REGEX"):
        parse_count_checks(["tracker count.gps_fixes"])
    with pytest.raises(ValueError, match="bad regex"):
        parse_count_checks(["tracker k ("])


def test_reindex_refuses_what_it_cannot_finish(tmp_path):
    with pytest.raises(BagError, match="folder"):
        reindex(tmp_path / "nothing.mcap")
    bag = tmp_path / "bag"
    killed_recording(bag, flushed=10)
    f = bag / "bag_0.mcap"
    data = bytearray(f.read_bytes())
    after_header = 8 + 9 + int.from_bytes(data[9:17], "little")  # magic, header record
    data[after_header + 1:after_header + 9] = b"\xff" * 8  # a record length no file has: corrupt
    f.write_bytes(bytes(data))
    with pytest.raises(BagError, match="corrupt"):
        reindex(bag)
    assert f.read_bytes() == bytes(data)  # left alone
