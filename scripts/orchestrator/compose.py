"""Graph composition per subcommand: which nodes a run starts, in which stage, with which parameters
(each node's shipped config YAML, then this run's settings, then the user's ``--params-file``s and
``--set`` overrides, all checked against the nodes' schemas by orchestrator.params before any node
starts). Values derived for several nodes (the lockstep cycle, the clock start) come from the final
values of the node that owns them (orchestrator.params.RunParams.effective)."""

from __future__ import annotations

import argparse
import functools
import re
import tempfile
import time
import uuid
from pathlib import Path
from typing import Any

from orchestrator.network import namespace_regex, network_namespace, record_topics
from orchestrator.params import RunParams, schema_for
from orchestrator.supervision import NodeSpec, log, package_config
from ptz_core.names import in_namespace


@functools.cache
def _scenario_ids(scenario: str, seed: int) -> tuple[tuple[str, ...], float, tuple[str, ...]]:
    from ptz_core.scenario import load_scenario  # numpy and the scenario stack: not for `ptz --help`

    sc = load_scenario(scenario, seed=seed)
    return tuple(c.id for c in sc.cameras), float(sc.duration_s), tuple(u.id for u in sc.gps_units)


def scenario_info(scenario: str, seed: int) -> tuple[list[str], float]:
    """(camera ids, duration_s) of a scenario, from the shared ROS-free scenario loader."""
    cameras, duration_s, _ = _scenario_ids(scenario, seed)
    return list(cameras), duration_s


def records_gps(args: argparse.Namespace) -> bool:
    """Whether this run's recorder (--record with its --topics) records a GPS fix topic of the
    scenario: only then must the world's start gate wait for it to match the GPS publishers."""
    if not getattr(args, "record", None):
        return False
    from ptz_bag.recording import TopicFilter  # the recorder's own topic choice

    spec = recorder_spec(args, network_namespace(args))
    p = spec.params
    chosen = TopicFilter(list(p.get("topics", [])), p.get("topics_regex", ""), bool(p.get("all_topics")))
    namespace = network_namespace(args)
    units = _scenario_ids(args.scenario, args.seed)[2]
    return any(chosen.wants(in_namespace(namespace, f"gps/{u}/fix")) for u in units)


def _finish(spec: NodeSpec, config: str | None) -> NodeSpec:
    """The spec with its package's shipped parameter file; the user's files and --set are merged in by
    orchestrator.params.RunParams.apply (run_graph), after checking them."""
    if config:
        shipped = package_config(spec.package, config)
        if shipped is not None:
            spec.param_files.insert(0, shipped)
    return spec


# The world holds its /clock at scenario t = 0 this long (wall s) before time runs: every node and the
# recorder see the clock and have matched the world's publishers before the first ground truth / GPS.
WORLD_HOLD_S = 2.0
# The replay waits this long (wall s) before playing: its publishers match the re-run nodes first.
REPLAY_DELAY_S = 3.0


def world_resume_file(args: argparse.Namespace) -> str:
    """The restarted world's resume state (world_node ``resume_file``) in the run directory (ptz_network
    prepares it before composing; a caller that did not, e.g. a test composing a graph, gets a temp
    dir's name); a file an earlier run left there is removed (a run starts at scenario t = 0, only a
    restarted world resumes)."""
    if not getattr(args, "run_dir", None):
        args.run_dir = str(Path(tempfile.gettempdir()) / f"ptz-run-{uuid.uuid4().hex[:12]}")
    path = Path(args.run_dir).resolve() / "world.resume.json"
    path.unlink(missing_ok=True)
    return str(path)


def _planner_options(args: argparse.Namespace) -> dict[str, Any]:
    """--policy and --search-mode when given (otherwise the shipped config's values hold)."""
    return {k: v for k, v in (("policy", args.policy), ("search_mode", args.search_mode)) if v is not None}


def lockstep_planner() -> dict[str, Any]:
    """The planner of a lockstep run: cycles on the tracker's output, and the largest budget there is, so
    the search mode never depends on the machine's load (the in-process run has no budget: the two
    runs make the same plans; a user's --set or --params-file still wins)."""
    return {"cycle_on_tracks": True,
            "budget_s": schema_for("ptz_control", "planner_node")["budget_s"].max}


