"""The orchestrator's start-up check of parameters (scripts/orchestrator/params.py).

Each bad start-up fails before any node starts, with exit code 2 and one line naming the node, the
parameter, the value, where it came from and what is allowed; the checks need no ROS graph. An
integer for a double is converted (the tracker then runs at 20.0 Hz), and the lockstep cycle follows
the planner's cycle_period_s wherever it was set.
"""

from __future__ import annotations

import argparse
import itertools
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from ptz_network import build_parser

from orchestrator.compose import compose
from orchestrator.params import ParamError, RunParams, key_matches
from ptz_bag import SplitBagWriter
from ptz_testing import REPO_ROOT

SCRIPT = REPO_ROOT / "scripts" / "ptz_network.py"


def ptz(*argv: str, timeout_s: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *argv], capture_output=True, text=True,
                          timeout=timeout_s)


def param_file(tmp_path: Path, doc: dict) -> str:
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def one_line_error(out: subprocess.CompletedProcess) -> str:
    """The run failed with exit code 2 and printed exactly one line, the error; that line."""
    lines = [line for line in (out.stdout + out.stderr).splitlines() if line.strip()]
    assert out.returncode == 2, out.stdout + out.stderr
    assert len(lines) == 1, lines
    assert lines[0].startswith("[ptz] error: ")
    return lines[0]


CASES = {
    "unknown parameter": (["sim", "--set", "planner.nonexistent=3"],
                          ["planner: unknown parameter nonexistent = 3 (from --set planner.nonexistent=3)",
                           "planner has no parameter 'nonexistent'", "horizon_steps, "]),
    "misspelt parameter": (["live", "--set", "planner.horizon_step=10"],
                           ["unknown parameter horizon_step = 10", "did you mean horizon_steps?"]),
    "wrong type": (["sim", "--set", "planner.horizon_steps=ten"],
                   ["planner: parameter horizon_steps = 'ten' (from --set planner.horizon_steps=ten) "
                    "refused: expected int, got 'ten'; allowed: int in [2, 60]"]),
    "out of range": (["sim", "--set", "tracker.gate_probability=2"],
                     ["tracker: parameter gate_probability = 2 (from --set tracker.gate_probability=2) "
                      "refused: 2.0 is above the maximum 0.999999; allowed: double in [0.5, 0.999999]"]),
    "misspelt node label": (["sim", "--set", "plannr.x=1"],
                            ["--set plannr.x=1: no node 'plannr' in this run (its nodes: world, cam1.driver,",
                             "tracker, planner)"]),
    "node not in this run": (["live", "--set", "world.rate=2"],
                             ["--set world.rate=2: no node 'world' in this run (its nodes: camera_tf, "
                              "tracker, planner)"]),
    "unknown policy": (["sim", "--policy", "selectve"],
                       ["planner: parameter policy = 'selectve' (from --policy) refused: 'selectve' is "
                        "not one of [", "'selective'"]),
    "unknown search mode": (["live", "--search-mode", "bogus"],
                            ["parameter search_mode = 'bogus' (from --search-mode) refused: 'bogus' is not "
                             "one of ['heuristic', 'selective', 'exhaustive']"]),
    "bad rate": (["sim", "--rate", "1000"],
                 ["world: parameter rate = 1000.0 (from --rate) refused: 1000.0 is above the maximum 100.0"]),
    "record": (["record", "/nonexistent/bag", "--set", "tracker.confirm_hits=0"],
               ["tracker: parameter confirm_hits = 0", "below the minimum 1; allowed: int in [1, 100]"]),
    "replay": (["replay", "BAG", "--with-planner", "--policy", "selectve"],
               ["planner: parameter policy = 'selectve' (from --policy) refused"]),
    "replay without a planner": (["replay", "BAG", "--set", "planner.horizon_steps=10"],
                                 ["no node 'planner' in this run (its nodes: replay, camera_tf, tracker)"]),
    "replay of a missing bag": (["replay", "/nonexistent/bag"], ["bag /nonexistent/bag: no such file or "
                                                                 "directory"]),
    "replay of a folder that is no bag": (["replay", "EMPTY"], ["bag ", ": "]),
    "misspelt scenario file": (["sim", "--scenario", "misspelt.yaml"],
                               ["[ptz] error: misspelt.yaml: cannot read (No such file or directory)"]),
    "unknown built-in scenario": (["sim", "--scenario", "exercize"],
                                  ["unknown scenario 'exercize': built-ins are ['campus', 'exercise',"]),
    "unknown scenario, replay": (["replay", "BAG", "--scenario", "exercize"],
                                 ["unknown scenario 'exercize'"]),
    "run: -p out of range": (["run", "ptz_control", "planner_node", "--ros-args", "-p", "horizon_steps:=100"],
                             ["planner: parameter horizon_steps = 100 (from -p horizon_steps:=100) refused: "
                              "100 is above the maximum 60"]),
    "run: a bad regex": (["run", "ptz_bag", "replay_node", "--ros-args", "-p", "topics_regex:=("],
                         ["replay: parameter topics_regex = '(' (from -p topics_regex:=() refused: '(' "
                          "is not a regular expression"]),
    "run: -p unknown": (["run", "ptz_tracking", "tracker_node", "--ros-args", "-r", "__node:=trk",
                         "-p", "nonexistent:=3"],
                        ["trk: unknown parameter nonexistent = 3 (from -p nonexistent:=3)"]),
}


