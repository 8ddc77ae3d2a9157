"""The parameter schema loader (ptz_core.parameters): what it accepts, and the errors a bad schema gets."""

from __future__ import annotations

import pytest

from ptz_core.parameters import ParamSpec, SchemaError, load_schema, parse_schema, value_problem

SOURCE = "pkg/params/demo.yaml"


def schema_text(spec: str) -> str:
    """A one-parameter schema file of node `demo` whose parameter `p` has this spec (YAML lines)."""
    body = "\n".join("    " + line for line in spec.strip().splitlines())
    return f"demo:\n  p:\n{body}\n"


def parse_one(spec: str) -> ParamSpec:
    return parse_schema(schema_text(spec), SOURCE, "demo")["p"]


def test_a_schema_keeps_types_bounds_choices_and_order():
    text = """
demo:
  rate_hz:
    type: double
    default: 2
    min: 0
    max: 1.0e+3
    description: Rate, Hz.
  mode:
    type: string
    default: a
    choices: [a, b]
    read_only: true
    description: Mode.
  ids:
    type: string_array
    default: [""]
    description: Ids.
"""
    schema = parse_schema(text, SOURCE, "demo")
    assert schema.node == "demo" and schema.names() == ["rate_hz", "mode", "ids"]
    rate = schema["rate_hz"]
    assert rate.default == 2.0 and isinstance(rate.default, float)  # an integer is accepted for a double
    assert (rate.min, rate.max) == (0.0, 1000.0) and isinstance(rate.min, float)
    assert schema["mode"].choices == ("a", "b") and schema["mode"].read_only
    assert schema.defaults() == {"rate_hz": 2.0, "mode": "a", "ids": [""]}
    assert [s.name for s in schema] == schema.names()


@pytest.mark.parametrize(("spec", "key", "why"), [
    ("type: int\ndefault: 1\ndescription: d\nunit: s", "p.unit", "unknown key"),
    ("type: integer\ndefault: 1\ndescription: d", "p.type", "unknown type 'integer'"),
    ("default: 1\ndescription: d", "p.type", "missing"),
    ("type: int\ndefault: 1", "p.description", "missing"),
    ("type: int\ndefault: 1.5\ndescription: d", "p.default", "expected int, got 1.5"),
    ("type: int\ndefault: true\ndescription: d", "p.default", "expected int, got True"),
    ("type: bool\ndefault: 0\ndescription: d", "p.default", "expected bool, got 0"),
    ("type: double\ndefault: 1e9\ndescription: d", "p.default", "write 1.0e+9"),
    ("type: double\ndefault: 5.0\nmax: 1.0\ndescription: d", "p.default", "above the maximum 1.0"),
    ("type: int\ndefault: -1\nmin: 0\ndescription: d", "p.default", "below the minimum 0"),
    ("type: double\ndefault: .nan\ndescription: d", "p.default", "NaN is not allowed"),
    ("type: string\ndefault: c\nchoices: [a, b]\ndescription: d", "p.default", "not one of ['a', 'b']"),
    ("type: int\ndefault: 1\nmin: 2\nmax: 1\ndescription: d", "p.max", "below the min 2"),
    ("type: string\ndefault: a\nmin: 0\ndescription: d", "p.min", "only int and double"),
    ("type: int\ndefault: 1\nmax: 2.5\ndescription: d", "p.max", "expected int"),
    ("type: string_array\ndefault: []\ndescription: d", "p.default", "non-empty list"),
    ("type: double_array\ndefault: [0]\ndescription: d", "p.default", "item 0"),
    ("type: string\ndefault: a\nchoices: [a]\ndynamic_choices: m:f\ndescription: d", "p.choices",
     "not both"),
    ("type: string\ndefault: a\ndynamic_choices: true\ndescription: d", "p.dynamic_choices",
     "expected module:function"),
    ("type: string\ndefault: a\nread_only: yes please\ndescription: d", "p.read_only", "true or false"),
    ("type: string\ndefault: a\ndescription: ''", "p.description", "non-empty"),
    ("type: int\ndefault: 1\nformat: regex\ndescription: d", "p.format", "on a string parameter"),
    ("type: string\ndefault: a\nformat: glob\ndescription: d", "p.format", "expected one of regex"),
    ("type: string\ndefault: '('\nformat: regex\ndescription: d", "p.default", "not a regular expression"),
])
def test_a_bad_spec_is_an_error_naming_the_file_and_key(spec: str, key: str, why: str):
    with pytest.raises(SchemaError) as err:
        parse_one(spec)
    message = str(err.value)
    assert message.startswith(f"{SOURCE}: demo.{key}: "), message
    assert why in message


@pytest.mark.parametrize(("text", "why"), [
    ("other:\n  p: {type: int, default: 1, description: d}\n", "of 'other', expected 'demo'"),
    ("demo: {}\n", "expected a mapping of parameter name -> spec"),
    ("a: {}\nb: {}\n", "expected one mapping"),
    ("demo:\n  2p: {type: int, default: 1, description: d}\n", "demo.2p: not a parameter name"),
    ("demo:\n  p: 3\n", "demo.p: expected a mapping"),
    ("demo: [\n", "not valid YAML"),
])
def test_a_bad_file_is_an_error_naming_it(text: str, why: str):
    with pytest.raises(SchemaError) as err:
        parse_schema(text, SOURCE, "demo")
    assert str(err.value).startswith(SOURCE) and why in str(err.value)


def test_a_missing_schema_file_is_named():
    with pytest.raises(SchemaError, match=r"ptz_sim/params/nope\.yaml: no such schema file"):
        load_schema("ptz_sim", "nope")


