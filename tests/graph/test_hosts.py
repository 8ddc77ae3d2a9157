"""Host groups (issue 19, acceptance 5): a hosts file places each node of a run on one host; `ptz` on
each host starts and supervises its own group; across two network namespaces joined by a veth pair
(UDP only) the two groups make one graph, and a 5 s link cut heals without a node restarted by hand."""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ptz_testing import REPO_ROOT

sys.path.insert(0, str(REPO_ROOT / "scripts"))  # the orchestrator lives in scripts/
from orchestrator.hosts import HostsError, HostWatch, host_placement, load_hosts, place
from orchestrator.supervision import NodeSpec

SCRIPT = REPO_ROOT / "scripts" / "ptz_network.py"


def _specs() -> list[NodeSpec]:
    return [NodeSpec("world", "ptz_sim", "world_node", network="/a"),
            NodeSpec("driver", "ptz_sim", "camera_driver_node", namespace="/cam1", network="/a"),
            NodeSpec("driver", "ptz_sim", "camera_driver_node", namespace="/cam2", network="/a"),
            NodeSpec("camera_tf", "ptz_tf", "camera_tf_node", network="/a"),
            NodeSpec("tracker", "ptz_tracking", "tracker_node", network="/a"),
            NodeSpec("planner", "ptz_control", "planner_node", network="/a")]