def step_lead(planner: dict[str, Any]) -> dict[str, Any]:
    """The drivers' max_step_lead_s when the planner's horizon (horizon_steps x cycle_period_s, plus two
    cycles) reaches past the drivers' default: a driver refuses plan steps further ahead than that, so
    a long horizon must widen it (else {}: the default stands)."""
    need_s = (planner["horizon_steps"] + 2) * planner["cycle_period_s"]
    default_s = schema_for("ptz_sim", "camera_driver_node").default("max_step_lead_s")
    return {"max_step_lead_s": float(need_s)} if need_s > default_s else {}


def compose(args: argparse.Namespace, with_sim: bool, with_planner: bool = True) -> list[NodeSpec]:
    """The node list of a run, in dependency order: world, drivers, camera_tf, tracker, planner."""
    run_params = RunParams(args)
    # the network namespace now, not only when the run starts: a user's file may key a node by its full
    # name (/a/planner), and the lockstep cycle below reads the values that file gives
    ns = network_namespace(args)
    network = "" if ns == "/" else ns
    sim_time = with_sim and args.rate > 0
    common = {"use_sim_time": sim_time}
    # the simulated drivers and the replay offer reliable: subscribing reliable loses nothing under load
    # (lockstep and the replay-equals-live runs need every input); real drivers (`live`) may offer best
    # effort, which the nodes' default best_effort subscriptions accept
    replay = getattr(args, "command", "") == "replay"
    sensor = {"sensor_qos_reliability": "reliable"} if with_sim or replay else {}
    specs: list[NodeSpec] = []
    viewed = bool(getattr(args, "view", False))
    cameras, _ = scenario_info(args.scenario, args.seed)
    lockstep = with_sim and sim_time and getattr(args, "lockstep", False)
    if getattr(args, "lockstep", False) and not lockstep:
        log("--lockstep needs the sim clock (--rate > 0); running without it")
    planner = None
    if with_planner:
        planner = _finish(NodeSpec("planner", "ptz_control", "planner_node", stage=3, network=network,
                                   params={**common, **sensor, "scenario": args.scenario,
                                           **_planner_options(args),
                                           **(lockstep_planner() if lockstep else {})}),
                          "planner.yaml")
    # lockstep: the world's barrier and the drivers' plan gate run on the planner's cycle, whatever set it
    # (its shipped config, a --params-file or --set)
    cycle = {} if planner is None else {"cycle_s": run_params.effective(planner)["cycle_period_s"]}
    lead = {} if planner is None else step_lead(run_params.effective(planner))
    if with_sim:
        # The world owns the sim clock: it starts last, so scenario time 0 finds every node up
        # (nodes on use_sim_time see no time pass before the first /clock).
        world = _finish(NodeSpec("world", "ptz_sim", "world_node", stage=4, network=network, params={
            **common, **sensor, "scenario": args.scenario, "seed": args.seed,
            **({"rate": float(args.rate)} if sim_time else {}), "publish_clock": sim_time,
            "use_sim_time": False, "start_hold_s": WORLD_HOLD_S, "resume_file": world_resume_file(args),
            # the tracker (and a recorder of GPS fixes) must have matched the GPS publishers before the
            # first fix (the view subscribes too: counted, so it never stands in for the tracker)
            "start_subscribers": 1 + int(records_gps(args)) + int(viewed),
            # ... and every node on the sim clock has matched /clock (drivers, camera_tf, tracker, planner,
            # recorder)
            "start_clock_subscribers": (len(cameras) + 2 + int(with_planner)
                                        + int(bool(getattr(args, "record", None))) + int(viewed))
            if sim_time else 0}),
            "world.yaml")
        t0 = None
        if lockstep:  # every node agrees on the ROS time of scenario t = 0 (whole seconds: grids align)
            t0 = run_params.effective(world)["clock_start_s"] or float(int(time.time()))
            world.params.update({"lockstep": with_planner, "clock_start_s": t0, **cycle})
        specs.append(world)
        for cam in cameras:
            specs.append(_finish(NodeSpec("driver", "ptz_sim", "camera_driver_node", namespace=f"/{cam}",
                                          stage=1,
                                          params={**common, "scenario": args.scenario, "seed": args.seed,
                                                  "camera_id": cam,
                                                  **({"scenario_start_s": t0} if lockstep else {}),
                                                  **({"plan_cycle_s": cycle["cycle_s"]} if lockstep and cycle
                                                     else {}), **lead}),
                                 "camera_driver.yaml"))
    # TF of the network (map -> mounts from the scenario, heads from each ptz/state): sim, live, replay
    specs.append(_finish(NodeSpec("camera_tf", "ptz_tf", "camera_tf_node", stage=1,
                                  params={**common, **sensor, "scenario": args.scenario, "seed": args.seed}),
                         "camera_tf.yaml"))
    specs.append(_finish(NodeSpec("tracker", "ptz_tracking", "tracker_node", stage=2,
                                  params={**common, **sensor, "scenario": args.scenario, "seed": args.seed}),
                         "tracker.yaml"))
    if planner is not None:
        specs.append(planner)
    if viewed:
        specs.append(view_spec(args, sim_time))
    return specs


