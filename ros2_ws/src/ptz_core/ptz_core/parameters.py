"""Node parameter schemas: every parameter of a node declared once, in the node's YAML file (no ROS).

The pattern of generate_parameter_library (one parameters file per node giving each parameter's
type, default, description, validation and read_only, from which the node's declarations come),
without its code generation. A package keeps ``<package>/params/<node>.yaml``; the node declares
from it with ptz_common.params.declare_params, and ROS-free code (tests, tools) reads the same file
with load_schema. A schema file is one mapping, node name -> parameter name -> spec, in declaration
order::

    planner:
      horizon_steps:
        type: int
        default: 20
        min: 2
        max: 60
        description: Planning horizon H in cycles.

Spec keys: ``type`` (one of TYPES), ``default`` and ``description`` are required; ``min`` / ``max``
(int and double only, inclusive); ``choices`` (the values allowed); ``dynamic_choices`` (the choices
are known only at run time: ``module:function`` names a function returning them, e.g.
``ptz_control.registry:policy_names``, so the node and the orchestrator's start-up check ask the same
one); ``format`` (``regex``: a string that must compile as a Python regular expression, so a bad
pattern is refused naming its parameter, not a crash later); ``read_only`` (true: fixed when the node
starts, rclpy refuses a set at run time with the reason; false: the node applies a new value at its
next cycle). An integer is accepted for a double (converted by ``ParamSpec.coerce``), as the nodes and
the orchestrator accept one. The loader checks the schema itself: an unknown key or type, a default of
the wrong type or outside its own bounds or choices is a SchemaError naming the file and the key.

Beyond one value (``ParamSpec.problem``), ``NodeSchema.refusal`` says why a node refuses a name and
value (unknown, read-only at run time, wrong type, out of range, not a choice) and
``ParamSpec.allowed`` what it would take: the text of the nodes' set_parameters refusals
(ptz_common.params) and of the orchestrator's one-line start-up errors alike.
"""

from __future__ import annotations

import contextlib
import difflib
import importlib
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from importlib.resources import files
from typing import Any

import yaml

SCALAR_TYPES: dict[str, tuple[type, ...]] = {"bool": (bool,), "int": (int,), "double": (float, int),
                                             "string": (str,)}
TYPES = (*SCALAR_TYPES, *(f"{t}_array" for t in SCALAR_TYPES))
SPEC_KEYS = ("type", "default", "description", "min", "max", "choices", "dynamic_choices", "read_only",
             "format")
FORMATS = ("regex",)  # string parameters whose text must also parse as one
_REQUIRED = ("type", "default", "description")
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_PROVIDER = re.compile(r"^[A-Za-z_][A-Za-z0-9_.]*:[A-Za-z_][A-Za-z0-9_]*$")
_Fail = Callable[[str, str], "SchemaError"]  # (key, why) -> the error naming file, node, parameter, key


class SchemaError(ValueError):
    """A parameter schema file that is not valid; the message names the file and the key."""


def value_problem(name: str, value: Any, default: Any, min_value: float | None, max_value: float | None,
                  choices: Sequence[Any] | None) -> str | None:
    """Why `value` is not acceptable for a parameter with this default, range and choices, or None.

    The check a node applies to a user's override before declaring it (ptz_common.params.declare).
    """
    if isinstance(default, bool) != isinstance(value, bool):
        return f"{name}: expected {type(default).__name__}, got {value!r}"
    if isinstance(default, (int, float)) and not isinstance(default, bool):
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            return f"{name}: expected a number, got {value!r}"
        if value != value:  # NaN
            return f"{name}: NaN is not allowed"
        if min_value is not None and value < min_value:
            return f"{name}: {value} is below the minimum {min_value}"
        if max_value is not None and value > max_value:
            return f"{name}: {value} is above the maximum {max_value}"
    if choices is not None and value not in choices:
        return f"{name}: {value!r} is not one of {list(choices)}"
    return None


