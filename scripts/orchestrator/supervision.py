"""Node specs and supervised node processes: the command line of each node, its output prefixed,
forwarded and kept line by line in the run directory, its stop (SIGINT, SIGTERM, SIGKILL) and a kill
for the watchdog; the run directory, the orchestrator's log and the progress bar.  The graph that starts
and supervises them is orchestrator.graph.  There is no `ros2 launch` in a PyPI install of Jazzy."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from orchestrator.liveness import NodeRecord, lost_from_line
from ptz_common.node_main import SUPERVISOR_PID_ENV

_LOG_FILE: list[Any] = []  # the run directory's orchestrator.log, once open_run_log opened it


def log(msg: str) -> None:
    """Orchestrator's own messages, prefixed like the nodes' lines; also in the run's orchestrator.log
    (flushed per line: a log that outlives the orchestrator)."""
    line = f"[ptz] {msg}"
    print(line, flush=True)
    for f in _LOG_FILE:
        with contextlib.suppress(ValueError, OSError):
            f.write(line + "\n")


def prepare_run_dir(run_dir: str | None) -> Path:
    """The run directory (node logs, parameter files, the world's resume state): `run_dir` resolved and
    created, or a new temp dir. Resolved before the graph is composed, so a node's parameters may name
    files in it."""
    path = Path(run_dir or tempfile.mkdtemp(prefix="ptz-run-")).resolve()
    path.mkdir(parents=True, exist_ok=True)
    return path


def open_run_log(run_dir: Path) -> None:
    """Keep the orchestrator's own lines in `run_dir`/orchestrator.log from now on (line-buffered)."""
    close_run_log()
    _LOG_FILE.append(open(run_dir / "orchestrator.log", "a", buffering=1))  # noqa: SIM115


def close_run_log() -> None:
    while _LOG_FILE:
        _LOG_FILE.pop().close()


@dataclass
class NodeSpec:
    """One node of the graph: what to run, with which parameters, and how to tell it is up."""

    name: str
    package: str
    executable: str
    namespace: str = ""  # inside the network's ("/cam1" for a driver)
    params: dict[str, Any] = field(default_factory=dict)
    param_files: list[Path] = field(default_factory=list)
    extra_args: list[str] = field(default_factory=list)
    ros_args: list[str] = field(default_factory=list)
    critical: bool = True  # the run fails when this node cannot be kept running
    stage: int = 0  # nodes of one stage start together; a stage starts when the previous one is up
    ends_run: bool = False  # a finite node (replay): its clean exit ends the run, a failed one fails it
    recorder: bool = False  # its lost messages (diagnostics count.lost / its log) are the run's losses
    network: str = ""  # the run's network namespace ("/a"; "" = the root): orchestrator.network

    @property
    def full_namespace(self) -> str:
        """The node's namespace: the network's, then its own ("/a/cam1"; "" at the root)."""
        parts = [p for p in f"{self.network}/{self.namespace}".split("/") if p]
        return "/" + "/".join(parts) if parts else ""

    @property
    def fqn(self) -> str:
        return f"{self.full_namespace}/{self.name}"

    @property
    def label(self) -> str:
        """The node's name for --set and its log file: namespace and name without the network's."""
        ns = self.namespace.strip("/")
        return f"{ns}/{self.name}".lstrip("/").replace("/", ".")


def executable_path(package: str, executable: str) -> Path:
    """Resolve a package's console script in the built workspace (what `ros2 run` does)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = Path(get_package_prefix(package))
    except PackageNotFoundError as exc:
        raise SystemExit(f"[ptz] package {package} is not built: run ./scripts/setup.sh") from exc
    path = prefix / "lib" / package / executable
    if not path.exists():
        raise SystemExit(f"[ptz] {package} has no executable {executable} ({path}); run ./scripts/setup.sh")
    return path


def package_config(package: str, filename: str) -> Path | None:
    """A package's shipped parameter file (share/<pkg>/config/<file>), when it exists."""
    from ament_index_python.packages import get_package_share_directory

    try:
        path = Path(get_package_share_directory(package)) / "config" / filename
    except Exception:  # noqa: BLE001 - a missing package is reported when its node starts
        return None
    return path if path.exists() else None


class Supervised:
    """A running node process: output prefixed, forwarded and logged line by line; restarts counted in
    its NodeRecord (orchestrator.liveness), which outlives each process."""

    def __init__(self, spec: NodeSpec, run_dir: Path, env: dict[str, str], max_restarts: int,
                 quiet: bool) -> None:
        self.spec = spec
        self.run_dir = run_dir
        self.env = env
        self.max_restarts = max_restarts
        self.quiet = quiet
        self.record = NodeRecord(spec.fqn, records=spec.recorder)
        self.proc: subprocess.Popen | None = None
        self.failed = False  # given up on (or left stopped): not supervised any more
        self.stopping = False
        self.up = False  # in the ROS graph since its last start
        self.started_s = 0.0  # monotonic s of the last start
        self.restart_at_s: float | None = None  # a restart waiting for its back-off
        self.watchdog_kill = False  # the current process was killed by the watchdog
        self.sched: deque[tuple[float, int, int]] = deque(maxlen=900)  # (monotonic s, cpu ns, wait ns)
        self.spared = False  # the watchdog said it spares this silence (starved): said once
        self._reader: threading.Thread | None = None
        self.log_path = run_dir / f"{spec.label}.log"

    @property
    def restarts(self) -> int:
        return len(self.record.restarts)

    def command(self) -> list[str]:
        s = self.spec
        cmd = [str(executable_path(s.package, s.executable)), *s.extra_args, "--ros-args",
               "-r", f"__node:={s.name}"]
        if s.full_namespace:
            cmd += ["-r", f"__ns:={s.full_namespace}"]
        for f in s.param_files:
            cmd += ["--params-file", str(f)]
        if s.params:
            pfile = self.run_dir / f"{s.label}.params.yaml"
            pfile.write_text(yaml.safe_dump({s.fqn: {"ros__parameters": s.params}}, sort_keys=True))
            cmd += ["--params-file", str(pfile)]
        return cmd + list(s.ros_args)

    def start(self) -> None:
        cmd = self.command()
        self.record.new_run()
        self.up, self.watchdog_kill, self.started_s = False, False, time.monotonic()
        self.sched.clear()
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     env={**self.env, SUPERVISOR_PID_ENV: str(os.getpid())},
                                     start_new_session=True, text=True, bufsize=1)
        self._reader = threading.Thread(target=self._pump, args=(self.proc,), daemon=True)
        self._reader.start()

    def _pump(self, proc: subprocess.Popen) -> None:
        prefix = f"[{self.spec.label}] "
        with open(self.log_path, "a", buffering=1) as logf:  # line-buffered: readable while it runs
            for line in proc.stdout:  # type: ignore[union-attr]
                logf.write(line)
                if self.spec.recorder:
                    self.record.note_lost(lost_from_line(line))
                if not self.quiet:
                    sys.stdout.write(prefix + line)
                    sys.stdout.flush()

    def poll(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def sample_sched(self, now_s: float) -> None:
        """Note the main thread's (CPU, run-queue wait) ns from /proc/<pid>/schedstat (Linux), about once
        a second, for the watchdog to tell a starved node from a frozen one."""
        if self.proc is None or (self.sched and now_s - self.sched[-1][0] < 1.0):
            return
        try:
            fields = Path(f"/proc/{self.proc.pid}/schedstat").read_text().split()
            cpu_ns, wait_ns = int(fields[0]), int(fields[1])
        except (OSError, ValueError, IndexError):
            return
        self.sched.append((now_s, cpu_ns, wait_ns))

    def sched_since(self, t_s: float) -> tuple[float, float] | None:
        """(CPU s, run-queue wait s) of the main thread since about `t_s` (None without samples)."""
        base = next((x for x in reversed(self.sched) if x[0] <= t_s), self.sched[0] if self.sched else None)
        if base is None:
            return None
        last = self.sched[-1]
        return (last[1] - base[1]) * 1e-9, (last[2] - base[2]) * 1e-9

    def kill(self) -> None:
        """SIGKILL the node's process group (a stopped or hung process takes no other signal) and reap it."""
        p = self.proc
        if p is None or p.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError):
            os.killpg(p.pid, signal.SIGKILL)
        with contextlib.suppress(subprocess.TimeoutExpired):
            p.wait(5.0)

    def join_output(self, timeout_s: float = 3.0) -> None:
        """Wait until the exited process's last lines are read (its loss report)."""
        if self._reader is not None:
            self._reader.join(timeout_s)

    def stop(self, timeout_s: float = 8.0) -> None:
        self.stopping = True
        self.restart_at_s = None
        p = self.proc
        if p is None or p.poll() is not None:
            return
        for sig, wait_s in ((signal.SIGINT, timeout_s), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
            try:
                os.killpg(p.pid, sig)
                if sig != signal.SIGKILL:
                    os.killpg(p.pid, signal.SIGCONT)  # a stopped process must run to take the signal
            except ProcessLookupError:
                return
            try:
                p.wait(wait_s)
                return
            except subprocess.TimeoutExpired:
                continue


class StartInterruptedError(Exception):
    """Ctrl-C (SIGINT/SIGTERM) arrived while the graph was starting."""


class Progress:
    """A one-line progress bar on a terminal; periodic plain lines otherwise (logs, CI)."""

    def __init__(self, total_s: float, label: str) -> None:
        self.total_s = max(total_s, 1e-9)
        self.label = label
        self.tty = sys.stderr.isatty()
        self._last_decile = -1
        self._t0 = time.monotonic()

    def update(self, done_s: float) -> None:
        frac = min(max(done_s / self.total_s, 0.0), 1.0)
        wall = time.monotonic() - self._t0
        speed = done_s / wall if wall > 0 else 0.0
        text = f"{self.label} {done_s:7.1f}/{self.total_s:.1f} s ({100 * frac:5.1f}%, x{speed:.1f} real time)"
        if self.tty:
            width = 30
            bar = "#" * int(frac * width) + "." * (width - int(frac * width))
            sys.stderr.write(f"\r[{bar}] {text}")
            sys.stderr.flush()
        else:
            decile = int(frac * 10)
            if decile > self._last_decile:
                self._last_decile = decile
                log(text)

    def finish(self) -> None:
        if self.tty:
            sys.stderr.write("\n")