def small_bag(path: Path, scenario: str = "hallway", seed: int = 0) -> str:
    """A finished bag of one topic whose metadata says the run it came from."""
    w = SplitBagWriter(path, custom_data={"scenario": scenario, "seed": str(seed)})
    w.add_topic("/chat", "std_msgs/msg/String", "string data\n", "RIHS01_" + "0" * 64, [])
    w.close()
    return str(path)


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_bad_start_up_fails_with_one_line(case: str, tmp_path: Path):
    argv, expected = CASES[case]
    (tmp_path / "empty").mkdir()
    given = {"BAG": small_bag(tmp_path / "bag"), "EMPTY": str(tmp_path / "empty")}
    argv = [given.get(a, a) for a in argv]
    for option, value in (("--scenario", "hallway"), ("--seed", "0")):
        if argv[0] == "replay" and option not in argv:
            argv += [option, value]  # (else a line says what the bag chose)
    line = one_line_error(ptz(*argv))
    for text in expected:
        assert text in line, line


@pytest.mark.parametrize(("doc", "subcommand", "expected"), [
    ({"planner": {"ros__parameters": {"nonexistent": 3}}}, "sim",
     "planner: unknown parameter nonexistent = 3 (from --params-file "),
    ({"planner": {"ros__parameters": {"search_mode": "bogus"}}}, "live",
     "planner: parameter search_mode = 'bogus' (from "),
    ({"tracker": {"ros__parameters": {"publish_rate_hz": "fast"}}}, "replay",
     "tracker: parameter publish_rate_hz = 'fast'"),
    ({"plannr": {"ros__parameters": {"horizon_steps": 10}}}, "sim",
     "section 'plannr' names no node of this run (its nodes: /world, /cam1/driver"),
    ({"/**": {"ros__parameters": {"horizon_stepz": 10}}}, "record",
     "[/**]: unknown parameter horizon_stepz = 10: no node it names (/world, "),
    ({"planner": {"horizon_steps": 10}}, "sim", "planner: expected ros__parameters: {name: value}"),
])
def test_a_bad_params_file_fails_with_one_line(tmp_path: Path, doc: dict, subcommand: str, expected: str):
    path = param_file(tmp_path, doc)
    bag = [str(tmp_path / "bag")] if subcommand == "record" else []
    if subcommand == "replay":
        bag = [small_bag(tmp_path / "bag"), "--scenario", "hallway", "--seed", "0"]
    line = one_line_error(ptz(subcommand, *bag, "--params-file", path))
    assert expected in line and path in line, line


