#!/usr/bin/env python3
"""Fault benchmark of the orchestrated graph (issue 15). Run by hand; prints figures.

  source scripts/env.sh && python bench/bench_faults.py [--faults world_kill,driver_stop] [--all]
  source scripts/env.sh && python bench/bench_faults.py --transports [--rounds 2]

Faults: each one on its own `./scripts/ptz record` run (default `exercise` at rate 1; the input cut on
`hallway`, which has no GPS, so cutting the cameras cuts every input) in a leased ROS domain, injected
once the graph has run --warm-s of sim time. Per fault: detected after (s, from the injection to the
first sign the graph noticed it), recovered after (s, to the first sign it works again) and messages
lost (the recorder's count in the run's summary). A fault whose handling is not on main yet prints
"n/a (not on main yet)" (--all measures it anyway):

  world_kill    SIGKILL the world: detected = the orchestrator sees it exit; recovered = /clock runs
                again; notes: the clock's jump across the restart, track ids kept
  driver_stop   SIGSTOP cam1's driver: detected = the watchdog's line; recovered = cam1/ptz/state again
  recorder_kill SIGKILL the recorder: detected = its exit; recovered = it is up and beating again
  tracker_flood one DetectionArray of 10,000 valid detections on cam1/detections: detected = a tracker
                rejection counted (or the watchdog restarting it); recovered = /tracks with confirmed
                tracks stamped after the flood
  slow_slew     a cam1 command at 1e-6 rad/s: detected = the driver's rejection; recovered = refused
  input_cut     SIGSTOP every driver for --cut-s: detected = every track coasting; recovered = a track
                confirmed again after the drivers resume

--transports: Fast DDS shared memory against UDPv4 on loopback under SIGKILL of each node type (hallway,
watchdog off so a freeze stays visible): per transport, kills, and the other nodes that stopped
beating (/diagnostics heartbeat) or publishing (ptz/state, /tracks) for more than --freeze-s within
--window-s of a kill.
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import math
import os
import re
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from orchestrated import Heartbeats, OrchestratedRun  # noqa: E402
from ptz_testing import Collector, RosHarness, wait_until  # noqa: E402

NA = "n/a (not on main yet)"


class Timed(Collector):
    """A Collector that also keeps each message's monotonic time of receipt."""

    def __init__(self) -> None:
        super().__init__()
        self.timed: list[tuple[float, Any]] = []

    def __call__(self, msg: Any) -> None:
        self.timed.append((time.monotonic(), msg))
        super().__call__(msg)

    def first_after(self, t_s: float, pred: Callable[[Any], bool] = lambda m: True) -> float | None:
        return next((t for t, m in list(self.timed) if t > t_s and pred(m)), None)

    def wait_after(self, t_s: float, timeout_s: float,
                   pred: Callable[[Any], bool] = lambda m: True) -> float | None:
        with contextlib.suppress(AssertionError):
            return wait_until(lambda: self.first_after(t_s, pred), timeout_s, "a message", poll_s=0.05)
        return None


class LogWatch:
    """The orchestrator's log lines with the monotonic time each was first seen."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.lines: list[tuple[float, str]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, daemon=True)
        self._thread.start()

    def _poll(self) -> None:
        seen = 0
        while not self._stop.is_set():
            with contextlib.suppress(OSError):
                lines = self.path.read_text(errors="replace").splitlines()
                now = time.monotonic()
                self.lines += [(now, line) for line in lines[seen:]]
                seen = len(lines)
            time.sleep(0.05)

    def wait(self, pattern: str, after_s: float, timeout_s: float) -> float | None:
        rx = re.compile(pattern)

        def hit() -> float | None:
            return next((t for t, line in list(self.lines) if t >= after_s and rx.search(line)), None)

        with contextlib.suppress(AssertionError):
            return wait_until(hit, timeout_s, pattern, poll_s=0.05)
        return None

    def close(self) -> None:
        self._stop.set()


@dataclass
class Row:
    fault: str
    detected_s: float | None = None
    recovered_s: float | None = None
    lost: str = ""
    note: str = ""


def sim_s(stamp: Any) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


@dataclass
class Graph:
    run: OrchestratedRun
    log: LogWatch
    node: Any
    beats: Heartbeats
    ros: RosHarness


@contextlib.contextmanager
def graph(ros: RosHarness, work: Path, name: str, scenario: str, rate: float, *extra: str) -> Iterator[Graph]:
    """`ptz record` of `scenario` in the bench's domain, its log watched; always stopped."""
    run = OrchestratedRun(ros.env, work, "record", str(work / f"{name}_bag"), "--scenario", scenario,
                          "--rate", str(rate), "--duration", "3600", "--quiet", *extra, name=name)
    log = LogWatch(run.log_path)
    try:
        node = ros.make_node(f"bench_{name}")
        yield Graph(run, log, node, Heartbeats(node), ros)
    finally:
        log.close()
        run.close()


