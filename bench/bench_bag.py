#!/usr/bin/env python3
"""Benchmark of the rosbag replay and recorder nodes. Run by hand; prints figures.

  source scripts/env.sh && python bench/bench_bag.py [--messages 20000] [--out /tmp/bench_bag]
  source scripts/env.sh && python bench/bench_bag.py --big-replay [--big-gb 1.0] [--big-path DIR]

1. Read speed on one bag: rosbags' Reader (raw bytes, no deserialisation) vs ptz_bag (open_bag and
   streaming every payload).
2. Replay throughput at rate 0 (as fast as possible): messages/s published by the replay node, and
   how many a raw subscriber in another process received.
3. Timing jitter at rate 1: lateness of each publish against the bag schedule, p50/p99 (node side),
   and of each reception at a subscriber in another process.
4. Recorder: the highest publish rate (from another process) recorded without loss.

--big-replay instead writes a bag of about --big-gb GB (a 4-camera run: bgr8 images, detections,
PTZ states, camera infos, tracks, ground truth, plans; ptz_bag's writer) in a temporary folder (or
--big-path, kept), replays it with the replay node process at rate 0 while sampling that process's
memory, and prints its peak RSS, the messages/s it published and the bag's size.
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
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import Reader
from sensor_msgs.msg import CameraInfo, Image

from ptz_bag import QosSpec, SplitBagWriter, TypeCatalog, open_bag, to_rosbags_qos
from ptz_msgs.msg import (
    Detection,
    DetectionArray,
    GroundTruthArray,
    NetworkPlan,
    PtzState,
    TargetState,
    Track,
    TrackArray,
)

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
    from ptz_bag.replay_node import ReplayNode  # after the subscriber process started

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
    from ptz_bag.record_node import RecordNode  # only for this part of the benchmark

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


# --- large bag: memory of the replay node ---------------------------------------------------------
IMAGE_W, IMAGE_H, CAMERAS = 640, 480, 4
TICK_HZ, IMAGE_EVERY, PLAN_EVERY = 30, 3, 30  # detections/states at 30 Hz, images 10 Hz, plans 1 Hz
BIG_DELAY_S = 3.0  # the replay waits this long (wall) before playing: its subscriber matches first


def _big_topics() -> dict[str, tuple[str, int]]:
    """topic -> (type, recorded keep_last depth) of a 4-camera run."""
    topics = {"/tracks": ("ptz_msgs/msg/TrackArray", 10),
              "/ground_truth": ("ptz_msgs/msg/GroundTruthArray", 10),
              "/plan": ("ptz_msgs/msg/NetworkPlan", 10)}
    for c in range(1, CAMERAS + 1):
        topics[f"/cam{c}/image"] = ("sensor_msgs/msg/Image", 2)
        topics[f"/cam{c}/detections"] = ("ptz_msgs/msg/DetectionArray", 10)
        topics[f"/cam{c}/ptz/state"] = ("ptz_msgs/msg/PtzState", 10)
        topics[f"/cam{c}/camera_info"] = ("sensor_msgs/msg/CameraInfo", 10)
    return topics


def _big_messages(tick: int, t_ns: int) -> list[tuple[str, object]]:
    """The messages of one 1/30 s tick (ROS message objects, stamped t_ns)."""
    out: list[tuple[str, object]] = []
    stamp = (t_ns // 1_000_000_000, t_ns % 1_000_000_000)
    for c in range(1, CAMERAS + 1):
        if tick % IMAGE_EVERY == 0:
            img = Image(height=IMAGE_H, width=IMAGE_W, encoding="bgr8", step=IMAGE_W * 3,
                        data=_IMAGE_BYTES[c % 2])
            out.append((f"/cam{c}/image", img))
            out.append((f"/cam{c}/camera_info", CameraInfo(height=IMAGE_H, width=IMAGE_W)))
        dets = [Detection(u_px=10.0 * k, v_px=5.0 * k, height_px=80.0, width_px=20.0, ground_truth_id=f"t{k}")
                for k in range(6)]
        out.append((f"/cam{c}/detections",
                    DetectionArray(camera_id=f"cam{c}", frame_index=tick, detections=dets)))
        out.append((f"/cam{c}/ptz/state", PtzState(camera_id=f"cam{c}", mode=PtzState.MODE_DWELLING)))
    if tick % IMAGE_EVERY == 0:
        tracks = [Track(id=f"track-{k}", covariance=[0.1] * 36, existence_probability=0.9) for k in range(8)]
        out.append(("/tracks", TrackArray(tracks=tracks)))
        gt = [TargetState(id=f"t{k}", height_m=1.8, visible_from=["cam1", "cam2"]) for k in range(8)]
        out.append(("/ground_truth", GroundTruthArray(targets=gt)))
    if tick % PLAN_EVERY == 0:
        out.append(("/plan", NetworkPlan(policy="ilie_welch_selective", metric=2.5)))
    for _, msg in out:
        if hasattr(msg, "header"):
            msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    return out


_IMAGE_BYTES = [bytes(np.random.default_rng(k).integers(0, 256, IMAGE_W * IMAGE_H * 3, dtype=np.uint8))
                for k in range(2)]


def make_big_bag(path: Path, target_bytes: int) -> tuple[int, int]:
    """Write about target_bytes of a 4-camera run with ptz_bag's writer; (messages, bytes on disk)."""
    catalog = TypeCatalog()
    w = SplitBagWriter(path, custom_data={"scenario": "bench_big"})
    for topic, (msgtype, depth) in _big_topics().items():
        msgdef, rihs = catalog.definition(msgtype)
        w.add_topic(topic, msgtype, msgdef, rihs, [to_rosbags_qos(QosSpec(depth=depth))])
    t0, tick, written = 1_700_000_000_000_000_000, 0, 0
    while written < target_bytes:
        t_ns = t0 + tick * 1_000_000_000 // TICK_HZ
        for k, (topic, msg) in enumerate(_big_messages(tick, t_ns)):
            data = serialize_message(msg)
            w.write(topic, t_ns + k * 1000, data)  # a receive time per message, as a recorder logs
            written += len(data)
        tick += 1
    w.close()
    return w.total, sum(f.stat().st_size for f in path.iterdir())


