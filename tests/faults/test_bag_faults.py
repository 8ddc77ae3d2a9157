"""Faults of recording and replay (issue 15): a SIGKILLed recorder leaves a bag that replays every
message it had written up to 1 s before the kill, and a recorder restarted into it continues it; the
recorder counts each lost message once; a record with an impossible log time is skipped and the rest
plays; at rate 0 the replay delivers every message to a slow reliable keep-last subscriber and to the
tracker, and its delivery check reports a shortfall."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import pytest
from bagdata import diagnostic_value, payloads
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.rosbag2 import Reader
from std_msgs.msg import Header, String

from ptz_bag import QosSpec, SplitBagWriter, TypeCatalog, open_bag
from ptz_bag.metadata import read_recorder_state
from ptz_bag.repair import describe, reindex
from ptz_bag.replay_node import ReplayNode
from ptz_testing import REPO_ROOT

pytestmark = pytest.mark.ros
NS = 1_000_000_000
KEEP_ALL = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE)


def _replay(ros, bag, **params) -> ReplayNode:
    overrides = [Parameter("bag_path", value=str(bag)), Parameter("exit_on_end", value=False),
                 Parameter("rate", value=0.0), Parameter("delay_s", value=1.0)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    rep = ReplayNode(context=ros.context, parameter_overrides=overrides)
    ros.add_node(rep)
    return rep


def _strings(bag, topic: str) -> list[str]:
    return [deserialize_message(d, String).data for d in payloads(open_bag(bag), topic)]


@pytest.mark.slow
def test_a_sigkilled_recorder_leaves_a_bag_that_replays_all_it_wrote_a_second_before(ros, tmp_path):
    out = tmp_path / "bag"
    talker = ros.make_node("talker")
    pub = talker.create_publisher(String, "/fault/chat", QoSProfile(depth=1000))  # reliable
    diags: list[tuple[float, int]] = []  # (received at, monotonic s; the recorder's count of written)
    lock = threading.Lock()

    def on_diag(msg: DiagnosticArray) -> None:
        n = diagnostic_value(msg, "/record", "recorded./fault/chat")
        if n is not None:
            with lock:
                diags.append((time.monotonic(), int(n)))

    talker.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 100)
    rec = ros.launch("ptz_bag", "record_node", params={"output": str(out), "topics": ["/fault/chat"],
                                                       "discovery_period_s": 0.1})
    ros.wait_for_subscribers(pub, 1, timeout_s=30.0)
    i, first_diag_s = 0, None
    while True:  # ~200 Hz until the recorder has reported for 4 s, and more than 100 written a second
        pub.publish(String(data=str(i)))  # ago (a loaded machine publishes slower), then SIGKILL it
        i += 1
        time.sleep(0.005)
        now = time.monotonic()
        with lock:
            if diags and first_diag_s is None:
                first_diag_s = diags[0][0]
            before = [n for t, n in diags if t <= now - 1.0]
        if first_diag_s is not None and now - first_diag_s > 4.0 and before and max(before) > 100:
            kill_s = now
            os.killpg(rec.popen.pid, signal.SIGKILL)
            break
        assert now < (first_diag_s or now) + 120, "the recorder reported no diagnostics, or wrote too little"
    rec.popen.wait(10)
    with lock:
        written = max(n for t, n in diags if t <= kill_s - 1.0)  # written by then: reported before
    got = _strings(out, "/fault/chat")
    assert got[:written] == [str(k) for k in range(written)], (written, len(got))
    b = open_bag(out)
    assert not b.problems and b.unfinished, (b.problems, b.warnings)
    # ... and the replay plays all of it (an unfinished bag plays, with a warning, exit code 0)
    probe = ros.make_node("probe")
    col = ros.collect(probe, String, "/fault/chat_again", qos=KEEP_ALL)
    rep = _replay(ros, out, remap=["/fault/chat:=/fault/chat_again"])
    assert rep.done.wait(60.0) and rep.exit_code == 0
    col.wait_for(len(got), 30.0)
    assert [m.data for m in col.messages] == got

    # The recorder restarted by the same parent (as the orchestrator does) continues the bag.
    with lock:
        diags.clear()
    rec2 = ros.launch("ptz_bag", "record_node", params={"output": str(out), "topics": ["/fault/chat"],
                                                        "discovery_period_s": 0.1})
    more: list[str] = []
    deadline = time.monotonic() + 60.0
    while not (diags and diags[-1][1] >= 20):  # publish until the new recorder has written 20
        assert time.monotonic() < deadline, rec2.output()
        more.append(f"after {len(more)}")
        pub.publish(String(data=more[-1]))
        time.sleep(0.02)
    ros.wait_until(lambda: diags[-1][1] >= 20 and len(diags) >= 2, 10.0, "the new recorder's report")
    assert rec2.stop() == 0, rec2.output()
    assert "continuing bag" in rec2.output() and rec2.output().rstrip().endswith("lost 0 messages")
    s = describe(out)
    assert s.finished and [f[0] for f in s.files] == ["bag_0.mcap", "bag_1.mcap"], s
    assert read_recorder_state(out)["sessions"] == 2
    final = _strings(out, "/fault/chat")
    assert final[:len(got)] == got
    second = final[len(got):]  # from the first message the new recorder matched to the last one sent
    assert len(second) >= 20 and second == more[len(more) - len(second):]
    with Reader(out) as r:  # finished for any tool
        assert sum(1 for _ in r.messages()) == len(final)


@pytest.mark.slow
def test_the_recorder_counts_each_lost_message_once(ros, tmp_path):
    """A flood into a keep-last-1 subscription: recorded + reported lost = sent, exactly."""
    out = tmp_path / "flood"
    talker = ros.make_node("talker")
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    pub = talker.create_publisher(String, "/fault/flood", best_effort)
    last = ros.collect(talker, DiagnosticArray, "/diagnostics", qos=100)
    rec = ros.launch("ptz_bag", "record_node", params={"output": str(out), "topics": ["/fault/flood"],
                                                       "queue_depth": 1, "discovery_period_s": 0.1})
    ros.wait_for_subscribers(pub, 1, timeout_s=30.0)
    time.sleep(1.0)
    sent = 0

    def slowly() -> None:  # each of these arrives: every loss in between shows as a sequence gap
        nonlocal sent
        for _ in range(20):
            time.sleep(0.05)
            pub.publish(String(data=str(sent)))
            sent += 1

    slowly()
    for _ in range(5000):
        pub.publish(String(data=str(sent)))
        sent += 1
    slowly()
    last.wait_for(1, 30.0, lambda m: int(diagnostic_value(m, "/record", "recorded./fault/flood") or 0) > 0)
    time.sleep(2.0)  # the slow tail recorded
    code = rec.stop()
    text = rec.output()
    recorded = len(payloads(open_bag(out), "/fault/flood"))
    lost = int(text.rstrip().rsplit("lost ", 1)[1].split()[0])  # the last line: "lost N messages"
    assert lost > 0, "the flood lost nothing: the premise of the test"
    assert recorded + lost == sent, (recorded, lost, sent, text[-2000:])
    assert code == 3 and read_recorder_state(out)["lost"] == lost
    reported = [int(v) for m in last.messages
                if (v := diagnostic_value(m, "/record", "count.lost")) is not None]
    assert reported and max(reported) <= lost


def test_a_record_with_log_time_2_to_the_63_is_skipped_and_the_rest_plays(ros, tmp_path):
    bag = tmp_path / "odd.mcap"
    sent = []
    with bag.open("wb") as fh:
        w = McapWriter(fh, compression=CompressionType.NONE)
        w.start(profile="ros2", library="test")
        sid = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data\n")
        cid = w.register_channel("/fault/odd", "cdr", sid, {"offered_qos_profiles": ""})
        for k in range(50):
            data = serialize_message(String(data=str(k)))
            t = 2**63 if k == 20 else NS + k * 1_000_000
            w.add_message(cid, t, data, t)
            if k != 20:
                sent.append(str(k))
        w.finish()
    probe = ros.make_node("probe")
    col = ros.collect(probe, String, "/fault/odd", qos=KEEP_ALL)
    rep = _replay(ros, bag)
    assert rep.done.wait(60.0)
    col.wait_for(49, 30.0)
    assert [m.data for m in col.messages] == sent
    assert rep.exit_code == 1 and rep._stats()["skipped_records"] == 1  # a problem: counted, reported


class SlowConsumer:
    """A reliable keep-last-10 subscriber that takes 3 ms per message (a node slower than the replay),
    publishes the stamp of the last one it took (its output) and reports its count in /diagnostics."""

    def __init__(self, ros) -> None:
        self.node = ros.make_node("consumer")
        self.got: list[int] = []
        self.out = self.node.create_publisher(Header, "/fault/progress", 10)
        self.diag = self.node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.node.create_subscription(Header, "/fault/in", self._on_in,
                                      QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.node.create_timer(0.2, self._report)

    def _on_in(self, msg: Header) -> None:
        time.sleep(0.003)
        self.got.append(msg.stamp.sec * NS + msg.stamp.nanosec)
        self.out.publish(msg)

    def _report(self) -> None:
        self.diag.publish(DiagnosticArray(status=[DiagnosticStatus(
            name="/consumer", values=[KeyValue(key="count.in", value=str(len(self.got)))])]))


def _header_bag(path, n: int) -> list[int]:
    w = SplitBagWriter(path)
    w.add_topic("/fault/in", "std_msgs/msg/Header", *TypeCatalog().definition("std_msgs/msg/Header"),
                [QosSpec(depth=10)])
    stamps = [5 * NS + k * 50_000_000 for k in range(n)]  # 20 Hz of bag time
    for t in stamps:
        w.write("/fault/in", t, serialize_message(Header(stamp=Time(sec=t // NS, nanosec=t % NS))))
    w.close()
    return stamps


@pytest.mark.slow
def test_rate_0_paced_by_the_consumer_delivers_every_message_to_a_keep_last_subscriber(ros, tmp_path):
    stamps = _header_bag(tmp_path / "in", 400)
    consumer = SlowConsumer(ros)
    rep = _replay(ros, tmp_path / "in", pace_topic="/fault/progress", pace_lag_s=0.2,
                  check_counts=["/consumer count.in ^/fault/in$"], check_timeout_s=20.0)
    assert rep.done.wait(180.0)
    assert consumer.got == stamps  # every one, in order
    assert rep.exit_code == 0
    assert [(r.expected, r.reported) for r in rep.delivery.check_results] == [(400, 400)]
    assert rep.delivery.pacer is not None and rep.delivery.pacer.timeouts == 0


def test_rate_0_delivery_check_reports_what_an_unpaced_replay_overran(ros, tmp_path):
    """Without pacing, acknowledgements alone let the replay overwrite the slow subscriber's queue;
    the check at the end says by how much (exit code 3) or, if nothing was lost, that all arrived."""
    _header_bag(tmp_path / "in", 400)
    consumer = SlowConsumer(ros)
    rep = _replay(ros, tmp_path / "in", check_counts=["/consumer count.in ^/fault/in$"], check_timeout_s=5.0)
    assert rep.done.wait(120.0)
    [result] = rep.delivery.check_results
    expected, reported = result.expected, result.reported
    assert expected == 400 and reported == len(consumer.got)
    assert rep.exit_code == (0 if reported == 400 else 3)
    print(f"unpaced rate 0: the slow subscriber got {reported} of 400")


@pytest.mark.slow
def test_replay_at_rate_0_delivers_every_detection_and_fix_to_the_tracker(ros, tmp_path):
    """`ptz record` a short sim, then `ptz replay --rate 0` into the tracker: the replay's check of the
    tracker's own counts (its /diagnostics) finds every detection array and GPS fix played."""
    script = REPO_ROOT / "scripts" / "ptz_network.py"
    bag = tmp_path / "bag"

    def run(*args: str, timeout_s: float) -> None:
        proc = subprocess.run([sys.executable, str(script), *args, "--quiet"], env=ros.env,
                              capture_output=True, text=True, timeout=timeout_s)
        assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]

    run("record", str(bag), "--scenario", "exercise", "--policy", "static", "--rate", "1", "--duration",
        "15", "--topics", r"/cam[0-9]+/(detections|camera_info|ptz/state)", r"/gps/.*",
        "--run-dir", str(tmp_path / "run1"), timeout_s=240)
    b = open_bag(bag)
    n_det = sum(t.message_count for t in b.topics if t.name.endswith("/detections"))
    n_gps = sum(t.message_count for t in b.topics if t.name.endswith("/fix"))
    assert n_det > 100 and n_gps > 10
    run("replay", str(bag), "--scenario", "exercise", "--rate", "0", "--run-dir", str(tmp_path / "run2"),
        timeout_s=240)
    log = (tmp_path / "run2" / "replay.log").read_text()
    assert f"count.detection_arrays = {n_det} of {n_det} played: ok" in log, log[-3000:]
    assert f"count.gps_fixes = {n_gps} of {n_gps} played: ok" in log, log[-3000:]
    assert reindex(bag).rewritten == []  # the recorder finished its bag
