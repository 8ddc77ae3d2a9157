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
(int and double only, inclusive); ``choices`` (the values allowed); ``dynamic_choices`` (true: the
choices are known only at start and the node passes them, e.g. the registered policies);
``read_only`` (rclpy refuses a set at run time). An integer is accepted for a double, as the nodes
accept one. The loader checks the schema itself: an unknown key or type, a default of the wrong type
or outside its own bounds or choices is a SchemaError naming the file and the key.
"""

from __future__ import annotations

import contextlib
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from importlib.resources import files
from typing import Any

import yaml

SCALAR_TYPES: dict[str, tuple[type, ...]] = {"bool": (bool,), "int": (int,), "double": (float, int),
                                             "string": (str,)}
TYPES = (*SCALAR_TYPES, *(f"{t}_array" for t in SCALAR_TYPES))
SPEC_KEYS = ("type", "default", "description", "min", "max", "choices", "dynamic_choices", "read_only")
_REQUIRED = ("type", "default", "description")
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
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
    dynamic_choices: bool = False
    read_only: bool = False

    def problem(self, value: Any, choices: Sequence[Any] | None = None) -> str | None:
        """Why `value` is not acceptable for this parameter, or None; `choices` stands in for dynamic ones."""
        why = type_problem(self.type, value)
        if why is not None:
            return f"{self.name}: {why}"
        allowed = self.choices if choices is None else choices
        return value_problem(self.name, value, self.default, self.min, self.max, allowed)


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
        return {s.name: list(s.default) if isinstance(s.default, list) else s.default for s in self.specs}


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
    if raw.get("dynamic_choices", False):
        raise fail("choices", "give choices or dynamic_choices, not both")
    return tuple(values)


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
    spec = ParamSpec(name, param_type, default, raw["description"], lo, hi, _choices(raw, param_type, fail),
                     _flag(raw, "dynamic_choices", fail), _flag(raw, "read_only", fail))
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