BIG_SUBSCRIBER = textwrap.dedent("""
    import importlib, sys, time, rclpy
    from rclpy.qos import QoSProfile
    rclpy.init()
    node = rclpy.create_node("bench_big_sub")
    got = []
    for item in sys.argv[2:]:
        topic, _, typ = item.partition("=")
        pkg, kind, name = typ.split("/")
        cls = getattr(importlib.import_module(f"{pkg}.{kind}"), name)
        node.create_subscription(cls, topic, lambda m: got.append(time.time()), QoSProfile(depth=10),
                                 raw=True)
    deadline = time.time() + float(sys.argv[1])
    print("ready", flush=True)
    while time.time() < deadline and (not got or time.time() - got[-1] < 3.0):
        rclpy.spin_once(node, timeout_sec=0.05)
    print(len(got), got[0] if got else 0.0, got[-1] if got else 0.0, flush=True)
""")


def _status_kb(pid: int) -> dict[str, int]:
    """VmRSS / VmHWM (peak RSS) of a live process [kB], from /proc (Linux)."""
    out = {}
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            key, _, value = line.partition(":")
            if key in ("VmRSS", "VmHWM"):
                out[key] = int(value.split()[0])
    return out


def _log_time_s(lines: list[str], needle: str) -> float:
    """Wall time [s] of the first ROS log line containing `needle` ('[INFO] [<epoch s>] [node]: ...')."""
    line = next(x for x in lines if needle in x)
    return float(line.split("[")[2].split("]")[0])