def warm(g: Graph, warm_s: float) -> Timed:
    """Wait until the graph is up and its sim clock has run `warm_s`; the /clock collector."""
    from rosgraph_msgs.msg import Clock

    clock = Timed()
    g.node.create_subscription(Clock, "/clock", clock, 10)
    g.run.wait_for("/world is up", 300.0)
    first = sim_s(clock.wait_for(1, 60.0)[0].clock)
    clock.wait_for(1, 60.0 + 3 * warm_s, predicate=lambda m: sim_s(m.clock) >= first + warm_s)
    return clock


def lost(g: Graph) -> str:
    """The messages lost in the run's summary (after stopping it)."""
    g.run.interrupt(180.0)
    m = re.search(r"summary: messages lost: (\S+)", g.run.text())
    return m.group(1) if m else "?"


def since(t0: float, t: float | None) -> float | None:
    return None if t is None else t - t0


# ------------------------------------------------------------------------------------------ the faults
def fault_world_kill(ros: RosHarness, work: Path, args: argparse.Namespace) -> Row:
    from ptz_msgs.msg import Track, TrackArray

    with graph(ros, work, "world_kill", args.scenario, args.rate) as g:
        tracks = Timed()
        g.node.create_subscription(TrackArray, "/tracks", tracks, 10)
        clock = warm(g, args.warm_s)
        ids_before = {t.id for t in tracks.messages[-1].tracks if t.status == Track.STATUS_CONFIRMED}
        last = sim_s(clock.messages[-1].clock)
        t0 = time.monotonic()
        os.kill(g.run.pid("/world"), signal.SIGKILL)
        detected = g.log.wait(r"/world exited with code -9", t0, 60.0)
        up = g.log.wait(r"/world is up", t0, 120.0) or t0
        first_new = clock.wait_after(up, 60.0)
        jump, running = None, None
        if first_new is not None:
            base = next(sim_s(m.clock) for t, m in list(clock.timed) if t >= first_new)
            jump = base - last
            running = clock.wait_after(first_new, 60.0, lambda m: sim_s(m.clock) > base)
        recovered = since(t0, running)
        with contextlib.suppress(AssertionError):
            tracks.wait_for(len(tracks.messages) + (10 * 5), 60.0)
        ids_after = {t.id for t in tracks.messages[-1].tracks if t.status == Track.STATUS_CONFIRMED}
        note = (f"clock jump {jump:+.1f} s across the restart; " if jump is not None else "") + \
            f"confirmed track ids kept {len(ids_before & ids_after)}/{len(ids_before)}"
        return Row("world_kill", since(t0, detected), recovered, lost(g), note)


def fault_driver_stop(ros: RosHarness, work: Path, args: argparse.Namespace) -> Row:
    from ptz_msgs.msg import PtzState

    with graph(ros, work, "driver_stop", args.scenario, args.rate, "--watchdog-s", str(args.watchdog_s)) as g:
        states = Timed()
        g.node.create_subscription(PtzState, "/cam1/ptz/state", states, 10)
        warm(g, args.warm_s)
        pid = g.run.pid("/cam1/driver")
        t0 = time.monotonic()
        os.kill(pid, signal.SIGSTOP)
        detected = g.log.wait(r"watchdog: /cam1/driver", t0, 120.0)
        recovered = states.wait_after(detected or t0, 120.0) if detected else None
        return Row("driver_stop", since(t0, detected), since(t0, recovered), lost(g),
                   f"watchdog deadline {args.watchdog_s:g} s")


