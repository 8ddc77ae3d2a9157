"""Liveness faults on a running `./scripts/ptz` graph (issue 15): a frozen node is restarted by the
heartbeat watchdog, killing any one process leaves every other publishing, a failing recorder never
ends the network, a clean exit is not restarted, a world restart does not end the run early, and the
end summary and exit code say what happened."""

from __future__ import annotations

import contextlib
import os
import re
import signal
import time
from collections.abc import Iterator
from typing import Any

import pytest
from rosgraph_msgs.msg import Clock

from orchestrated import Heartbeats, OrchestratedRun
from ptz_msgs.msg import PtzState, TrackArray
from ptz_testing import Collector, wait_until

pytestmark = [pytest.mark.ros, pytest.mark.slow]

CAMERAS = ("cam1", "cam2", "cam3", "cam4")  # hallway's
SIM_NODES = [f"/{c}/driver" for c in CAMERAS] + ["/camera_tf", "/tracker", "/planner", "/world"]
UP_S = 240.0  # the whole graph coming up on a loaded 2-core machine


@contextlib.contextmanager
def _graph(ros, tmp_path, *extra: str,
           record: bool = False) -> Iterator[tuple[OrchestratedRun, Any, Heartbeats]]:
    """`ptz sim` (or `ptz record`) of hallway in the test's domain, a probe node of the test and the
    nodes' heartbeats; the run is always stopped."""
    command = ("record", str(tmp_path / "bag")) if record else ("sim",)
    run = OrchestratedRun(ros.env, tmp_path, *command, "--scenario", "hallway", "--quiet", *extra)
    try:
        node = ros.make_node()
        yield run, node, Heartbeats(node)
    finally:
        run.close()


def _summary(text: str, key: str) -> str:
    m = re.search(rf"\[ptz\] summary: {key}: (.*)", text)
    assert m, text
    return m.group(1)


def test_a_frozen_driver_is_restarted_by_the_watchdog(ros, tmp_path):
    with _graph(ros, tmp_path, "--rate", "1", "--duration", "900",
                "--watchdog-s", "8") as (run, node, beats):
        states = ros.collect(node, PtzState, "/cam1/ptz/state")
        run.wait_for("/world is up", UP_S)
        # the node logs in the run directory are line-buffered: readable while the nodes run
        wait_until(lambda: "tracker" in (run.run_dir / "tracker.log").read_text(), 60.0,
                   "the tracker's first lines in its run-dir log")
        beats.wait_beating(["/cam1/driver"], 0.0, 2, 60.0)
        frozen = run.pid("/cam1/driver")
        os.kill(frozen, signal.SIGSTOP)
        run.wait_for("watchdog: /cam1/driver is alive but sent no heartbeat", 120.0)
        run.wait_for("/cam1/driver is up", 180.0, count=2)
        assert run.pid("/cam1/driver") != frozen
        t_back = time.monotonic()
        beats.wait_beating(["/cam1/driver"], t_back, 2, 60.0)
        n = len(states.messages)
        states.wait_for(n + 10, timeout_s=60.0)  # the new driver publishes its state again
        code = run.interrupt()
        text = run.text()
        assert re.search(r"/cam1/driver x\d+ \(watchdog", _summary(text, "restarts")), text
        assert int(_summary(text, "watchdog actions")) >= 1
        assert code == 3, text  # a node had to be restarted


def _kill_and_check(ros, run: OrchestratedRun, beats: Heartbeats, fqn: str, alive: list[str],
                    topics: dict[str, Collector]) -> None:
    """SIGKILL `fqn`; every node of `alive` goes on beating, and every topic of `topics` (publisher
    fqn -> Collector) whose publisher is alive goes on coming (the world's death stops sim time, hence
    the sim-clock topics: then only heartbeats)."""
    pid = run.pid(fqn)
    t_kill = time.monotonic()
    os.kill(pid, signal.SIGKILL)
    others = [n for n in alive if n != fqn]
    beats.wait_beating(others, t_kill, 3, 90.0)
    if fqn != "/world":
        for publisher, collector in topics.items():
            if publisher != fqn:
                n = len(collector.messages)
                collector.wait_for(n + 3, timeout_s=90.0)


