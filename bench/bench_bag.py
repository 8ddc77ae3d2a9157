#!/usr/bin/env python3
"""Benchmark of the rosbag replay and recorder nodes (issue 6, item 6). Run by hand; prints figures.

  source scripts/env.sh && python bench/bench_bag.py [--messages 20000] [--out /tmp/bench_bag]

1. Read speed on one bag: rosbags' Reader (raw bytes, no deserialisation) vs ptz_sim.bag.open_bag.
2. Replay throughput at rate 0 (as fast as possible): messages/s published by the replay node, and
   how many a raw subscriber in another process received.
3. Timing jitter at rate 1: lateness of each publish against the bag schedule, p50/p99 (node side),
   and of each reception at a subscriber in another process.
4. Recorder: the highest publish rate (from another process) recorded without loss.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rosbags.rosbag2 import Reader

from ptz_sim.bag import open_bag
from ptz_sim.bag.recording import SplitBagWriter, TypeCatalog

DOMAIN = os.environ.get("ROS_DOMAIN_ID", "87")


def cdr_string(s: str) -> bytes:
    b = s.encode() + b"\0"
    return b"\x00\x01\x00\x00" + len(b).to_bytes(4, "little") + b


def make_bag(path: Path, n: int, hz: float, size: int) -> Path:
    msgdef, rihs = TypeCatalog().definition("std_msgs/msg/String")
    w = SplitBagWriter(path)
    w.add_topic("/bench/a", "std_msgs/msg/String", msgdef, rihs, [])
    w.add_topic("/bench/b", "std_msgs/msg/String", msgdef, rihs, [])
    t0 = 1_700_000_000_000_000_000
    for i in range(n):
        topic = "/bench/a" if i % 2 else "/bench/b"
        w.write(topic, t0 + round(i * 1e9 / hz), cdr_string(f"{i:08d}" + "x" * size))
    w.close()
    return path


SUBSCRIBER = textwrap.dedent("""
    import sys, time, rclpy
    from rclpy.qos import QoSProfile, HistoryPolicy
    from std_msgs.msg import String
    rclpy.init()
    node = rclpy.create_node("bench_sub")
    times = []
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL)
    for t in ("/bench/a", "/bench/b"):
        node.create_subscription(String, t, lambda m: times.append(time.time_ns()), qos, raw=True)
    n, deadline = int(sys.argv[1]), time.time() + float(sys.argv[2])
    print("ready", flush=True)
    while len(times) < n and time.time() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(" ".join(map(str, times)))
""")

PUBLISHER = textwrap.dedent("""
    import sys, time, rclpy
    from rclpy.qos import QoSProfile, HistoryPolicy
    from std_msgs.msg import String
    rclpy.init()
    node = rclpy.create_node("bench_pub")
    n, hz = int(sys.argv[1]), float(sys.argv[2])
    # hz 0: as fast as possible on a KEEP_ALL reliable writer (flow-controlled by the recorder's acks)
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL) if hz == 0 else QoSProfile(depth=1000)
    pub = node.create_publisher(String, "/bench/rec", qos)
    deadline = time.time() + 10
    while pub.get_subscription_count() < 1 and time.time() < deadline:
        time.sleep(0.01)
    time.sleep(0.2)
    msg = String(data="y" * 200)
    t0 = time.perf_counter()
    for i in range(n):  # paced in 5 ms bursts (sleeping, not spinning: the machine has 2 cores)
        if hz > 0:
            due = t0 + i / hz
            if due - time.perf_counter() > 0.005:
                time.sleep(due - time.perf_counter())
        while True:
            try:
                pub.publish(msg)
                break
            except Exception:  # full KEEP_ALL history: wait for acks
                time.sleep(0.001)
    print(time.perf_counter() - t0, flush=True)
    time.sleep(0.5)