def fault_recorder_kill(ros: RosHarness, work: Path, args: argparse.Namespace) -> Row:
    with graph(ros, work, "recorder_kill", args.scenario, args.rate) as g:
        warm(g, args.warm_s)
        t0 = time.monotonic()
        os.kill(g.run.pid("/record"), signal.SIGKILL)
        detected = g.log.wait(r"/record exited with code -9", t0, 60.0)
        up = g.log.wait(r"/record is up", t0, 60.0)
        recovered = None
        if up is not None:
            with contextlib.suppress(AssertionError):
                g.beats.wait_beating(["/record"], up, 1, 30.0)
                recovered = time.monotonic()
        note = "" if recovered else "not recovered: " + ("given up on" if "/record (kept failing)" in
                                                          g.run.text() else "restarts failed")
        return Row("recorder_kill", since(t0, detected), since(t0, recovered), lost(g), note)


def _flood(g: Graph, n: int) -> float:
    """Publish one DetectionArray of `n` valid detections from cam1 (its latest state and size); its stamp."""
    import numpy as np
    from sensor_msgs.msg import CameraInfo

    from ptz_msgs.msg import Detection, DetectionArray, PtzState

    state, info = Timed(), Timed()
    g.node.create_subscription(PtzState, "/cam1/ptz/state", state, 10)
    g.node.create_subscription(CameraInfo, "/cam1/camera_info", info, 10)
    st = state.wait_for(1, 30.0)[-1]
    ci = info.wait_for(1, 30.0)[-1]
    pub = g.node.create_publisher(DetectionArray, "/cam1/detections", 10)
    g.ros.wait_for_subscribers(pub, 1, 30.0)
    rng = np.random.default_rng(0)
    msg = DetectionArray(camera_id="cam1", ptz=st.current, width_px=ci.width, height_px=ci.height,
                         frame_index=10**9)
    msg.header.stamp = state.messages[-1].header.stamp
    msg.header.frame_id = "cam1_optical"
    msg.detections = [Detection(u_px=float(u), v_px=float(v), covariance_px2=[4.0, 0.0, 0.0, 4.0],
                                height_px=80.0, width_px=30.0, confidence=0.9)
                      for u, v in zip(rng.uniform(1, ci.width - 1, n), rng.uniform(1, ci.height - 1, n),
                                      strict=True)]
    pub.publish(msg)
    return sim_s(msg.header.stamp)


def _rejections(values: dict[str, str]) -> int:
    return sum(int(float(v)) for k, v in values.items() if k.startswith("rejected."))


def fault_tracker_flood(ros: RosHarness, work: Path, args: argparse.Namespace) -> Row:
    from diagnostic_msgs.msg import DiagnosticArray

    from ptz_msgs.msg import Track, TrackArray

    with graph(ros, work, "tracker_flood", args.scenario, args.rate) as g:
        tracks, diags = Timed(), Timed()
        g.node.create_subscription(TrackArray, "/tracks", tracks, 10)
        g.node.create_subscription(DiagnosticArray, "/diagnostics", diags, 100)
        warm(g, args.warm_s)

        def tracker_rejections(m: Any) -> int:
            return max((_rejections({kv.key: kv.value for kv in s.values}) for s in m.status
                        if s.name == "/tracker"), default=-1)

        before = max(tracker_rejections(m) for m in diags.messages)
        t0 = time.monotonic()
        stamp_s = _flood(g, 10_000)
        counted = diags.wait_after(t0, 60.0, lambda m: tracker_rejections(m) > before)
        watchdog = g.log.wait(r"watchdog: /tracker", t0, 1.0 if counted else 60.0)
        detected = min((t for t in (counted, watchdog) if t is not None), default=None)
        recovered = tracks.wait_after(t0, 120.0, lambda m: sim_s(m.header.stamp) > stamp_s + 0.5 and any(
            t.status == Track.STATUS_CONFIRMED for t in m.tracks))
        note = "restarted by the watchdog" if watchdog else ""
        if counted:
            def last_values(ms: list[Any]) -> dict[str, str]:
                return next(({kv.key: kv.value for kv in s.values} for m in reversed(ms) for s in m.status
                             if s.name == "/tracker"), {})

            old, new = last_values([m for t, m in diags.timed if t <= t0]), last_values(diags.messages)
            grown = sorted(k for k, v in new.items() if k.startswith("rejected.") and v != old.get(k, "0"))
            note = f"counted {', '.join(grown)}"
        return Row("tracker_flood", since(t0, detected), since(t0, recovered), lost(g), note)


