"""Namespaces and remapping: `--namespace NS` moves a whole network, `--remap` reaches every node, and two
networks share one ROS domain without seeing each other (issue 14, acceptance 2)."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from ptz_bag import SplitBagWriter, open_bag, ptz_typestore
from ptz_common.conversions import s_to_stamp
from ptz_control.ilie_welch.tasks import ENTRY_ZONE_PREFIX
from ptz_eval.bag import read_bag, read_diagnostics
from ptz_sim.camera_driver_node import CameraDriverNode
from ptz_testing import REPO_ROOT, wait_until
from ptz_tracking.tracker import STATUS_CONFIRMED
from ptz_tracking.tracker_node import TrackerNode

sys.path.insert(0, str(REPO_ROOT / "scripts"))  # the orchestrator lives in scripts/
import ptz_network as cli  # noqa: I001 - the `ptz` command line
from orchestrator.params import RunParams
from orchestrator.supervision import Supervised

SCRIPT = REPO_ROOT / "scripts" / "ptz_network.py"
GENERATED = "generated:cameras=2,targets=2,occluders=0,layout=ring"


def _composed(monkeypatch, tmp_path, *argv: str) -> tuple[dict[str, list[str]], dict, str]:
    """The command line of every node `ptz ARGV` would start (by label), its specs, its clock topic."""
    seen = {}

    def fake_run_graph(specs, args, duration_s, use_sim_time, label, clock_topic="/clock",
                       diagnostics_topic="/diagnostics", clock_rate=None, cameras=None):
        RunParams(args).apply(specs)  # what run_graph does first: the checked parameter layers
        seen.update(specs=specs, clock=clock_topic, diagnostics=diagnostics_topic)
        return 0

    monkeypatch.setattr(cli, "run_graph", fake_run_graph)
    assert cli.main(list(argv)) == 0
    cmds = {s.label: Supervised(s, tmp_path, {}, 0, True).command() for s in seen["specs"]}
    return cmds, {s.label: s for s in seen["specs"]}, seen["clock"]


def _rules(cmd: list[str]) -> list[str]:
    return [cmd[i + 1] for i, a in enumerate(cmd) if a == "-r"]


def _params(cmd: list[str], label: str) -> dict:
    files = [cmd[i + 1] for i, a in enumerate(cmd) if a == "--params-file" and label in cmd[i + 1]]
    return yaml.safe_load(Path(files[-1]).read_text())


# ------------------------------------------------------------------ the composed command lines
def test_namespace_and_remaps_reach_every_node(monkeypatch, tmp_path):
    cmds, specs, clock = _composed(monkeypatch, tmp_path, "sim", "--scenario", "hallway", "--namespace", "a",
                                   "--remap", "cam1/detections:=cam1/raw", "--remap", "planner:plan:=/x/plan",
                                   "--set", "cam2.driver.frame_rate_hz=5")
    assert clock == "/a/clock"
    assert sorted(cmds) == ["cam1.driver", "cam2.driver", "cam3.driver", "cam4.driver", "camera_tf",
                            "planner", "tracker", "world"]
    for label, cmd in cmds.items():
        ns = "/a/" + label.split(".")[0] if "driver" in label else "/a"
        rules = _rules(cmd)
        assert f"__ns:={ns}" in rules, (label, rules)
        # the user's rules first (relative names in the network namespace), then the sim clock's
        assert rules[-3:] == ["/a/cam1/detections:=/a/cam1/raw", "planner:/a/plan:=/x/plan",
                              "/clock:=/a/clock"], (label, rules)
        assert list(_params(cmd, label)) == [specs[label].fqn]
    assert specs["cam2.driver"].fqn == "/a/cam2/driver" and specs["tracker"].fqn == "/a/tracker"
    driver_params = _params(cmds["cam2.driver"], "cam2.driver")["/a/cam2/driver"]["ros__parameters"]
    assert driver_params["frame_rate_hz"] == 5  # --set labels do not name the network
    # the orchestrator's own publishers offer reliable: its sim subscribes reliable
    for label in ("tracker", "planner", "world", "camera_tf"):
        assert specs[label].params["sensor_qos_reliability"] == "reliable"


def test_root_network_is_unchanged(monkeypatch, tmp_path):
    cmds, specs, clock = _composed(monkeypatch, tmp_path, "live", "--scenario", "hallway")
    assert clock == "/clock" and sorted(cmds) == ["camera_tf", "planner", "tracker"]
    assert _rules(cmds["tracker"]) == ["__node:=tracker"] and specs["tracker"].fqn == "/tracker"
    assert "sensor_qos_reliability" not in specs["tracker"].params  # live: the default, best effort


@pytest.mark.parametrize(("argv", "message"), [
    (["--namespace", "1a"], "not a ROS name token"),
    (["--remap", "__ns:=/x"], "use --namespace"),
    (["--remap", "tracks"], "expects from:=to"),
])
def test_bad_namespace_or_remap_is_refused(monkeypatch, tmp_path, argv, message):
    with pytest.raises(SystemExit, match=message):
        _composed(monkeypatch, tmp_path, "sim", "--scenario", "hallway", *argv)


def test_record_takes_the_namespaces_topics_and_says_its_namespace(monkeypatch, tmp_path):
    import re

    _, specs, _ = _composed(monkeypatch, tmp_path, "record", str(tmp_path / "bag"), "--scenario", "hallway",
                            "--namespace", "a", "--topics", "/tracks", "plan", "cam[0-9]+/detections")
    p = specs["record"].params
    assert p["topics"] == ["/a/tracks", "/a/plan"] and p["custom_data"] == ["seed=0", "namespace=/a"]
    rx = re.compile(p["topics_regex"])
    assert rx.search("/a/cam1/detections") and not rx.search("/b/cam1/detections")
    assert not rx.search("/cam1/detections")
    _, specs, _ = _composed(monkeypatch, tmp_path, "record", str(tmp_path / "bag2"), "--scenario", "hallway",
                            "--namespace", "a")
    p = specs["record"].params
    assert "all_topics" not in p and re.search(p["topics_regex"], "/a/ground_truth")
    assert not re.search(p["topics_regex"], "/b/ground_truth")


def _bag_recorded_in(path, namespace: str) -> None:
    w = SplitBagWriter(path, custom_data={"namespace": namespace})
    w.add_topic(f"{namespace}/chat", "std_msgs/msg/String", "string data\n", "RIHS01_" + "0" * 64, [])
    w.close()


def test_replay_moves_a_bag_into_the_namespace(monkeypatch, tmp_path):
    import re

    bag = tmp_path / "bag"
    _bag_recorded_in(bag, "/a")
    cmds, specs, clock = _composed(monkeypatch, tmp_path, "replay", str(bag), "--scenario", "hallway",
                                   "--namespace", "b", "--with-planner")
    p = specs["replay"].params
    assert (p["namespace"], p["bag_namespace"], clock) == ("/b", "/a", "/b/clock")
    assert "__ns:=/b" in _rules(cmds["tracker"]) and "/clock:=/b/clock" in _rules(cmds["replay"])
    ex = re.compile(p["exclude_regex"])  # what the re-run nodes publish themselves, in the bag's names
    assert all(ex.search(t) for t in ("/a/clock", "/a/tracks", "/a/plan/markers", "/a/cam1/ptz/command"))
    assert not any(ex.search(t) for t in ("/a/cam1/detections", "/a/gps/u1/fix", "/tracks"))
    # without --namespace the re-run network is the recorded one
    cmds, specs, clock = _composed(monkeypatch, tmp_path, "replay", str(bag), "--scenario", "hallway")
    assert "namespace" not in specs["replay"].params and clock == "/a/clock"
    assert "__ns:=/a" in _rules(cmds["tracker"])


# ------------------------------------------------------------------ the rules at topic level
@pytest.mark.ros
def test_composed_rules_reach_the_nodes_and_the_clock_follows_its_remap(ros, monkeypatch, tmp_path):
    """The ros-args of the composed command lines, given to the real node classes: the remap moves
    the driver's publisher and the tracker's subscription alike, and both run on /a/clock."""
    cmds, _, _ = _composed(monkeypatch, tmp_path, "sim", "--scenario", "hallway", "--namespace", "a",
                           "--remap", "cam1/detections:=cam1/raw")

    def ros_args(label):
        cmd = cmds[label]
        return cmd[cmd.index("--ros-args"):]

    tracker = ros.add_node(TrackerNode(context=ros.context, cli_args=ros_args("tracker"),
                                       parameter_overrides=[Parameter("discover", value=False)]))
    driver = ros.add_node(CameraDriverNode(context=ros.context, cli_args=ros_args("cam1.driver")))
    probe = ros.make_node("probe")
    assert tracker.get_fully_qualified_name() == "/a/tracker" and driver.camera_id == "cam1"
    ros.wait_until(lambda: probe.count_subscribers("/a/cam1/raw") >= 1 and probe.count_publishers(
        "/a/cam1/raw") >= 1, 10.0, "driver and tracker on the remapped /a/cam1/raw")
    assert probe.count_publishers("/a/cam1/detections") == probe.count_subscribers("/a/cam1/detections") == 0
    assert probe.count_publishers("/a/diagnostics") >= 2  # the driver reports in its network, not /a/cam1
    clock = probe.create_publisher(Clock, "/a/clock", 10)
    ros.wait_until(lambda: clock.get_subscription_count() >= 2, 10.0, "both nodes on /a/clock")
    assert probe.count_subscribers("/clock") == 0

    def on_sim_clock():
        clock.publish(Clock(clock=s_to_stamp(1234.5)))
        return all(n.get_clock().now().nanoseconds == 1_234_500_000_000 for n in (tracker, driver))

    ros.wait_until(on_sim_clock, 10.0, "the nodes' time is /a/clock's")


# ------------------------------------------------------------------ acceptance 2
def _outside_own_network(probe) -> list[str]:
    """Topics a node of /a or /b publishes or subscribes outside its own network namespace."""
    bad = []
    for name, ns in probe.get_node_names_and_namespaces():
        net = "/" + ns.strip("/").split("/")[0]
        if net not in ("/a", "/b"):
            continue
        topics = probe.get_publisher_names_and_types_by_node(name, ns)
        topics += probe.get_subscriber_names_and_types_by_node(name, ns)
        bad += [f"{ns}/{name}: {t}" for t, _ in topics
                if not t.startswith(net + "/") and t not in ("/rosout", "/parameter_events")]
    return bad


def _messages(bag_path, topic: str, msgtype: str) -> list:
    store = ptz_typestore()
    with open_bag(bag_path) as bag:
        ti = bag.topic(topic).index
        return [store.deserialize_cdr(raw, msgtype) for _, _, raw in bag.messages(
            [i for i, k in enumerate(bag.topic_index) if k == ti])]


@pytest.mark.ros
@pytest.mark.slow
def test_two_namespaced_networks_share_a_domain(ros, tmp_path):
    """`sim --namespace a` (hallway: targets H1, H2, no GPS) and `sim --namespace b` (a generated scene:
    targets t1, t2 with GPS; the same camera ids cam1, cam2) at once on one domain: every node's topics
    stay in its network, each tracker's tracks come from its own cameras' detections (their ground-truth
    ids) and GPS only, each planner plans on its own tracks and commands only its own drivers."""
    runs = {}
    cameras = {"a": ["cam1", "cam2", "cam3", "cam4"], "b": ["cam1", "cam2"]}
    for ns, scenario in (("a", "hallway"), ("b", GENERATED)):
        log = open(tmp_path / f"{ns}.log", "w")  # noqa: SIM115 - closed with the run
        cmd = [sys.executable, str(SCRIPT), "sim", "--namespace", ns, "--scenario", scenario,
               "--duration", "10", "--record", str(tmp_path / f"bag_{ns}"), "--quiet",
               "--run-dir", str(tmp_path / f"run_{ns}")]
        runs[ns] = (subprocess.Popen(cmd, env=ros.env, stdout=log, stderr=subprocess.STDOUT), log)
    probe = ros.make_node("probe")
    try:
        def both_up() -> bool:
            names = {f"{ns.rstrip('/')}/{n}" for n, ns in probe.get_node_names_and_namespaces()}
            assert all(p.poll() is None for p, _ in runs.values()), "a run ended while starting"
            return {"/a/world", "/b/world"} <= names

        wait_until(both_up, 180.0, "both networks up")
        # discovery of every node's endpoints takes a while on a loaded machine: wait for the clocks'
        wait_until(lambda: probe.count_publishers("/a/clock") == probe.count_publishers("/b/clock") == 1,
                   60.0, "each network's /NS/clock publisher discovered")
        time.sleep(1.0)  # ... and the rest of the endpoints
        assert _outside_own_network(probe) == []
        assert probe.count_publishers("/clock") == 0
        for ns, cams in cameras.items():  # each network's planner, and no other, commands its drivers
            assert [probe.count_publishers(f"/{ns}/{c}/ptz/command") for c in cams] == [1] * len(cams)
        for ns, (p, _) in runs.items():
            # 3: it ran to its end but lost messages or restarted a node (two whole graphs on a loaded
            # machine); what is checked here is that each network stays in its namespace
            code, text = p.wait(240), (tmp_path / f"{ns}.log").read_text()
            assert code == 0 or (code == 3 and "reached 10.0 s; stopping" in text), text[-3000:]
    finally:
        for p, log in runs.values():
            if p.poll() is None:
                p.kill()
                p.wait(10)
            log.close()
    truth = {"a": {"H1", "H2"}, "b": {"t1", "t2"}}
    for ns, gt in truth.items():
        bag, out = tmp_path / f"bag_{ns}", (tmp_path / f"{ns}.log").read_text()[-3000:]
        with open_bag(bag) as b:
            assert b.custom_data["namespace"] == f"/{ns}"
            assert all(t.name.startswith(f"/{ns}/") for t in b.topics), [t.name for t in b.topics]
        log = read_bag(bag)  # the recorded namespace's network
        # every ground-truth id of the network's truth, detections and tracks is its own scenario's
        assert set(log.target_ids) == gt, (ns, log.target_ids, out)
        assert (log.trk_status == STATUS_CONFIRMED).any(), f"no confirmed track in /{ns}: {out}"
        if ns == "a":  # hallway has no GPS: its tracks come from its cameras' detections alone (in /b's
            # 10 s the GPS may make every track before a camera, slowed by load, sees anyone)
            assert (log.trk_gt >= 0).any(), f"no track from /{ns}'s own targets: {out}"
        diag = read_diagnostics(bag)["/tracker"]
        assert diag.get("rejected.unknown_camera", "0") == "0"
        fixes = int(diag.get("count.gps_fixes", "0"))
        assert (fixes > 0) == (ns == "b"), (ns, fixes)  # hallway has no GPS unit: /b's are not heard in /a
        plans = _messages(bag, f"/{ns}/plan", "ptz_msgs/msg/NetworkPlan")
        members = {m for pl in plans for ag in pl.agencies for m in ag.member_track_ids
                   if not m.startswith(ENTRY_ZONE_PREFIX)}  # the planner's own entry-zone ROIs aside
        assert plans and members <= set(log.track_ids), (ns, members - set(log.track_ids))
        assert {cp.camera_id for pl in plans for cp in pl.plans} <= set(cameras[ns])


def test_replay_re_runs_the_scenario_and_seed_the_bag_was_recorded_from(monkeypatch, tmp_path, capsys):
    bag = tmp_path / "bag"
    w = SplitBagWriter(bag, custom_data={"scenario": "hallway", "seed": "3"})
    w.add_topic("/chat", "std_msgs/msg/String", "string data\n", "RIHS01_" + "0" * 64, [])
    w.close()
    _, specs, _ = _composed(monkeypatch, tmp_path, "replay", str(bag))
    assert (specs["tracker"].params["scenario"], specs["camera_tf"].params["seed"]) == ("hallway", 3)
    out = capsys.readouterr().out
    assert "[ptz] replay: scenario 'hallway' (from the bag)" in out and "seed 3 (from the bag)" in out
    _, specs, _ = _composed(monkeypatch, tmp_path, "replay", str(bag), "--scenario", "lab")  # the user's wins
    assert specs["tracker"].params["scenario"] == "lab"


def test_record_says_the_seed_and_the_scenario_file_by_its_absolute_path(monkeypatch, tmp_path):
    scenario = tmp_path / "site.yaml"
    scenario.write_text((REPO_ROOT / "ros2_ws/src/ptz_core/ptz_core/scenarios/hallway.yaml").read_text())
    monkeypatch.chdir(tmp_path)
    _, specs, _ = _composed(monkeypatch, tmp_path, "record", str(tmp_path / "bag"), "--scenario", "site.yaml",
                            "--seed", "5")
    p = specs["record"].params
    assert p["scenario"] == str(scenario) and p["custom_data"] == ["seed=5"]
