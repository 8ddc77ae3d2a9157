"""Topic-level tests of the replay node on the stock rosbag2 bags.

Bytes are checked against the storage files read with sqlite3 / the mcap library (bagdata), timing
against the bag's log times, both for every stock bag (both storages, metadata versions 4-8).
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from bagdata import bag_id, raw_messages, require_resources, stock_bags
from builtin_interfaces.msg import Time
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from ptz_bag import open_bag
from ptz_bag.replay_node import ReplayNode
from ptz_bag.typestore import load_msg_type
from ptz_msgs.srv import Seek, SetRate

pytestmark = pytest.mark.ros
ALL_KEEP_ALL = "{}"


def make_replay(ros, bag: Path, **params) -> ReplayNode:
    overrides = [Parameter("bag_path", value=str(bag)), Parameter("exit_on_end", value=False),
                 Parameter("progress_period_s", value=0.0)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    node = ReplayNode(context=ros.context, parameter_overrides=overrides)
    ros.add_node(node)
    return node


class RawProbe:
    """Raw subscriptions to every topic the replay publishes; messages kept per bag topic name."""

    def __init__(self, ros, replay: ReplayNode, durability=DurabilityPolicy.VOLATILE) -> None:
        self.node = ros.make_node("probe")
        self.got: dict[str, list[bytes]] = defaultdict(list)
        self.lock = threading.Lock()
        self.subs = []
        for ti, pub in replay.publishers_by_topic.items():
            info = replay.bag.topics[ti]
            spec = replay.qos_used[info.name]
            qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, durability=durability,
                             reliability=(ReliabilityPolicy.BEST_EFFORT if spec.reliability == "best_effort"
                                          else ReliabilityPolicy.RELIABLE))
            self.subs.append(self.node.create_subscription(
                load_msg_type(info.type), pub.topic_name, lambda d, n=info.name: self._on(n, d), qos,
                raw=True))
        for pub in replay.publishers_by_topic.values():
            ros.wait_for_subscribers(pub, 1, timeout_s=15.0)

    def _on(self, name: str, data: bytes) -> None:
        with self.lock:
            self.got[name].append(data)

    def count(self) -> int:
        with self.lock:
            return sum(len(v) for v in self.got.values())


def call(ros, srv_type, name: str, request):
    node = ros.make_node("caller") if not hasattr(ros, "_caller") else ros._caller
    ros._caller = node
    client = node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=10.0), f"service {name} not available"
    future = client.call_async(request)
    ros.wait_until(future.done, 10.0, f"answer of {name}")
    return future.result()


PLAYABLE = [b for b in stock_bags() if "wrong_rmw" not in str(b)]


@pytest.mark.parametrize("bag", PLAYABLE, ids=bag_id)
def test_replay_stock_bag_bytes_and_timing(ros, bag: Path):
    """Every message published with the stored bytes, per topic in order; gaps = bag gaps / rate."""
    require_resources()
    b = open_bag(bag)
    span_s = (b.end_ns - b.start_ns) / 1e9
    rate = max(1.0, span_s / 0.4)  # real timing, compressed to <= 0.4 s of wall time
    topics = {t.name for t in b.topics}
    qos = "{" + ", ".join(f"'{n}': {{history: keep_all}}" for n in topics) + "}"
    # The live graph has its own /rosout and /parameter_events: replay the bag's beside them.
    remap = [f"{n}:=/replayed{n}" for n in ("/rosout", "/parameter_events") if n in topics] or [""]
    replay = make_replay(ros, bag, start_paused=True, rate=rate, qos_overrides_yaml=qos, remap=remap)
    probe = RawProbe(ros, replay)
    played = {replay.bag.topics[ti].name for ti in replay.publishers_by_topic}
    expected = defaultdict(list)
    for topic, _, data in sorted(raw_messages(bag), key=lambda m: m[1]):
        if topic in played:
            expected[topic].append(data)
    n_expected = sum(len(v) for v in expected.values())
    assert len(replay.plan) == n_expected
    # Topics not played are exactly the ones whose type is not installed (warned, skipped).
    for info in b.topics:
        if info.name not in played:
            with pytest.raises(ImportError):
                load_msg_type(info.type)
            assert info.name in replay.skipped
    resp = call(ros, Trigger, "/replay/resume", Trigger.Request())
    assert resp.success
    ros.wait_until(replay.done.is_set, 30.0, "end of playback")
    ros.wait_until(lambda: probe.count() >= n_expected, 15.0,
                   f"{n_expected} messages (got {probe.count()})")
    assert probe.count() == n_expected
    for topic, msgs in expected.items():
        assert probe.got[topic] == msgs, f"bytes or order differ on {topic}"
    # Timing: each message goes out at its bag time / rate after the resume anchor, never early;
    # lateness is bounded loosely here (the machine is shared: bench/bench_bag.py measures jitter).
    if len(replay.publish_log) > 2:
        pos = np.array([p for p, _ in replay.publish_log])
        wall = np.array([w for _, w in replay.publish_log], dtype=np.int64)
        bag_t = replay.bag.t_ns[replay.plan[pos]]
        wall0, bag0 = replay.player.anchor
        late_ms = ((wall - wall0) - (bag_t - bag0) / rate) / 1e6
        assert late_ms.min() >= -0.05, f"a message went out {-late_ms.min():.3f} ms early"
        assert np.all(np.diff(wall) >= 0)
        wall_span_s = (bag_t[-1] - bag_t[0]) / rate / 1e9
        if len(pos) / max(wall_span_s, 1e-9) < 500:  # a schedule rclpy can keep
            assert np.median(late_ms) < 25.0, f"median lateness {np.median(late_ms):.2f} ms"
    # Non-zero exit only when the bag had messages but none of them could be played.
    assert replay.exit_code == (1 if n_expected == 0 and b.message_count else 0)


def test_real_rate_timing_is_preserved(ros):
    """At rate 1 the inter-message gaps of a real recording (talker: 10 msgs over 4.5 s) are kept."""
    root = require_resources()
    replay = make_replay(ros, root / "rosbag2_py/test/resources/sqlite3/talker", topics=["/topic"],
                         start_offset_s=2.5, rate=1.0, start_paused=True)
    probe = RawProbe(ros, replay)
    replay_t0 = time.monotonic()
    call(ros, Trigger, "/replay/resume", Trigger.Request())
    ros.wait_until(replay.done.is_set, 10.0, "end of playback")
    ros.wait_until(lambda: probe.count() >= len(replay.plan), 5.0, "the last message")
    assert probe.count() == len(replay.plan) >= 4
    wall = np.array([w for _, w in replay.publish_log]) / 1e9
    bag_t = replay.bag.t_ns[replay.plan] / 1e9
    gaps_err = np.diff(wall) - np.diff(bag_t)
    assert np.median(np.abs(gaps_err)) < 0.010 and np.max(np.abs(gaps_err)) < 0.100, gaps_err
    # The first message came at (its bag time - window start), i.e. the offset was honoured.
    first_wait = wall[0] - replay_t0
    assert first_wait < (bag_t[0] - (replay.bag.start_ns / 1e9 + 2.5)) + 0.2


def test_services_clock_seek_rate(ros):
    root = require_resources()
    bag = root / "rosbag2_transport/test/resources/mcap/test_bag_for_seek"
    replay = make_replay(ros, bag, start_paused=True, publish_clock=True, clock_hz=200.0, rate=1.0)
    probe = RawProbe(ros, replay)
    clocks = ros.collect(probe.node, Clock, "/clock", qos=QoSProfile(depth=100))
    t = replay.bag.t_ns
    assert call(ros, Trigger, "/replay/play_next", Trigger.Request()).success
    ros.wait_until(lambda: probe.count() == 1, 5.0, "one message after play_next")
    msgs = clocks.wait_for(1, 5.0, predicate=lambda m: m.clock.sec * 10**9 + m.clock.nanosec == t[0])
    assert msgs
    call(ros, Trigger, "/replay/pause", Trigger.Request())
    seek_to = int(t[3])
    req = Seek.Request(time=Time(sec=seek_to // 10**9, nanosec=seek_to % 10**9))
    assert call(ros, Seek, "/replay/seek", req).success
    assert call(ros, SetRate, "/replay/set_rate", SetRate.Request(rate=0.0)).success
    assert not call(ros, SetRate, "/replay/set_rate", SetRate.Request(rate=-2.0)).success
    assert call(ros, Trigger, "/replay/resume", Trigger.Request()).success
    ros.wait_until(replay.done.is_set, 10.0, "end of playback")
    raw = [d for _, _, d in sorted(raw_messages(bag), key=lambda m: m[1])]
    ros.wait_until(lambda: probe.count() >= 1 + len(raw) - 3, 5.0, "messages after the seek")
    got = probe.got["topic1"]
    assert got == [raw[0], *raw[3:]], "play_next then seek(t[3]) must give msg 0, then 3.."
    clock_ns = [m.clock.sec * 10**9 + m.clock.nanosec for m in clocks.messages]
    assert max(clock_ns) >= t[-1] and min(clock_ns) >= t[0]


def test_latched_topics_stay_transient_local(ros):
    """cdr_test offers transient_local: a subscriber that joins after playback still gets the data."""
    root = require_resources()
    bag = root / "rosbag2_tests/resources/sqlite3/cdr_test"
    replay = make_replay(ros, bag, rate=0.0)
    ros.wait_until(replay.done.is_set, 10.0, "end of playback")
    late = ros.make_node("late")
    for topic in ("/array_topic", "/test_topic"):
        infos = late.get_publishers_info_by_topic(topic)
        ros.wait_until(lambda t=topic: late.get_publishers_info_by_topic(t), 5.0, f"publisher of {topic}")
        infos = late.get_publishers_info_by_topic(topic)
        assert infos[0].qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
        assert infos[0].qos_profile.reliability == ReliabilityPolicy.RELIABLE
    depth = replay.qos_used["/test_topic"].depth
    assert depth == 3  # the recorded depth
    msg_type = load_msg_type("test_msgs/msg/BasicTypes")
    col = ros.collect(late, msg_type, "/test_topic", raw=True,
                      qos=QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    col.wait_for(3, 10.0)
    expected = [d for topic, _, d in sorted(raw_messages(bag), key=lambda m: m[1]) if topic == "/test_topic"]
    assert col.messages == expected


def test_remap_and_exclude(ros):
    root = require_resources()
    bag = root / "rosbag2_py/test/resources/mcap/wbag"
    replay = make_replay(ros, bag, start_paused=True, rate=0.0, topics_regex="^[AB]",
                         exclude_topics=["BBB"], remap=["AAA:=/renamed/aaa"],
                         qos_overrides_yaml="{AAA: {history: keep_all}}")
    assert [p.topic_name for p in replay.publishers_by_topic.values()] == ["/renamed/aaa"]
    probe = RawProbe(ros, replay)
    call(ros, Trigger, "/replay/resume", Trigger.Request())
    ros.wait_until(replay.done.is_set, 10.0, "end of playback")
    expected = [d for topic, _, d in sorted(raw_messages(bag), key=lambda m: m[1]) if topic == "AAA"]
    ros.wait_until(lambda: probe.count() >= len(expected), 10.0, "AAA messages")
    assert probe.got["AAA"] == expected


def test_loop_plays_again(ros):
    root = require_resources()
    bag = root / "rosbag2_transport/test/resources/sqlite3/test_bag_for_seek"
    replay = make_replay(ros, bag, start_paused=True, rate=0.0, loop=True,
                         qos_overrides_yaml="{topic1: {history: keep_all}}")
    probe = RawProbe(ros, replay)
    call(ros, Trigger, "/replay/resume", Trigger.Request())
    ros.wait_until(lambda: probe.count() >= 12, 10.0, "more than two rounds of the 5-message bag")
    call(ros, Trigger, "/replay/pause", Trigger.Request())
    raw = [d for _, _, d in sorted(raw_messages(bag), key=lambda m: m[1])]
    got = probe.got["topic1"]
    assert got[:10] == raw + raw and not replay.done.is_set()


# --- the process: exit codes and messages ---------------------------------------------------------
def run_replay_process(ros, bag: Path, *extra: str, timeout_s: float = 60.0) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "ptz_bag.replay_node", "--ros-args", "-p", f"bag_path:={bag}",
           "-p", "rate:=0.0", *extra]
    return subprocess.run(cmd, env=ros.env, capture_output=True, text=True, timeout=timeout_s,
                          cwd=os.fspath(ros.tmp_dir))


def test_process_exit_codes(ros, tmp_path):
    root = require_resources()
    ok = run_replay_process(ros, root / "rosbag2_tests/resources/mcap/cdr_test")
    assert ok.returncode == 0, ok.stderr
    assert "playback finished: 7 messages published" in ok.stderr
    for storage in ("sqlite3", "mcap"):
        bad = run_replay_process(ros, root / f"rosbag2_tests/resources/{storage}/wrong_rmw_test")
        assert bad.returncode == 1
        assert "serialization format 'wrong_format' is not supported" in bad.stderr
    # Truncated bag: the readable part is played, then the problem is reported, exit 1.
    import shutil

    trunc = tmp_path / "talker"
    shutil.copytree(root / "rosbag2_py/test/resources/sqlite3/talker", trunc)
    db = trunc / "talker.db3"
    db.write_bytes(db.read_bytes()[:8192])
    res = run_replay_process(ros, trunc)
    assert res.returncode == 1
    assert "problem" in res.stderr and "talker.db3" in res.stderr
    missing = run_replay_process(ros, tmp_path / "no_such_bag")
    assert missing.returncode == 1 and "does not exist" in missing.stderr


def test_topic_with_unknown_type_is_skipped_with_warning(ros, tmp_path):
    """A topic whose message package is not installed is skipped; the others still play."""
    from ptz_bag import SplitBagWriter

    w = SplitBagWriter(tmp_path / "mixed")
    w.add_topic("/known", "std_msgs/msg/String", "string data\n",
                "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18", [])
    w.add_topic("/unknown", "no_such_pkg/msg/Thing", "int32 x\n", "RIHS01_" + "0" * 64, [])
    payloads = [b"\x00\x01\x00\x00\x02\x00\x00\x00" + bytes([65 + i]) + b"\x00" for i in range(5)]
    for i, d in enumerate(payloads):
        w.write("/known", 1000 + 2 * i, d)
        w.write("/unknown", 1001 + 2 * i, b"\x00\x01\x00\x00\x07\x00\x00\x00")
    w.close()
    replay = make_replay(ros, tmp_path / "mixed", start_paused=True, rate=0.0,
                         qos_overrides_yaml="{/known: {history: keep_all}}")
    assert "/unknown" in replay.skipped and "no_such_pkg" in replay.skipped["/unknown"]
    assert len(replay.plan) == 5
    probe = RawProbe(ros, replay)
    call(ros, Trigger, "/replay/resume", Trigger.Request())
    ros.wait_until(replay.done.is_set, 10.0, "end of playback")
    ros.wait_until(lambda: probe.count() >= 5, 5.0, "the known topic's messages")
    assert probe.got["/known"] == payloads and replay.exit_code == 0


def test_namespace_moves_the_recorded_network(ros, tmp_path):
    """A bag recorded in /a (custom_data namespace) replayed with namespace /b: the topics under /a are
    published under /b with their bytes, others keep their names, remaps still win."""
    from ptz_bag import SplitBagWriter

    w = SplitBagWriter(tmp_path / "ns", custom_data={"namespace": "/a"})
    hash_ = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
    topics = ("/a/cam1/detections", "/a/tracks", "/ab/other", "/a/plan")
    for t in topics:
        w.add_topic(t, "std_msgs/msg/String", "string data\n", hash_, [])
    sent = [b"\x00\x01\x00\x00\x02\x00\x00\x00" + bytes([65 + i]) + b"\x00" for i in range(3)]
    for i, d in enumerate(sent):
        for k, t in enumerate(topics):
            w.write(t, 1000 + 10 * i + k, d)
    w.close()
    replay = make_replay(ros, tmp_path / "ns", start_paused=True, rate=0.0, namespace="b",
                         remap=["/a/plan:=/elsewhere/plan"], qos_overrides_yaml=ALL_KEEP_ALL)
    names = sorted(p.topic_name for p in replay.publishers_by_topic.values())
    assert names == ["/ab/other", "/b/cam1/detections", "/b/tracks", "/elsewhere/plan"]
    probe = RawProbe(ros, replay)
    call(ros, Trigger, "/replay/resume", Trigger.Request())
    ros.wait_until(lambda: probe.count() >= 3 * len(topics), 10.0, "every message")
    assert probe.got["/a/cam1/detections"] == sent  # kept by bag topic name, received on /b/cam1/detections
    bad = make_replay(ros, tmp_path / "ns", start_paused=True, namespace="1b")
    assert bad.health.rejections.get("bad_parameter") == 1
    assert "/a/tracks" in [p.topic_name for p in bad.publishers_by_topic.values()]  # names as recorded


def test_delivery_checks_that_pass_and_fail_are_both_logged_and_counted(ros):
    """A replay's delivery checks, one met and one short: both are said (info, then error) and the result
    is False. rclpy refuses two severities from one call site; that once killed the playback thread
    after a full bag, and the replay ran on forever (the getting-started `replay --rate 0` hung)."""
    import threading

    from ptz_bag.replay_delivery_node import ReplayDelivery
    from ptz_common.diagnostics import NodeHealth

    node = ros.make_node("replay_checks")
    params = {"ack_window": 0, "ack_timeout_s": 0.1, "check_timeout_s": 0.2, "pace_topic": "",
              "pace_lag_s": 0.5, "pace_timeout_s": 1.0,
              "check_counts": ["tracker count.a /cam1/detections$", "tracker count.b /cam2/detections$"]}
    d = ReplayDelivery(node, params, 0, NodeHealth(node), {}, threading.Condition())
    d.published_counts = lambda: {"/cam1/detections": 3, "/cam2/detections": 4}  # type: ignore[method-assign]
    d._reported = lambda check: 3 if check.key == "count.a" else None  # type: ignore[method-assign]
    assert d.check_counts(lambda: False) is False
    assert [r.ok for r in d.check_results] == [True, False]
    assert d.check_counts(lambda: False) is False  # and again: the same call sites, no error
