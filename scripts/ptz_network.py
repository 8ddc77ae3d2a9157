#!/usr/bin/env python3
"""ptz-network orchestration: start the node graph, supervise it, record, replay and evaluate.

There is no `ros2 launch` in a PyPI install of Jazzy, so this script is the user's entry point:

    ./scripts/ptz sim [--scenario exercise] [--rate 4] [--duration S] [--policy selective]
    ./scripts/ptz live --scenario my_network.yaml          # real cameras (its devices:), tracker, planner
    ./scripts/ptz record --out runs/bag1 [--topics ...] sim ...
    ./scripts/ptz replay BAG [--rate 1] [--with-planner]
    ./scripts/ptz sim --namespace a ... & ./scripts/ptz sim --namespace b ...   # two networks, one domain
    ./scripts/ptz eval [--scenario exercise] [--policies static,selective] [--out runs/eval]
    ./scripts/ptz eval --seeds 0-9 | --suite [--jobs N | --cluster tcp://HOST:PORT]
    ./scripts/ptz sim --view                                # ... with the Foxglove view on ws://127.0.0.1:8765
    ./scripts/ptz view --bag BAG --export out.mcap          # a bag's view as an MCAP for Foxglove
    ./scripts/ptz run PACKAGE EXECUTABLE [--ros-args ...]   # one node, like `ros2 run`
    ./scripts/ptz bag info BAG | ./scripts/ptz bag reindex BAG   # what a bag holds; finish a killed one

Nodes start in dependency order, each waited for until it is in the ROS graph; every node gets
its parameters as `--ros-args --params-file` (the package's config YAML, then a generated file of
this run's settings, then the user's `--params-file`s), log lines are prefixed with the node name,
a node that dies is restarted a bounded number of times (and the script says so), Ctrl-C stops
everything cleanly, and the exit code is non-zero when the run failed.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from orchestrator.compose import compose, recorder_spec, replay_spec, scenario_info, view_spec
from orchestrator.devices import device_specs
from orchestrator.graph import WATCHDOG_S, run_graph
from orchestrator.hosts import HostsError
from orchestrator.network import (
    BagPathError,
    apply_network,
    bag_namespace,
    check_bag,
    clock_topic,
    network_namespace,
    recorded_run,
)
from orchestrator.params import ParamError, check_node_args
from orchestrator.supervision import NodeSpec, executable_path, prepare_run_dir
from orchestrator.view import export_args, view_opts, view_parser
from ptz_core.names import in_namespace
from ptz_core.scenario import DEFAULT_SCENARIO, ScenarioError


def _run(specs: list[NodeSpec], args: argparse.Namespace, namespace: str, duration_s: float | None,
         use_sim_time: bool, label: str, clock_rate: float | None = None,
         cameras: list[str] | None = None) -> int:
    """Every node into the run's namespace (with the remaps), then run the graph (its heartbeats on the
    network's diagnostics; clock_rate: the world's, whose /clock jumps are reported)."""
    apply_network(specs, args, namespace)
    if namespace != "/":
        label = f"{label} in {namespace}"
    return run_graph(specs, args, duration_s, use_sim_time=use_sim_time, label=label,
                     clock_topic=clock_topic(namespace),
                     diagnostics_topic=in_namespace(namespace, "diagnostics"), clock_rate=clock_rate,
                     cameras={c: in_namespace(namespace, f"{c}/ptz/state") for c in cameras or []})


def cmd_sim(args: argparse.Namespace) -> int:
    """`ptz sim`: the whole simulated graph (and a recorder) for the scenario's duration."""
    _, duration = scenario_info(args.scenario, args.seed)
    duration = args.duration or duration
    namespace = network_namespace(args)
    specs = compose(args, with_sim=True)
    if args.record:
        specs.append(recorder_spec(args, namespace))
    return _run(specs, args, namespace, duration, use_sim_time=args.rate > 0, label=f"sim {args.scenario}",
                clock_rate=args.rate if args.rate > 0 else None)


def cmd_live(args: argparse.Namespace) -> int:
    """`ptz live`: tracker and planner, and a driver and detection adapter per device of the network
    file (orchestrator.devices), until --duration or Ctrl-C."""
    namespace = network_namespace(args)
    specs = compose(args, with_sim=False)
    cameras, _ = scenario_info(args.scenario, args.seed)
    specs += device_specs(args, cameras)  # the network file's real cameras: a driver and an adapter each
    if args.record:
        specs.append(recorder_spec(args, namespace))
    return _run(specs, args, namespace, args.duration, use_sim_time=False, label="live", cameras=cameras)


def cmd_record(args: argparse.Namespace) -> int:
    """`ptz record BAG`: `sim` (or `live`) with a recorder writing BAG."""
    args.record = args.bag_dir
    return cmd_live(args) if args.live else cmd_sim(args)