def big_replay(size_gb: float, path: Path | None, domain: str) -> None:
    """Peak RSS of the replay node process playing a ~size_gb GB bag at rate 0; msgs/s; bag size."""
    tmp = None if path is not None else tempfile.TemporaryDirectory(prefix="bench_bag_big_")
    bag = path if path is not None else Path(tmp.name) / "big"
    try:
        if not (bag / "metadata.yaml").exists():
            t = time.perf_counter()
            n, nbytes = make_big_bag(bag, round(size_gb * 1e9))
            print(f"wrote {bag}: {n:,} messages, {nbytes / 1e9:.3f} GB in {time.perf_counter() - t:.0f} s")
        nbytes = sum(f.stat().st_size for f in bag.iterdir())
        env = dict(os.environ, ROS_DOMAIN_ID=domain, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        # a raw subscriber on every topic in another process, as the re-run nodes of a replay are
        topics = [f"{t}={typ}" for t, (typ, _) in _big_topics().items()]
        sub = subprocess.Popen([sys.executable, "-c", BIG_SUBSCRIBER, "600", *topics], env=env,
                               stdout=subprocess.PIPE, text=True)
        assert sub.stdout.readline().strip() == "ready"
        cmd = [sys.executable, "-m", "ptz_bag.replay_node", "--ros-args", "-p", f"bag_path:={bag}",
               "-p", "rate:=0.0", "-p", "progress_period_s:=0.0", "-p", "publish_clock:=false",
               "-p", f"delay_s:={BIG_DELAY_S}"]
        with tempfile.TemporaryFile("w+") as log:
            proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, text=True)
            peak_kb, samples = 0, []
            while proc.poll() is None:
                try:
                    st = _status_kb(proc.pid)
                except (FileNotFoundError, ProcessLookupError):
                    break
                peak_kb = max(peak_kb, st.get("VmHWM", 0))
                samples.append(st.get("VmRSS", 0))
                time.sleep(0.02)
            proc.wait()
            log.seek(0)
            lines = log.read().splitlines()
        received, first_s, last_s = sub.communicate(timeout=700)[0].split()
        done = next(x for x in lines if "playback finished" in x)
        published = int(done.split("playback finished: ")[1].split()[0])
        span_s = _log_time_s(lines, "playback finished") - _log_time_s(lines, "playing ") - BIG_DELAY_S
        print(f"replay node (rate 0, exit code {proc.returncode}): bag {nbytes / 1e9:.3f} GB, "
              f"{published:,} messages in {span_s:.1f} s = {published / span_s:,.0f} msgs/s "
              f"({nbytes / 1e6 / span_s:,.0f} MB/s); subscriber (other process) received "
              f"{int(received):,} in {float(last_s) - float(first_s):.1f} s")
        print(f"replay node RSS: peak {peak_kb / 1024:.0f} MB (VmHWM), sampled max "
              f"{max(samples) / 1024:.0f} MB, median {np.median(samples) / 1024:.0f} MB "
              f"over {len(samples)} samples "
              f"({'under' if peak_kb < 300 * 1024 else 'OVER'} the 300 MB bar)")
    finally:
        if tmp is not None:
            tmp.cleanup()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--messages", type=int, default=20000)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--big-replay", action="store_true",
                    help="only the large-bag replay: peak RSS of the replay node, messages/s, bag size")
    ap.add_argument("--big-gb", type=float, default=1.0, help="size of the large bag [GB]")
    ap.add_argument("--big-path", type=Path, default=None,
                    help="write (or reuse) the large bag here and keep it (default: a temporary folder)")
    args = ap.parse_args()
    if args.big_replay:
        big_replay(args.big_gb, args.big_path, DOMAIN)
        return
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
    streamed = sum(1 for _ in b.messages())
    dt_ours = time.perf_counter() - t
    assert count == b.message_count == streamed == n
    print(f"read: rosbags Reader {n / dt_rosbags:12,.0f} msgs/s | "
          f"ptz_bag open_bag + messages() {n / dt_ours:12,.0f} msgs/s")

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
