"""Test harness for topic-level tests: an isolated ROS domain per test, nodes in-process or as subprocesses.

Isolation: each test gets its own ROS_DOMAIN_ID, reserved with an exclusive lock file so that two test
processes on one machine (or two tests in one process) never share a domain, and
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST so nothing leaves the machine or hears a user's graph.
Waits are bounded (`wait_until`, `Collector.wait_for`); nothing synchronises with bare sleeps.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
import yaml
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile

REPO_ROOT = Path(__file__).resolve().parents[1]
LOCK_DIR = Path(tempfile.gettempdir()) / "ptz-test-domains"
# Domains 1..101 are valid for any participant count with the default port mapping; 0 is the user's.
DOMAIN_RANGE = range(1, 102)
SPIN_POLL_S = 0.1  # longest wait of the background spin before it sees a stop request


def shared_dir() -> Path:
    """The project's shared/ folder (beside the repo), overridable with PTZ_SHARED_DIR."""
    return Path(os.environ.get("PTZ_SHARED_DIR", REPO_ROOT.parent / "shared"))


class DomainLease:
    """An exclusive reservation of one ROS domain id, held through an flock'ed file."""

    def __init__(self) -> None:
        forced = os.environ.get("PTZ_TEST_FORCE_DOMAIN")
        if forced:  # only for the isolation test's control run: the caller holds the lease
            self.domain_id = int(forced)
            self._file = None
            return
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        start = (os.getpid() * 7919 + time.monotonic_ns()) % len(DOMAIN_RANGE)
        ids = list(DOMAIN_RANGE)
        for i in ids[start:] + ids[:start]:
            f = open(LOCK_DIR / f"{i}.lock", "w")  # noqa: SIM115 - held open as the lease
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                f.close()
                continue
            self.domain_id = i
            self._file = f
            return
        raise RuntimeError("no free ROS domain id for the test (all 101 leased)")

    def release(self) -> None:
        if self._file is None:
            return
        fcntl.flock(self._file, fcntl.LOCK_UN)
        self._file.close()


def wait_until(predicate: Callable[[], Any], timeout_s: float, what: str, poll_s: float = 0.02) -> Any:
    """Poll `predicate` until it returns a truthy value; AssertionError naming `what` on timeout."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s:.1f} s waiting for {what}")
        time.sleep(poll_s)


class Collector:
    """Keeps every message received on one topic (thread-safe), with bounded waits."""

    def __init__(self) -> None:
        self.messages: list[Any] = []
        self._cond = threading.Condition()

    def __call__(self, msg: Any) -> None:
        with self._cond:
            self.messages.append(msg)
            self._cond.notify_all()

    def wait_for(self, n: int = 1, timeout_s: float = 10.0,
                 predicate: Callable[[Any], bool] | None = None) -> list[Any]:
        """Wait until `n` messages (matching `predicate`, when given) arrived; return them."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while True:
                got = [m for m in self.messages if predicate is None or predicate(m)]
                if len(got) >= n:
                    return got
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise AssertionError(
                        f"timed out after {timeout_s:.1f} s: {len(got)} of {n} messages arrived")
                self._cond.wait(remaining)


