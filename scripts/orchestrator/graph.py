"""The supervised graph: start NodeSpecs in stages (each waited for until it is in the ROS graph), then
keep them running by the restart policy (orchestrator.liveness.exit_action: crashed nodes and nodes the
heartbeat watchdog finds silent are restarted, bounded and with a back-off, without holding the others'
supervision up; a clean exit is left alone; only a critical node ends the network), stop them cleanly;
``run_graph`` runs one graph until its (sim) duration, its end or Ctrl-C, then prints its summary."""

from __future__ import annotations

import argparse
import os
import signal
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from orchestrator.hosts import HostWatch, host_placement
from orchestrator.liveness import (
    EXIT_FAILED,
    EXIT_LOSSES,
    EXIT_OK,
    Action,
    CameraHearing,
    ClockJump,
    exit_action,
    lost_from_values,
    restart_delay_s,
    starved,
    summary,
)
from orchestrator.params import RunParams
from orchestrator.probe import GraphProbe
from orchestrator.supervision import (
    NodeSpec,
    Progress,
    StartInterruptedError,
    Supervised,
    close_run_log,
    log,
    open_run_log,
    prepare_run_dir,
)

# Default of --watchdog-s: wall seconds without a heartbeat (NodeHealth publishes one per second) after
# which a running node is taken as frozen and restarted; generous, so a loaded machine is not a freeze.
WATCHDOG_S = 15.0
# Fast DDS's transports for every node (FASTDDS_BUILTIN_TRANSPORTS): UDP on loopback, no shared memory,
# so a process killed while holding a shared-memory port cannot freeze another (docs/reliability.md).
TRANSPORT = "UDPv4"


def node_env(transport: str = TRANSPORT) -> dict[str, str]:
    """The nodes' environment: unbuffered Python and ROS logging (their lines reach the run's logs as
    they are written) and the chosen DDS transport (the user's FASTDDS_BUILTIN_TRANSPORTS wins; with
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST rmw_fastrtps sets shared memory and UDP itself)."""
    env = dict(os.environ, PYTHONUNBUFFERED="1", RCUTILS_LOGGING_BUFFERED_STREAM="0",
               RCUTILS_COLORIZED_OUTPUT="0")
    if transport:
        env.setdefault("FASTDDS_BUILTIN_TRANSPORTS", transport)
    return env