""")


def run_replay(bag: Path, rate: float, expect: int, timeout_s: float) -> tuple[object, list[int]]:
    """Play `bag` in-process; a subscriber process records receive times (wall ns)."""
    env = dict(os.environ, ROS_DOMAIN_ID=DOMAIN, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    sub = subprocess.Popen([sys.executable, "-c", SUBSCRIBER, str(expect), str(timeout_s)],
                           stdout=subprocess.PIPE, text=True, env=env)
    assert sub.stdout.readline().strip() == "ready"
    from ptz_sim.replay_node import ReplayNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(DOMAIN))
    node = ReplayNode(context=ctx, parameter_overrides=[
        Parameter("bag_path", value=str(bag)), Parameter("rate", value=rate),
        Parameter("exit_on_end", value=False), Parameter("start_paused", value=True),
        Parameter("progress_period_s", value=0.0),
        Parameter("qos_overrides_yaml",
                  value="{/bench/a: {history: keep_all}, /bench/b: {history: keep_all}}")])
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    deadline = time.time() + 10
    while any(p.get_subscription_count() < 1 for p in node.publishers_by_topic.values()) \
            and time.time() < deadline:
        ex.spin_once(timeout_sec=0.05)
    time.sleep(0.3)
    wall_offset = time.time_ns() - time.monotonic_ns()
    with node._cond:
        node.player.resume()
        node._cond.notify_all()
    while not node.done.is_set():
        ex.spin_once(timeout_sec=0.05)
    out, _ = sub.communicate(timeout=timeout_s + 10)
    recv = [int(x) - wall_offset for x in out.split()]  # -> monotonic ns
    result = node.publish_log, node.player.anchor, node.plan, node.bag.t_ns
    ex.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    return result, recv


def bench_recorder(out: Path, rates: list[float], n: int) -> list[tuple[float, int, int, int, float]]:
    from ptz_sim.record_node import RecordNode

    rows = []
    env = dict(os.environ, ROS_DOMAIN_ID=DOMAIN, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    for k, hz in enumerate(rates):
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=int(DOMAIN))
        rec = RecordNode(context=ctx, parameter_overrides=[
            Parameter("output", value=str(out / f"rec_{k}")), Parameter("topics", value=["/bench/rec"]),
            Parameter("discovery_period_s", value=0.05)])
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(rec)
        spinner = threading.Thread(target=ex.spin, daemon=True)  # as run_node spins the real node
        spinner.start()
        pub = subprocess.Popen([sys.executable, "-c", PUBLISHER, str(n), str(hz)], stdout=subprocess.PIPE,
                               text=True, env=env)
        pub_out, _ = pub.communicate(timeout=120)
        send_s = float(pub_out.strip() or "nan")
        time.sleep(1.0)  # let the last messages arrive
        got, dropped = rec.writer.counts.get("/bench/rec", 0), rec.dropped
        print(f"  (recorder took {rec.drained} of {got} messages by draining its queue)")
        ex.shutdown()
        spinner.join(timeout=5)
        rec.close()
        rec.destroy_node()
        rclpy.try_shutdown(context=ctx)
        rows.append((hz, n, got, dropped, n / send_s))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--messages", type=int, default=20000)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    root = args.out or Path(tempfile.mkdtemp(prefix="bench_bag_"))
    root.mkdir(parents=True, exist_ok=True)
    n = args.messages
    bag = make_bag(root / "fast", n, hz=10000.0, size=100)
    print(f"bench bag: {n} std_msgs/String messages of ~110 bytes on 2 topics ({bag})")

    t = time.perf_counter()
    with Reader(bag) as r:
        count = sum(1 for _ in r.messages())
    dt_rosbags = time.perf_counter() - t
    t = time.perf_counter()
    b = open_bag(bag)
    dt_ours = time.perf_counter() - t
    assert count == b.message_count == n
    print(f"read: rosbags Reader {n / dt_rosbags:12,.0f} msgs/s | "
          f"ptz_sim.bag.open_bag {n / dt_ours:12,.0f} msgs/s")

    rclpy.init()  # default context, for the type support
    (log, _, _, _), recv = run_replay(bag, 0.0, n, timeout_s=60)
    pub_t = np.array([w for _, w in log])
    rate0 = (len(log) - 1) / ((pub_t[-1] - pub_t[0]) / 1e9)
    print(f"replay rate 0: published {len(log)} msgs at {rate0:10,.0f} msgs/s; "
          f"subscriber (other process) received {len(recv)}/{n}")

    hz, dur = 200.0, 3.0
    bag1 = make_bag(root / "timed", int(hz * dur), hz=hz, size=100)
    (log, (wall0, bag0), plan, t_ns), recv = run_replay(bag1, 1.0, int(hz * dur), timeout_s=dur + 20)
    pos = np.array([p for p, _ in log])
    wall = np.array([w for _, w in log], dtype=np.int64)
    sched = wall0 + (t_ns[plan[pos]] - bag0)
    late_us = (wall - sched) / 1e3
    print(f"replay rate 1 ({hz:.0f} Hz, {dur:.0f} s): "
          f"publish lateness p50 {np.percentile(late_us, 50):7.1f} us, "
          f"p99 {np.percentile(late_us, 99):8.1f} us, max {late_us.max():8.1f} us")
    if len(recv) == len(pos):
        rl = (np.array(recv) - sched) / 1e3
        print(f"                  receive lateness (other process) p50 {np.percentile(rl, 50):7.1f} us, "
              f"p99 {np.percentile(rl, 99):8.1f} us")
    else:
        print(f"                  subscriber received {len(recv)}/{len(pos)}")

    rows = bench_recorder(root, [1000.0, 2000.0, 4000.0, 8000.0, 0.0], n=min(n, 8000))
    best = 0.0
    for hz, sent, got, dropped, achieved in rows:
        ok = got == sent and dropped == 0
        best = max(best, achieved) if ok and hz > 0 else best
        what = f"at {hz:6.0f} Hz target" if hz > 0 else "KEEP_ALL publisher, flat out"
        print(f"recorder {what} ({achieved:8,.0f} msgs/s sent): recorded {got}/{sent}, "
              f"reported dropped {dropped} (recorded + reported = {got + dropped}) {'OK' if ok else 'LOSS'}")
    print(f"recorder: {best:,.0f} msgs/s recorded without loss from a keep_last(1000) publisher "
          f"(highest paced rate tried that kept all); flow-controlled: {rows[-1][4]:,.0f} msgs/s")
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
