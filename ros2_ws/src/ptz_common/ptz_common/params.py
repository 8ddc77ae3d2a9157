"""Parameter declaration and run-time sets from a node's schema; a bad value is refused, never fatal.

A node declares its parameters from its schema file (ptz_core.parameters) with declare_params. At
start a bad override is rejected (logged, counted, the default used); at run time (set_parameters)
a read-only parameter is refused by rclpy with its reason, any other is checked by its spec (an
integer is accepted for a double) and by the node's own cross-check before it is set, and a set that
succeeded reaches the node's `on_change` so it applies the value at its next cycle. Refusals are
counted as ``refused_parameter`` in /diagnostics.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

from ptz_core.parameters import NodeSchema, ParamSpec, format_problem, value_problem

#: (values after the set) -> why the node refuses them together, or None (e.g. min <= max dwell)
Validator = Callable[[Mapping[str, Any]], "str | None"]
#: (name -> new value of every parameter a successful set changed) -> None
ChangeHandler = Callable[[dict[str, Any]], None]


def refuses_unbuildable(build: Callable[[Mapping[str, Any]], Any]) -> Validator:
    """A validator giving the ValueError's message when `build` (a configuration's ``from_params``) cannot
    make a configuration of the values: values that pass one by one but not together."""
    def validate(values: Mapping[str, Any]) -> str | None:
        try:
            build(values)
        except ValueError as exc:
            return str(exc)
        return None

    return validate


def declare(node: Node, name: str, default: Any, description: str, *,
            min_value: float | None = None, max_value: float | None = None,
            choices: Sequence[Any] | None = None, read_only: bool = False,
            health: Any | None = None, fmt: str | None = None) -> Any:
    """Declare a parameter with a description and range; return its (validated) value.

    A user override that is out of range, of the wrong type, not one of `choices` or not in its
    format `fmt` (ptz_core.parameters.FORMATS) is rejected with
    an error log (and counted in `health`, a NodeHealth, when given); the default is used instead.
    An integer override of a double parameter is taken as that double.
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
        as_double = isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool)
        if as_double:
            value = float(value)
        why = value_problem(name, value, default, min_value, max_value, choices) or \
            format_problem(name, fmt, value)
        if why is not None:
            node.get_logger().error(f"rejected parameter {why}; using the default {default!r}")
            if health is not None:
                health.reject("bad_parameter", why)
            return node.declare_parameter(name, default, descriptor, ignore_override=True).value
        if as_double:  # rclpy would refuse the integer: declare the double it stands for
            return node.declare_parameter(name, value, descriptor, ignore_override=True).value
    try:
        return node.declare_parameter(name, default, descriptor).value
    except (InvalidParameterValueException, ParameterException, TypeError) as exc:
        node.get_logger().error(f"rejected parameter {name}: {exc}; using the default {default!r}")
        if health is not None:
            health.reject("bad_parameter", f"{name}: {exc}")
        return node.declare_parameter(name, default, descriptor, ignore_override=True).value


def declare_params(node: Node, specs: Iterable[ParamSpec], health: Any | None,
                   choices: Mapping[str, Sequence[Any]] | None = None, *,
                   validate: Validator | None = None, on_change: ChangeHandler | None = None
                   ) -> dict[str, Any]:
    """Declare every spec in order with `declare` (a bad override is rejected, the default used), then
    watch run-time sets (RuntimeParams).

    Returns the values by parameter name; the dict is kept current by every successful set.
    `choices` gives the allowed values of the specs marked dynamic_choices, one list for each of them
    (default: what their dynamic_choices function returns). `validate` cross-checks the values a set
    would give; `on_change` receives the changed values after a successful set.
    """
    specs = tuple(specs)
    dynamic = {s.name for s in specs if s.dynamic_choices}
    given = dict(choices) if choices is not None else {s.name: s.resolved_choices() or ()
                                                       for s in specs if s.dynamic_choices}
    if set(given) != dynamic:
        raise ValueError(f"choices given for {sorted(given)}, but the dynamic-choice parameters are "
                         f"{sorted(dynamic)}")
    values = {s.name: _plain(s, declare(node, s.name, s.default, s.description, min_value=s.min,
                                        max_value=s.max, choices=given.get(s.name, s.choices),
                                        read_only=s.read_only, health=health, fmt=s.format))
              for s in specs}
    RuntimeParams(node, specs, values, health, given, validate, on_change)
    return values


def _plain(spec: ParamSpec, value: Any) -> Any:
    """A parameter value as the schema has it (arrays as lists, not array.array)."""
    return list(value) if spec.type.endswith("_array") else value


class RuntimeParams:
    """The set_parameters side of a node's schema: convert, check, count, apply.

    pre-set: an integer for a double becomes the double (rclpy checks the type before anything else),
    and a set the node will refuse is counted (``refused_parameter``) and logged; on-set: the reason of
    the refusal (ptz_core.parameters.NodeSchema.refusal: read-only, type, range, choices; then the
    node's `validate` on the values the set would give); post-set: `values` updated, `on_change` told.
    Parameters outside the schema (rclpy's use_sim_time) pass through untouched.
    """

    def __init__(self, node: Node, specs: Sequence[ParamSpec], values: dict[str, Any], health: Any | None,
                 choices: Mapping[str, Sequence[Any]], validate: Validator | None,
                 on_change: ChangeHandler | None) -> None:
        self.node, self.values, self.health = node, values, health
        self.schema = NodeSchema(node.get_name(), tuple(specs), "")
        self.specs = {s.name: s for s in specs}
        self.choices, self.validate, self.on_change = dict(choices), validate, on_change
        node.add_pre_set_parameters_callback(self._pre_set)
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    def _refusal(self, param: Parameter) -> str | None:
        return self.schema.refusal(param.name, _plain(self.specs[param.name], param.value), self.choices,
                                   at_runtime=True)

    def _refuse(self, why: str) -> None:
        if self.health is not None:
            self.health.reject("refused_parameter", why)
        else:
            self.node.get_logger().warning(f"refused parameter {why}")

    def _pre_set(self, params: list[Parameter]) -> list[Parameter]:
        out = []
        for p in params:
            spec = self.specs.get(p.name)
            if spec is not None and spec.type == "double" and p.type_ == Parameter.Type.INTEGER:
                p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            if spec is not None and (why := self._refusal(p)) is not None:
                self._refuse(why)
            out.append(p)
        return out

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        mine = [p for p in params if p.name in self.specs]
        for p in mine:
            why = self._refusal(p)
            if why is not None:
                return SetParametersResult(successful=False, reason=why)
        if mine and self.validate is not None:
            after = {**self.values, **{p.name: _plain(self.specs[p.name], p.value) for p in mine}}
            why = self.validate(after)
            if why is not None:
                self._refuse(why)
                return SetParametersResult(successful=False, reason=why)
        return SetParametersResult(successful=True)

    def _post_set(self, params: list[Parameter]) -> None:
        changed = {p.name: _plain(self.specs[p.name], p.value) for p in params if p.name in self.specs}
        if not changed:
            return
        self.values.update(changed)
        if self.health is not None:
            self.health.count("parameter_sets", len(changed))
        if self.on_change is not None:
            self.on_change(changed)
