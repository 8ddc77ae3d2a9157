#!/usr/bin/env python3
"""Benchmark of the Foxglove view's cost to the graph. Run by hand; prints figures, asserts nothing.

The whole `exercise` graph (`./scripts/ptz sim`, rate 1) runs several times, alternately without and
with `--view` (and a Foxglove-protocol client subscribed to every channel, reading all of it), each
run recording /tracks and /plan. Side by side in one run of this script:

- tracker latency: how late each TrackArray reached the recorder after its grid stamp (bag log time -
  header stamp, both on the sim clock), the tracker falling behind when it is short of CPU;
- planner cycle time: the planner's own compute_time_s of each /plan.

    source scripts/env.sh && python bench/bench_view.py [--pairs 2] [--duration 40]
"""

from __future__ import annotations

import argparse
import os
import resource
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the tests' Foxglove client

from foxglove_client import FoxgloveClient  # noqa: E402
from ptz_bag import open_bag, ptz_typestore  # noqa: E402


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _cpu_s(ppid: int, names: tuple[str, ...]) -> dict[str, float]:
    """CPU seconds (user + system) so far of the children of `ppid` whose command names one of `names`."""
    tick = os.sysconf("SC_CLK_TCK")
    out: dict[str, float] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            if int(stat[1]) != ppid:
                continue
            cmd = (entry / "cmdline").read_bytes().decode(errors="replace")
        except (OSError, ValueError, IndexError):
            continue
        for n in names:
            if n in cmd:
                out[n] = out.get(n, 0.0) + (int(stat[11]) + int(stat[12])) / tick
    return out


NODES = ("tracker_node", "planner_node", "view_node")


def run(
    tmp: Path, label: str, duration_s: float, view: bool, env: dict[str, str], client_niceness: int = 0
) -> tuple[np.ndarray, np.ndarray, int, dict[str, float], float]:
    """One graph run; (tracker latencies ms, planner cycle times ms, messages the client received, CPU
    seconds per node and of this process (the client), wall seconds the graph ran)."""
    own0 = resource.getrusage(resource.RUSAGE_SELF)
    bag = tmp / label
    port = free_port()
    cmd = [
        sys.executable,
        str(ROOT / "scripts" / "ptz_network.py"),
        "sim",
        "--quiet",
        "--duration",
        str(duration_s),
        "--record",
        str(bag),
        "--topics",
        "/tracks",
        "/plan",
        "--run-dir",
        str(tmp / f"{label}_run"),
    ]
    if view:
        cmd += ["--view", "--view-port", str(port)]
    with open(tmp / f"{label}.log", "w") as log:
        proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
        client = None
        while view and client is None and proc.poll() is None:
            try:
                client = FoxgloveClient(f"ws://127.0.0.1:{port}")
            except OSError:
                time.sleep(0.5)
        if client is not None and client.thread_id is not None and client_niceness > 0:
            os.setpriority(os.PRIO_PROCESS, client.thread_id, client_niceness)
        cpu: dict[str, float] = {}
        t_up: float | None = None
        while proc.poll() is None:  # the nodes' CPU time, read until they stop
            now = _cpu_s(proc.pid, NODES)
            if len(now) >= 2 and t_up is None:
                t_up = time.monotonic()
            cpu = {k: max(v, cpu.get(k, 0.0)) for k, v in now.items()} | {
                k: v for k, v in cpu.items() if k not in now
            }
            time.sleep(0.5)
        wall_s = time.monotonic() - t_up if t_up is not None else float("nan")
    own1 = resource.getrusage(resource.RUSAGE_SELF)
    cpu["client (bench process)"] = own1.ru_utime + own1.ru_stime - own0.ru_utime - own0.ru_stime
    received = len(client.messages) if client is not None else 0
    if client is not None:
        client.close()
    store = ptz_typestore()
    lat, cyc = [], []
    with open_bag(bag) as b:
        names = {t.index: (t.name, t.type) for t in b.topics}
        for ti, t_ns, raw in b.messages():
            name, msgtype = names[ti]
            msg = store.deserialize_cdr(raw, msgtype)
            if name == "/tracks":
                lat.append((t_ns - (msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)) * 1e-6)
            elif name == "/plan":
                cyc.append(msg.compute_time_s * 1e3)
    return np.array(lat), np.array(cyc), received, cpu, wall_s


def summary(x: np.ndarray) -> str:
    return f"median {np.median(x):7.1f}  p90 {np.percentile(x, 90):7.1f}  mean {x.mean():7.1f}  (n={len(x)})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=int, default=2, help="runs without and with the view, alternating")
    ap.add_argument("--duration", type=float, default=40.0, help="sim seconds per run")
    ap.add_argument("--client-niceness", type=int, default=0,
                    help="niceness of the client's reading thread (it stands in for a Foxglove app, which "
                    "usually runs on another machine; 0 = unchanged)")
    args = ap.parse_args()
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=os.environ.get("PTZ_BENCH_DOMAIN", "97"),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    out: dict[bool, list[tuple[np.ndarray, np.ndarray]]] = {False: [], True: []}
    cpus: dict[bool, list[dict[str, float]]] = {False: [], True: []}
    with tempfile.TemporaryDirectory(prefix="bench_view_") as d:
        for k in range(args.pairs):
            for view in (False, True) if k % 2 == 0 else (True, False):
                label = f"{'view' if view else 'plain'}{k}"
                lat, cyc, got, cpu, wall_s = run(Path(d), label, args.duration, view, env,
                                                 args.client_niceness)
                out[view].append((lat, cyc))
                cpus[view].append({k: v / wall_s for k, v in cpu.items()})
                extra = f", client received {got} messages" if view else ""
                extra += ", CPU (cores) " + ", ".join(f"{k} {v / wall_s:.2f}" for k, v in sorted(cpu.items()))
                print(
                    f"[{label}] tracker latency median {np.median(lat):.1f} ms, planner cycle median "
                    f"{np.median(cyc):.1f} ms{extra}",
                    flush=True,
                )
    print(f"\nexercise, {args.pairs} x 2 runs of {args.duration:.0f} s sim time at rate 1, side by side:")
    for what, i in (
        ("tracker latency, ms (recorder log time - grid stamp)", 0),
        ("planner cycle time, ms", 1),
    ):
        print(what)
        base = np.concatenate([r[i] for r in out[False]])
        view = np.concatenate([r[i] for r in out[True]])
        print(f"  without view: {summary(base)}")
        print(f"  with view:    {summary(view)}")
        print(
            f"  change of the median: {100 * (np.median(view) / np.median(base) - 1):+.1f} %, of the mean: "
            f"{100 * (view.mean() / base.mean() - 1):+.1f} %"
        )
    print("CPU per node, cores (CPU seconds / wall seconds from the nodes' start to the run's end):")
    for with_view in (False, True):
        names = sorted({n for c in cpus[with_view] for n in c})
        per = ", ".join(f"{n} {np.mean([c.get(n, 0.0) for c in cpus[with_view]]):.2f}" for n in names)
        print(f"  {'with view:   ' if with_view else 'without view:'} {per}")
    print(f"load average at the end: {os.getloadavg()[0]:.1f} (other work on the machine adds noise)")


if __name__ == "__main__":
    main()
