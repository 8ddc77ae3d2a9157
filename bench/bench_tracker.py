#!/usr/bin/env python3
"""Benchmark of the tracker. Run by hand; prints figures, asserts nothing.

1. Core throughput: 8 cameras x 30 Hz x 20 targets (every target seen by every camera), detections/s
   of Tracker.add_camera_frame and the real-time factor against that network's 4800 detections/s
   (the bar is >= 10x).
2. Node latency (--node): tracker_node as a subprocess, the same network published into it at 30 Hz
   per camera; latency from a frame's exposure stamp to the arrival of the first /tracks array that
   includes it (some track's last_update >= the stamp), p50 / p99.

    source scripts/env.sh && python bench/bench_tracker.py [--seconds 5] [--node] [--publish-rate 30]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from ptz_core.scenario import load_scenario
from ptz_tracking.synthetic import SyntheticWorld, ring_cameras
from ptz_tracking.tracker import Tracker, TrackerConfig

N_CAMS, RATE_HZ, N_TARGETS = 8, 30.0, 20


def ring_scenario_file(tmp: Path) -> Path:
    """A scenario YAML holding the 8 ring cameras (so the node and the benchmark share the models)."""
    cams = ring_cameras(N_CAMS, radius_m=30.0)
    doc = {"name": "bench_ring", "duration_s": 3600.0, "extent_m": [-30, 30, -30, 30],
           "datum": [35.9049, -79.0469, 80.0],
           "cameras": [{"id": c.camera_id, "position_m": c.position_m.tolist(),
                        "mount_yaw_toward_m": [0.0, 0.0]} for c in cams], "targets": []}
    path = tmp / "bench_ring.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def make_world(cams, seed=0) -> SyntheticWorld:
    return SyntheticWorld(cams, n_targets=N_TARGETS, seed=seed, speed_m_s=1.0, extent_m=10.0, steer=True,
                          q_m2_s3=(0.5, 0.5, 0.0))


def bench_core(seconds: float, cams) -> None:
    w = make_world(cams)
    frames = []
    n_steps = int((seconds + 2.0) * RATE_HZ)
    for _ in range(n_steps):
        w.step(1.0 / RATE_HZ)
        for k, c in enumerate(cams):
            f = w.frame(c)
            f.t_s += k * 1e-3
            frames.append(f)
    warm = int(2.0 * RATE_HZ) * len(cams)
    tr = Tracker(cams, TrackerConfig(seed=0))
    for f in frames[:warm]:
        tr.add_camera_frame(f)
    per = []
    c0 = time.process_time()
    t0 = time.perf_counter()
    for f in frames[warm:]:
        a = time.perf_counter()
        tr.add_camera_frame(f)
        per.append(time.perf_counter() - a)
    dt = time.perf_counter() - t0
    cpu = time.process_time() - c0
    n_det = sum(f.n for f in frames[warm:])
    rate = n_det / dt
    print(f"core CPU time {cpu:.2f} s -> {n_det / cpu:,.0f} detections per CPU-second "
          f"({n_det / cpu / (N_CAMS * RATE_HZ * N_TARGETS):.1f}x; wall figures below include other load)")
    net = N_CAMS * RATE_HZ * N_TARGETS
    per_ms = np.array(per) * 1e3
    print(f"core: {len(frames) - warm} frames, {n_det} detections in {dt:.2f} s -> {rate:,.0f} detections/s, "
          f"{rate / net:.1f}x the network's {net:,.0f}/s (bar: 10x); per frame p50 "
          f"{np.percentile(per_ms, 50):.3f} ms, p99 {np.percentile(per_ms, 99):.3f} ms; "
          f"tracks {tr.n_tracks}; "
          f"confirmed {len(tr.tracks(include_tentative=False))}")


def bench_node(seconds: float, scenario_path: Path, publish_rate_hz: float) -> None:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from ptz_common.conversions import s_to_stamp, stamp_to_s
    from ptz_msgs.msg import Detection, DetectionArray, TrackArray

    domain = int(os.environ.get("ROS_DOMAIN_ID", "0")) or (os.getpid() % 100) + 100
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    os.environ.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    params = Path(tempfile.mkdtemp()) / "p.yaml"
    params.write_text(yaml.safe_dump({"tracker": {"ros__parameters": {
        "scenario": str(scenario_path), "discover": False, "publish_rate_hz": publish_rate_hz}}}))
    from ament_index_python.packages import get_package_prefix

    exe = Path(get_package_prefix("ptz_tracking")) / "lib" / "ptz_tracking" / "tracker_node"
    proc = subprocess.Popen([str(exe), "--ros-args", "--params-file", str(params)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT,
                            start_new_session=True)
    rclpy.init()
    node = rclpy.create_node("bench_probe")
    sc = load_scenario(scenario_path)
    cams = [c.model for c in sc.cameras]
    w = make_world(cams)
    pubs = {c.camera_id: node.create_publisher(DetectionArray, f"/{c.camera_id}/detections", 50)
            for c in cams}
    sent: list[float] = []
    arrivals: list[tuple[float, float]] = []  # (wall arrival, max last_update in the array)

    def on_tracks(msg):
        if msg.tracks:
            arrivals.append((time.time(), max(stamp_to_s(t.last_update) for t in msg.tracks)))

    node.create_subscription(TrackArray, "/tracks", on_tracks, 50)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    deadline = time.time() + 20.0
    while time.time() < deadline and any(p.get_subscription_count() == 0 for p in pubs.values()):
        ex.spin_once(timeout_sec=0.1)
    state = {"t_prev": None}

    def tick():
        t = time.time()
        dt = 1.0 / RATE_HZ if state["t_prev"] is None else t - state["t_prev"]
        state["t_prev"] = t
        w.step(dt)
        for c in cams:
            f = w.frame(c)
            msg = DetectionArray(camera_id=c.camera_id)
            msg.header.stamp = s_to_stamp(t)
            msg.ptz.pan_rad, msg.ptz.tilt_rad, msg.ptz.zoom = f.pan_rad, f.tilt_rad, f.zoom
            msg.detections = [Detection(u_px=float(u), v_px=float(v), covariance_px2=[2.25, 0.0, 0.0, 2.25],
                                        confidence=0.9) for u, v in f.uv_px]
            pubs[c.camera_id].publish(msg)
        sent.append(t)

    node.create_timer(1.0 / RATE_HZ, tick)
    end = time.time() + seconds + 2.0
    while time.time() < end:
        ex.spin_once(timeout_sec=0.01)
    proc.terminate()
    proc.wait(timeout=10)
    warm = [s for s in sent if s > sent[0] + 2.0][:-int(RATE_HZ)]  # skip start-up and the tail
    arr = np.array(arrivals)
    lat = []
    for s in warm:
        k = np.flatnonzero(arr[:, 1] >= s - 1e-6) if len(arr) else []
        if len(k):
            lat.append(arr[k[0], 0] - s)
    lat_ms = np.array(lat) * 1e3
    if len(lat_ms):
        print(f"node: {len(lat_ms)} frames of {N_CAMS} cameras x {N_TARGETS} targets at {RATE_HZ:.0f} Hz, "
              f"/tracks at {publish_rate_hz:.0f} Hz: latency detection stamp -> TrackArray p50 "
              f"{np.percentile(lat_ms, 50):.1f} ms, p99 {np.percentile(lat_ms, 99):.1f} ms "
              f"(includes up to one publish period, {1e3 / publish_rate_hz:.1f} ms)")
    else:
        print("node: no track arrays received", file=sys.stderr)
    node.destroy_node()
    rclpy.shutdown()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--node", action="store_true", help="also measure the node's latency (subprocess)")
    ap.add_argument("--publish-rate", type=float, default=30.0)
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_tracker_"))
    path = ring_scenario_file(tmp)
    cams = [c.model for c in load_scenario(path).cameras]
    bench_core(a.seconds, cams)
    if a.node:
        bench_node(a.seconds, path, a.publish_rate)


if __name__ == "__main__":
    main()
