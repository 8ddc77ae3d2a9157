"""Every node's parameters come from its schema file (<package>/params/<node>.yaml, ptz_core.parameters).

Checked here: a node declares exactly its schema's parameters, with the schema's types, defaults,
descriptions, ranges and read-only flags in the ParameterDescriptor; the shipped config files (the
values the orchestrator passes) set only declared parameters, each to its spec's default; the config
dataclasses' defaults are the schema defaults and every field is a parameter (but the track-id seed);
a bad override is rejected and the default used; an integer override of a double is taken.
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
from ptz_control.model import FIELD_PARAMS as PLANNER_FIELD_PARAMS
from ptz_control.model import PlannerConfig
from ptz_control.planner_node import PlannerNode
from ptz_control.registry import policy_names
from ptz_core.parameters import NodeSchema, ParamSpec, load_schema
from ptz_drivers.detection_adapter_node import DetectionAdapterNode
from ptz_drivers.detector_node import DetectorNode
from ptz_drivers.driver_node import PtzDriverNode
from ptz_msgs.srv import SetRate
from ptz_sim.camera_driver_node import CameraDriverNode
from ptz_sim.world_node import WorldNode
from ptz_tf.camera_tf_node import CameraTfNode
from ptz_tracking.tracker_config import FIELD_PARAMS as TRACKER_FIELD_PARAMS
from ptz_tracking.tracker_config import TrackerConfig
from ptz_tracking.tracker_node import TrackerNode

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
    "camera_tf": ("ptz_tf", CameraTfNode),
    "device_driver": ("ptz_drivers", PtzDriverNode),
    "detection_adapter": ("ptz_drivers", DetectionAdapterNode),
    "detector": ("ptz_drivers", DetectorNode),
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
    # the values are the declarations' (one source): a different value belongs in the schema
    differ = {k: (v, sch.default(k)) for k, v in values.items() if v != sch.default(k)}
    assert differ == {}, f"config/{name}.yaml: values other than the schema defaults: {differ}"


def comparable(cfg: Any) -> dict[str, Any]:
    """A config's fields, its motion model as (order, q)."""
    out = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}
    if "motion" in out:
        out["motion"] = (cfg.motion.order, cfg.motion.q.tolist())
    return out


def test_the_config_dataclasses_defaults_are_the_schema_defaults():
    assert comparable(PlannerConfig.from_params(schema("planner").defaults())) == comparable(PlannerConfig())
    assert comparable(TrackerConfig.from_params(schema("tracker").defaults())) == comparable(TrackerConfig())


@pytest.mark.parametrize(("config", "name", "mapped", "not_params"), [
    (PlannerConfig, "planner", PLANNER_FIELD_PARAMS, {"detection", "motion"}),
    (TrackerConfig, "tracker", TRACKER_FIELD_PARAMS, {"seed", "birth_z_range_m"}),
])
def test_every_config_field_is_a_parameter(config: type, name: str, mapped: dict[str, str],
                                           not_params: set[str]):
    """A new field needs its parameter (detection and motion are parameters detection_* and motion_q;
    birth_z_range_m is birth_z_min_m / birth_z_max_m; the seed is derived by the feed)."""
    names = set(schema(name).names())
    missing = [f.name for f in dataclasses.fields(config)
               if f.name not in not_params and mapped.get(f.name, f.name) not in names]
    assert missing == []


def test_a_large_value_stands_for_inf_in_the_tracker_config():
    values = schema("tracker").defaults() | {"gps_swap_margin": 1e9, "camera_noise_dof": 5.0}
    cfg = TrackerConfig.from_params(values)
    assert cfg.gps_swap_margin == math.inf and cfg.camera_noise_dof == 5.0


def test_the_planner_config_takes_the_metrics_detection_and_motion_parameters():
    values = schema("planner").defaults() | {
        "detection_min_height_px": 20.0, "detection_full_height_px": 60.0, "motion_q": 0.5,
        "min_dwell_steps": 12}
    cfg = PlannerConfig.from_params(values)
    assert (cfg.detection.min_height_px, cfg.detection.full_height_px) == (20.0, 60.0)
    assert cfg.motion.order == "PV" and cfg.motion.q.tolist() == [0.5, 0.5, 0.5]
    assert cfg.min_dwell_steps == cfg.max_dwell_steps == 12  # the longest dwell raised to the shortest
    with pytest.raises(ValueError, match="full_height_px"):
        PlannerConfig.from_params(values | {"detection_full_height_px": 10.0})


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
def test_an_integer_override_of_a_double_is_taken(ros, tmp_path: Path):
    node, _ = start(ros, "tracker", tmp_path, publish_rate_hz=20)
    assert node.params["publish_rate_hz"] == 20.0 and isinstance(node.params["publish_rate_hz"], float)
    assert node.get_parameter("publish_rate_hz").type_ == Parameter.Type.DOUBLE
    assert node.feed.rate_hz == 20.0 and "bad_parameter" not in node.health.rejections


@pytest.mark.ros
def test_the_world_takes_set_rate_as_a_set_of_its_rate_parameter(ros, tmp_path: Path):
    node, _ = start(ros, "world", tmp_path, publish_clock=True)
    top = schema("world")["rate"].max
    bad = node._on_set_rate(SetRate.Request(rate=top * 10), SetRate.Response())
    assert not bad.success and "out of range" in bad.message and "100.0" in bad.message
    assert node.health.rejections["refused_parameter"] == 1
    ok = node._on_set_rate(SetRate.Request(rate=top), SetRate.Response())
    assert ok.success and node.rate == top and node.get_parameter("rate").value == top
    assert node.set_parameters([Parameter("rate", value=2)])[0].successful  # an integer for the double
    assert node.rate == 2.0


@pytest.mark.ros
def test_the_world_refuses_a_rate_without_its_clock(ros, tmp_path: Path):
    node, _ = start(ros, "world", tmp_path)
    res = node._on_set_rate(SetRate.Request(rate=2.0), SetRate.Response())
    assert not res.success and res.message == "rate applies only with publish_clock"
    assert node.rate == 1.0 and node.get_parameter("rate").value == 1.0


@pytest.mark.ros
def test_dynamic_choices_must_be_given_for_exactly_the_specs_that_have_them(ros):
    node = ros.make_node("choices_probe")
    specs = schema("planner")
    with pytest.raises(ValueError, match="dynamic-choice parameters are"):
        declare_params(node, specs, None, choices={})
    with pytest.raises(ValueError, match="dynamic-choice parameters are"):
        declare_params(node, specs, None, choices={"policy": ["static"], "scenario": ["exercise"]})


@pytest.mark.ros
@pytest.mark.parametrize(("name", "overrides", "check"), [
    ("planner", {"detection_full_height_px": 5.0},
     lambda node: node.config.detection.full_height_px == 40.0),
    ("tracker", {"birth_z_min_m": 3.0, "birth_z_max_m": 1.0},
     lambda node: node.feed.config.birth_z_range_m == (0.2, 2.5)),
])
def test_values_that_do_not_fit_together_at_start_give_the_default_configuration(ros, tmp_path: Path, name,
                                                                                 overrides, check):
    node, _ = start(ros, name, tmp_path, **overrides)  # each value passes alone: declared as given
    assert node.health.rejections["bad_parameter"] == 1 and check(node)
