"""An orchestrated graph (``scripts/ptz_network.py``, what ``./scripts/ptz`` runs) as a subprocess of a
test's ROS domain, for the fault tests (tests/faults) and bench/bench_faults.py: its log, its node
processes by name, and every node's heartbeat on the network's /diagnostics."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node

from ptz_testing import REPO_ROOT, wait_until

ORCHESTRATOR = REPO_ROOT / "scripts" / "ptz_network.py"


def _stat(pid: int) -> list[str] | None:
    """/proc/<pid>/stat's fields after the command name (state, ppid, pgrp, ...; starttime is [19])."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None


def node_processes(parent_pid: int) -> dict[str, tuple[int, str]]:
    """fqn -> (pid, start time) of the node processes the orchestrator `parent_pid` started (its direct
    children, read from /proc: each command line has ``-r __node:=NAME`` and, in a namespace,
    ``-r __ns:=NS``). Only meaningful while `parent_pid` is alive or not yet reaped: a reaped pid may be
    another process's already."""
    out: dict[str, tuple[int, str]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        stat = _stat(int(entry.name))
        if stat is None or len(stat) < 20 or stat[1] != str(parent_pid):
            continue
        try:
            argv = (entry / "cmdline").read_bytes().decode(errors="replace").split("\0")
        except OSError:
            continue
        name = next((a.split(":=", 1)[1] for a in argv if a.startswith("__node:=")), None)
        ns = next((a.split(":=", 1)[1] for a in argv if a.startswith("__ns:=")), "")
        if name:
            out[f"{ns.rstrip('/')}/{name}"] = (int(entry.name), stat[19])
    return out


def kill_if_same(pid: int, start_time: str, sig: int = signal.SIGKILL) -> None:
    """Signal `pid`'s process group only while `pid` is still the process that started at `start_time`
    and leads its group (a node: a session of its own); a pid reused by someone else is left alone."""
    stat = _stat(pid)
    if stat is not None and len(stat) > 19 and stat[19] == start_time and stat[2] == str(pid):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(pid, sig)


class OrchestratedRun:
    """``scripts/ptz_network.py ARGV`` in the test's domain (`env`): its output in a log file, its run
    directory, its node processes by fully qualified name; always stopped (`close`)."""

    def __init__(self, env: dict[str, str], work_dir: Path, *argv: str, name: str = "orchestrator") -> None:
        self.run_dir = work_dir / f"{name}_run"
        self.log_path = work_dir / f"{name}.log"
        self._log = open(self.log_path, "w")  # noqa: SIM115 - closed in close()
        self.popen = subprocess.Popen(
            [sys.executable, str(ORCHESTRATOR), *argv, "--run-dir", str(self.run_dir)],
            env=env, stdout=self._log, stderr=subprocess.STDOUT, start_new_session=True)

    def text(self) -> str:
        return self.log_path.read_text(errors="replace")

    def wait_for(self, needle: str, timeout_s: float, count: int = 1) -> str:
        """Wait until `needle` is in the log `count` times (AssertionError with the log when the
        orchestrator exits first or on timeout)."""
        def seen() -> bool:
            if self.text().count(needle) >= count:
                return True
            if self.popen.poll() is not None:
                raise AssertionError(f"the orchestrator exited ({self.popen.returncode}) before "
                                     f"{needle!r} x{count}:\n{self.text()}")
            return False

        try:
            wait_until(seen, timeout_s, f"{needle!r} x{count} in the orchestrator's log", poll_s=0.1)
        except AssertionError as exc:
            raise AssertionError(f"{exc}\n{self.text()}") from None
        return self.text()

    def pids(self) -> dict[str, int]:
        """fqn -> pid of its running nodes ({} once it has exited: its pid may be reused)."""
        return {fqn: pid for fqn, (pid, _) in self._nodes().items()}

    def _nodes(self) -> dict[str, tuple[int, str]]:
        # alive at poll(), it stays at least a zombie (its pid ours) until the next poll() reaps it
        return {} if self.popen.poll() is not None else node_processes(self.popen.pid)

    def pid(self, fqn: str, timeout_s: float = 30.0) -> int:
        return wait_until(lambda: self.pids().get(fqn), timeout_s, f"the process of {fqn}")

    def interrupt(self, timeout_s: float = 120.0) -> int:
        """Ctrl-C (SIGINT to the orchestrator); its exit code."""
        if self.popen.poll() is None:
            os.kill(self.popen.pid, signal.SIGINT)
        return self.wait(timeout_s)

    def wait(self, timeout_s: float) -> int:
        try:
            return self.popen.wait(timeout_s)
        except subprocess.TimeoutExpired:
            raise AssertionError(f"the orchestrator did not end within {timeout_s:.0f} s:\n"
                                 f"{self.text()}") from None

    def close(self) -> None:
        """Stop it (and, should it have left any, its nodes) whatever state it is in."""
        nodes = self._nodes()
        if self.popen.poll() is None:
            with contextlib.suppress(ProcessLookupError, AssertionError):
                self.interrupt(60.0)
        if self.popen.poll() is None:
            os.killpg(self.popen.pid, signal.SIGKILL)
            self.popen.wait(10)
        for pid, start_time in nodes.values():  # a node the orchestrator left (it was SIGKILLed)
            kill_if_same(pid, start_time, signal.SIGCONT)
            kill_if_same(pid, start_time, signal.SIGKILL)
        self._log.close()


class Heartbeats:
    """Every node's heartbeats as they arrive on a network's /diagnostics (ptz_common.diagnostics.NodeHealth):
    node name -> [(monotonic s of receipt, heartbeat value)]."""

    def __init__(self, node: Node, topic: str = "/diagnostics") -> None:
        self.beats: dict[str, list[tuple[float, int]]] = {}
        self._lock = threading.Lock()
        node.create_subscription(DiagnosticArray, topic, self._on_msg, 100)

    def _on_msg(self, msg: Any) -> None:
        now = time.monotonic()
        with self._lock:
            for status in msg.status:
                value = next((kv.value for kv in status.values if kv.key == "heartbeat"), None)
                if value is not None:
                    self.beats.setdefault(status.name, []).append((now, int(value)))

    def since(self, name: str, t_s: float) -> int:
        """Heartbeats of `name` received after monotonic `t_s`."""
        with self._lock:
            return sum(1 for t, _ in self.beats.get(name, []) if t > t_s)

    def wait_beating(self, names: Iterable[str], t_s: float, n: int, timeout_s: float) -> None:
        """Wait until every node of `names` sent `n` heartbeats after `t_s`; AssertionError naming the
        silent ones."""
        names = list(names)
        try:
            wait_until(lambda: all(self.since(m, t_s) >= n for m in names), timeout_s,
                       f"{n} heartbeats of each of {names}", poll_s=0.1)
        except AssertionError as exc:
            counts = {m: self.since(m, t_s) for m in names}
            raise AssertionError(f"{exc}: heartbeats since then {counts}") from None