def fault_slow_slew(ros: RosHarness, work: Path, args: argparse.Namespace) -> Row:
    from diagnostic_msgs.msg import DiagnosticArray

    from ptz_msgs.msg import PtzCommand, PtzState

    with graph(ros, work, "slow_slew", args.scenario, args.rate) as g:
        states, diags = Timed(), Timed()
        g.node.create_subscription(PtzState, "/cam1/ptz/state", states, 10)
        g.node.create_subscription(DiagnosticArray, "/diagnostics", diags, 100)
        warm(g, args.warm_s)

        def driver_rejections(m: Any) -> int:
            return max((_rejections({kv.key: kv.value for kv in s.values}) for s in m.status
                        if s.name == "/cam1/driver"), default=-1)

        before = max(driver_rejections(m) for m in diags.messages)
        st = states.messages[-1]
        cmd = PtzCommand(camera_id="cam1", goal=st.current, pan_speed_rad_s=1e-6, tilt_speed_rad_s=1e-6,
                         zoom_speed_per_s=1e-6)
        cmd.goal.pan_rad = st.current.pan_rad + 0.5
        cmd.header.stamp = st.header.stamp
        pub = g.node.create_publisher(PtzCommand, "/cam1/ptz/command", 10)
        g.ros.wait_for_subscribers(pub, 1, 30.0)
        t0 = time.monotonic()
        pub.publish(cmd)
        detected = diags.wait_after(t0, 30.0, lambda m: driver_rejections(m) > before)
        stuck = states.wait_after(t0, 10.0, lambda m: m.mode == PtzState.MODE_TRANSITIONING
                                  and m.time_to_goal_s > 3600.0)
        recovered = detected if not stuck else None
        note = "refused" if detected else ("accepted: time to goal > 1 h" if stuck else "")
        return Row("slow_slew", since(t0, detected), since(t0, recovered), lost(g), note)


def fault_input_cut(ros: RosHarness, work: Path, args: argparse.Namespace) -> Row:
    from ptz_msgs.msg import Track, TrackArray

    with graph(ros, work, "input_cut", "hallway", args.rate, "--watchdog-s", "0") as g:
        tracks = Timed()
        g.node.create_subscription(TrackArray, "/tracks", tracks, 10)
        warm(g, min(args.warm_s, 4.0))  # hallway lasts 14 s: the cut ends with people in view
        drivers = [pid for fqn, pid in g.run.pids().items() if fqn.endswith("/driver")]
        t0 = time.monotonic()
        for pid in drivers:
            os.kill(pid, signal.SIGSTOP)
        time.sleep(args.cut_s)
        t_resume = time.monotonic()
        for pid in drivers:
            os.kill(pid, signal.SIGCONT)
        coasting = tracks.first_after(t0, lambda m: bool(m.tracks) and all(
            t.status == Track.STATUS_COASTING for t in m.tracks))
        deleted = tracks.first_after(t0, lambda m: not m.tracks)
        coasting, deleted = (t if t is not None and t < t_resume else None for t in (coasting, deleted))
        recovered = tracks.wait_after(t_resume, 120.0, lambda m: any(
            t.status == Track.STATUS_CONFIRMED for t in m.tracks))
        note = (f"cut {args.cut_s:g} s; deleted after {deleted - t0:.1f} s" if deleted else
                f"cut {args.cut_s:g} s; tracks not deleted during the cut") + "; recovered from the cut's end"
        return Row("input_cut", since(t0, coasting), since(t_resume, recovered), lost(g), note)


