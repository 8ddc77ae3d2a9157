#!/usr/bin/env python3
"""Benchmarks of the simulator. Run by hand; prints figures.

  source scripts/env.sh && python bench/bench_sim.py [--seconds 20] [--skip-driver]

1. Vectorised projection of 10,000 points x 8 cameras (with distortion) by PtzCamera.project, beside
   cv2.projectPoints on the same points (one call per camera), and the largest difference.
2. World stepping: ground truth and visible_from per call (the world node's main costs).
3. One camera driver node (in this process) with 30 targets and 30 Hz frames, fed by a world node
   (a separate process) publishing ground truth at 30 Hz: CPU time of this process (time.process_time)
   over the run / wall time = share of one core. Target: < 25 %.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from ptz_core.camera import PtzCamera, rotation_from_rpy


def bench_projection(n_points: int = 10_000, n_cameras: int = 8, repeats: int = 30) -> None:
    rng = np.random.default_rng(0)
    cams = []
    for i in range(n_cameras):
        a = 2 * np.pi * i / n_cameras
        cams.append(
            PtzCamera(
                f"cam{i}",
                [30 * np.cos(a), 30 * np.sin(a), 8.0],
                rotation_from_rpy(0, 0, a + np.pi),
                distortion=[-0.2, 0.05, 1e-3, -1e-3, 0.01],
            )
        )
    pts = np.column_stack(
        [rng.uniform(-10, 10, n_points), rng.uniform(-10, 10, n_points), rng.uniform(0, 2, n_points)]
    )
    settings = [(*c.look_at([0.0, 0.0, 1.0]), 2.0) for c in cams]
    extr = [c.opencv_extrinsics(float(p), float(t)) for c, (p, t, _) in zip(cams, settings, strict=True)]
    Ks = [c.K(z) for c, (_, _, z) in zip(cams, settings, strict=True)]

    def ours():
        return [c.project(pts, p, t, z)[0] for c, (p, t, z) in zip(cams, settings, strict=True)]

    def opencv():
        return [
            cv2.projectPoints(pts, rv, tv, K, c.distortion)[0].reshape(-1, 2)
            for c, (rv, tv), K in zip(cams, extr, Ks, strict=True)
        ]

    # one camera model, 8 settings at once (the planner's broadcasting use): S = (8,)
    pans = np.array([s[0] for s in settings])
    tilts = np.array([s[1] for s in settings])

    def broadcast():
        return cams[0].project(pts, pans, tilts, 2.0)[0]

    diff = max(float(np.nanmax(np.abs(a - b))) for a, b in zip(ours(), opencv(), strict=True))
    results = {}
    for name, fn in (
        ("PtzCamera.project, 8 calls", ours),
        ("cv2.projectPoints, 8 calls", opencv),
        ("PtzCamera.project, S=(8,) one call", broadcast),
    ):
        fn()
        t0 = time.perf_counter()
        for _ in range(repeats):
            fn()
        dt = (time.perf_counter() - t0) / repeats
        results[name] = dt
        print(
            f"  {name:38s} {dt * 1e3:8.2f} ms per {n_points} pts x {n_cameras} cams "
            f"= {n_points * n_cameras / dt / 1e6:6.2f} M point-projections/s"
        )
    ratio = results["PtzCamera.project, 8 calls"] / results["cv2.projectPoints, 8 calls"]
    print(f"  time ratio PtzCamera / cv2.projectPoints: {ratio:.2f}  (max |difference| {diff:.2e} px)")


def bench_world(repeats: int = 50) -> None:
    from ptz_core.scenario import load_scenario
    from ptz_core.world import World

    for name in ("exercise", "generated:cameras=8,targets=30,occluders=4"):
        sc = load_scenario(name)
        world = World(sc)
        settings = {c.id: tuple(c.initial_ptz) for c in sc.cameras}
        truth = world.ground_truth(sc.duration_s / 2)
        t0 = time.perf_counter()
        for _ in range(repeats):
            world.ground_truth(sc.duration_s / 2)
        t_gt = (time.perf_counter() - t0) / repeats
        t0 = time.perf_counter()
        for _ in range(repeats // 5):
            world.visible_from(truth, settings)
        t_vis = (time.perf_counter() - t0) / (repeats // 5)
        print(
            f"  {sc.name}: ground truth {t_gt * 1e3:.2f} ms, visible_from ({len(sc.cameras)} cameras, "
            f"{len(truth.ids)} targets) {t_vis * 1e3:.2f} ms -> world core share at 30 Hz truth + 5 Hz "
            f"visible_from ~ {100 * (30 * t_gt + 5 * t_vis):.1f} % (plus ROS messaging)"
        )


def bench_driver(seconds: float, n_targets: int = 30, frame_rate_hz: float = 30.0) -> None:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from ptz_sim.camera_driver_node import CameraDriverNode

    scenario = f"generated:cameras=1,targets={n_targets},occluders=4,layout=ring"
    domain = str(90 + os.getpid() % 10)
    env = dict(os.environ, ROS_DOMAIN_ID=domain, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    os.environ.update(ROS_DOMAIN_ID=domain, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    with tempfile.TemporaryDirectory() as tmp:
        pfile = Path(tmp) / "world.yaml"
        pfile.write_text(
            f"/**:\n  ros__parameters:\n    scenario: '{scenario}'\n    ground_truth_rate_hz: 30.0\n"
        )
        from ament_index_python.packages import get_package_prefix

        exe = Path(get_package_prefix("ptz_sim")) / "lib" / "ptz_sim" / "world_node"
        world = subprocess.Popen(
            [str(exe), "--ros-args", "--params-file", str(pfile)],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        try:
            rclpy.init()
            node = CameraDriverNode(
                parameter_overrides=[
                    Parameter("scenario", value=scenario),
                    Parameter("camera_id", value="cam1"),
                    Parameter("frame_rate_hz", value=frame_rate_hz),
                ]
            )
            ex = SingleThreadedExecutor()
            ex.add_node(node)
            deadline = time.monotonic() + 15
            while node._truth is None and time.monotonic() < deadline:  # wait for discovery + first truth
                ex.spin_once(timeout_sec=0.1)
            if node._truth is None:
                print("  world node's ground truth never arrived; skipping")
                return
            f0 = node.frame_index
            d0 = node.health.counters.get("detections_published", 0)
            c0, w0 = time.process_time(), time.monotonic()
            while time.monotonic() - w0 < seconds:
                ex.spin_once(timeout_sec=0.1)
            cpu, wall = time.process_time() - c0, time.monotonic() - w0
            frames = node.frame_index - f0
            dets = node.health.counters.get("detections_published", 0) - d0
            print(
                f"  {n_targets} targets in the world, {len(node._truth.targets)} in the last ground truth; "
                f"{frames / wall:.1f} frames/s, {dets / max(frames, 1):.1f} detections/frame"
            )
            print(
                f"  driver CPU: {cpu:.2f} s over {wall:.1f} s wall = {100 * cpu / wall:.1f} % of one core "
                f"(target < 25 %)"
            )
            node.destroy_node()
            rclpy.try_shutdown()
        finally:
            world.terminate()
            try:
                world.wait(5)
            except subprocess.TimeoutExpired:
                world.kill()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=20.0, help="driver run length, s")
    ap.add_argument("--skip-driver", action="store_true")
    args = ap.parse_args()
    print("1. projection, 10,000 points x 8 cameras (plumb_bob distortion)")
    bench_projection()
    print("2. world stepping (ROS-free part of the world node)")
    bench_world()
    if not args.skip_driver:
        print(f"3. one camera driver node, 30 targets, 30 Hz frames, {args.seconds:g} s")
        bench_driver(args.seconds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
