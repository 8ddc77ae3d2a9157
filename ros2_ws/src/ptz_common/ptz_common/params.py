"""Parameter declaration with description and range; a bad value is rejected, never fatal.

A node declares its parameters from its schema file (ptz_core.parameters) with declare_params.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
)
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.node import Node

from ptz_core.parameters import ParamSpec, value_problem


def declare(node: Node, name: str, default: Any, description: str, *,
            min_value: float | None = None, max_value: float | None = None,
            choices: Sequence[Any] | None = None, read_only: bool = False,
            health: Any | None = None) -> Any:
    """Declare a parameter with a description and range; return its (validated) value.

    A user override that is out of range, of the wrong type or not one of `choices` is rejected with
    an error log (and counted in `health`, a NodeHealth, when given); the default is used instead.
    Later `set_parameters` calls are validated the same way by rclpy's ranges and `choices` check.
    """
    desc = description
    if choices is not None:
        desc += f" One of: {', '.join(map(str, choices))}."
    descriptor = ParameterDescriptor(description=desc, read_only=read_only)
    if isinstance(default, float) and (min_value is not None or max_value is not None):
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=float(min_value if min_value is not None else -1e300),
            to_value=float(max_value if max_value is not None else 1e300), step=0.0)]
    elif isinstance(default, int) and not isinstance(default, bool) and (
            min_value is not None or max_value is not None):
        descriptor.integer_range = [IntegerRange(
            from_value=int(min_value if min_value is not None else -(2**62)),
            to_value=int(max_value if max_value is not None else 2**62), step=1)]
    overrides = node._parameter_overrides
    override = overrides.get(name)
    if override is not None:
        value = override.value
        if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        why = value_problem(name, value, default, min_value, max_value, choices)
        if why is not None:
            node.get_logger().error(f"rejected parameter {why}; using the default {default!r}")
            if health is not None:
                health.reject("bad_parameter", why)
            return node.declare_parameter(name, default, descriptor, ignore_override=True).value
    try:
        return node.declare_parameter(name, default, descriptor).value
    except (InvalidParameterValueException, ParameterException, TypeError) as exc:
        node.get_logger().error(f"rejected parameter {name}: {exc}; using the default {default!r}")
        if health is not None:
            health.reject("bad_parameter", f"{name}: {exc}")
        return node.declare_parameter(name, default, descriptor, ignore_override=True).value


def declare_params(node: Node, specs: Iterable[ParamSpec], health: Any | None,
                   choices: Mapping[str, Sequence[Any]] | None = None) -> dict[str, Any]:
    """Declare every spec in order with `declare` (a bad override is rejected, the default used).

    Returns the values by parameter name. `choices` gives the allowed values of the specs marked
    dynamic_choices (known only at start, e.g. the registered policies): one list for each of them.
    """
    specs = tuple(specs)
    given = dict(choices or {})
    dynamic = {s.name for s in specs if s.dynamic_choices}
    if set(given) != dynamic:
        raise ValueError(f"choices given for {sorted(given)}, but the dynamic-choice parameters are "
                         f"{sorted(dynamic)}")
    return {s.name: declare(node, s.name, s.default, s.description, min_value=s.min, max_value=s.max,
                            choices=given.get(s.name, s.choices), read_only=s.read_only, health=health)
            for s in specs}