def test_dynamic_choices_are_checked_against_the_choices_given():
    spec = parse_one("type: string\ndefault: a\ndynamic_choices: ptz_control.registry:policy_names\n"
                     "description: d")
    assert spec.dynamic_choices == "ptz_control.registry:policy_names" and spec.choices is None
    assert "ilie_welch" in spec.resolved_choices()  # what the function gives, asked now
    assert spec.problem("z") is None  # nothing to check against until the node passes the choices
    assert "not one of" in spec.problem("z", choices=["a", "b"])
    assert spec.problem("b", choices=["a", "b"]) is None


def test_values_are_checked_by_type_range_and_choices():
    rate = parse_one("type: double\ndefault: 1.0\nmin: 0.5\ndescription: d")
    assert rate.problem(2) is None  # an integer for a double, as the node accepts it
    assert rate.problem(0.1) == "p: 0.1 is below the minimum 0.5"
    assert rate.problem("2") == "p: expected double, got '2'"
    assert rate.problem("2e3") == "p: expected double, got '2e3' (YAML reads 1e9 as text: write 1.0e+9)"
    ids = parse_one('type: string_array\ndefault: [""]\ndescription: d')
    assert ids.problem(["a", "b"]) is None and ids.problem(["a", 1]) == "p: item 1: expected string, got 1"
    datum = parse_one("type: double_array\ndefault: [0.0]\ndescription: d")
    assert datum.problem([1.0, 2.0, 3.0]) is None and "item 0" in datum.problem([1, 2.0, 3.0])
    count = parse_one("type: int\ndefault: 1\ndescription: d")
    assert count.problem(True) == "p: expected int, got True"


def test_value_problem_is_the_override_check_of_the_nodes():
    assert value_problem("x", 3, 1.0, 0.0, 2.0, None) == "x: 3 is above the maximum 2.0"
    assert value_problem("x", True, 1.0, None, None, None) == "x: expected float, got True"
    assert value_problem("x", "a", 1, None, None, None) == "x: expected a number, got 'a'"
    assert value_problem("x", "c", "a", None, None, ("a", "b")) == "x: 'c' is not one of ['a', 'b']"
    assert value_problem("x", 1.5, 1.0, 0.0, 2.0, None) is None


def test_an_integer_for_a_double_is_converted_and_nothing_else_is():
    rate = parse_one("type: double\ndefault: 1.0\ndescription: d")
    assert rate.coerce(20) == 20.0 and isinstance(rate.coerce(20), float)
    assert rate.coerce(True) is True and rate.coerce("2") == "2"  # refused by problem(), not converted
    count = parse_one("type: int\ndefault: 1\ndescription: d")
    assert count.coerce(3) == 3 and isinstance(count.coerce(3), int)


def test_allowed_says_what_a_parameter_takes():
    assert parse_one("type: int\ndefault: 3\nmin: 2\nmax: 60\ndescription: d").allowed() == "int in [2, 60]"
    assert parse_one("type: double\ndefault: 1.0\nmin: 0\ndescription: d").allowed() == "double >= 0.0"
    assert parse_one("type: int\ndefault: 1\nmax: 9\ndescription: d").allowed() == "int <= 9"
    assert parse_one("type: string\ndefault: a\nchoices: [a, b]\ndescription: d").allowed() == "one of a, b"
    assert parse_one('type: string_array\ndefault: [""]\ndescription: d').allowed() == "string list"
    assert parse_one("type: bool\ndefault: true\ndescription: d").allowed() == "bool"


REFUSAL_SCHEMA = """
demo:
  horizon_steps: {type: int, default: 20, min: 2, max: 60, description: d}
  mode: {type: string, default: a, choices: [a, b], description: d}
  scenario: {type: string, default: x, read_only: true, description: d}
  rate_hz: {type: double, default: 1.0, min: 0.5, description: d}
"""


@pytest.mark.parametrize(("name", "value", "at_runtime", "why"), [
    ("horizon_steps", 10, True, None),
    ("rate_hz", 20, True, None),  # an integer for a double
    ("use_sim_time", True, True, None),  # rclpy's own parameter
    ("horizon_steps", 100, False, "horizon_steps: 100 is above the maximum 60"),
    ("horizon_steps", "ten", False, "horizon_steps: expected int, got 'ten'"),
    ("mode", "bogus", True, "mode: 'bogus' is not one of ['a', 'b']"),
    ("scenario", "y", True, "scenario is read-only: it is fixed when the node starts"),
    ("scenario", "y", False, None),  # at start a read-only parameter takes any good value
    ("horizon_step", 10, False, "demo has no parameter 'horizon_step' (did you mean horizon_steps?); it has "
     "horizon_steps, mode, scenario, rate_hz"),
    ("rate_hz", float("nan"), True, "rate_hz: NaN is not allowed"),
])
def test_refusal_says_why_a_node_refuses_a_name_and_value(name, value, at_runtime, why):
    schema = parse_schema(REFUSAL_SCHEMA, SOURCE, "demo")
    assert schema.refusal(name, value, at_runtime=at_runtime) == why


def test_refusal_checks_dynamic_choices_given():
    schema = load_schema("ptz_control", "planner")
    choices = schema.dynamic_choices()
    assert "selective" in choices["policy"]
    assert schema.refusal("policy", "selectve", choices).startswith("policy: 'selectve' is not one of")
    assert schema.refusal("policy", "static", choices) is None


def test_a_regex_parameter_refuses_text_that_is_no_regular_expression():
    spec = parse_one("type: string\ndefault: ''\nformat: regex\ndescription: d")
    assert spec.problem("^/cam[0-9]+/detections$") is None and spec.problem("") is None
    assert "p: '(' is not a regular expression (missing )" in str(spec.problem("("))