FAULTS: dict[str, Callable[[RosHarness, Path, argparse.Namespace], Row]] = {
    "world_kill": fault_world_kill, "driver_stop": fault_driver_stop, "recorder_kill": fault_recorder_kill,
    "tracker_flood": fault_tracker_flood, "slow_slew": fault_slow_slew, "input_cut": fault_input_cut}


def on_main() -> dict[str, bool]:
    """Which faults' handling the code base has (the others print NA unless --all)."""
    from ptz_core.parameters import load_schema
    from ptz_tracking.tracker import Tracker

    def has(package: str, node: str, pattern: str) -> bool:
        return any(re.search(pattern, name) for name in load_schema(package, node).names())

    return {"world_kill": True, "driver_stop": True, "recorder_kill": True,
            "tracker_flood": has("ptz_tracking", "tracker", r"max_detections"),
            "slow_slew": has("ptz_sim", "camera_driver", r"min_.*speed"),
            "input_cut": hasattr(Tracker, "advance_to")}  # coasting and deletion on the tracker's clock


def fmt(x: float | None) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.1f}"


def run_faults(args: argparse.Namespace) -> None:
    names = args.faults.split(",") if args.faults else list(FAULTS)
    available = on_main()
    rows: list[Row | str] = []
    with tempfile.TemporaryDirectory(prefix="bench_faults_") as tmp:
        for name in names:
            if not (args.all or available[name]):
                rows.append(name)
                continue
            ros = RosHarness(Path(tmp))
            try:
                row = FAULTS[name](ros, Path(tmp), args)
            finally:
                ros.shutdown()
            print(f"{row.fault}: detected {fmt(row.detected_s)} s, recovered {fmt(row.recovered_s)} s, "
                  f"lost {row.lost}; {row.note}", flush=True)
            rows.append(row)
    print(f"\n{args.scenario} (input_cut: hallway) at rate {args.rate:g}, {os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.1f}\n")
    print("| fault | detected after (s) | recovered after (s) | messages lost | notes |")
    print("|---|---|---|---|---|")
    for r in rows:
        if isinstance(r, str):
            print(f"| {r} | {NA} | {NA} | {NA} | |")
        else:
            print(f"| {r.fault} | {fmt(r.detected_s)} | {fmt(r.recovered_s)} | {r.lost} | {r.note} |")


# -------------------------------------------------------------------------------- transport comparison
_RANGE, _BUILTIN = "ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTDDS_BUILTIN_TRANSPORTS"
TRANSPORTS = {  # name -> the nodes' environment
    "shm+udp (LOCALHOST range)": {_RANGE: "LOCALHOST", _BUILTIN: "DEFAULT"},
    "shm+udp (SUBNET, DEFAULT)": {_RANGE: "SUBNET", _BUILTIN: "DEFAULT"},
    "udp only (SUBNET, UDPv4)": {_RANGE: "SUBNET", _BUILTIN: "UDPv4"},
}
KILL_ORDER = ("/cam1/driver", "/camera_tf", "/tracker", "/planner", "/world", "/record")


def _gap(times: list[float], t0: float, t1: float) -> float:
    """The longest time without a message in [t0, t1]."""
    pts = [t0, *sorted(t for t in times if t0 < t < t1), t1]
    return max(b - a for a, b in itertools.pairwise(pts))