def test_run_checks_the_params_file_sections_that_name_the_node(tmp_path: Path):
    path = param_file(tmp_path, {"world": {"ros__parameters": {"seed": "zero"}},
                                 "planner": {"ros__parameters": {"horizon_steps": 1}}})
    line = one_line_error(ptz("run", "ptz_sim", "world_node", "--ros-args", "--params-file", path))
    assert "world: parameter seed = 'zero' (from --params-file" in line, line


# ------------------------------------------------------------------ what a good run is given
def composed(*argv: str) -> dict[str, object]:
    """The node specs `ptz <argv>` would start, by label, after the start-up check."""
    args: argparse.Namespace = build_parser().parse_args(list(argv))
    specs = compose(args, with_sim=args.command == "sim")
    RunParams(args).apply(specs)
    return {s.label: s for s in specs}


def test_an_integer_for_a_double_is_passed_as_a_double(tmp_path: Path):
    specs = composed("sim", "--scenario", "hallway", "--set", "tracker.publish_rate_hz=20",
                     "--params-file", param_file(tmp_path, {"/**": {"ros__parameters": {"marker_sigma": 3,
                                                                                         "budget_s": 2}}}))
    tracker, planner = specs["tracker"].params, specs["planner"].params
    assert tracker["publish_rate_hz"] == 20.0 and isinstance(tracker["publish_rate_hz"], float)
    assert tracker["marker_sigma"] == 3.0 and isinstance(tracker["marker_sigma"], float)
    assert isinstance(planner["budget_s"], float)
    assert "budget_s" not in tracker  # a wildcard section gives each node only what it declares


@pytest.mark.parametrize("source", ["--set", "--params-file", "a namespaced --params-file",
                                    "the shipped config"])
def test_the_lockstep_cycle_follows_the_planners_cycle_period(tmp_path: Path, source: str,
                                                               monkeypatch: pytest.MonkeyPatch):
    argv = ["sim", "--scenario", "hallway", "--lockstep"]
    if source == "--set":
        argv += ["--set", "planner.cycle_period_s=2"]
    elif source == "--params-file":
        doc = {"planner": {"ros__parameters": {"cycle_period_s": 2}}}
        argv += ["--params-file", param_file(tmp_path, doc)]
    elif source == "a namespaced --params-file":  # keyed by the node's full name in the network
        doc = {"/a/planner": {"ros__parameters": {"cycle_period_s": 2}}}
        argv += ["--namespace", "a", "--params-file", param_file(tmp_path, doc)]
    else:  # a shipped config whose value is 2 s (the real one holds the schema's default)
        shipped = tmp_path / "planner.yaml"
        shipped.write_text(yaml.safe_dump({"planner": {"ros__parameters": {"cycle_period_s": 2.0}}}))
        import orchestrator.compose as compose_module

        real = compose_module.package_config
        monkeypatch.setattr(compose_module, "package_config",
                            lambda pkg, name: shipped if name == "planner.yaml" else real(pkg, name))
    specs = composed(*argv)
    assert specs["world"].params["cycle_s"] == 2.0
    assert {specs[f"cam{k}.driver"].params["plan_cycle_s"] for k in range(1, 5)} == {2.0}
    assert RunParams(build_parser().parse_args(argv)).effective(specs["planner"])["cycle_period_s"] == 2.0


def test_the_default_lockstep_cycle_is_the_schemas():
    specs = composed("sim", "--scenario", "hallway", "--lockstep")
    assert specs["world"].params["cycle_s"] == 1.0 and specs["cam1.driver"].params["plan_cycle_s"] == 1.0


def test_user_files_and_set_override_the_run_settings_in_that_order(tmp_path: Path):
    path = param_file(tmp_path, {"/**/driver": {"ros__parameters": {"seed": 5}},
                                 "/cam2/driver": {"ros__parameters": {"seed": 6}}})
    specs = composed("sim", "--scenario", "hallway", "--seed", "1", "--params-file", path,
                     "--set", "cam3.driver.seed=7")
    assert [specs[f"cam{k}.driver"].params["seed"] for k in range(1, 5)] == [5, 6, 7, 5]
    assert specs["world"].params["seed"] == 1