class Graph:
    """Starts NodeSpecs in order, waits for each, supervises and stops them."""

    def __init__(self, specs: Sequence[NodeSpec], run_dir: Path, use_sim_time: bool,
                 max_restarts: int = 3, start_timeout_s: float = 60.0, quiet: bool = False,
                 clock_topic: str = "/clock", diagnostics_topic: str = "/diagnostics",
                 watchdog_s: float = WATCHDOG_S, clock_rate: float | None = None) -> None:
        self.specs = list(specs)
        self.clock_topic = clock_topic  # the network's sim clock (orchestrator.network.clock_topic)
        self.diagnostics_topic = diagnostics_topic  # where the network's nodes report (heartbeats)
        self.run_dir = run_dir
        self.use_sim_time = use_sim_time
        self.max_restarts = max_restarts
        self.start_timeout_s = start_timeout_s
        self.watchdog_s = watchdog_s
        self.clock_rate = clock_rate  # the world's /clock rate; None: no world (jumps are not reported)
        self.env = node_env()
        self.procs: list[Supervised] = []
        self.quiet = quiet
        self.probe: GraphProbe | None = None
        self.failure: str | None = None
        self.finished = False
        self.interrupted = False  # set by the Ctrl-C handler; start-up stops waiting at once

    def start(self) -> None:
        transport = self.env.get("FASTDDS_BUILTIN_TRANSPORTS")
        if transport:  # the orchestrator's own participant on the nodes' transport too
            os.environ.setdefault("FASTDDS_BUILTIN_TRANSPORTS", transport)
        on_jump = (lambda j: log(j.describe())) if self.clock_rate is not None else None
        self.probe = GraphProbe(self.use_sim_time, self.clock_topic, self.diagnostics_topic,
                                rate=self.clock_rate or 1.0, watchdog_s=self.watchdog_s, on_jump=on_jump)
        for stage in sorted({s.stage for s in self.specs}):
            if self.interrupted:
                raise StartInterruptedError()
            started = []
            for spec in (s for s in self.specs if s.stage == stage):
                sup = Supervised(spec, self.run_dir, self.env, self.max_restarts, self.quiet)
                self.procs.append(sup)
                log(f"starting {spec.fqn} ({spec.package}/{spec.executable})")
                self._launch(sup)
                started.append(sup)
            for sup in started:
                self._wait_up(sup)

    def _launch(self, sup: Supervised) -> None:
        # watched from its first heartbeat
        self.probe.forget(sup.spec.fqn)  # type: ignore[union-attr]
        sup.start()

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
        sup.up = True
        log(f"{sup.spec.fqn} is up")

    def supervise_once(self) -> bool:
        """One pass: pending restarts, exits by the restart policy, restarted nodes coming up, silent
        nodes; False once the run is over (finished or failed). Never waits on a node."""
        now = time.monotonic()
        for sup in self.procs:
            if sup.stopping or sup.failed:
                continue
            if sup.restart_at_s is not None:
                if now >= sup.restart_at_s:
                    sup.restart_at_s = None
                    self._launch(sup)
                continue
            code = sup.poll()
            if code is None:
                self._check_up(sup, now)
                if sup.spec.recorder:
                    sup.record.note_lost(lost_from_values(self.probe.node_values(sup.spec.fqn)))  # type: ignore[union-attr]
            elif not self._on_exit(sup, code, now):
                return False
        self._watchdog()
        return True

    def _check_up(self, sup: Supervised, now: float) -> None:
        """A restarted node: say when it is in the graph again; kill it when it never comes (the next
        pass restarts it as a failure)."""
        if sup.up:
            return
        if self.probe.node_up(sup.spec.fqn):  # type: ignore[union-attr]
            sup.up = True
            log(f"{sup.spec.fqn} is up")
        elif now - sup.started_s > self.start_timeout_s:
            log(f"{sup.spec.fqn} did not come up within {self.start_timeout_s:.0f} s (log: {sup.log_path}); "
                "killing it")
            sup.kill()

    def _on_exit(self, sup: Supervised, code: int, now: float) -> bool:
        """Apply the restart policy to an exited node; False when the run is over."""
        spec = sup.spec
        sup.join_output(1.0)  # its last lines (a recorder's loss report) are read
        if spec.params.get("publish_clock"):  # the world (or the replay): its /clock starts again
            self.probe.clock_source_restarted()  # type: ignore[union-attr]
        if spec.recorder:
            sup.record.note_lost(lost_from_values(self.probe.node_values(spec.fqn)))  # type: ignore[union-attr]
        why = "was killed by the watchdog" if sup.watchdog_kill else f"exited with code {code}"
        action = exit_action(code, critical=spec.critical, ends_run=spec.ends_run, watchdog=sup.watchdog_kill,
                             restarts=sup.restarts, max_restarts=self.max_restarts)
        if action is Action.FINISH:
            sup.stopping = True
            log(f"{spec.fqn} finished")
            self.finished = True
            return False
        if action is Action.LEAVE:
            sup.failed = True
            sup.record.left = "exited cleanly"
            log(f"{spec.fqn} exited cleanly (code 0); not restarting it (a clean exit is a requested stop)")
            return True
        if action is Action.RESTART:
            delay = restart_delay_s(sup.restarts)
            sup.record.restarts.append("watchdog" if sup.watchdog_kill else f"exit {code}")
            log(f"{spec.fqn} {why}; restarting it ({sup.restarts}/{self.max_restarts})"
                + (f" in {delay:.0f} s" if delay else ""))
            sup.restart_at_s = now + delay
            return True
        sup.stopping = action is Action.FAIL
        sup.failed = True
        if spec.ends_run:
            self.failure = f"{spec.fqn} {why}"
            return False
        sup.record.left = "kept failing"
        log(f"{spec.fqn} {why} and was restarted {sup.restarts} times already; giving up on it"
            + ("" if spec.critical else "; the network goes on without it"))
        if action is Action.FAIL:
            self.failure = f"{spec.fqn} kept failing"
            return False
        return True

    def _watchdog(self) -> None:
        """Kill every running node silent past the deadline that is not merely starved of CPU; the next
        pass restarts it."""
        now = time.monotonic()
        running = {s.spec.fqn: s for s in self.procs
                   if s.up and not (s.stopping or s.failed or s.watchdog_kill) and s.poll() is None}
        for sup in running.values():
            sup.sample_sched(now)
        silent = dict(self.probe.silent(list(running)))  # type: ignore[union-attr]
        for fqn, sup in running.items():
            if fqn not in silent:
                sup.spared = False
        for fqn, silent_s in silent.items():
            sup = running[fqn]
            sched = sup.sched_since(now - silent_s)
            if sched is not None and starved(*sched, silent_s):
                if not sup.spared:
                    sup.spared = True
                    log(f"watchdog: {fqn} sent no heartbeat for {silent_s:.1f} s but is waiting for a CPU "
                        f"({sched[1]:.1f} s of it, load {os.getloadavg()[0]:.1f}): not restarting it")
                continue
            sup.watchdog_kill = True
            sup.record.watchdog_actions += 1
            log(f"watchdog: {fqn} is alive but sent no heartbeat on {self.diagnostics_topic} for "
                f"{silent_s:.1f} s (deadline {self.watchdog_s:.1f} s); killing it to restart it")
            sup.kill()

    def stop(self) -> None:
        for sup in reversed(self.procs):
            sup.stop()
        for sup in self.procs:
            sup.join_output()
            if sup.spec.recorder and self.probe is not None:
                sup.record.note_lost(lost_from_values(self.probe.node_values(sup.spec.fqn)))
        if self.probe is not None:
            self.probe.close()
        self.probe = None

    def jumps(self) -> list[ClockJump]:
        """The sim clock's jumps (with a world: a replay's clock seeks)."""
        if self.probe is None or self.clock_rate is None:
            return []
        return list(self.probe.clock.jumps)