@dataclass
class ManagedProcess:
    """A node subprocess whose output is kept (shown when a test fails) and which is always stopped."""

    name: str
    popen: subprocess.Popen
    log_path: Path
    _log_file: Any = field(repr=False, default=None)

    def output(self) -> str:
        if self._log_file is not None and not self._log_file.closed:
            self._log_file.flush()
        return self.log_path.read_text(errors="replace")

    def alive(self) -> bool:
        return self.popen.poll() is None

    def stop(self, timeout_s: float = 10.0) -> int:
        """SIGINT, then SIGTERM, then SIGKILL; returns the exit code."""
        if self.popen.poll() is None:
            for sig, wait_s in ((signal.SIGINT, timeout_s), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
                try:
                    os.killpg(self.popen.pid, sig)
                except ProcessLookupError:
                    break
                try:
                    self.popen.wait(wait_s)
                    break
                except subprocess.TimeoutExpired:
                    continue
        if self._log_file and not self._log_file.closed:
            self._log_file.close()
        return self.popen.returncode


def executable_path(package: str, executable: str) -> str:
    """Path of a package's installed console script (like `ros2 run` resolves it)."""
    from ament_index_python.packages import get_package_prefix

    path = Path(get_package_prefix(package)) / "lib" / package / executable
    if not path.exists():
        raise FileNotFoundError(f"{package} has no executable {executable} at {path} (rebuild?)")
    return str(path)


SHUTDOWN_TIMEOUT_S = 60.0
# Harness shutdowns that deadlocked in the middleware (see RosHarness.shutdown); the process then ends
# with os._exit at the end of the session (conftest), as its exit handlers would deadlock the same way.
STUCK_SHUTDOWNS: list[str] = []


class RosHarness:
    """Per-test ROS environment: domain, context, background executor, managed node processes."""

    def __init__(self, tmp_dir: Path) -> None:
        self.lease = DomainLease()
        self.domain_id = self.lease.domain_id
        self.tmp_dir = tmp_dir
        self.env = dict(os.environ)
        self.env.update(ROS_DOMAIN_ID=str(self.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                        ROS_LOCALHOST_ONLY="0", PYTHONUNBUFFERED="1",
                        RCUTILS_LOGGING_BUFFERED_STREAM="0")
        # In-process nodes read the domain from the context; discovery range from the environment.
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        os.environ["ROS_DOMAIN_ID"] = str(self.domain_id)
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id)
        # SingleThreadedExecutor: rclpy's MultiThreadedExecutor starves timers here (a 20 Hz timer
        # fired 13 times in 3 s next to an idle subscription; single-threaded: 60 of 60).
        self.executor = SingleThreadedExecutor(context=self.context)
        self._nodes: list[Node] = []
        self.processes: list[ManagedProcess] = []
        self._stop_spin = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        # spin_once in a loop the harness ends itself: rclpy's executor.shutdown() racing a spin() in
        # another thread can hand that thread a destroyed guard condition
        with contextlib.suppress(ExternalShutdownException):
            while not self._stop_spin.is_set() and self.context.ok():
                self.executor.spin_once(timeout_sec=SPIN_POLL_S)

    # --- in-process nodes -------------------------------------------------------------------
    def make_node(self, name: str = "test_probe", **kwargs: Any) -> Node:
        """A fresh node in this test's context, spun in the background."""
        node = Node(name, context=self.context, **kwargs)
        return self.add_node(node)

    def add_node(self, node: Node) -> Node:
        """Spin an already-built node (built with `context=ros.context`) in the background."""
        self._nodes.append(node)
        self.executor.add_node(node)
        self.executor.wake()
        return node

    def collect(self, node: Node, msg_type: Any, topic: str, qos: QoSProfile | int = 10,
                raw: bool = False) -> Collector:
        """Subscribe `node` to `topic`; every message lands in the returned Collector."""
        collector = Collector()
        sub = node.create_subscription(msg_type, topic, collector, qos, raw=raw)
        collector.subscription = sub  # type: ignore[attr-defined]
        return collector

    def wait_for_subscribers(self, publisher: Any, n: int = 1, timeout_s: float = 10.0) -> None:
        """Wait until `publisher` has matched `n` subscriptions (discovery done)."""
        wait_until(lambda: publisher.get_subscription_count() >= n, timeout_s,
                   f"{n} subscriber(s) on {publisher.topic_name}")

    def wait_for_publishers(self, node: Node, topic: str, n: int = 1, timeout_s: float = 10.0) -> None:
        """Wait until `n` publishers of `topic` are discovered."""
        wait_until(lambda: node.count_publishers(topic) >= n, timeout_s, f"{n} publisher(s) on {topic}")

    wait_until = staticmethod(wait_until)

    # --- subprocess nodes -------------------------------------------------------------------
    def launch(self, package: str, executable: str, params: dict[str, Any] | None = None,
               param_files: Iterable[str | Path] = (), ros_args: Sequence[str] = (),
               name: str | None = None, args: Sequence[str] = (),
               env: dict[str, str] | None = None) -> ManagedProcess:
        """Start `package`'s `executable` as a subprocess in this test's domain.

        `params` are written to a parameter YAML file (`/**: ros__parameters:`) and passed with
        `--params-file`, like a user would.
        """
        label = name or executable
        cmd = [executable_path(package, executable), *args, "--ros-args"]
        for f in param_files:
            cmd += ["--params-file", str(f)]
        if params:
            pfile = self.tmp_dir / f"{label}_{len(self.processes)}_params.yaml"
            pfile.write_text(yaml.safe_dump({"/**": {"ros__parameters": params}}))
            cmd += ["--params-file", str(pfile)]
        if name:
            cmd += ["-r", f"__node:={name}"]
        cmd += list(ros_args)
        log_path = self.tmp_dir / f"{label}_{len(self.processes)}.log"
        log_file = open(log_path, "w")  # noqa: SIM115 - closed in ManagedProcess.stop
        proc_env = dict(self.env)
        if env:
            proc_env.update(env)
        popen = subprocess.Popen(cmd, stdout=log_file, stderr=subprocess.STDOUT, env=proc_env,
                                 start_new_session=True)
        mp = ManagedProcess(label, popen, log_path, log_file)
        self.processes.append(mp)
        return mp

    def shutdown(self) -> str:
        """Stop everything; return the subprocesses' output (for failure reports)."""
        logs = []
        for p in self.processes:
            p.stop()
            logs.append(f"----- {p.name} (exit {p.popen.returncode}) -----\n{p.output()}")
        # The executor stops (its thread joined) before any node is destroyed: a node destroyed under a
        # spinning executor makes it raise InvalidHandle in its thread.
        self.stop_executor()

        def destroy() -> None:
            for node in self._nodes:
                node.destroy_node()
            self._nodes.clear()
            rclpy.try_shutdown(context=self.context)

        # Fast DDS 2.14 can deadlock destroying a publisher (its event thread and a receive thread on
        # the discovery mutex: eProsima/Fast-DDS#6502, open); a test must not hang the run on it
        closer = threading.Thread(target=destroy, daemon=True, name="harness-shutdown")
        closer.start()
        closer.join(timeout=SHUTDOWN_TIMEOUT_S)
        if closer.is_alive():
            STUCK_SHUTDOWNS.append(f"domain {self.env.get('ROS_DOMAIN_ID')}")
            print(f"WARNING: the test's ROS nodes did not shut down within {SHUTDOWN_TIMEOUT_S:.0f} s (a "
                  "Fast DDS deadlock, eProsima/Fast-DDS#6502); left behind, their domain kept",
                  file=sys.stderr, flush=True)
            return "\n".join(logs)
        self.lease.release()
        return "\n".join(logs)

    def stop_executor(self, timeout_s: float = 10.0) -> None:
        """Stop spinning: the spin thread ends (after its current callback) and is joined, then the
        executor shuts down (idempotent)."""
        self._stop_spin.set()
        self.executor.wake()
        self._thread.join(timeout=timeout_s)
        if self._thread.is_alive():
            raise RuntimeError(f"the test executor's thread did not stop within {timeout_s:.0f} s")
        self.executor.shutdown(timeout_sec=timeout_s)

