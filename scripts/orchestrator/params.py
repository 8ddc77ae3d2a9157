"""The start-up check of a run's parameters against the nodes' schemas (ROS-free, before any node starts).

Every node of a run has a schema (``<package>/params/<node>.yaml``, ptz_core.parameters), found from
its package and executable, so a node added to a composition is checked without more code here.
A node's values come in layers: the schema's defaults, its package's shipped config file, this run's
settings (``--policy``, ``--rate``, ...), the user's ``--params-file`` sections that match the node
(ROS rules: ``/**``, ``/**/driver``, ``/cam1/driver``, ``planner``), then ``--set node.param=value``
(node = the node's label, e.g. ``cam1.driver``, or its name, ``driver`` for every driver). Every
entry of every layer is checked: an unknown node label or parameter, a wrong type, a value out of
range or not a choice is a ParamError whose message is one line naming the node, the parameter, the
value, where it came from and what is allowed. An integer given for a double is converted (rclpy
refuses an integer for a double from a parameter file). ``effective`` gives a node's final values,
from which the orchestrator derives others (the lockstep cycle from the planner's cycle_period_s).
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from typing import Any

import yaml

from ptz_core.parameters import NodeSchema, load_schema

# where this run's settings come from, for the messages (the rest: the orchestrator's own)
RUN_OPTIONS = {"policy": "--policy", "search_mode": "--search-mode", "scenario": "--scenario",
               "seed": "--seed", "rate": "--rate", "bag_path": "the BAG argument",
               "output": "the bag directory"}


class ParamError(ValueError):
    """A parameter the run cannot start with; the message is one line."""


def schema_for(package: str, executable: str) -> NodeSchema:
    """The schema of a package's node executable: ``params/<executable minus _node>.yaml``, else
    ``params/<executable>.yaml`` (world_node -> world, game_node -> game_node)."""
    names = [executable.removesuffix("_node"), executable]
    for name in names:
        try:
            if (files(package) / "params" / f"{name}.yaml").is_file():
                return load_schema(package, name)
        except ModuleNotFoundError:
            break
    raise ParamError(f"{package}/{executable} has no parameter schema (looked for "
                     f"{' and '.join(f'{package}/params/{n}.yaml' for n in dict.fromkeys(names))})")


def key_matches(key: str, fqn: str) -> bool:
    """Whether a parameter file's node key (``/**``, ``/**/driver``, ``/*/driver``, ``planner``) names
    the node of fully qualified name `fqn`, as rcl matches them."""
    pattern = ""
    for token in str(key).strip().strip("/").split("/"):
        if token == "**":
            pattern += "(?:/[^/]+)*"
        else:
            pattern += "/" + "[^/]*".join(re.escape(part) for part in token.split("*"))
    return re.fullmatch(pattern, fqn) is not None


def _flatten(values: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mappings as ROS names them: {a: {b: 1}} -> {"a.b": 1}."""
    out: dict[str, Any] = {}
    for k, v in values.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def read_param_file(path: Path) -> list[tuple[str, dict[str, Any]]]:
    """(node key, parameters) of each section of a ROS parameter file."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise ParamError(f"--params-file {path}: cannot read it: {exc.strerror}") from exc
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ParamError(f"--params-file {path}: not valid YAML: {' '.join(str(exc).split())}") from exc
    if not isinstance(doc, dict):
        raise ParamError(f"--params-file {path}: expected a mapping node -> ros__parameters")
    out = []
    for key, section in doc.items():
        if not isinstance(section, dict) or not isinstance(section.get("ros__parameters"), dict):
            raise ParamError(f"--params-file {path}: {key}: expected ros__parameters: {{name: value}}")
        out.append((str(key), _flatten(section["ros__parameters"])))
    return out


@dataclass
class UserParams:
    """The user's --params-file sections and --set items of a run."""

    files: list[tuple[Path, str, dict[str, Any]]] = field(default_factory=list)  # (file, key, values)
    sets: list[tuple[str, str, Any, str]] = field(default_factory=list)  # (node label, param, value, item)


def user_params(args: argparse.Namespace) -> UserParams:
    """Parse --params-file and --set (a value is read as YAML, as rcl reads -p values)."""
    user = UserParams()
    for name in getattr(args, "params_file", None) or []:
        path = Path(name).resolve()
        user.files += [(path, key, values) for key, values in read_param_file(path)]
    for item in getattr(args, "set", None) or []:
        key, eq, text = item.partition("=")
        node, _, param = key.rpartition(".")
        if not node or not param or not eq:
            raise ParamError(f"--set expects node.param=value, got {item!r}")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ParamError(f"--set {item}: the value is not YAML: {' '.join(str(exc).split())}") from exc
        user.sets.append((node, param, value, item))
    return user


def _check(label: str, schema: NodeSchema, values: Mapping[str, Any], source: str | Mapping[str, str],
           choices: Mapping[str, Sequence[Any]]) -> dict[str, Any]:
    """The values converted as the node holds them; ParamError for the first one the node refuses."""
    out = {}
    for name, value in values.items():
        why = schema.refusal(name, value, choices)
        where = source if isinstance(source, str) else source.get(name, "the orchestrator's settings")
        if why is not None:
            spec = schema.lookup(name)
            if spec is None:
                raise ParamError(f"{label}: unknown parameter {name} = {value!r} (from {where}): {why}")
            listed = choices.get(name, spec.choices) is not None  # the refusal names the choices
            allowed = "" if listed else f"; allowed: {spec.allowed()}"
            raise ParamError(f"{label}: parameter {name} = {value!r} (from {where}) refused: "
                             f"{why.removeprefix(name + ': ')}{allowed}")
        spec = schema.lookup(name)
        out[name] = spec.coerce(value) if spec is not None else value
    return out