def run_graph(specs: list[NodeSpec], args: argparse.Namespace, duration_s: float | None,
              use_sim_time: bool, label: str, clock_topic: str = "/clock",
              diagnostics_topic: str = "/diagnostics", clock_rate: float | None = None,
              cameras: dict[str, str] | None = None) -> int:
    """Start, supervise until `duration_s` of (sim) time has passed (from the first /clock, jumps not
    counted), the run's end or Ctrl-C; stop; print the summary; the exit code (orchestrator.liveness:
    EXIT_OK, EXIT_FAILED, EXIT_LOSSES).

    Every node's parameters are checked first (orchestrator.params: a ParamError before any node starts).
    cameras (camera id -> its ptz/state topic): drivers the run does not start (`live`): which are heard
    is logged (liveness.CameraHearing).
    """
    RunParams(args).apply(specs)
    placement = host_placement(specs, args)
    if placement is not None:
        specs = placement.mine
    run_dir = prepare_run_dir(getattr(args, "run_dir", None))
    open_run_log(run_dir)
    log(f"run directory (node logs, parameters): {run_dir}")
    if placement is not None:
        log(f"host {placement.host}: starting {', '.join(s.label for s in specs)}; the other hosts run "
            f"{', '.join(sorted(placement.others)) or 'nothing of this run'}")
    graph = Graph(specs, run_dir, use_sim_time, max_restarts=args.max_restarts, quiet=args.quiet,
                  clock_topic=clock_topic, diagnostics_topic=diagnostics_topic,
                  watchdog_s=getattr(args, "watchdog_s", WATCHDOG_S), clock_rate=clock_rate)
    interrupted = False

    def _sigint(signum, frame):
        nonlocal interrupted
        interrupted = True
        graph.interrupted = True

    old = signal.signal(signal.SIGINT, _sigint)
    signal.signal(signal.SIGTERM, _sigint)
    code = EXIT_OK
    jumps: list[ClockJump] = []
    try:
        graph.start()
        hearing = None
        if cameras and graph.probe is not None:
            graph.probe.watch_cameras(cameras)
            hearing = CameraHearing(list(cameras))
        watch = (HostWatch(placement.others, clock_source=placement.clock_source)
                 if placement is not None and placement.others else None)
        code = _supervise(graph, duration_s, use_sim_time, label, lambda: interrupted, hearing, watch)
        if interrupted:
            log("interrupted; stopping the graph")
    except StartInterruptedError:
        log("interrupted while starting; stopping the graph")
    except RuntimeError as exc:
        log(f"ERROR: {exc}")
        code = EXIT_FAILED
    finally:
        jumps = graph.jumps()
        graph.stop()
        signal.signal(signal.SIGINT, old)
    code = _report(graph, jumps, code)
    close_run_log()
    return code