def transport_round(ros: RosHarness, work: Path, name: str, args: argparse.Namespace) -> list[str]:
    """One graph on `name`'s transport; every node type killed in turn; the freezes seen."""
    from ptz_msgs.msg import PtzState, TrackArray

    ros.env.update(TRANSPORTS[name])
    work.mkdir(parents=True, exist_ok=True)
    freezes: list[str] = []
    tag = re.sub(r"\W+", "_", name)
    with graph(ros, work, tag, "hallway", 1.0, "--watchdog-s", "0") as g:
        topics: dict[str, Timed] = {}
        for cam in ("cam1", "cam2", "cam3", "cam4"):
            topics[f"/{cam}/driver"] = Timed()
            g.node.create_subscription(PtzState, f"/{cam}/ptz/state", topics[f"/{cam}/driver"], 10)
        topics["/tracker"] = Timed()
        g.node.create_subscription(TrackArray, "/tracks", topics["/tracker"], 10)
        warm(g, 3.0)
        nodes = [*(f"/cam{i}/driver" for i in range(1, 5)), "/camera_tf", "/tracker", "/planner", "/world",
                 "/record"]
        g.beats.wait_beating(nodes, 0.0, 2, 60.0)
        for fqn in args.kill_order.split(","):
            pid = g.run.pids().get(fqn)
            if pid is None:  # a recorder given up on
                continue
            before = g.run.pids()
            t0 = time.monotonic()
            os.kill(pid, signal.SIGKILL)
            time.sleep(args.window_s)  # what the other nodes do meanwhile
            t1 = time.monotonic()
            after = g.run.pids()  # the others that ran throughout (not one given up on)
            for other in (n for n in nodes if n != fqn and before.get(n) == after.get(n) is not None):
                beats = [t for t, _ in g.beats.beats.get(other, [])]
                if _gap(beats, t0, t1) > args.freeze_s:
                    freezes.append(f"{other} heartbeat after killing {fqn}")
                if other in topics and fqn != "/world" and _gap([t for t, _ in topics[other].timed], t0, t1) \
                        > args.freeze_s:
                    freezes.append(f"{other} topic after killing {fqn}")
            g.log.wait(rf"{re.escape(fqn)} is up|{re.escape(fqn)} .*giving up", t0, 120.0)
            with contextlib.suppress(AssertionError):
                g.beats.wait_beating([fqn], time.monotonic(), 2, 30.0)
    return freezes


def run_transports(args: argparse.Namespace) -> None:
    results: dict[str, tuple[int, list[str]]] = {}
    with tempfile.TemporaryDirectory(prefix="bench_transports_") as tmp:
        for name in (n for n in TRANSPORTS if not args.only or n in args.only.split(",")):
            kills, freezes = 0, []
            for r in range(args.rounds):
                ros = RosHarness(Path(tmp))
                try:
                    freezes += transport_round(ros, Path(tmp) / f"r{r}", name, args)
                finally:
                    ros.shutdown()
                kills += len(args.kill_order.split(","))
            results[name] = (kills, freezes)
            print(f"{name}: {kills} kills, {len(freezes)} freezes {freezes}", flush=True)
    print(f"\nSIGKILL of each node type in turn (hallway, rate 1, watchdog off), {args.rounds} round(s); "
          f"a freeze: another node silent > {args.freeze_s:g} s within {args.window_s:g} s of a kill\n")
    print("| transport | kills | freezes |")
    print("|---|---|---|")
    for name, (kills, freezes) in results.items():
        print(f"| {name} | {kills} | {len(freezes)}{': ' + '; '.join(freezes) if freezes else ''} |")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--faults", help=f"comma-separated, of {', '.join(FAULTS)} (default: all)")
    p.add_argument("--all", action="store_true", help="measure faults whose handling is not on main too")
    p.add_argument("--scenario", default="exercise")
    p.add_argument("--rate", type=float, default=1.0)
    p.add_argument("--warm-s", type=float, default=10.0, help="sim time run before the fault")
    p.add_argument("--watchdog-s", type=float, default=10.0, help="the run's --watchdog-s (driver_stop)")
    p.add_argument("--cut-s", type=float, default=6.0,
                   help="input_cut: how long the drivers stay stopped (hallway: delete_after_s 3 s)")
    p.add_argument("--transports", action="store_true", help="compare the DDS transports under SIGKILL")
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--kill-order", default=",".join(KILL_ORDER),
                   help="--transports: the nodes killed in turn in each round")
    p.add_argument("--only", help="--transports: comma-separated names of TRANSPORTS to run")
    p.add_argument("--window-s", type=float, default=10.0)
    p.add_argument("--freeze-s", type=float, default=5.0)
    args = p.parse_args()
    if args.transports:
        run_transports(args)
    else:
        run_faults(args)


if __name__ == "__main__":
    main()