def cmd_replay(args: argparse.Namespace) -> int:
    """`ptz replay BAG`: the bag on its own clock into a re-run tracker (and planner), in --namespace
    (default: the namespace the bag was recorded in)."""
    args.rate_sim = True
    recorded = bag_namespace(args.bag)
    if args.scenario is None or args.seed is None:  # the bag says what was run
        data = recorded_run(args.bag)
        for key, value in (("scenario", data.get("scenario") or DEFAULT_SCENARIO),
                           ("seed", int(data["seed"]) if data.get("seed", "").isdigit() else 0)):
            if getattr(args, key) is None:
                setattr(args, key, value)
                print(f"[ptz] replay: {key} {value!r}"
                      f"{' (from the bag)' if key in data else ' (the bag does not say; the default)'}",
                      flush=True)
    namespace = network_namespace(args) if args.namespace else recorded
    specs = [replay_spec(args, namespace, recorded)]
    specs += compose(args, with_sim=False, with_planner=args.with_planner)
    if args.record:  # e.g. the re-run tracker's /tracks, to compare with the recorded ones
        specs.append(recorder_spec(args, namespace))
    for s in specs[1:]:
        s.params["use_sim_time"] = True
    return _run(specs, args, namespace, None, use_sim_time=True, label="replay")


def cmd_view(args: argparse.Namespace) -> int:
    """`ptz view`: the view node alone, against a network already running (in --namespace), until Ctrl-C
    or --duration; with --bag, the bag's view written to --export (ptz_view.export)."""
    if args.bag or args.export:
        from ptz_view.export import main as export_main  # the bag stack loads only for an export

        return export_main(export_args(args))
    args.scenario = args.scenario or "exercise"
    return _run([view_spec(args, args.sim_time)], args, network_namespace(args), args.duration,
                use_sim_time=args.sim_time, label="view")


def cmd_run(args: argparse.Namespace) -> int:
    """`ptz run PACKAGE EXECUTABLE`: become that node (as `ros2 run`), its -p / --params-file values
    checked against its schema first."""
    path = executable_path(args.package, args.executable)
    check_node_args(args.package, args.executable, args.node_args)
    os.execv(str(path), [str(path), *args.node_args])
    return 1  # not reached


def cmd_eval(args: argparse.Namespace) -> int:
    """`ptz eval`: the in-process evaluation (ptz_eval.cli) of each policy."""
    from ptz_eval.cli import main as eval_main  # the evaluation stack loads only for `ptz eval`

    forwarded = ["--scenario", args.scenario, "--seed", str(args.seed)]
    for flag, value in (("--out", args.out), ("--policies", args.policies), ("--duration", args.duration),
                        ("--seeds", args.seeds), ("--scenarios", args.scenarios), ("--jobs", args.jobs),
                        ("--cluster", args.cluster)):
        if value:
            forwarded += [flag, str(value)]
    return eval_main(forwarded + (["--suite"] if args.suite else []))


