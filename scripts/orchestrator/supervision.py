"""Node specs and supervision: start a graph of node processes in stages, wait for each in the ROS
graph, forward their output, restart crashed ones (bounded), stop them cleanly; ``run_graph`` runs one
graph until its duration, its end or Ctrl-C.  There is no `ros2 launch` in a PyPI install of Jazzy."""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from orchestrator.params import RunParams


def log(msg: str) -> None:
    """Orchestrator's own messages, prefixed like the nodes' lines."""
    print(f"[ptz] {msg}", flush=True)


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
    """A running node process: output prefixed and forwarded, restarts counted."""

    def __init__(self, spec: NodeSpec, run_dir: Path, env: dict[str, str], max_restarts: int,
                 quiet: bool) -> None:
        self.spec = spec
        self.run_dir = run_dir
        self.env = env
        self.max_restarts = max_restarts
        self.quiet = quiet
        self.restarts = 0
        self.proc: subprocess.Popen | None = None
        self.failed = False
        self.stopping = False
        self._reader: threading.Thread | None = None
        self.log_path = run_dir / f"{spec.label}.log"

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
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     env=self.env, start_new_session=True, text=True, bufsize=1)
        self._reader = threading.Thread(target=self._pump, args=(self.proc,), daemon=True)
        self._reader.start()

    def _pump(self, proc: subprocess.Popen) -> None:
        prefix = f"[{self.spec.label}] "
        with open(self.log_path, "a") as logf:
            for line in proc.stdout:  # type: ignore[union-attr]
                logf.write(line)
                if not self.quiet:
                    sys.stdout.write(prefix + line)
                    sys.stdout.flush()

    def poll(self) -> int | None:
        return None if self.proc is None else self.proc.poll()

    def stop(self, timeout_s: float = 8.0) -> None:
        self.stopping = True
        p = self.proc
        if p is None or p.poll() is not None:
            return
        for sig, wait_s in ((signal.SIGINT, timeout_s), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
            try:
                os.killpg(p.pid, sig)
            except ProcessLookupError:
                return
            try:
                p.wait(wait_s)
                return
            except subprocess.TimeoutExpired:
                continue


class StartInterruptedError(Exception):
    """Ctrl-C (SIGINT/SIGTERM) arrived while the graph was starting."""


class GraphProbe:
    """An rclpy node of the orchestrator: sees which nodes are up and follows the sim clock."""

    def __init__(self, use_sim_time: bool, clock_topic: str = "/clock") -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import qos_profile_sensor_data
        from rosgraph_msgs.msg import Clock

        self._rclpy = rclpy
        # The orchestrator handles Ctrl-C itself (it must stop the nodes first), so rclpy must not.
        rclpy.init(args=None, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = Node("ptz_orchestrator")
        self.sim_time_s: float | None = None
        if use_sim_time:
            self.node.create_subscription(Clock, clock_topic, self._on_clock, qos_profile_sensor_data)
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        with contextlib.suppress(ExternalShutdownException):
            self._executor.spin()

    def _on_clock(self, msg: Any) -> None:
        self.sim_time_s = msg.clock.sec + msg.clock.nanosec * 1e-9

    def node_up(self, fqn: str) -> bool:
        for name, ns in self.node.get_node_names_and_namespaces():
            full = (ns.rstrip("/") + "/" + name) if ns != "/" else "/" + name
            if full == fqn:
                return True
        return False

    def close(self) -> None:
        self._rclpy.try_shutdown()  # ends the spin thread with ExternalShutdownException
        self._thread.join(timeout=5.0)
        self._executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()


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


class Graph:
    """Starts NodeSpecs in order, waits for each, supervises and stops them."""

    def __init__(self, specs: Sequence[NodeSpec], run_dir: Path, use_sim_time: bool,
                 max_restarts: int = 3, start_timeout_s: float = 60.0, quiet: bool = False,
                 clock_topic: str = "/clock") -> None:
        self.specs = list(specs)
        self.clock_topic = clock_topic  # the network's sim clock (orchestrator.network.clock_topic)
        self.run_dir = run_dir
        self.use_sim_time = use_sim_time
        self.max_restarts = max_restarts
        self.start_timeout_s = start_timeout_s
        self.env = dict(os.environ, PYTHONUNBUFFERED="1", RCUTILS_LOGGING_BUFFERED_STREAM="0",
                        RCUTILS_COLORIZED_OUTPUT="0")
        self.procs: list[Supervised] = []
        self.quiet = quiet
        self.probe: GraphProbe | None = None
        self.failure: str | None = None
        self.finished = False
        self.interrupted = False  # set by the Ctrl-C handler; start-up stops waiting at once

    def start(self) -> None:
        self.probe = GraphProbe(self.use_sim_time, self.clock_topic)
        for stage in sorted({s.stage for s in self.specs}):
            if self.interrupted:
                raise StartInterruptedError()
            started = []
            for spec in (s for s in self.specs if s.stage == stage):
                sup = Supervised(spec, self.run_dir, self.env, self.max_restarts, self.quiet)
                self.procs.append(sup)
                log(f"starting {spec.fqn} ({spec.package}/{spec.executable})")
                sup.start()
                started.append(sup)
            for sup in started:
                self._wait_up(sup)

    def _wait_up(self, sup: Supervised) -> None:
        deadline = time.monotonic() + self.start_timeout_s
        while not self.probe.node_up(sup.spec.fqn):  # type: ignore[union-attr]
            if self.interrupted:  # Ctrl-C while starting (the node may have got the SIGINT too)
                raise StartInterruptedError()
            code = sup.poll()
            if code is not None:
                raise RuntimeError(f"{sup.spec.fqn} exited with code {code} while starting "
                                   f"(log: {sup.log_path})")
            if time.monotonic() > deadline:
                raise RuntimeError(f"{sup.spec.fqn} did not come up within {self.start_timeout_s:.0f} s "
                                   f"(log: {sup.log_path})")
            time.sleep(0.05)
        log(f"{sup.spec.fqn} is up")

    def supervise_once(self) -> bool:
        """Restart crashed nodes (bounded); False once the run is over (finished or failed)."""
        for sup in self.procs:
            code = sup.poll()
            if code is None or sup.stopping:
                continue
            if sup.spec.ends_run:
                sup.stopping = True
                if code == 0:
                    log(f"{sup.spec.fqn} finished")
                    self.finished = True
                else:
                    self.failure = f"{sup.spec.fqn} exited with code {code}"
                return False
            if sup.restarts < self.max_restarts:
                sup.restarts += 1
                log(f"{sup.spec.fqn} exited with code {code}; restarting it "
                    f"({sup.restarts}/{self.max_restarts})")
                sup.start()
                try:
                    self._wait_up(sup)
                except RuntimeError as exc:
                    log(str(exc))
            elif not sup.failed:
                sup.failed = True
                log(f"{sup.spec.fqn} exited with code {code} and was restarted {sup.restarts} times "
                    "already; giving up on it")
                if sup.spec.critical:
                    self.failure = f"{sup.spec.fqn} kept failing"
                    return False
        return True

    def stop(self) -> None:
        for sup in reversed(self.procs):
            sup.stop()
        if self.probe is not None:
            self.probe.close()
            self.probe = None


def run_graph(specs: list[NodeSpec], args: argparse.Namespace, duration_s: float | None,
              use_sim_time: bool, label: str, clock_topic: str = "/clock") -> int:
    """Start, supervise until `duration_s` of (sim) time has passed or Ctrl-C; stop; exit code.

    Every node's parameters are checked first (orchestrator.params: a ParamError before any node starts).
    """
    RunParams(args).apply(specs)
    run_dir = Path(args.run_dir or tempfile.mkdtemp(prefix="ptz-run-")).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    log(f"run directory (node logs, parameters): {run_dir}")
    graph = Graph(specs, run_dir, use_sim_time, max_restarts=args.max_restarts, quiet=args.quiet,
                  clock_topic=clock_topic)
    interrupted = False

    def _sigint(signum, frame):
        nonlocal interrupted
        interrupted = True
        graph.interrupted = True

    old = signal.signal(signal.SIGINT, _sigint)
    signal.signal(signal.SIGTERM, _sigint)
    code = 0
    try:
        graph.start()
        progress = Progress(duration_s, label) if duration_s else None
        t_wall0 = time.monotonic()
        t_sim0: float | None = None
        while not interrupted:
            if not graph.supervise_once():
                code = 0 if graph.finished and not graph.failure else 1
                break
            if duration_s:
                if use_sim_time:
                    now = graph.probe.sim_time_s  # type: ignore[union-attr]
                    if now is not None and t_sim0 is None:
                        t_sim0 = now
                    done = 0.0 if now is None or t_sim0 is None else now - t_sim0
                else:
                    done = time.monotonic() - t_wall0
                progress.update(done)  # type: ignore[union-attr]
                if done >= duration_s:
                    progress.finish()  # type: ignore[union-attr]
                    log(f"{label}: reached {duration_s:.1f} s; stopping")
                    break
            time.sleep(0.1)
        if interrupted:
            log("interrupted; stopping the graph")
    except StartInterruptedError:
        log("interrupted while starting; stopping the graph")
    except RuntimeError as exc:
        log(f"ERROR: {exc}")
        code = 1
    finally:
        graph.stop()
        signal.signal(signal.SIGINT, old)
    restarted = [f"{p.spec.fqn} x{p.restarts}" for p in graph.procs if p.restarts]
    if restarted:
        log("restarted during the run: " + ", ".join(restarted))
    if graph.failure:
        log(f"FAILED: {graph.failure}")
    log("done" if code == 0 else f"exit code {code}")
    return code