def test_sigkill_of_each_node_type_leaves_every_other_node_publishing(ros, tmp_path):
    with _graph(ros, tmp_path, "--rate", "1", "--duration", "1800", "--watchdog-s", "30",
                record=True) as (run, node, beats):
        topics: dict[str, Collector] = {f"/{c}/driver": ros.collect(node, PtzState, f"/{c}/ptz/state")
                                     for c in CAMERAS}
        topics["/tracker"] = ros.collect(node, TrackArray, "/tracks")
        topics["/world"] = ros.collect(node, Clock, "/clock")
        run.wait_for("/world is up", UP_S)
        nodes = [*SIM_NODES, "/record"]
        beats.wait_beating(nodes, 0.0, 2, 90.0)
        ups = {n: 1 for n in nodes}
        for fqn in ("/cam2/driver", "/camera_tf", "/tracker", "/planner", "/world"):
            _kill_and_check(ros, run, beats, fqn, nodes, topics)
            ups[fqn] += 1
            run.wait_for(f"{fqn} is up", 180.0, count=ups[fqn])
            beats.wait_beating([fqn], time.monotonic(), 2, 90.0)  # the restarted node beats again
        # the recorder last: restarted into the same bag (or, while record_node refuses an existing
        # bag, given up on), it never takes the network down
        _kill_and_check(ros, run, beats, "/record", nodes, topics)
        assert run.popen.poll() is None, run.text()
        code = run.interrupt()
        text = run.text()
        restarts = _summary(text, "restarts")
        for fqn in ("/cam2/driver", "/camera_tf", "/tracker", "/planner", "/world", "/record"):
            assert f"{fqn} x" in restarts, text
        assert code == 3, text


def test_a_failing_recorder_leaves_the_network_running(ros, tmp_path):
    with _graph(ros, tmp_path, "--rate", "1", "--duration", "1800", "--max-restarts", "1",
                record=True) as (run, node, beats):
        tracks = ros.collect(node, TrackArray, "/tracks")
        run.wait_for("/world is up", UP_S)
        def recorder_given_up() -> bool:  # kill every recorder that runs until the orchestrator gives up
            text = run.text()
            if "giving up on it; the network goes on without it" in text:
                return True
            assert run.popen.poll() is None, text
            pid = run.pids().get("/record")
            if pid is not None:
                os.kill(pid, signal.SIGKILL)
            return False

        wait_until(recorder_given_up, 240.0, "the orchestrator to give up on the recorder", poll_s=0.5)
        t_given_up = time.monotonic()
        beats.wait_beating(SIM_NODES, t_given_up, 3, 90.0)
        n = len(tracks.messages)
        tracks.wait_for(n + 5, timeout_s=60.0)
        assert run.popen.poll() is None, run.text()
        code = run.interrupt()
        text = run.text()
        assert "/record (kept failing)" in _summary(text, "not restarted"), text
        assert "FAILED" not in text, text
        assert code == 3, text  # the recording is incomplete


def test_a_clean_exit_is_not_restarted(ros, tmp_path):
    # a long watchdog deadline: a loaded machine must not add a restart to this run
    with _graph(ros, tmp_path, "--rate", "1", "--duration", "900",
                "--watchdog-s", "120") as (run, _node, beats):
        run.wait_for("/world is up", UP_S)
        os.kill(run.pid("/planner"), signal.SIGINT)  # someone stops the planner as one stops a ROS node
        run.wait_for("/planner exited cleanly (code 0); not restarting it", 60.0)
        t_stopped = time.monotonic()
        others = [n for n in SIM_NODES if n != "/planner"]
        beats.wait_beating(others, t_stopped, 5, 90.0)  # the network goes on ...
        assert beats.since("/planner", t_stopped + 2.0) == 0  # ... without the planner
        assert "/planner" not in run.pids()
        code = run.interrupt()
        text = run.text()
        assert text.count("/planner is up") == 1, text
        assert _summary(text, "restarts") == "none", text
        assert "/planner (exited cleanly)" in _summary(text, "not restarted"), text
        assert code == 0, text  # a requested stop is no loss


def test_a_world_restart_does_not_end_the_run_early(ros, tmp_path):
    """The issue's run: after a world restart `ptz sim --duration 90` stopped at once ("142.0/90.0 s")
    because /clock jumped. The duration counts sim time from the first /clock, never a jump."""
    rate, duration_s = 0.5, 16.0
    with _graph(ros, tmp_path, "--rate", str(rate), "--duration", str(duration_s)) as (run, node, _beats):
        clock = ros.collect(node, Clock, "/clock")
        run.wait_for("/world is up", UP_S)

        def sim_s(msg) -> float:
            return msg.clock.sec + msg.clock.nanosec * 1e-9

        first = sim_s(clock.wait_for(1, timeout_s=60.0)[0])
        clock.wait_for(1, timeout_s=120.0, predicate=lambda m: sim_s(m) > first + 4.0)
        done_s = sim_s(clock.messages[-1]) - first
        os.kill(run.pid("/world"), signal.SIGKILL)
        t_kill = time.monotonic()
        run.wait_for(f"reached {duration_s:.1f} s; stopping", 600.0)
        wall_s = time.monotonic() - t_kill
        # the rest of the duration took at least its sim time at the clock's rate (a loaded machine only
        # makes it longer); a jump counted would have ended the run at once
        assert wall_s >= 0.8 * (duration_s - done_s - 1.0) / rate, run.text()
        code = run.wait(120.0)
        text = run.text()
        assert "/world x1 (exit -9)" in _summary(text, "restarts"), text
        assert code == 3, text
