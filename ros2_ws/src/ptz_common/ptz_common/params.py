"""Parameter declaration with description and range; a bad value is rejected, never fatal."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
)
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.node import Node


def _check(name: str, value: Any, default: Any, min_value: float | None, max_value: float | None,
           choices: Sequence[Any] | None) -> str | None:
    """Return why `value` is not acceptable for the parameter, or None when it is."""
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
        why = _check(name, value, default, min_value, max_value, choices)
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


