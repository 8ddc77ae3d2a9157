#!/usr/bin/env python3
"""Write docs/parameters.md's parameter table of every node from the parameter schemas (ROS-free).

Every ``ros2_ws/src/<pkg>/<pkg>/params/<node>.yaml`` gives one table (name, type, default, range or
choices, whether it may change at run time, description) between the page's markers, so a node
added with a schema gets its table here. ``--check`` only compares (exit 1 when the page differs);
tests/graph/test_readme.py runs the same comparison.

    source scripts/env.sh && python scripts/param_tables.py [--check]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ptz_core.parameters import NodeSchema, ParamSpec, parse_schema

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "parameters.md"
BEGIN = "<!-- BEGIN parameter tables: written by scripts/param_tables.py from the schemas, do not edit -->"
END = "<!-- END parameter tables -->"


def schemas(src: Path = ROOT / "ros2_ws" / "src") -> list[tuple[str, NodeSchema]]:
    """(package, schema) of every node schema in the sources, by package and node name."""
    out = []
    for path in sorted(src.glob("*/*/params/*.yaml")):
        package = path.parents[1].name  # <pkg>/<pkg>/params/<node>.yaml
        if path.parents[2].name == package:
            out.append((package, parse_schema(path.read_text(), f"{package}/params/{path.name}", path.stem)))
    return out


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"' if v == "" else v
    if isinstance(v, list):
        return "[" + ", ".join('""' if x == "" else _value(x) for x in v) + "]"
    return repr(v)


def _range(spec: ParamSpec) -> str:
    if spec.dynamic_choices:
        module, _, function = spec.dynamic_choices.partition(":")
        return f"one of `{module}.{function}()`"
    if spec.choices is not None:
        return ", ".join(f"`{_value(c)}`" for c in spec.choices)
    return spec.bounds(_value)


def table(package: str, schema: NodeSchema) -> str:
    """One node's table, with a heading naming the node and its schema file."""
    lines = [f"### `{schema.node}` ({package}, `{schema.source}`)", "",
             "| parameter | type | default | range / choices | at run time | description |",
             "| --- | --- | --- | --- | --- | --- |"]
    for s in schema:
        text = " ".join(s.description.split()).replace("|", "\\|")
        lines.append(f"| `{s.name}` | {s.type} | `{_value(s.default)}` | {_range(s)} | "
                     f"{'read-only' if s.read_only else 'runtime'} | {text} |")
    return "\n".join(lines)


def generated() -> str:
    """Everything between the markers."""
    return "\n\n".join(table(package, schema) for package, schema in schemas())


def page_with_tables(text: str) -> str:
    """The page's text with the generated part replaced (ValueError when the markers are missing)."""
    head, sep, rest = text.partition(BEGIN)
    _, sep2, tail = rest.partition(END)
    if not sep or not sep2:
        raise ValueError(f"docs/parameters.md needs the lines {BEGIN!r} and {END!r}")
    return f"{head}{BEGIN}\n\n{generated()}\n\n{END}{tail}"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--check", action="store_true", help="only compare; exit 1 when the page differs")
    args = p.parse_args(argv)
    text = PAGE.read_text()
    new = page_with_tables(text)
    if args.check:
        if new != text:
            print("docs/parameters.md's parameter tables differ from the schemas: run "
                  "scripts/param_tables.py",
                  file=sys.stderr)
            return 1
        return 0
    if new != text:
        PAGE.write_text(new)
        print("docs/parameters.md: parameter tables written")
    return 0


if __name__ == "__main__":
    sys.exit(main())