def _hosts(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "hosts.yaml"
    p.write_text(text)
    return p


def test_each_node_goes_to_the_one_host_that_names_it(tmp_path):
    hosts = load_hosts(_hosts(tmp_path, "hosts:\n  cams: [world, driver, camera_tf]\n"
                                        "  compute: [tracker, planner, record]\n"))
    pl = place(_specs(), hosts, "compute")
    assert [s.label for s in pl.mine] == ["tracker", "planner"] and pl.clock_source == "/a/world"
    assert place(_specs(), hosts, "cams").clock_source is None  # its own world
    assert pl.others == {"/a/world": "cams", "/a/cam1/driver": "cams", "/a/cam2/driver": "cams",
                         "/a/camera_tf": "cams"}
    # a driver by its label; `record` names no node of this run, which is fine
    hosts = load_hosts(_hosts(tmp_path, "hosts:\n  a: [world, cam1.driver, camera_tf]\n"
                                        "  b: [cam2.driver, tracker, planner]\n"))
    assert [s.label for s in place(_specs(), hosts, "b").mine] == ["cam2.driver", "tracker", "planner"]


@pytest.mark.parametrize("text, host, problem", [
    ("hosts:\n  a: [world, driver, camera_tf, tracker]\n", "a", "node planner is on no host"),
    ("hosts:\n  a: [world, driver, camera_tf, tracker, planner]\n  b: [planner]\n", "a",
     "node planner is on more than one host: a, b"),
    ("hosts:\n  a: [world, driver, camera_tf, tracker, planner]\n", "c", "no host 'c' (hosts: a)"),
    ("hosts:\n  a: [world, driver, camera_tf, tracker, planner]\n  b: [record]\n", "b",
     "host 'b' runs none of this run's nodes"),
])
def test_a_placement_that_misses_or_doubles_a_node_is_refused(tmp_path, text, host, problem):
    with pytest.raises(HostsError, match=problem.replace("(", r"\(").replace(")", r"\)")):
        place(_specs(), load_hosts(_hosts(tmp_path, text)), host)


@pytest.mark.parametrize("text, problem", [
    ("hosts: [a, b]\n", "expected one key `hosts`"),
    ("hosts:\n  a: tracker\n", "hosts.a: expected a list of node names"),
    ("hosts:\n  a: [trackr]\n", "hosts.a: unknown node 'trackr'"),
    ("hosts: {}\n", "hosts: no host"),
    ("hosts:\n  a: [tracker\n", "not YAML"),
])
def test_a_malformed_hosts_file_names_its_key(tmp_path, text, problem):
    with pytest.raises(HostsError, match=problem):
        load_hosts(_hosts(tmp_path, text))


def test_host_defaults_to_this_machines_name_and_needs_a_file(tmp_path):
    path = _hosts(tmp_path, "hosts:\n  elsewhere: [world, driver, camera_tf, tracker, planner]\n")
    with pytest.raises(HostsError, match="this machine's host name"):
        host_placement(_specs(), argparse.Namespace(hosts=str(path), host=None))
    with pytest.raises(HostsError, match="--host names a host of a hosts file"):
        host_placement(_specs(), argparse.Namespace(hosts=None, host="a"))
    assert host_placement(_specs(), argparse.Namespace(hosts=None, host=None)) is None


def test_the_other_hosts_nodes_are_reported_as_they_come_and_go():
    w = HostWatch({"/world": "cams", "/cam1/driver": "cams"}, every_s=5.0, clock_source="/world")
    assert w.report(set(), 0.0) == []  # a first chance to see them
    assert w.report({"/world", "/tracker"}, 1.0) == ["/world (host cams) is on the graph"]
    assert w.report({"/world"}, 5.5) == ["waiting for host cams: /cam1/driver (is `ptz` running there, in "
                                         "this domain, with the same hosts file?)"]
    assert w.report({"/world", "/cam1/driver"}, 6.0) == ["/cam1/driver (host cams) is on the graph"]
    assert w.all_seen()
    assert not w.gone("/world")
    assert w.report({"/cam1/driver"}, 7.0) == ["/world (host cams) left the graph"]
    assert w.gone("/world") and not w.gone("/cam1/driver") and not w.gone("/never/seen")
    assert w.clock_source_gone()


def test_the_command_line_refuses_a_bad_hosts_file_before_any_node_starts(tmp_path):
    path = _hosts(tmp_path, "hosts:\n  a: [world, driver, camera_tf, tracker]\n")
    out = subprocess.run([sys.executable, str(SCRIPT), "sim", "--scenario", "hallway", "--hosts", str(path),
                          "--host", "a", "--run-dir", str(tmp_path / "run")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2, out.stdout + out.stderr
    assert "node planner is on no host" in out.stderr and "starting" not in out.stdout


# ------------------------------------------------------------------ two hosts: network namespaces
NS = ("ptzhostA", "ptzhostB")


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, timeout=30)


@pytest.fixture
def two_hosts():
    """Two network namespaces joined by a veth pair (10.77.0.1 <-> 10.77.0.2), loopback up in both."""
    if os.geteuid() != 0 or shutil.which("ip") is None:
        pytest.skip("needs root and iproute2 (network namespaces)")
    for ns in NS:
        subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=30)
    try:
        for ns in NS:
            _ip("netns", "add", ns)
            _ip("-n", ns, "link", "set", "lo", "up")
        _ip("link", "add", "vptzA", "netns", NS[0], "type", "veth", "peer", "name", "vptzB", "netns", NS[1])
        _ip("-n", NS[0], "addr", "add", "10.77.0.1/24", "dev", "vptzA")
        _ip("-n", NS[1], "addr", "add", "10.77.0.2/24", "dev", "vptzB")
        for ns, dev in zip(NS, ("vptzA", "vptzB"), strict=True):
            _ip("-n", ns, "link", "set", dev, "up")
    except (subprocess.CalledProcessError, OSError) as exc:
        for ns in NS:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=30)
        pytest.skip(f"cannot make network namespaces here: {exc}")
    yield NS
    for ns in NS:
        subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=30)


PLAN_PROBE = r"""
import sys, time, rclpy
from ptz_msgs.msg import NetworkPlan
from ptz_common.qos import LATCHED_QOS
rclpy.init()
node = rclpy.create_node("plan_probe")
node.create_subscription(NetworkPlan, "/plan", lambda m: print(f"plan {time.time():.3f}", flush=True),
                         LATCHED_QOS)
end = time.time() + float(sys.argv[1])
while time.time() < end:
    rclpy.spin_once(node, timeout_sec=0.2)
"""


