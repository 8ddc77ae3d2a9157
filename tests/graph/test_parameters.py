"""Every node's parameters come from its schema file (<package>/params/<node>.yaml, ptz_core.parameters).

Checked here: a node declares exactly its schema's parameters, with the schema's types, defaults,
descriptions and ranges in the ParameterDescriptor; the shipped config files (the values the
orchestrator passes) set only declared parameters, each to a value its spec accepts; the schema
defaults give the config dataclasses' defaults; a bad override is rejected and the default used.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import pytest
import yaml
from bagdata import require_resources, stock_bags
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter

from ptz_bag.record_node import RecordNode
from ptz_bag.replay_node import ReplayNode
from ptz_common.params import declare_params
from ptz_control.game_node import GameNode
from ptz_control.model import PlannerConfig
from ptz_control.planner_node import PLANNER_CONFIG_PARAMS, PlannerNode, planner_config
from ptz_control.registry import policy_names
from ptz_core.parameters import NodeSchema, ParamSpec, load_schema
from ptz_msgs.srv import SetRate
from ptz_sim.camera_driver_node import CameraDriverNode
from ptz_sim.world_node import WorldNode
from ptz_tracking.tracker_config import TrackerConfig
from ptz_tracking.tracker_node import TRACKER_CONFIG_PARAMS, TrackerNode, tracker_config

SRC = Path(__file__).resolve().parents[2] / "ros2_ws" / "src"
# schema name -> (package, node class); each package's config/<name>.yaml holds that node's values
NODES = {
    "world": ("ptz_sim", WorldNode),
    "camera_driver": ("ptz_sim", CameraDriverNode),
    "planner": ("ptz_control", PlannerNode),
    "game_node": ("ptz_control", GameNode),
    "tracker": ("ptz_tracking", TrackerNode),
    "record": ("ptz_bag", RecordNode),
    "replay": ("ptz_bag", ReplayNode),
}
DYNAMIC_CHOICES = {"planner": {"policy": policy_names()}}
ROS_TYPES = {"bool": ParameterType.PARAMETER_BOOL, "int": ParameterType.PARAMETER_INTEGER,
             "double": ParameterType.PARAMETER_DOUBLE, "string": ParameterType.PARAMETER_STRING,
             "bool_array": ParameterType.PARAMETER_BOOL_ARRAY,
             "int_array": ParameterType.PARAMETER_INTEGER_ARRAY,
             "double_array": ParameterType.PARAMETER_DOUBLE_ARRAY,
             "string_array": ParameterType.PARAMETER_STRING_ARRAY}
RCLPY_OWN = {"use_sim_time", "start_type_description_service"}  # declared by rclpy for every node


def schema(name: str) -> NodeSchema:
    return load_schema(NODES[name][0], name)


def choices_of(name: str, spec: ParamSpec) -> Any:
    return DYNAMIC_CHOICES.get(name, {}).get(spec.name, spec.choices)


# ------------------------------------------------------------------ the shipped files
def test_every_package_ships_a_schema_for_each_config_file():
    for pkg in sorted({p for p, _ in NODES.values()}):
        configs = {f.stem for f in (SRC / pkg / "config").glob("*.yaml")}
        schemas = {f.stem for f in (SRC / pkg / pkg / "params").glob("*.yaml")}
        assert configs == schemas == {n for n, (p, _) in NODES.items() if p == pkg}, pkg


@pytest.mark.parametrize("name", sorted(NODES))
def test_the_config_file_sets_declared_parameters_to_values_their_specs_accept(name: str):
    pkg = NODES[name][0]
    doc = yaml.safe_load((SRC / pkg / "config" / f"{name}.yaml").read_text())
    (node_key, section), = doc.items()
    assert node_key in (f"/**/{name}", "/**")  # any namespace: `--namespace` moves the nodes
    values = section["ros__parameters"]
    sch = schema(name)
    unknown = sorted(set(values) - set(sch.names()))
    assert not unknown, f"config/{name}.yaml sets parameters {name} does not declare: {unknown}"
    problems = [sch[k].problem(v, choices=choices_of(name, sch[k])) for k, v in values.items()]
    assert [p for p in problems if p] == []


def test_the_schema_defaults_are_the_config_dataclasses_defaults():
    def fields(cfg: Any, names: tuple[str, ...]) -> dict[str, Any]:
        return {f: getattr(cfg, f) for f in names}

    planner_fields = ("dt_s", *PLANNER_CONFIG_PARAMS)
    assert fields(planner_config(schema("planner").defaults()), planner_fields) == fields(
        PlannerConfig(), planner_fields)
    tracker_fields = ("motion_order", "q_horizontal_m2_s3", "q_vertical_m2_s3", *TRACKER_CONFIG_PARAMS)
    inf = {f: math.inf for f in ("gps_swap_margin", "camera_noise_dof") if getattr(TrackerConfig(), f) >= 1e9}
    assert fields(tracker_config(schema("tracker").defaults()), tracker_fields) == fields(
        dataclasses.replace(TrackerConfig(), **inf), tracker_fields)


def test_a_large_value_stands_for_inf_in_the_tracker_config():
    values = schema("tracker").defaults() | {"gps_swap_margin": 1e9, "camera_noise_dof": 5.0}
    cfg = tracker_config(values)
    assert cfg.gps_swap_margin == math.inf and cfg.camera_noise_dof == 5.0


# ------------------------------------------------------------------ what the nodes declare
def start(ros, name: str, tmp_path: Path, **overrides: Any):
    """The node of schema `name` in-process, with what it needs to start (a camera, a bag, a folder)."""
    needs = {"camera_driver": {"camera_id": "cam1"}, "record": {"output": str(tmp_path / "bag")},
             "replay": {"exit_on_end": False}}.get(name, {})
    if name == "replay":
        require_resources()
        needs["bag_path"] = str(stock_bags()[0])
    values = needs | overrides
    node = NODES[name][1](context=ros.context,
                          parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
    ros.add_node(node)
    return node, values


def expected_description(spec: ParamSpec, choices: Any) -> str:
    """What ptz_common.params.declare puts in the descriptor: the description, then the choices."""
    return spec.description + (f" One of: {', '.join(map(str, choices))}." if choices is not None else "")


def check_descriptor(node, name: str, spec: ParamSpec) -> None:
    d = node.describe_parameter(spec.name)
    assert d.type == ROS_TYPES[spec.type], spec.name
    assert d.description == expected_description(spec, choices_of(name, spec)), spec.name
    assert d.read_only == spec.read_only, spec.name
    bounded = spec.min is not None or spec.max is not None
    fp = [(r.from_value, r.to_value) for r in d.floating_point_range]
    ints = [(r.from_value, r.to_value) for r in d.integer_range]
    if spec.type == "double" and bounded:
        assert fp == [(spec.min if spec.min is not None else -1e300,
                       spec.max if spec.max is not None else 1e300)], spec.name
    else:
        assert fp == [], spec.name
    if spec.type == "int" and bounded:
        assert ints == [(spec.min if spec.min is not None else -(2**62),
                         spec.max if spec.max is not None else 2**62)], spec.name
    else:
        assert ints == [], spec.name


@pytest.mark.ros
@pytest.mark.parametrize("name", sorted(NODES))
def test_a_node_declares_exactly_its_schema(ros, tmp_path: Path, name: str):
    node, given = start(ros, name, tmp_path)
    sch = schema(name)
    declared = [n for n in node._parameters if n not in RCLPY_OWN]
    assert declared == sch.names()  # every parameter, in the schema's order, and no other
    for spec in sch:
        check_descriptor(node, name, spec)
        value = node.get_parameter(spec.name).value
        expected = given.get(spec.name, spec.default)
        assert (list(value) if spec.type.endswith("_array") else value) == expected, spec.name


@pytest.mark.ros
def test_a_bad_override_is_rejected_counted_and_the_default_used(ros, tmp_path: Path):
    node, _ = start(ros, "world", tmp_path, rate=1000.0, seed=7, loop="yes")
    assert node.params["rate"] == 1.0 and node.get_parameter("rate").value == 1.0  # above its max 100
    assert node.params["loop"] is False  # a string for a bool
    assert node.params["seed"] == 7  # a good override is kept
    assert node.health.rejections["bad_parameter"] == 2


@pytest.mark.ros
def test_the_world_takes_set_rate_within_the_rate_parameters_range(ros, tmp_path: Path):
    node, _ = start(ros, "world", tmp_path, publish_clock=True)
    top = schema("world")["rate"].max
    bad = node._on_set_rate(SetRate.Request(rate=top * 10), SetRate.Response())
    assert not bad.success and bad.message == "rate must be in [0.01, 100], got 1000.0"
    ok = node._on_set_rate(SetRate.Request(rate=top), SetRate.Response())
    assert ok.success and node.rate == top


@pytest.mark.ros
def test_dynamic_choices_must_be_given_for_exactly_the_specs_that_have_them(ros):
    node = ros.make_node("choices_probe")
    specs = schema("planner")
    with pytest.raises(ValueError, match="dynamic-choice parameters are"):
        declare_params(node, specs, None)
    with pytest.raises(ValueError, match="dynamic-choice parameters are"):
        declare_params(node, specs, None, choices={"policy": ["static"], "scenario": ["exercise"]})