def view_spec(args: argparse.Namespace, use_sim_time: bool) -> NodeSpec:
    """The Foxglove view (--view, `ptz view`): the network's scenario, --view-port; not critical (a view
    that keeps failing never stops the run), and started early, so it sees the run from scenario t = 0."""
    port = getattr(args, "view_port", None)
    return _finish(NodeSpec("view", "ptz_view", "view_node", stage=1, critical=False,
                            params={"use_sim_time": use_sim_time, "scenario": args.scenario,
                                    "seed": args.seed, **({"port": int(port)} if port is not None else {})}),
                   "view.yaml")


def recorder_spec(args: argparse.Namespace, namespace: str = "/") -> NodeSpec:
    """The recorder of --record: the network's topics (--topics relative to its namespace, default all of
    them); a namespaced network's bag says its namespace in custom_data (replay and ptz_eval read it)."""
    scenario = Path(args.scenario).resolve() if Path(args.scenario).is_file() else args.scenario
    params: dict[str, Any] = {"output": str(Path(args.record).resolve()), "scenario": str(scenario),
                              "use_sim_time": getattr(args, "rate", 0) > 0 and args.command != "live",
                              "custom_data": [f"seed={args.seed}"]}  # replay re-runs the same layout
    names, patterns = record_topics(args.topics or [], namespace)
    if names:
        params["topics"] = names
    if patterns:
        params["topics_regex"] = "|".join(f"(?:{p})" for p in patterns)
    if not names and not patterns:
        if namespace == "/":
            params["all_topics"] = True
        else:
            params["topics_regex"] = namespace_regex(namespace)
    if namespace != "/":
        params["custom_data"].append(f"namespace={namespace}")
    # not critical: a recorder that fails (again and again) never ends the network; restarted, it gets
    # the same output path (a new split of the same bag)
    return _finish(NodeSpec("record", "ptz_bag", "record_node", params=params, stage=-1, critical=False,
                            recorder=True), "record.yaml")


def replay_exclusions(with_planner: bool, bag_namespace: str = "/") -> str:
    """Recorded topics the replay must not publish: what the re-run nodes produce themselves.

    The replay publishes its own /clock from the bag's time line; the tracker re-creates /tracks,
    camera_tf /tf and /tf_static from the replayed ptz/state; with the planner also /plan and the PTZ
    commands. Names in the bag's recorded namespace.
    """
    topics = [r"/clock", r"/tracks(/.*)?", r"/diagnostics", r"/tf", r"/tf_static"]
    if with_planner:
        topics += [r"/plan(/.*)?", r"/[^/]+/ptz/command"]
    return "^" + re.escape(bag_namespace.rstrip("/")) + "(" + "|".join(topics) + ")$"


# A replay into the re-run tracker never drops silently: at rate 0 it stays within pace_lag_s of the
# tracker's /tracks (else acknowledgements every 10 messages), and at the end the tracker's own counts
# must reach every detection array and GPS fix played.
REPLAY_INTO_TRACKER: dict[str, object] = {
    "pace_topic": "tracks", "ack_window": 10,
    "check_counts": ["tracker count.detection_arrays /detections$",
                     "tracker count.gps_fixes /gps/[^/]+/fix$"]}


def replay_spec(args: argparse.Namespace, namespace: str = "/", bag_namespace: str = "/") -> NodeSpec:
    """The replay node of `ptz replay`: plays the bag on its own /clock, ends the run at the bag's end;
    the topics recorded in bag_namespace are published in the run's namespace."""
    moved = {"namespace": namespace, "bag_namespace": bag_namespace} if namespace != bag_namespace else {}
    return _finish(NodeSpec("replay", "ptz_bag", "replay_node", stage=10, ends_run=True,
                            params={"bag_path": str(Path(args.bag).resolve()), "rate": float(args.rate),
                                    "publish_clock": True, "exit_on_end": True, "delay_s": REPLAY_DELAY_S,
                                    "exclude_regex": replay_exclusions(args.with_planner, bag_namespace),
                                    **REPLAY_INTO_TRACKER, **moved}),
                   "replay.yaml")
