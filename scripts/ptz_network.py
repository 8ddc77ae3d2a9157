#!/usr/bin/env python3
"""ptz-network orchestration: start the node graph, supervise it, record, replay and evaluate.

There is no `ros2 launch` in a PyPI install of Jazzy, so this script is the user's entry point:

    ./scripts/ptz sim [--scenario exercise] [--rate 4] [--duration S] [--policy selective]
    ./scripts/ptz live --scenario my_network.yaml          # tracker + planner for real drivers
    ./scripts/ptz record --out runs/bag1 [--topics ...] sim ...
    ./scripts/ptz replay BAG [--rate 1] [--with-planner]
    ./scripts/ptz eval [--scenario exercise] [--policies static,selective] [--out runs/eval]
    ./scripts/ptz run PACKAGE EXECUTABLE [--ros-args ...]   # one node, like `ros2 run`

Nodes start in dependency order, each waited for until it is in the ROS graph; every node gets
its parameters as `--ros-args --params-file` (the package's config YAML, then a generated file of
this run's settings, then the user's `--params-file`s), log lines are prefixed with the node name,
a node that dies is restarted a bounded number of times (and the script says so), Ctrl-C stops
everything cleanly, and the exit code is non-zero when the run failed.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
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

ROOT = Path(__file__).resolve().parents[1]


def log(msg: str) -> None:
    """Orchestrator's own messages, prefixed like the nodes' lines."""
    print(f"[ptz] {msg}", flush=True)


# --------------------------------------------------------------------------------------------
# Node specs and supervision
# --------------------------------------------------------------------------------------------
@dataclass
class NodeSpec:
    """One node of the graph: what to run, with which parameters, and how to tell it is up."""

    name: str
    package: str
    executable: str
    namespace: str = ""
    params: dict[str, Any] = field(default_factory=dict)
    param_files: list[Path] = field(default_factory=list)
    extra_args: list[str] = field(default_factory=list)
    ros_args: list[str] = field(default_factory=list)
    critical: bool = True  # the run fails when this node cannot be kept running
    stage: int = 0  # nodes of one stage start together; a stage starts when the previous one is up
    ends_run: bool = False  # a finite node (replay): its clean exit ends the run, a failed one fails it

    @property
    def fqn(self) -> str:
        ns = self.namespace.rstrip("/")
        return f"{ns}/{self.name}" if ns else f"/{self.name}"

    @property
    def label(self) -> str:
        return self.fqn.lstrip("/").replace("/", ".")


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
        if s.namespace:
            cmd += ["-r", f"__ns:={s.namespace}"]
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

    def __init__(self, use_sim_time: bool) -> None:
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
            self.node.create_subscription(Clock, "/clock", self._on_clock, qos_profile_sensor_data)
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
                 max_restarts: int = 3, start_timeout_s: float = 60.0, quiet: bool = False) -> None:
        self.specs = list(specs)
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
        self.probe = GraphProbe(self.use_sim_time)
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


# --------------------------------------------------------------------------------------------
# Graph composition per subcommand
# --------------------------------------------------------------------------------------------
def scenario_info(scenario: str, seed: int) -> tuple[list[str], float]:
    """(camera ids, duration_s) of a scenario, from the shared ROS-free scenario loader."""
    from ptz_core.scenario import load_scenario

    sc = load_scenario(scenario, seed=seed)
    return [c.id for c in sc.cameras], float(sc.duration_s)


def _user_param_files(args: argparse.Namespace) -> list[Path]:
    return [Path(p).resolve() for p in (args.params_file or [])]


def _overrides(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    """`--set node.param=value` overrides (value parsed as YAML), by node label."""
    out: dict[str, dict[str, Any]] = {}
    for item in args.set or []:
        key, _, value = item.partition("=")
        node, _, param = key.rpartition(".")
        if not node or not param or not _:
            raise SystemExit(f"[ptz] --set expects node.param=value, got {item!r}")
        out.setdefault(node, {})[param] = yaml.safe_load(value)
    return out


def _finish(spec: NodeSpec, config: str | None, args: argparse.Namespace,
            overrides: dict[str, dict[str, Any]]) -> NodeSpec:
    if config:
        shipped = package_config(spec.package, config)
        if shipped is not None:
            spec.param_files.insert(0, shipped)
    spec.param_files += _user_param_files(args)
    spec.params.update(overrides.get(spec.label, {}))
    spec.params.update(overrides.get(spec.name, {}))
    return spec


# The world holds its /clock at scenario t = 0 this long (wall s) before time runs: every node and the
# recorder see the clock and have matched the world's publishers before the first ground truth / GPS.
WORLD_HOLD_S = 2.0
# The replay waits this long (wall s) before playing: its publishers match the re-run nodes first.
REPLAY_DELAY_S = 3.0


def compose(args: argparse.Namespace, with_sim: bool, with_planner: bool = True) -> list[NodeSpec]:
    """The node list of a run, in dependency order: world, drivers, tracker, planner."""
    overrides = _overrides(args)
    sim_time = with_sim and args.rate > 0
    common = {"use_sim_time": sim_time}
    specs: list[NodeSpec] = []
    cameras, _ = scenario_info(args.scenario, args.seed)
    lockstep = with_sim and sim_time and getattr(args, "lockstep", False)
    if getattr(args, "lockstep", False) and not lockstep:
        log("--lockstep needs the sim clock (--rate > 0); running without it")
    t0 = None
    cycle_s = float(overrides.get("planner", {}).get("cycle_period_s", 1.0))
    if lockstep:  # every node agrees on the ROS time of scenario t = 0 (whole seconds: grids align)
        t0 = float(overrides.get("world", {}).get("clock_start_s") or int(time.time()))
    if with_sim:
        # The world owns the sim clock: it starts last, so scenario time 0 finds every node up
        # (nodes on use_sim_time see no time pass before the first /clock).
        specs.append(_finish(NodeSpec("world", "ptz_sim", "world_node", stage=4, params={
            **common, "scenario": args.scenario, "seed": args.seed, "rate": float(args.rate),
            "publish_clock": sim_time, "use_sim_time": False, "start_hold_s": WORLD_HOLD_S,
            # the tracker (and a recorder) must have matched the GPS publishers before the first fix
            "start_subscribers": 1 + int(bool(getattr(args, "record", None))),
            # ... and every node on the sim clock has matched /clock (drivers, tracker, planner, recorder)
            "start_clock_subscribers": (len(cameras) + 1 + int(with_planner)
                                        + int(bool(getattr(args, "record", None)))) if sim_time else 0,
            **({"lockstep": with_planner, "clock_start_s": t0, "cycle_s": cycle_s} if lockstep else {})}),
            "world.yaml", args, overrides))
        for cam in cameras:
            specs.append(_finish(NodeSpec("driver", "ptz_sim", "camera_driver_node", namespace=f"/{cam}",
                                          stage=1,
                                          params={**common, "scenario": args.scenario, "seed": args.seed,
                                                  "camera_id": cam,
                                                  **({"scenario_start_s": t0} if lockstep else {}),
                                                  **({"plan_cycle_s": cycle_s} if lockstep and with_planner
                                                     else {})}),
                                 "camera_driver.yaml", args, overrides))
    specs.append(_finish(NodeSpec("tracker", "ptz_tracking", "tracker_node", stage=2,
                                  params={**common, "scenario": args.scenario, "seed": args.seed}),
                         "tracker.yaml", args, overrides))
    if with_planner:
        specs.append(_finish(NodeSpec("planner", "ptz_control", "planner_node", stage=3,
                                      params={**common, "scenario": args.scenario, "policy": args.policy,
                                              "search_mode": args.search_mode,
                                              **({"cycle_on_tracks": True} if lockstep else {})}),
                             "planner.yaml", args, overrides))
    return specs


def run_graph(specs: list[NodeSpec], args: argparse.Namespace, duration_s: float | None,
              use_sim_time: bool, label: str) -> int:
    """Start, supervise until `duration_s` of (sim) time has passed or Ctrl-C; stop; exit code."""
    run_dir = Path(args.run_dir or tempfile.mkdtemp(prefix="ptz-run-")).resolve()
    run_dir.mkdir(parents=True, exist_ok=True)
    log(f"run directory (node logs, parameters): {run_dir}")
    graph = Graph(specs, run_dir, use_sim_time, max_restarts=args.max_restarts, quiet=args.quiet)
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


def cmd_sim(args: argparse.Namespace) -> int:
    _, duration = scenario_info(args.scenario, args.seed)
    duration = args.duration or duration
    specs = compose(args, with_sim=True)
    if args.record:
        specs.append(recorder_spec(args))
    return run_graph(specs, args, duration, use_sim_time=args.rate > 0, label=f"sim {args.scenario}")


def cmd_live(args: argparse.Namespace) -> int:
    specs = compose(args, with_sim=False)
    if args.record:
        specs.append(recorder_spec(args))
    return run_graph(specs, args, args.duration, use_sim_time=False, label="live")


def cmd_record(args: argparse.Namespace) -> int:
    args.record = args.bag_dir
    return cmd_live(args) if args.live else cmd_sim(args)


def recorder_spec(args: argparse.Namespace) -> NodeSpec:
    params: dict[str, Any] = {"output": str(Path(args.record).resolve()), "scenario": args.scenario,
                              "use_sim_time": getattr(args, "rate", 0) > 0 and args.command != "live"}
    names = [t for t in args.topics or [] if re.fullmatch(r"[A-Za-z0-9_/~]+", t)]
    patterns = [t for t in args.topics or [] if t not in names]
    if names:
        params["topics"] = names
    if patterns:
        params["topics_regex"] = "|".join(f"(?:{p})" for p in patterns)
    if not names and not patterns:
        params["all_topics"] = True
    return _finish(NodeSpec("record", "ptz_sim", "record_node", params=params, stage=-1),
                   "record.yaml", args, _overrides(args))


def replay_exclusions(with_planner: bool) -> str:
    """Recorded topics the replay must not publish: what the re-run nodes produce themselves.

    The replay publishes its own /clock from the bag's time line; the tracker re-creates /tracks;
    with the planner also /plan and the PTZ commands.
    """
    topics = [r"/clock", r"/tracks(/.*)?", r"/diagnostics"]
    if with_planner:
        topics += [r"/plan(/.*)?", r"/[^/]+/ptz/command"]
    return "^(" + "|".join(topics) + ")$"


def cmd_replay(args: argparse.Namespace) -> int:
    args.rate_sim = True
    specs = [_finish(NodeSpec("replay", "ptz_sim", "replay_node", stage=10, ends_run=True,
                              params={"bag_path": str(Path(args.bag).resolve()), "rate": float(args.rate),
                                      "publish_clock": True, "exit_on_end": True, "delay_s": REPLAY_DELAY_S,
                                      "exclude_regex": replay_exclusions(args.with_planner)}),
                     "replay.yaml", args, _overrides(args))]
    specs += compose(args, with_sim=False, with_planner=args.with_planner)
    if args.record:  # e.g. the re-run tracker's /tracks, to compare with the recorded ones
        specs.append(recorder_spec(args))
    for s in specs[1:]:
        s.params["use_sim_time"] = True
    return run_graph(specs, args, None, use_sim_time=True, label="replay")


def cmd_run(args: argparse.Namespace) -> int:
    path = executable_path(args.package, args.executable)
    os.execv(str(path), [str(path), *args.node_args])
    return 1  # not reached


def cmd_eval(args: argparse.Namespace) -> int:
    from ptz_eval.cli import main as eval_main

    forwarded = ["--scenario", args.scenario, "--seed", str(args.seed), "--out", args.out]
    if args.policies:
        forwarded += ["--policies", args.policies]
    if args.duration:
        forwarded += ["--duration", str(args.duration)]
    return eval_main(forwarded)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ptz", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    def graph_opts(sp: argparse.ArgumentParser, sim: bool) -> None:
        sp.add_argument("--scenario", default="exercise", help="built-in name or scenario YAML path")
        sp.add_argument("--seed", type=int, default=0)
        sp.add_argument("--policy", default="ilie_welch",
                        help="planner policy (the planner node's `policy` parameter)")
        sp.add_argument("--search-mode", default="selective",
                        choices=["heuristic", "selective", "exhaustive"],
                        help="local planning exploration of the ilie_welch policy")
        sp.add_argument("--duration", type=float, default=None,
                        help="stop after this many seconds of (sim) time; default: the scenario's")
        if sim:
            sp.add_argument("--rate", type=float, default=1.0,
                            help="sim clock rate factor (1 = real time, 4 = four times faster)")
            sp.add_argument("--lockstep", action="store_true",
                            help="deterministic for the seed, as the in-process runner: drivers expose on "
                                 "their grids from the scenario's exact ground truth, commands act at their "
                                 "cycle's time, the planner plans on the tracks of each cycle stamp and the "
                                 "clock waits for each cycle's plan (needs --rate > 0)")
        sp.add_argument("--params-file", action="append", help="extra ROS parameter YAML for all nodes")
        sp.add_argument("--set", action="append", metavar="NODE.PARAM=VALUE",
                        help="override one parameter of one node (e.g. planner.horizon_s=20)")
        sp.add_argument("--record", metavar="BAG_DIR", help="also record topics to this bag")
        sp.add_argument("--topics", nargs="*", help="topics (names or regex) to record; default all")
        sp.add_argument("--max-restarts", type=int, default=3)
        sp.add_argument("--run-dir", help="where node logs and parameter files go (default: a temp dir)")
        sp.add_argument("--quiet", action="store_true", help="do not echo node output (it is still logged)")

    sp = sub.add_parser("sim", help="world + drivers + tracker + planner on a scenario")
    graph_opts(sp, sim=True)
    sp.set_defaults(func=cmd_sim)
    sp = sub.add_parser("live", help="tracker + planner for a real camera network")
    graph_opts(sp, sim=False)
    sp.set_defaults(func=cmd_live)
    sp = sub.add_parser("record", help="`sim` (or `live` with --live) while recording topics to a bag")
    sp.add_argument("bag_dir", help="output bag directory (must not exist)")
    sp.add_argument("--live", action="store_true", help="record a live network (tracker + planner only)")
    graph_opts(sp, sim=True)
    sp.set_defaults(func=cmd_record)
    sp = sub.add_parser("replay", help="replay a bag into the tracker (and planner)")
    sp.add_argument("bag")
    graph_opts(sp, sim=False)
    sp.add_argument("--rate", type=float, default=1.0, help="replay rate (0 = as fast as possible)")
    sp.add_argument("--with-planner", action="store_true")
    sp.set_defaults(func=cmd_replay)
    sp = sub.add_parser("run", help="run one node, like `ros2 run PACKAGE EXECUTABLE [args]`")
    sp.add_argument("package")
    sp.add_argument("executable")
    sp.add_argument("node_args", nargs=argparse.REMAINDER, help="arguments, e.g. --ros-args -p a:=1")
    sp.set_defaults(func=cmd_run)
    sp = sub.add_parser("eval", help="run a scenario per policy and write a report")
    sp.add_argument("--scenario", default="exercise")
    sp.add_argument("--seed", type=int, default=0)
    sp.add_argument("--policies", default=None, help="comma-separated; default: every policy")
    sp.add_argument("--duration", type=float, default=None)
    sp.add_argument("--out", default="runs/eval")
    sp.set_defaults(func=cmd_eval)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
