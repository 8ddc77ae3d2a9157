"""The orchestration script (scripts/ptz_network.py): full graph start, supervision, restart, clean stop."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrated import kill_if_same, node_processes
from ptz_testing import REPO_ROOT, wait_until

SCRIPT = REPO_ROOT / "scripts" / "ptz_network.py"


def _children(pid: int) -> list[tuple[int, str]]:
    """(pid, cmdline) of the direct children of `pid`, read from /proc."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == pid:
                cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
                out.append((int(entry.name), cmd))
        except (OSError, ValueError, IndexError):
            continue
    return out


def _start(ros, tmp_path: Path, *extra: str) -> tuple[subprocess.Popen, Path]:
    log_path = tmp_path / "orchestrator.log"
    proc = subprocess.Popen(
        [sys.executable, str(SCRIPT), "sim", "--scenario", "hallway", "--quiet",
         "--run-dir", str(tmp_path / "run"), *extra],
        env=ros.env, stdout=open(log_path, "w"), stderr=subprocess.STDOUT,  # noqa: SIM115
        start_new_session=True)
    return proc, log_path


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(10)


@pytest.mark.ros
@pytest.mark.slow
def test_killed_tracker_is_restarted_and_the_run_completes(ros, tmp_path):
    proc, log_path = _start(ros, tmp_path, "--rate", "1", "--duration", "12")
    try:
        wait_until(lambda: "/planner is up" in log_path.read_text() or proc.poll() is not None,
                   120.0, "the whole graph to come up")
        assert proc.poll() is None, log_path.read_text()
        trackers = [pid for pid, cmd in _children(proc.pid) if "tracker_node" in cmd]
        assert len(trackers) == 1, _children(proc.pid)
        os.kill(trackers[0], signal.SIGKILL)
        proc.wait(timeout=180)
        text = log_path.read_text()
        assert "/tracker exited with code -9; restarting it (1/3)" in text, text
        assert text.count("/tracker is up") == 2, text
        assert "reached 12.0 s; stopping" in text, text
        # The restarted tracker kept working: its log shows it started twice and the run ended cleanly,
        # with exit code 3: its output was lost while it restarted (docs/reliability.md)
        assert proc.returncode == 3, text
        assert "restarted during the run: /tracker x1" in text
        assert "[ptz] summary: restarts: /tracker x1 (exit -9)" in text
        # Every node process is gone after the run.
        assert _children(proc.pid) == []
    finally:
        _stop(proc)


@pytest.mark.ros
@pytest.mark.slow
def test_ctrl_c_stops_every_node_and_exits_cleanly(ros, tmp_path):
    proc, log_path = _start(ros, tmp_path, "--rate", "1", "--duration", "600")
    try:
        wait_until(lambda: "/planner is up" in log_path.read_text() or proc.poll() is not None,
                   120.0, "the whole graph to come up")
        # world, 4 drivers, camera_tf, tracker, planner (the world starts just after the planner is up)
        wait_until(lambda: len(_children(proc.pid)) == 8, 60.0, "the world's process")
        nodes = [pid for pid, _ in _children(proc.pid)]
        t0 = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C sends to the foreground group
        proc.wait(timeout=60)
        text = log_path.read_text()
        assert "interrupted" in text and "stopping the graph" in text, text
        assert "ERROR" not in text, text
        assert time.monotonic() - t0 < 60
        for pid in nodes:
            assert not Path(f"/proc/{pid}").exists() or "zombie" in Path(f"/proc/{pid}/status").read_text()
    finally:
        _stop(proc)


def _gone(pid: int, start_time: str) -> bool:
    """The process is gone (or a zombie), or its pid is another process's now."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return True
    return fields[0] == "Z" or fields[19] != start_time


@pytest.mark.ros
@pytest.mark.slow
def test_a_sigkilled_orchestrator_takes_every_node_with_it(ros, tmp_path):
    """No orphans: SIGKILL reaches the orchestrator only (each node has a session of its own), and every
    node stops by itself (PR_SET_PDEATHSIG, ptz_common.node_main.die_with_supervisor)."""
    proc, log_path = _start(ros, tmp_path, "--rate", "1", "--duration", "600")
    nodes: dict[str, tuple[int, str]] = {}
    try:
        wait_until(lambda: "/planner is up" in log_path.read_text() or proc.poll() is not None,
                   120.0, "the whole graph to come up")
        wait_until(lambda: len(node_processes(proc.pid)) == 8, 60.0, "the world's process")
        nodes = node_processes(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        wait_until(lambda: all(_gone(*n) for n in nodes.values()), 60.0, "every node to stop")
    finally:
        _stop(proc)
        for pid, start_time in nodes.values():
            kill_if_same(pid, start_time)


@pytest.mark.ros
@pytest.mark.slow
def test_live_says_which_cameras_it_hears_and_which_it_waits_for(ros, tmp_path):
    log_path = tmp_path / "orchestrator.log"
    proc = subprocess.Popen(
        [sys.executable, str(SCRIPT), "live", "--scenario", "hallway", "--duration", "600",
         "--run-dir", str(tmp_path / "run")],
        env=ros.env, stdout=open(log_path, "w"), stderr=subprocess.STDOUT,  # noqa: SIM115
        start_new_session=True)
    driver = None
    try:
        waiting = "live: heard 0 of 4 cameras; waiting for cam1, cam2, cam3, cam4"
        wait_until(lambda: waiting in log_path.read_text() or proc.poll() is not None, 180.0,
                   "live to say it waits for the cameras")
        assert proc.poll() is None, log_path.read_text()
        driver = subprocess.Popen(  # one driver, as a user would start it
            [sys.executable, str(SCRIPT), "run", "ptz_sim", "camera_driver_node", "--ros-args", "-r",
             "__ns:=/cam1", "-r", "__node:=driver", "-p", "scenario:=hallway", "-p", "camera_id:=cam1"],
            env=ros.env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT, start_new_session=True)
        wait_until(lambda: "live: cam1 heard (its ptz/state)" in log_path.read_text(), 120.0, "cam1 heard")
        wait_until(lambda: "heard 1 of 4 cameras; waiting for cam2, cam3, cam4" in log_path.read_text(), 60.0,
                   "the count to include cam1")
    finally:
        for p in (driver, proc):
            if p is not None and p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(10)


def test_bad_node_parameter_override_syntax_is_refused(tmp_path):
    out = subprocess.run([sys.executable, str(SCRIPT), "sim", "--set", "noequals"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode != 0
    assert "--set expects node.param=value" in out.stdout + out.stderr
