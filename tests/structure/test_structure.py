"""The code base's structure: no import cycle among the project's modules, no deferred
import of a first-party module without a comment saying why, no oversized module, and the ROS-free
cores never reach rclpy.

The import graph is read from the sources with ``ast`` (nothing is imported): every ``import`` and
``from ... import`` at any depth of a module, deferred ones included (a cycle hidden behind a
function-level import is still a cycle).  ``if TYPE_CHECKING:`` blocks are left out: they never run.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "ros2_ws" / "src"
FIRST_PARTY = ("ptz_core", "ptz_common", "ptz_sim", "ptz_tracking", "ptz_control", "ptz_eval", "ptz_bag",
               "ptz_tf", "ptz_drivers")
MAX_LINES = 500
# what a ROS-free module may not reach: rclpy itself, the ROS helpers, generated message packages
ROS_ROOTS = ("rclpy", "ptz_common", "ptz_msgs", "sensor_msgs", "geometry_msgs", "std_msgs", "std_srvs",
             "visualization_msgs", "diagnostic_msgs", "rosgraph_msgs", "builtin_interfaces", "rcl_interfaces",
             "tf2_msgs", "vision_msgs")


def _modules() -> dict[str, Path]:
    """Every first-party module by dotted name (packages by their __init__)."""
    out: dict[str, Path] = {}
    for pkg in FIRST_PARTY:
        base = SRC / pkg / pkg
        if not base.is_dir():
            continue
        for f in sorted(base.rglob("*.py")):
            rel = f.relative_to(SRC / pkg).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    for f in sorted((ROOT / "scripts").rglob("*.py")):  # the orchestrator (a launch tool: it uses rclpy)
        rel = f.relative_to(ROOT / "scripts").with_suffix("")
        parts = [p for p in rel.parts if p != "__init__"]
        out[".".join(parts)] = f
    return out


MODULES = _modules()


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def _imports(path: Path) -> list[tuple[str, int, bool]]:
    """(imported dotted name, line, deferred) of every import statement that can run."""
    tree = ast.parse(path.read_text(), str(path))
    out: list[tuple[str, int, bool]] = []

    def visit(node: ast.AST, deferred: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child):
                for sub in child.orelse:
                    visit(sub, deferred)
                continue
            inner = deferred or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda)
            if isinstance(child, ast.Import):
                out.extend((a.name, child.lineno, deferred) for a in child.names)
            elif isinstance(child, ast.ImportFrom) and child.module and not child.level:
                for a in child.names:  # `from pkg import sub` imports the submodule when there is one
                    sub = f"{child.module}.{a.name}"
                    out.append((sub if sub in MODULES else child.module, child.lineno, deferred))
            visit(child, inner)

    visit(tree, False)
    return out


def _resolve(name: str) -> str | None:
    """The first-party module a dotted import name loads (its longest known prefix), else None."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        cand = ".".join(parts[:k])
        if cand in MODULES:
            return cand
    return None


GRAPH = {m: {r for n, _, _ in _imports(p) if (r := _resolve(n)) and r != m} for m, p in MODULES.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def strong(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return out


def test_the_sources_are_found():
    assert len(MODULES) > 60 and "ptz_control.policy" in MODULES and "ptz_core.camera" in MODULES


def test_no_import_cycle_among_the_projects_modules():
    assert _cycles(GRAPH) == []


def test_the_cycle_finder_finds_cycles():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_deferred_first_party_imports_say_why():
    """A function-level import of a first-party module needs a comment on its line or the line above
    saying why (usually import cost: what it loads and who pays for it)."""
    bad = []
    for p in MODULES.values():
        lines = p.read_text().splitlines()
        for name, line, deferred in _imports(p):
            if not deferred or _resolve(name) is None:
                continue
            near = (lines[line - 1], lines[line - 2] if line > 1 else "")
            comments = [ln.split("#", 1)[1].strip() for ln in near if "#" in ln]
            if not any(len(c) > 10 for c in comments):
                bad.append(f"{p.relative_to(ROOT)}:{line} imports {name} inside a function")
    assert bad == []


@pytest.mark.parametrize("path", sorted(MODULES.values()), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_is_oversized(path: Path):
    assert len(path.read_text().splitlines()) <= MAX_LINES


def _reaches_ros(module: str, seen: set[str] | None = None) -> list[str]:
    """The import chain from a module to a ROS package, or [] when there is none."""
    seen = set() if seen is None else seen
    seen.add(module)
    for name, _, _ in _imports(MODULES[module]):
        if name.split(".")[0] in ROS_ROOTS:
            return [module, name]
        dep = _resolve(name)
        if dep is not None and dep not in seen:
            chain = _reaches_ros(dep, seen)
            if chain:
                return [module, *chain]
    return []


def _ros_free(module: str) -> bool:
    """Cores never touch ROS: all of ptz_core and ptz_eval, and every other module but the nodes
    (``*_node``) and ptz_common (the nodes' helpers)."""
    pkg, leaf = module.split(".")[0], module.split(".")[-1]
    return pkg not in ("ptz_common", "orchestrator", "ptz_network") and not leaf.endswith("_node")


@pytest.mark.parametrize("module", sorted(m for m in MODULES if _ros_free(m)))
def test_ros_free_cores_never_reach_ros(module: str):
    assert _reaches_ros(module) == []


@pytest.mark.parametrize("pkg", FIRST_PARTY)
def test_every_module_folder_is_a_package_setuptools_installs(pkg: str):
    """A folder without __init__.py is left out by find_packages: a plain (not --symlink-install)
    colcon build would install the package without it."""
    from setuptools import find_packages  # only this test needs setuptools

    found = set(find_packages(str(SRC / pkg), exclude=["test"]))
    folders = {".".join(f.parent.relative_to(SRC / pkg).parts) for f in (SRC / pkg / pkg).rglob("*.py")}
    assert folders <= found, f"not installed by setup.py: {sorted(folders - found)}"