def format_problem(name: str, fmt: str | None, value: Any) -> str | None:
    """Why a string `value` does not parse in its parameter's `format` (FORMATS), or None."""
    if fmt == "regex" and isinstance(value, str) and value:
        try:
            re.compile(value)
        except re.error as exc:
            return f"{name}: {value!r} is not a regular expression ({exc})"
    return None


def _scalar_problem(scalar_type: str, value: Any) -> str | None:
    """Why `value` is not of the scalar type (bool is not an int; an int is a double), or None."""
    is_bool = isinstance(value, bool)
    if isinstance(value, SCALAR_TYPES[scalar_type]) and is_bool == (scalar_type == "bool"):
        return None
    hint = ""
    if isinstance(value, str) and scalar_type in ("int", "double") and "e" in value.lower():
        with contextlib.suppress(ValueError):
            float(value)
            hint = " (YAML reads 1e9 as text: write 1.0e+9)"
    return f"expected {scalar_type}, got {value!r}{hint}"


def type_problem(param_type: str, value: Any) -> str | None:
    """Why `value` does not have the parameter type, or None; an array must hold one or more items."""
    if not param_type.endswith("_array"):
        return _scalar_problem(param_type, value)
    if not isinstance(value, (list, tuple)) or not value:
        return f"expected a non-empty list ({param_type}), got {value!r}"
    scalar = param_type.removesuffix("_array")
    for k, item in enumerate(value):
        why = _scalar_problem(scalar, item)
        if why is None and scalar == "double" and not isinstance(item, float):
            why = f"expected double, got {item!r} (write {item}.0: a node declares the array as given)"
        if why is not None:
            return f"item {k}: {why}"
    return None


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: its type (TYPES), default, description, bounds or choices, and read_only."""

    name: str
    type: str
    default: Any
    description: str
    min: float | None = None
    max: float | None = None
    choices: tuple[Any, ...] | None = None
    dynamic_choices: str | None = None  # "module:function" giving the choices at run time
    read_only: bool = False
    format: str | None = None  # one of FORMATS

    def problem(self, value: Any, choices: Sequence[Any] | None = None) -> str | None:
        """Why `value` is not acceptable for this parameter, or None; `choices` stands in for dynamic ones."""
        why = type_problem(self.type, value)
        if why is not None:
            return f"{self.name}: {why}"
        why = format_problem(self.name, self.format, value)
        if why is not None:
            return why
        allowed = self.choices if choices is None else choices
        return value_problem(self.name, value, self.default, self.min, self.max, allowed)

    def coerce(self, value: Any) -> Any:
        """The value as the node holds it: an integer for a double becomes a float (rclpy would refuse it)."""
        if self.type == "double" and isinstance(value, int) and not isinstance(value, bool):
            return float(value)
        return value

    def resolved_choices(self) -> tuple[Any, ...] | None:
        """The allowed values: the static ones, or those the dynamic_choices function gives now."""
        if self.dynamic_choices is None:
            return self.choices
        module, _, function = self.dynamic_choices.partition(":")
        return tuple(getattr(importlib.import_module(module), function)())

    def bounds(self, show: Callable[[Any], str] = str) -> str:
        """The range as text: "[2, 60]", ">= 0.0", "<= 9", or "" when unbounded."""
        lo, hi = (None if v is None else show(v) for v in (self.min, self.max))
        if lo is not None and hi is not None:
            return f"[{lo}, {hi}]"
        return f">= {lo}" if lo is not None else f"<= {hi}" if hi is not None else ""

    def allowed(self, choices: Sequence[Any] | None = None) -> str:
        """What the parameter takes, in words: "int in [2, 60]", "one of a, b", "double >= 0.0"."""
        listed = self.choices if choices is None else choices
        if listed is not None:
            return "one of " + ", ".join(map(str, listed))
        kind = self.type.replace("_array", " list")
        bounds = self.bounds()
        return f"{kind} in {bounds}" if bounds.startswith("[") else f"{kind} {bounds}".rstrip()


#: parameters rclpy declares on every node; a parameter file or the orchestrator may set them too
ROS_BUILTIN = (ParamSpec("use_sim_time", "bool", False, "Follow /clock instead of the system clock."),
               ParamSpec("start_type_description_service", "bool", True,
                         "Serve the node's message type descriptions."))


@dataclass(frozen=True)
class NodeSchema:
    """A node's parameters in declaration order, with the file they come from."""

    node: str
    specs: tuple[ParamSpec, ...]
    source: str

    def __iter__(self) -> Iterator[ParamSpec]:
        return iter(self.specs)

    def __getitem__(self, name: str) -> ParamSpec:
        for spec in self.specs:
            if spec.name == name:
                return spec
        raise KeyError(f"{self.source}: {self.node} has no parameter {name!r}")

    def names(self) -> list[str]:
        """The parameter names in declaration order."""
        return [s.name for s in self.specs]

    def defaults(self) -> dict[str, Any]:
        """Parameter name -> default (arrays copied: the specs stay as loaded)."""
        return {s.name: self.default(s.name) for s in self.specs}

    def default(self, name: str) -> Any:
        """One parameter's default (an array copied): what a config dataclass field defaults to."""
        value = self[name].default
        return list(value) if isinstance(value, list) else value

    def dynamic_choices(self) -> dict[str, tuple[Any, ...]]:
        """The allowed values of every dynamic-choice parameter, from its function (imported now)."""
        return {s.name: s.resolved_choices() or () for s in self.specs if s.dynamic_choices}

    def lookup(self, name: str) -> ParamSpec | None:
        """The spec of one of the node's parameters or of rclpy's own (ROS_BUILTIN), else None."""
        for spec in (*self.specs, *ROS_BUILTIN):
            if spec.name == name:
                return spec
        return None

    def refusal(self, name: str, value: Any, choices: Mapping[str, Sequence[Any]] | None = None,
                at_runtime: bool = False) -> str | None:
        """Why the node refuses `name` = `value` (an unknown name, a read-only one set at run time, a
        value its spec refuses), or None. `choices`: the dynamic choices (dynamic_choices())."""
        spec = self.lookup(name)
        if spec is None:
            near = difflib.get_close_matches(name, self.names(), n=1)
            hint = f" (did you mean {near[0]}?)" if near else ""
            return f"{self.node} has no parameter {name!r}{hint}; it has {', '.join(self.names())}"
        if at_runtime and spec.read_only:
            return f"{name} is read-only: it is fixed when the node starts"
        return spec.problem(spec.coerce(value), (choices or {}).get(name))