class RunParams:
    """The parameter layers of a run's nodes, checked against their schemas (module doc)."""

    def __init__(self, args: argparse.Namespace) -> None:
        self.user = user_params(args)
        self._schemas: dict[tuple[str, str], tuple[NodeSchema, dict[str, tuple[Any, ...]]]] = {}

    def schema(self, spec: Any) -> tuple[NodeSchema, dict[str, tuple[Any, ...]]]:
        """A NodeSpec's schema and its dynamic choices (cached per package and executable)."""
        key = (spec.package, spec.executable)
        if key not in self._schemas:
            schema = schema_for(*key)
            self._schemas[key] = (schema, schema.dynamic_choices())
        return self._schemas[key]

    def _layers(self, spec: Any) -> Iterator[tuple[str, dict[str, Any], bool]]:
        """(source, values, a user's) of each layer of one node, lowest priority first."""
        for path in spec.param_files:  # the shipped config file(s)
            for key, values in read_param_file(Path(path)):
                if key_matches(key, spec.fqn) or key == spec.name:
                    yield f"{Path(path).name}", values, False
        schema, _ = self.schema(spec)
        for path, key, values in self.user.files:
            if key_matches(key, spec.fqn):
                exact = "*" not in key  # a wildcard section gives each node only what it declares
                mine = {k: v for k, v in values.items() if exact or schema.lookup(k) is not None}
                yield f"--params-file {path} [{key}]", mine, True
        for node, param, value, item in self.user.sets:
            if node in (spec.label, spec.name):
                yield f"--set {item}", {param: value}, True

    def resolve(self, spec: Any) -> tuple[dict[str, Any], dict[str, Any]]:
        """(every parameter the orchestrator passes the node, converted; the node's final values).

        The node reads its shipped file first, then the generated file of what is passed (this run's
        settings, then the user's files and --set), so a later layer wins.
        """
        schema, choices = self.schema(spec)
        effective = schema.defaults()
        passed = _check(spec.label, schema, spec.params, RUN_OPTIONS, choices)
        for source, values, users in self._layers(spec):
            checked = _check(spec.label, schema, values, source, choices)
            (passed if users else effective).update(checked)
        effective.update(passed)
        return passed, effective

    def effective(self, spec: Any) -> dict[str, Any]:
        """The values the node will run with."""
        return self.resolve(spec)[1]

    def apply(self, specs: Sequence[Any]) -> None:
        """Check every node and every user entry; each spec's params become what it is passed. A --set
        label or a file section that names no node of the run, or a wildcard section's parameter that
        no node it names declares, is a ParamError."""
        nodes = ", ".join(dict.fromkeys(s.label for s in specs))
        for node, _, _, item in self.user.sets:
            if not any(node in (s.label, s.name) for s in specs):
                raise ParamError(f"--set {item}: no node {node!r} in this run (its nodes: {nodes})")
        for path, key, values in self.user.files:
            named = [s for s in specs if key_matches(key, s.fqn)]
            if not named:
                raise ParamError(f"--params-file {path}: section {key!r} names no node of this run "
                                 f"(its nodes: {', '.join(s.fqn for s in specs)})")
            for name, value in values.items():
                if not any(self.schema(s)[0].lookup(name) for s in named):
                    raise ParamError(f"--params-file {path} [{key}]: unknown parameter {name} = {value!r}: "
                                     f"no node it names ({', '.join(s.fqn for s in named)}) declares it")
        for spec in specs:
            spec.params = self.resolve(spec)[0]


def _ros_args(node_args: Sequence[str]) -> Iterator[tuple[str, str]]:
    """(flag, argument) of each -p / --param / --params-file / -r / --remap in the --ros-args sections."""
    inside, args = False, list(node_args)
    for k, arg in enumerate(args):
        if arg == "--ros-args":
            inside = True
        elif arg == "--":
            inside = False
        elif inside and arg in ("-p", "--param", "--params-file", "-r", "--remap") and k + 1 < len(args):
            yield arg, args[k + 1]


def check_node_args(package: str, executable: str, node_args: Sequence[str]) -> None:
    """`ptz run`: the -p values and --params-file sections naming the node checked against its schema
    (an executable without a schema, a tool, is not a node: nothing to check)."""
    try:
        schema = schema_for(package, executable)
    except ParamError:
        return
    name, namespace, layers = schema.node, "", []
    for flag, arg in _ros_args(node_args):
        if flag in ("-r", "--remap") and arg.startswith(("__node:=", "__name:=")):
            name = arg.partition(":=")[2]
        elif flag in ("-r", "--remap") and arg.startswith("__ns:="):
            namespace = arg.partition(":=")[2].rstrip("/")
        elif flag in ("-p", "--param"):
            param, sep, text = arg.partition(":=")
            if not sep:
                raise ParamError(f"{flag} {arg}: expected name:=value")
            layers.append((f"{flag} {arg}", {param: yaml.safe_load(text)}, ""))
        else:
            layers += [(f"--params-file {arg} [{key}]", values, key)
                       for key, values in read_param_file(Path(arg))]
    fqn = f"{namespace}/{name}" if namespace.startswith("/") else f"/{namespace}/{name}".replace("//", "/")
    choices = schema.dynamic_choices()
    for source, values, key in layers:
        if not key or key_matches(key, fqn):
            _check(fqn.lstrip("/").replace("/", "."), schema, values, source, choices)
