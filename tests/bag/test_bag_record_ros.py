"""Topic-level tests of the recorder node: topic choice and discovery, raw bytes, real QoS, custom data,
drop accounting, Ctrl-C of the process, and a record -> replay round trip with identical bytes."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest
import yaml
from bagdata import diagnostic_value, payloads
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.duration import Duration
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.rosbag2 import Reader
from std_msgs.msg import String

from ptz_bag import open_bag
from ptz_bag.record_node import RecordNode
from ptz_bag.replay_node import ReplayNode

pytestmark = pytest.mark.ros


def make_recorder(ros, out, **params) -> RecordNode:
    overrides = [Parameter("output", value=str(out)), Parameter("discovery_period_s", value=0.1)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    node = RecordNode(context=ros.context, parameter_overrides=overrides)
    ros.add_node(node)
    return node


def test_record_topics_qos_custom_data_and_round_trip(ros, tmp_path):
    pub_node = ros.make_node("talker")
    latched = pub_node.create_publisher(String, "/rec/latched",
                                        QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    latched.publish(String(data="map"))  # before the recorder exists: it must still get it
    chat = pub_node.create_publisher(String, "/rec/chat", 100)
    other = pub_node.create_publisher(String, "/rec/other", 10)
    out = tmp_path / "bag"
    rec = make_recorder(ros, out, topics=["/rec/latched"], topics_regex="^/rec/(chat|late)$",
                        scenario="exercise", custom_data=["seed=7"])
    ros.wait_for_subscribers(chat, 1)
    ros.wait_until(lambda: "/rec/latched" in rec.subs, 5.0, "latched topic subscribed")
    late = pub_node.create_publisher(String, "/rec/late", 100)  # appears after the recorder started
    ros.wait_for_subscribers(late, 1)
    sent = {"/rec/chat": [], "/rec/late": []}
    for i in range(300):
        for topic, pub in (("/rec/chat", chat), ("/rec/late", late)):
            msg = String(data=f"{topic} {i}" + "x" * (i % 13))
            pub.publish(msg)
            sent[topic].append(serialize_message(msg))
        other.publish(String(data="not recorded"))
        if i % 50 == 49:  # stay within the publishers' depth: reliable delivery, no loss
            ros.wait_until(lambda n=i + 1: rec.writer.counts.get("/rec/late", 0) >= n, 10.0, "recording")
    ros.wait_until(lambda: rec.writer.counts.get("/rec/chat", 0) >= 300
                   and rec.writer.counts.get("/rec/late", 0) >= 300
                   and rec.writer.counts.get("/rec/latched", 0) >= 1, 10.0, "all messages recorded")
    assert rec.dropped == 0
    rec.close()
    meta = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["custom_data"] == {"scenario": "exercise", "seed": "7"}
    assert meta["relative_file_paths"][0].endswith(".mcap")
    b = open_bag(out)
    assert not b.problems
    assert sorted(t.name for t in b.topics) == ["/rec/chat", "/rec/latched", "/rec/late"]
    for topic, msgs in sent.items():
        assert payloads(b, topic) == msgs
    lat = b.topic("/rec/latched")
    assert lat.message_count == 1 and lat.offered_qos[0].durability == "transient_local"
    assert b.topic("/rec/chat").offered_qos[0].durability == "volatile"
    assert b.topic("/rec/chat").type_description_hash.startswith("RIHS01_")
    with Reader(out) as r:  # rosbags reads the bag as well
        assert sum(1 for _ in r.messages()) == 601
    # Round trip: the replay publishes exactly the recorded bytes.
    rep = ReplayNode(context=ros.context, parameter_overrides=[
        Parameter("bag_path", value=str(out)), Parameter("exit_on_end", value=False),
        Parameter("start_paused", value=True), Parameter("rate", value=0.0),
        Parameter("remap", value=["/rec/chat:=/back/chat"]),
        Parameter("qos_overrides_yaml", value="{/rec/chat: {history: keep_all}}")])
    ros.add_node(rep)
    probe = ros.make_node("probe")
    col = ros.collect(probe, String, "/back/chat", raw=True, qos=QoSProfile(depth=1000))
    ros.wait_for_subscribers(next(p for p in rep.publishers_by_topic.values()
                                  if p.topic_name == "/back/chat"), 1)
    with rep._cond:
        rep.player.resume()
        rep._cond.notify_all()
    col.wait_for(300, 10.0)
    assert col.messages == sent["/rec/chat"]


def test_split_by_size_and_drop_accounting(ros, tmp_path):
    pub_node = ros.make_node("talker")
    chat = pub_node.create_publisher(String, "/split/chat", 100)
    out = tmp_path / "split"
    rec = make_recorder(ros, out, topics=["/split/chat"], max_bag_size_bytes=2000)
    ros.wait_for_subscribers(chat, 1)
    for i in range(100):
        chat.publish(String(data="y" * 50 + str(i)))
        if i % 25 == 24:
            ros.wait_until(lambda n=i + 1: rec.writer.counts["/split/chat"] >= n, 10.0, "recording")
    # Drop accounting: a publisher sequence gap on a single-publisher topic counts as lost messages.
    rec._on_msg("/split/chat", b"\x00\x01\x00\x00\x01\x00\x00\x00\x00",
                {"publication_sequence_number": 10_000})
    assert rec.seq_gaps["/split/chat"] == 10_000 - 100 - 1
    rec._on_msg("/not/added", b"", {})  # write failure (topic unknown to the writer) is counted too
    assert rec.write_errors == 1 and rec.dropped == 10_000 - 100 - 1 + 1
    assert rec.health.rejections["dropped"] == 1
    rec.close()
    b = open_bag(out)
    assert len(b.files) > 2 and b.message_count == 101 and not b.problems


def test_close_writes_the_messages_still_queued(ros, tmp_path):
    """Messages the middleware holds for the recorder when it closes are taken and written."""
    pub_node = ros.make_node("talker")
    pub = pub_node.create_publisher(String, "/drain/chat", 100)  # reliable
    out = tmp_path / "drain"
    # Never spun: whatever arrives stays queued on its subscription until close().
    rec = RecordNode(context=ros.context, parameter_overrides=[
        Parameter("output", value=str(out)), Parameter("topics", value=["/drain/chat"])])
    try:
        ros.wait_until(lambda: rec._discover() or "/drain/chat" in rec.subs, 10.0, "topic subscribed")
        ros.wait_for_subscribers(pub, 1)
        sent = []
        for i in range(50):
            msg = String(data=f"queued {i}")
            pub.publish(msg)
            sent.append(serialize_message(msg))
        # reliable: acknowledged = in the recorder's subscription queue
        assert pub.wait_for_all_acked(Duration(seconds=10.0))
        assert rec.writer.total == 0
        rec.close()
        assert rec.drained_at_close == 50 and rec.writer.counts["/drain/chat"] == 50
        assert rec._stats()["drained_at_close"] == 50 and rec.dropped == 0
    finally:
        rec.destroy_node()
    b = open_bag(out)
    assert not b.problems and payloads(b) == sent


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_record_process_stops_cleanly_on_ctrl_c(ros, tmp_path, sig):
    out = tmp_path / "proc_bag"
    pub_node = ros.make_node("talker")
    pub = pub_node.create_publisher(String, "/proc/chat", 10)
    diags = ros.collect(pub_node, DiagnosticArray, "/diagnostics")
    cmd = [sys.executable, "-m", "ptz_bag.record_node", "--ros-args", "-p", f"output:={out}",
           "-p", "all_topics:=true", "-p", "scenario:=lab"]
    proc = subprocess.Popen(cmd, env=ros.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        ros.wait_for_subscribers(pub, 1, timeout_s=20.0)
        for i in range(5):
            pub.publish(String(data=str(i)))
        # The recorder's own count of what it wrote (diagnostics, 1 Hz): then interrupt it.
        diags.wait_for(1, 20.0, lambda m: diagnostic_value(m, "/record", "recorded./proc/chat") == "5")
        proc.send_signal(sig)
        text, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, text
    assert f"stopping on {sig.name}" in text and "messages on" in text, text
    assert "Traceback" not in text, text
    b = open_bag(out)
    assert not b.problems
    assert b.custom_data["scenario"] == "lab"
    assert b.topic("/proc/chat").message_count == 5
    got = [deserialize_message(d, String).data for d in payloads(b, "/proc/chat")]
    assert got == [str(i) for i in range(5)]  # (bytes differ from serialize_message's: CDR padding)


def test_record_process_interrupted_while_writing_leaves_a_consistent_bag(ros, tmp_path):
    """SIGINT in the middle of a burst: the bag is valid, holds a gap-free prefix of the burst, and
    matches the count the recorder logged (nothing half-written, nothing lost silently)."""
    out = tmp_path / "burst_bag"
    pub_node = ros.make_node("talker")
    pub = pub_node.create_publisher(String, "/burst", QoSProfile(depth=20000))  # never overwrites unread
    cmd = [sys.executable, "-m", "ptz_bag.record_node", "--ros-args", "-p", f"output:={out}",
           "-p", "topics:=[/burst]", "-p", "max_bag_size_bytes:=20000"]
    proc = subprocess.Popen(cmd, env=ros.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        ros.wait_for_subscribers(pub, 1, timeout_s=20.0)
        # SIGINT once the recorder is into its second split (a loaded recorder may lag far behind the
        # publisher), then go on publishing: the signal lands in the middle of the burst
        i, interrupted_at, deadline = 0, None, time.monotonic() + 120.0
        while interrupted_at is None or i < interrupted_at + 2000:
            pub.publish(String(data=str(i)))
            i += 1
            if interrupted_at is None and i % 100 == 0:
                if len(list(out.glob("*.mcap"))) > 1 or time.monotonic() > deadline or i >= 15000:
                    proc.send_signal(signal.SIGINT)
                    interrupted_at = i
                else:
                    time.sleep(0.02)  # about 5,000 messages/s until then
        text, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0 and "Traceback" not in text, text
    b = open_bag(out)
    assert not b.problems and len(b.files) > 1
    got = [int(deserialize_message(d, String).data) for d in payloads(b)]
    assert got == list(range(len(got))) and got, text
    assert f"{len(got)} messages on 1 topics" in text, text