def _bound(raw: Mapping[str, Any], key: str, param_type: str, fail: _Fail) -> float | None:
    """A `min` / `max` entry, checked against the type (float for a double)."""
    if key not in raw:
        return None
    if param_type not in ("int", "double"):
        raise fail(key, f"only int and double parameters have a {key}, this one is {param_type}")
    why = _scalar_problem(param_type, raw[key])
    if why is not None:
        raise fail(key, why)
    return float(raw[key]) if param_type == "double" else raw[key]


def _choices(raw: Mapping[str, Any], param_type: str, fail: _Fail) -> tuple[Any, ...] | None:
    """The `choices` entry: a non-empty list of values of the parameter type."""
    if "choices" not in raw:
        return None
    values = raw["choices"]
    if not isinstance(values, list) or not values:
        raise fail("choices", f"expected a non-empty list, got {values!r}")
    for v in values:
        why = type_problem(param_type, v)
        if why is not None:
            raise fail("choices", why)
    if raw.get("dynamic_choices") is not None:
        raise fail("choices", "give choices or dynamic_choices, not both")
    return tuple(values)


def _provider(raw: Mapping[str, Any], fail: _Fail) -> str | None:
    """The `dynamic_choices` entry: "module:function" (a function of no arguments returning the choices)."""
    value = raw.get("dynamic_choices")
    if value is None:
        return None
    if not isinstance(value, str) or not _PROVIDER.match(value):
        raise fail("dynamic_choices", f"expected module:function, got {value!r}")
    return value


