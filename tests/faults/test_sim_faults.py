"""Faults of the simulator, the drivers and the planner (issue 15), on the topics.

A slow-slew command and a plan step 1e6 s ahead are refused by the driver, which keeps capturing; the
planner re-commands a camera that reports an absurd time to goal and names a silent camera in its
diagnostics; a SIGKILLed world is restarted by the orchestrator and resumes its clock and scenario
(no /clock jump, people where they were, the same track ids) and the run still lasts its duration.
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from ptz_common.conversions import ptz_setting_msg, s_to_stamp, stamp_to_s
from ptz_control.planner_node import PlannerNode
from ptz_core.scenario import load_scenario
from ptz_msgs.msg import DetectionArray, GroundTruthArray, PtzCommand, PtzState, Track, TrackArray
from ptz_sim.camera_driver_node import CameraDriverNode
from ptz_sim.world_resume import RESUME_PERIOD_S
from ptz_testing import REPO_ROOT, wait_until

pytestmark = pytest.mark.ros


def diag_values(msgs: list[DiagnosticArray], name_part: str) -> dict[str, str]:
    """The newest key/values a node (whose status name contains ``name_part``) published."""
    for m in reversed(msgs):
        for st in m.status:
            if name_part in st.name:
                return {kv.key: kv.value for kv in st.values}
    return {}


# ------------------------------------------------------------------ driver: bounded commands
def _command(pan: float, tilt: float, zoom: float, speeds=(0.0, 0.0, 0.0), dwell_end_s: float | None = None):
    msg = PtzCommand(camera_id="cam1")
    msg.goal = ptz_setting_msg(pan, tilt, zoom, 0.0)
    msg.pan_speed_rad_s, msg.tilt_speed_rad_s, msg.zoom_speed_per_s = (float(v) for v in speeds)
    if dwell_end_s is not None:
        msg.step.dwell_end = s_to_stamp(dwell_end_s)
    return msg


def test_slow_slew_and_far_dwell_end_are_refused_and_the_driver_keeps_capturing(ros):
    drv = ros.add_node(CameraDriverNode(context=ros.context, parameter_overrides=[
        Parameter("scenario", value="hallway"), Parameter("camera_id", value="cam1"),
        Parameter("false_positives_per_frame", value=0.0)]))
    probe = ros.make_node("probe")
    frames, states, diags = (ros.collect(probe, t, name) for t, name in (
        (DetectionArray, "/cam1/detections"), (PtzState, "/cam1/ptz/state"),
        (DiagnosticArray, "/diagnostics")))
    pub = probe.create_publisher(PtzCommand, "/cam1/ptz/command", 10)
    ros.wait_for_subscribers(pub)
    frames.wait_for(3, timeout_s=20)
    home = drv.axes.goal_ptz
    # the fault: 1e-6 rad/s on every axis (35 days to goal), then a dwell 1e6 s ahead
    pub.publish(_command(home[0] + 1.0, home[1], 2.0, speeds=(1e-6, 1e-6, 1e-6)))
    pub.publish(_command(home[0] + 1.0, home[1], 2.0, dwell_end_s=time.time() + 1e6))
    wait_until(lambda: {"rejected.slow_speed", "rejected.far_dwell_end"}
               <= set(diag_values(diags.messages, "camera_driver")), 20, "both refusals in /diagnostics")
    vals = diag_values(diags.messages, "camera_driver")
    assert vals["rejected.slow_speed"] == "1" and vals["rejected.far_dwell_end"] == "1"
    assert "count.commands_accepted" not in vals
    t_refused = time.time()
    # the head stays where it was, never transitioning, and frames keep coming
    ros.wait_until(lambda: sum(stamp_to_s(f.header.stamp) > t_refused for f in frames.messages) >= 5, 20,
                   "frames after the refused commands")
    np.testing.assert_allclose(drv.axes.goal_ptz, home)
    assert all(s.mode != PtzState.MODE_TRANSITIONING and s.time_to_goal_s == 0.0 for s in states.messages)
    # a valid command still works afterwards
    pub.publish(_command(home[0] + 0.2, home[1], 2.0))
    ros.wait_until(lambda: any(s.mode == PtzState.MODE_TRANSITIONING for s in states.messages), 20,
                   "the valid command's transition")


# ------------------------------------------------------------------ planner: liveness
CAMS = ["cam1", "cam2", "cam3", "cam4", "cam5", "cam6"]


def _track(tid: str, x: float, y: float) -> Track:
    t = Track(id=tid, status=Track.STATUS_CONFIRMED)
    t.position.x, t.position.y, t.position.z = x, y, 0.9
    cov = [0.0] * 36
    for i in range(6):
        cov[i * 7] = 0.25
    t.covariance = cov
    return t


def test_planner_re_commands_an_endless_transition_and_names_a_silent_camera(ros):
    node = ros.add_node(PlannerNode(context=ros.context, parameter_overrides=[
        Parameter("cycle_period_s", value=0.5), Parameter("state_timeout_s", value=1.0),
        Parameter("horizon_steps", value=10), Parameter("budget_s", value=0.3)]))
    probe = ros.make_node("probe")
    cmds = {c: ros.collect(probe, PtzCommand, f"/{c}/ptz/command") for c in CAMS}
    diags = ros.collect(probe, DiagnosticArray, "/diagnostics")
    state_pubs = {c: probe.create_publisher(PtzState, f"/{c}/ptz/state", 10) for c in CAMS}
    track_pub = probe.create_publisher(TrackArray, "/tracks", 10)
    silent = {"cam3"}

    def tick() -> None:
        now = probe.get_clock().now()
        for c in CAMS:
            if c in silent:
                continue
            m = PtzState(camera_id=c, mode=PtzState.MODE_DWELLING)
            m.header.stamp = now.to_msg()
            m.current = ptz_setting_msg(0.0, -0.3, 1.0, math.radians(90))
            if c == "cam1":  # stuck in a slew of 1e-6 rad/s: weeks to its goal, whatever it is told
                m.mode, m.time_to_goal_s = PtzState.MODE_TRANSITIONING, 3.0e6
                m.goal = ptz_setting_msg(3.0, -0.3, 1.0, math.radians(90))
            state_pubs[c].publish(m)
        ta = TrackArray(tracks=[_track("marine1", 20, 30), _track("civilian", 45, 12)])
        ta.header.stamp = now.to_msg()
        track_pub.publish(ta)

    probe.create_timer(0.1, tick)
    # every cycle it still reports the endless transition, cam1 gets a fresh plan step
    cmds["cam1"].wait_for(4, timeout_s=60)
    assert node.health.rejections["overlong_transition"] >= 3
    assert all(m.pan_speed_rad_s == 0.0 for m in cmds["cam1"].messages)  # at the heads' max speed
    wait_until(lambda: diag_values(diags.messages, "planner").get("stale_cameras") == "cam3", 30,
               "cam3 named stale")
    vals = diag_values(diags.messages, "planner")
    assert vals["stale_camera_count"] == "1" and int(vals["rejected.overlong_transition"]) >= 3
    assert not cmds["cam3"].messages  # a silent camera is not planned
    silent.clear()  # cam3 reports again: no longer stale
    wait_until(lambda: diag_values(diags.messages, "planner").get("stale_camera_count") == "0", 30,
               "cam3 no longer stale")
    silent.add("cam5")  # a camera that stops reporting is named too
    wait_until(lambda: diag_values(diags.messages, "planner").get("stale_cameras") == "cam5", 30,
               "cam5 named stale")


# ------------------------------------------------------------------ world: SIGKILL and restart
SCRIPT = REPO_ROOT / "scripts" / "ptz_network.py"
SCENARIO = "generated:cameras=2,targets=3,occluders=0"
RATE = 0.5
DURATION_S = 24.0
RESUME_WAIT_S = 60.0  # generous bound on a loaded machine (the acceptance: 5 s)


def _child_pids(pid: int, pattern: str) -> list[int]:
    """Pids of the direct children of ``pid`` whose command line matches ``pattern`` (pgrep)."""
    out = subprocess.run(["pgrep", "-P", str(pid), "-f", pattern], capture_output=True, text=True)
    return [int(p) for p in out.stdout.split()]


class Timed:
    """Messages with their receive time (monotonic, s), thread-safe."""

    def __init__(self) -> None:
        self.items: list[tuple[float, object]] = []
        self._lock = threading.Lock()

    def __call__(self, msg: object) -> None:
        with self._lock:
            self.items.append((time.monotonic(), msg))

    def snapshot(self) -> list[tuple[float, object]]:
        with self._lock:
            return list(self.items)


def _clock_s(msg: Clock) -> float:
    return msg.clock.sec + msg.clock.nanosec * 1e-9


def _ids(msg: TrackArray) -> set[str]:
    return {t.id for t in msg.tracks if t.status == Track.STATUS_CONFIRMED}


@pytest.mark.slow
def test_sigkilled_world_resumes_its_clock_and_scenario_and_the_tracks_keep_their_ids(ros, tmp_path):
    probe = ros.make_node("probe")
    clocks: list[tuple[float, int, int]] = []  # (value s, publication sequence number, publish time ns)
    clock_lock = threading.Lock()

    def on_clock(msg: Clock, info: dict) -> None:
        with clock_lock:
            clocks.append((_clock_s(msg), info["publication_sequence_number"], info["source_timestamp"]))

    def clock_snapshot() -> list[tuple[float, int, int]]:
        with clock_lock:
            return list(clocks)

    truth, tracks = Timed(), Timed()
    probe.create_subscription(Clock, "/clock", on_clock, 100)
    probe.create_subscription(GroundTruthArray, "/ground_truth", truth, 100)
    probe.create_subscription(TrackArray, "/tracks", tracks, 100)
    run_dir, log_path = tmp_path / "run", tmp_path / "orchestrator.log"
    proc = subprocess.Popen(
        [sys.executable, str(SCRIPT), "sim", "--scenario", SCENARIO, "--rate", str(RATE), "--duration",
         str(DURATION_S), "--policy", "static", "--quiet", "--run-dir", str(run_dir)],
        env=ros.env, stdout=open(log_path, "w"), stderr=subprocess.STDOUT,  # noqa: SIM115
        start_new_session=True)
    try:
        wait_until(lambda: "/world is up" in log_path.read_text() or proc.poll() is not None, 180,
                   "the graph to come up")
        assert proc.poll() is None, log_path.read_text()
        # the world is in the graph before its constructor has written the file: wait for it
        wait_until(lambda: (run_dir / "world.resume.json").is_file(), 60, "the world's resume file")
        resume = json.loads((run_dir / "world.resume.json").read_text())
        t0 = resume["t0_ns"] * 1e-9
        # the tracker holds every person (GPS on each) for a while before the kill
        sc = load_scenario(SCENARIO)
        wait_until(lambda: any(len(_ids(m)) == len(sc.targets) and _clock_s_of(m) - t0 > 6.0
                               for _, m in tracks.snapshot()), 180, "every person tracked, 6 s in")
        worlds = _child_pids(proc.pid, "world_node")
        assert len(worlds) == 1, worlds
        before_ids = _ids(tracks.snapshot()[-1][1])
        os.kill(worlds[0], signal.SIGKILL)
        t_kill_ns = time.time_ns()
        bound_s = t0 + json.loads((run_dir / "world.resume.json").read_text())["t_ns"] * 1e-9
        # resumed: the new world's /clock (its publisher's sequence numbers start again) runs
        split = wait_until(lambda: _restart(clock_snapshot()), RESUME_WAIT_S, "the restarted world's clock")
        old, new = clock_snapshot()[:split], clock_snapshot()[split:]
        last_before, first_after = max(v for v, _, _ in old), new[0][0]
        running_s = (next(ts for v, _, ts in new if v > first_after) - t_kill_ns) * 1e-9
        print(f"world: last /clock published {(old[-1][2] - t_kill_ns) * 1e-9:+.3f} s from its SIGKILL, the "
              f"restarted world's first received (its publication {new[0][1]}) "
              f"{(new[0][2] - t_kill_ns) * 1e-9:.2f} s after it, running {running_s:.2f} s after it")
        # 4 s of sim time after the restart the tracker has the same people under the same ids
        wait_until(lambda: any(_clock_s_of(m) > first_after + 4.0 for _, m in tracks.snapshot()), 120,
                   "tracks 4 s after the restart")
        after_ids = _ids(next(m for _, m in tracks.snapshot() if _clock_s_of(m) > first_after + 4.0))
        assert after_ids == before_ids, (before_ids, after_ids)
        proc.wait(timeout=300)
        text = log_path.read_text()
        assert "/world exited with code -9; restarting it (1/3)" in text, text
        resumed = re.search(r"resuming from .* \(scenario t ([0-9.]+) s", (run_dir / "world.log").read_text())
        assert resumed, (run_dir / "world.log").read_text()
        assert f"reached {DURATION_S:.1f} s; stopping" in text, text
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
    values = np.array([v for v, _, _ in clock_snapshot()])
    steps = np.diff(values)
    assert steps.min() >= 0.0, "the clock went back"
    restart_step = first_after - last_before
    normal = np.delete(steps, split - 1).max()
    print(f"/clock steps: over the restart {restart_step:.3f} s (the resume bound "
          f"{bound_s - last_before:.3f} s past the last /clock received), elsewhere at most {normal:.3f} s")
    # the restarted world continues at the bound its predecessor wrote (its log says where), which is
    # at most rate x RESUME_PERIOD_S past what that one published; the probe may not have received the
    # last publications of the killed process (allowed: 1 s of wall time of them), nor the first of the
    # new one (it may match the new publisher after the world's own subscribers did, which end the hold)
    assert t0 + float(resumed.group(1)) == pytest.approx(bound_s, abs=1e-3)  # logged to the ms
    assert first_after >= bound_s - 2e-5  # float s of a 1.8e9 s stamp
    assert last_before <= bound_s <= last_before + RATE * (2 * RESUME_PERIOD_S + 1.0), bound_s - last_before
    # the scenario went on: people at the scenario's positions for the restarted stamps, never back at
    # their starts, and the run lasted its duration of scenario time
    gts = [m for _, m in truth.snapshot()]
    gt_t = np.array([stamp_to_s(m.header.stamp) - t0 for m in gts])
    assert np.all(np.diff(gt_t) >= 0), "ground truth went back in time"
    gt_after = next(m for m in gts if stamp_to_s(m.header.stamp) > last_before)
    t_s = stamp_to_s(gt_after.header.stamp) - t0
    ids, pos, _vel = sc.target_states(t_s)
    got = {tg.id: (tg.position.x, tg.position.y, tg.position.z) for tg in gt_after.targets}
    for i, tid in enumerate(ids):
        np.testing.assert_allclose(got[tid], pos[i], atol=1e-6)
    assert t_s >= last_before - t0 > 6.0
    assert gt_t.max() >= DURATION_S - 0.5, gt_t.max()  # the run did not stop at the restart


def _restart(items: list[tuple[float, int, int]]) -> int | None:
    """Once the restarted world's clock runs past its first value: the index of that world's first
    /clock (where the publication sequence numbers start again), else None."""
    for i in range(1, len(items)):
        if items[i][1] < items[i - 1][1]:
            return i if any(v > items[i][0] for v, _, _ in items[i:]) else None
    return None


def _clock_s_of(msg: TrackArray) -> float:
    return stamp_to_s(msg.header.stamp)