def cmd_bag(args: argparse.Namespace) -> int:
    """`ptz bag info BAG` (topics, counts, duration, whether finished) and `ptz bag reindex BAG`
    (give an unfinished bag its MCAP summaries and metadata.yaml back), over ptz_bag.repair."""
    # the bag stack (rosbags, mcap) loads only for `ptz bag`, not for every `ptz` command
    from ptz_bag.errors import BagError
    from ptz_bag.repair import describe, format_summary, reindex  # (same: only for `ptz bag`)

    try:
        if args.action == "info":
            summary = describe(args.bag)
            print(format_summary(summary))
            return 1 if summary.problems else 0
        report = reindex(args.bag)
    except BagError as exc:
        print(f"[ptz] error: {exc}", file=sys.stderr, flush=True)
        return 1
    done = ", ".join(f"{r.name} ({r.messages} messages)" for r in report.rewritten) or "none needed it"
    print(f"[ptz] reindexed {report.path}: {report.messages} messages on {report.topics} topics; "
          f"summaries written: {done}; metadata.yaml rewritten")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The `ptz` command line: one subcommand per cmd_* function."""
    p = argparse.ArgumentParser(prog="ptz", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    def graph_opts(sp: argparse.ArgumentParser, sim: bool) -> None:
        replay = sp.prog.endswith(" replay")  # its defaults are the bag's (cmd_replay)
        sp.add_argument("--scenario", default=None if replay else DEFAULT_SCENARIO,
                        help="built-in name or scenario YAML path (default: "
                        f"{'the one the bag was recorded from' if replay else DEFAULT_SCENARIO})")
        sp.add_argument("--seed", type=int, default=None if replay else 0,
                        help="seed of a generated scenario (default: " + ("the bag's)" if replay else "0)"))
        sp.add_argument("--policy", default=None,
                        help="planner policy (the planner node's `policy` parameter; default: its config's)")
        sp.add_argument("--search-mode", default=None,
                        help="local planning exploration of the ilie_welch policy (the planner's "
                             "`search_mode`; default: its config's)")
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
                        help="override one parameter of one node, by label (cam1.driver) or name (driver: "
                             "every driver), e.g. planner.horizon_steps=20")
        sp.add_argument("--namespace", metavar="NS",
                        help="run the whole network in this namespace (its nodes in /NS, drivers in "
                             "/NS/<camera>, the sim clock on /NS/clock); replay: default the bag's")
        sp.add_argument("--remap", action="append", metavar="FROM:=TO",
                        help="a topic remap for every node (repeatable; relative names are in the "
                             "network namespace, e.g. cam1/detections:=cam1/raw)")
        sp.add_argument("--record", metavar="BAG_DIR", help="also record topics to this bag")
        sp.add_argument("--topics", nargs="*",
                        help="topics (names or regex, relative to the namespace) to record; default all "
                             "of the network's")
        view_opts(sp)
        sp.add_argument("--hosts", metavar="FILE",
                        help="a hosts file naming which nodes run on which host (docs/running.md, "
                             "\"Several hosts\"); this host starts and supervises its own group")
        sp.add_argument("--host", metavar="NAME",
                        help="which host of --hosts this is (default: this machine's host name)")
        sp.add_argument("--max-restarts", type=int, default=3,
                        help="restarts of a crashed (or frozen) node before giving up on it; a critical "
                             "node given up on ends the run, the recorder does not")
        sp.add_argument("--watchdog-s", type=float, default=WATCHDOG_S,
                        help="restart a running node that sent no heartbeat on /diagnostics for this many "
                             "wall seconds (0: no watchdog)")
        sp.add_argument("--run-dir", help="where node logs, parameter files and the orchestrator's log go "
                                          "(default: a temp dir)")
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
    sp = sub.add_parser("view", help="the Foxglove view of a running network, or a bag's as an MCAP (--bag)")
    view_parser(sp)
    sp.set_defaults(func=cmd_view)
    sp = sub.add_parser("run", help="run one node, like `ros2 run PACKAGE EXECUTABLE [args]`")
    sp.add_argument("package")
    sp.add_argument("executable")
    sp.add_argument("node_args", nargs=argparse.REMAINDER, help="arguments, e.g. --ros-args -p a:=1")
    sp.set_defaults(func=cmd_run)
    sp = sub.add_parser("bag", help="inspect a bag (info) or finish an unfinished one (reindex)")
    sp.add_argument("action", choices=["info", "reindex"])
    sp.add_argument("bag", help="bag folder (or, for info, a single .mcap/.db3)")
    sp.set_defaults(func=cmd_bag)
    sp = sub.add_parser("eval", help="run a scenario per policy and write a report")
    sp.add_argument("--scenario", default="exercise")
    sp.add_argument("--seed", type=int, default=0)
    sp.add_argument("--policies", default=None, help="comma-separated; default: every policy")
    sp.add_argument("--duration", type=float, default=None)
    sp.add_argument("--out", default=None, help="default runs/eval (runs/sweep, runs/suite for a grid)")
    sp.add_argument("--seeds", default=None, help="e.g. 0-9: a sweep, merged (mean, 95 %% interval)")
    sp.add_argument("--suite", action="store_true", help="every built-in scenario x policy x seed")
    sp.add_argument("--scenarios", default=None, help="comma-separated, for a sweep or the suite")
    sp.add_argument("--jobs", type=int, default=None, help="local processes (default: the cores)")
    sp.add_argument("--cluster", default=None, help="a Dask scheduler, tcp://HOST:PORT")
    sp.set_defaults(func=cmd_eval)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the command line and run the subcommand; its exit code (2: a parameter no node takes)."""
    args = build_parser().parse_args(argv)
    created = False
    if hasattr(args, "run_dir"):  # a graph: its run dir is known before it is composed
        created = not (args.run_dir and Path(args.run_dir).exists())
        args.run_dir = str(prepare_run_dir(args.run_dir))
    try:
        if getattr(args, "bag", None) and args.command == "replay":
            check_bag(args.bag)  # before any node starts
        return int(args.func(args) or 0)
    except (ParamError, ScenarioError, BagPathError, HostsError) as exc:
        print(f"[ptz] error: {exc}", file=sys.stderr, flush=True)
        if created and not any(Path(args.run_dir).iterdir()):
            Path(args.run_dir).rmdir()  # nothing started: leave no empty run dir behind
        return 2


if __name__ == "__main__":
    sys.exit(main())