def _flag(raw: Mapping[str, Any], key: str, fail: _Fail) -> bool:
    """A true / false entry, false when absent."""
    value = raw.get(key, False)
    if not isinstance(value, bool):
        raise fail(key, f"expected true or false, got {value!r}")
    return value


def parse_spec(name: str, raw: Any, where: str) -> ParamSpec:
    """One parameter's entry of a schema file -> ParamSpec; `where` is "file: node.name" for errors."""

    def fail(key: str, why: str) -> SchemaError:
        return SchemaError(f"{where}.{key}: {why}")

    if not _NAME.match(str(name)):
        raise SchemaError(f"{where}: not a parameter name (letters, digits, _; a letter first)")
    if not isinstance(raw, dict):
        raise SchemaError(f"{where}: expected a mapping of {', '.join(SPEC_KEYS)}, got {raw!r}")
    unknown = sorted(set(raw) - set(SPEC_KEYS))
    if unknown:
        raise fail(unknown[0], f"unknown key (allowed: {', '.join(SPEC_KEYS)})")
    for key in _REQUIRED:
        if key not in raw:
            raise fail(key, "missing")
    param_type = raw["type"]
    if param_type not in TYPES:
        raise fail("type", f"unknown type {param_type!r} (one of {', '.join(TYPES)})")
    if not isinstance(raw["description"], str) or not raw["description"].strip():
        raise fail("description", "expected a non-empty text")
    lo, hi = _bound(raw, "min", param_type, fail), _bound(raw, "max", param_type, fail)
    if lo is not None and hi is not None and lo > hi:
        raise fail("max", f"{hi} is below the min {lo}")
    default = raw["default"]
    if param_type == "double" and isinstance(default, int) and not isinstance(default, bool):
        default = float(default)
    if isinstance(default, list):
        default = list(default)
    fmt = raw.get("format")
    if fmt is not None and (fmt not in FORMATS or param_type != "string"):
        raise fail("format", f"expected one of {', '.join(FORMATS)} on a string parameter, got {fmt!r}")
    spec = ParamSpec(name, param_type, default, raw["description"], lo, hi, _choices(raw, param_type, fail),
                     _provider(raw, fail), _flag(raw, "read_only", fail), fmt)
    why = spec.problem(default)  # dynamic choices are checked when the node passes them
    if why is not None:
        raise fail("default", why.removeprefix(f"{name}: "))
    return spec


def parse_schema(text: str, source: str, node: str | None = None) -> NodeSchema:
    """A schema file's text -> NodeSchema; `node`, when given, is the node name the file must hold."""
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise SchemaError(f"{source}: not valid YAML: {exc}") from exc
    if not isinstance(doc, dict) or len(doc) != 1:
        raise SchemaError(f"{source}: expected one mapping, node name -> parameters")
    name, params = next(iter(doc.items()))
    if node is not None and name != node:
        raise SchemaError(f"{source}: holds the parameters of {name!r}, expected {node!r}")
    if not isinstance(params, dict) or not params:
        raise SchemaError(f"{source}: {name}: expected a mapping of parameter name -> spec")
    specs = tuple(parse_spec(p, raw, f"{source}: {name}.{p}") for p, raw in params.items())
    return NodeSchema(name, specs, source)


def load_schema(package: str, node: str) -> NodeSchema:
    """The schema of `node` shipped in `package` (``<package>/params/<node>.yaml``, package data)."""
    source = f"{package}/params/{node}.yaml"
    resource = files(package) / "params" / f"{node}.yaml"
    try:
        text = resource.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise SchemaError(f"{source}: no such schema file (is params/*.yaml package data?)") from exc
    return parse_schema(text, source, node)