def _supervise(graph: Graph, duration_s: float | None, use_sim_time: bool, label: str,
               interrupted: Callable[[], bool], hearing: CameraHearing | None = None,
               watch: HostWatch | None = None) -> int:
    """The supervision loop until the duration, the run's end or Ctrl-C; EXIT_OK or EXIT_FAILED. On a
    host whose sim clock comes from another host's node, the run also ends when that node leaves the
    graph (its host's run is over: this host may have counted less of the clock, e.g. across a link
    cut)."""
    progress = Progress(duration_s, label) if duration_s else None
    t_wall0 = time.monotonic()
    next_watch_s = 0.0
    while not interrupted():
        if not graph.supervise_once():
            return EXIT_OK if graph.finished and not graph.failure else EXIT_FAILED
        if watch is not None and graph.probe is not None and time.monotonic() >= next_watch_s:
            next_watch_s = time.monotonic() + 1.0  # the graph's node list: once a second is enough
            for line in watch.report(graph.probe.node_fqns(), time.monotonic()):
                log(f"{label}: {line}")
            if watch.clock_source_gone():
                log(f"{label}: {watch.clock_source}, the sim clock's source, left the graph: its host's run "
                    "is over; stopping")
                break
        if hearing is not None and graph.probe is not None:
            for cam, t_s in graph.probe.cameras_heard().items():
                hearing.heard(cam, t_s)
            for cam, reason in graph.probe.camera_faults().items():
                hearing.fault(cam, reason)
            for line in hearing.report(time.monotonic()):
                log(f"{label}: {line}")
        if progress is not None and duration_s:
            done = ((graph.probe.elapsed_s() or 0.0) if use_sim_time  # type: ignore[union-attr]
                    else time.monotonic() - t_wall0)
            progress.update(done)
            if done >= duration_s:
                progress.finish()
                log(f"{label}: reached {duration_s:.1f} s; stopping")
                break
        time.sleep(0.1)
    return EXIT_OK


def _report(graph: Graph, jumps: list[ClockJump], code: int) -> int:
    """The end-of-run summary; a run that lost anything but did not fail exits EXIT_LOSSES."""
    restarted = [f"{p.spec.fqn} x{p.restarts}" for p in graph.procs if p.restarts]
    if restarted:
        log("restarted during the run: " + ", ".join(restarted))
    lines, degraded = summary((p.record for p in graph.procs), jumps)
    for line in lines:
        log(f"summary: {line}")
    if graph.failure:
        log(f"FAILED: {graph.failure}")
    if code == EXIT_OK and degraded:
        code = EXIT_LOSSES
        log(f"exit code {code}: the run lost messages or had to restart nodes (summary above)")
    log("done" if code == EXIT_OK else f"exit code {code}")
    return code