@pytest.mark.parametrize(("key", "fqn", "match"), [
    ("/**", "/cam1/driver", True), ("/**/driver", "/cam1/driver", True), ("/**/driver", "/driver", True),
    ("/*/driver", "/cam1/driver", True), ("/*/driver", "/driver", False), ("planner", "/planner", True),
    ("/planner", "/planner", True), ("planner", "/a/planner", False), ("/cam1/*", "/cam1/driver", True),
    ("cam*/driver", "/cam12/driver", True), ("/cam1/driver", "/cam2/driver", False),
])
def test_params_file_keys_match_nodes_as_rcl_does(key: str, fqn: str, match: bool):
    assert key_matches(key, fqn) is match


def test_a_node_without_a_schema_is_an_error():
    from orchestrator.params import schema_for

    with pytest.raises(ParamError, match=r"ptz_sim/nope_node has no parameter schema \(looked for "
                                         r"ptz_sim/params/nope.yaml and ptz_sim/params/nope_node.yaml\)"):
        schema_for("ptz_sim", "nope_node")
    assert schema_for("ptz_control", "game_node").node == "game_node"
    assert schema_for("ptz_sim", "camera_driver_node").node == "camera_driver"


@pytest.mark.ros
def test_an_integer_rate_for_the_tracker_runs_it_at_20_hz(ros, tmp_path: Path):
    """`ptz live --set tracker.publish_rate_hz=20` (README's example): the tracker starts with 20.0 and
    publishes /tracks on the 50 ms grid."""
    from ptz_msgs.msg import TrackArray

    probe = ros.make_node("probe")
    tracks = ros.collect(probe, TrackArray, "/tracks")
    run_dir = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, str(SCRIPT), "live", "--scenario", "hallway", "--quiet",
                             "--duration", "600", "--run-dir", str(run_dir),
                             "--set", "tracker.publish_rate_hz=20"],
                            env=ros.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        tracks.wait_for(5, timeout_s=120.0)
    finally:
        proc.terminate()
        out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, out
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in tracks.messages]
    gaps = [b - a for a, b in itertools.pairwise(stamps)]
    assert min(gaps) == 50_000_000 and all(g % 50_000_000 == 0 for g in gaps), gaps
    log = (run_dir / "tracker.log").read_text()  # complete once the run has stopped
    assert "publishing at 20.0 Hz" in log and "rejected parameter" not in log, log
    assert yaml.safe_load((run_dir / "tracker.params.yaml").read_text())["/tracker"]["ros__parameters"][
        "publish_rate_hz"] == 20.0


def test_a_long_planner_horizon_widens_the_drivers_step_lead():
    """A driver refuses plan steps further ahead than max_step_lead_s (60 s): a 60 x 2 s horizon must
    reach the drivers, while the default horizon leaves their default alone."""
    specs = composed("sim", "--scenario", "hallway", "--set", "planner.horizon_steps=60",
                     "--set", "planner.cycle_period_s=2")
    assert {specs[f"cam{k}.driver"].params["max_step_lead_s"] for k in range(1, 5)} == {124.0}
    assert "max_step_lead_s" not in composed("sim", "--scenario", "hallway")["cam1.driver"].params


def test_lockstep_gives_the_planner_the_largest_budget_unless_the_user_sets_one():
    """`ptz sim --lockstep` is the in-process run (no budget): on a loaded machine a wall-clock budget
    would fall back to a cheaper search and change the plans."""
    assert composed("sim", "--scenario", "hallway", "--lockstep")["planner"].params["budget_s"] == 60.0
    assert "budget_s" not in composed("sim", "--scenario", "hallway")["planner"].params
    mine = composed("sim", "--scenario", "hallway", "--lockstep", "--set", "planner.budget_s=0.5")
    assert mine["planner"].params["budget_s"] == 0.5