@pytest.mark.slow
@pytest.mark.ros
def test_two_hosts_make_one_graph_and_a_link_cut_heals(ros, tmp_path, two_hosts):
    """Drivers + world + camera_tf on host A, tracker + planner (+ recorder) on B, each group started by
    `ptz` in its own network namespace over UDP only: tracks flow (confirmed tracks of the scenario's
    people in B's bag), /plan reaches B's probe; a 5 s cut of the link heals without any node
    restarted."""
    hosts = _hosts(tmp_path, "hosts:\n  cams: [world, driver, camera_tf]\n"
                             "  compute: [tracker, planner, record]\n")
    env = dict(ros.env, FASTDDS_BUILTIN_TRANSPORTS="UDPv4", ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET",
               ROS_LOCALHOST_ONLY="0")
    common = ["sim", "--scenario", "hallway", "--duration", "60", "--hosts", str(hosts), "--quiet"]
    logs, procs = {}, {}
    bag = tmp_path / "bag"
    try:
        for host, ns, extra in (("compute", NS[1], ["--record", str(bag), "--topics", "/tracks", "/plan"]),
                                ("cams", NS[0], [])):
            logs[host] = open(tmp_path / f"{host}.log", "w")  # noqa: SIM115 - closed below
            cmd = ["ip", "netns", "exec", ns, sys.executable, str(SCRIPT), *common, "--host", host,
                   "--run-dir", str(tmp_path / f"run_{host}"), *extra]
            procs[host] = subprocess.Popen(cmd, env=env, stdout=logs[host], stderr=subprocess.STDOUT)
        probe = subprocess.Popen(["ip", "netns", "exec", NS[1], sys.executable, "-c", PLAN_PROBE, "400"],
                                 env=env, stdout=subprocess.PIPE, text=True)
        arrivals: list[float] = []

        def read_until(pred, timeout_s: float) -> bool:
            end = time.time() + timeout_s
            while time.time() < end:
                line = probe.stdout.readline()  # type: ignore[union-attr]
                if line.startswith("plan "):
                    arrivals.append(float(line.split()[1]))
                    if pred():
                        return True
                assert all(p.poll() is None for p in procs.values()), "a host's run ended early"
            return False

        assert read_until(lambda: len(arrivals) >= 5, 300.0), "no /plan reached host B"
        _ip("-n", NS[0], "link", "set", "vptzA", "down")
        time.sleep(5.0)
        _ip("-n", NS[0], "link", "set", "vptzA", "up")
        healed = time.time()
        assert read_until(lambda: arrivals[-1] > healed, 120.0), "no /plan after the link healed"
        recovered_s = arrivals[-1] - healed
        print(f"first /plan {recovered_s:.2f} s after the heal")
        codes = {h: p.wait(300) for h, p in procs.items()}
        probe.kill()
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait(10)
        for f in logs.values():
            f.close()
    texts = {h: (tmp_path / f"{h}.log").read_text() for h in procs}
    for host, code in codes.items():
        assert code in (0, 3), texts[host][-3000:]
        assert "restarted during the run" not in texts[host], texts[host][-3000:]
        # the compute host ends at its duration or, having counted less of the clock across the cut,
        # when the world's host ends its run
        assert ("reached 60.0 s; stopping" in texts[host]
                or "the sim clock's source, left the graph" in texts[host]), texts[host][-3000:]
    assert "/world (host cams) is on the graph" in texts["compute"]
    assert "/tracker (host compute) is on the graph" in texts["cams"]
    from ptz_eval.bag import read_bag
    from ptz_tracking.tracker import STATUS_CONFIRMED

    log = read_bag(bag)
    assert (log.trk_status == STATUS_CONFIRMED).any() and set(log.target_ids) <= {"H1", "H2"}
