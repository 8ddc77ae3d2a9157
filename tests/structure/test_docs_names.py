"""The developer documents name only what exists: every first-party dotted name (``ptz_pkg.module``,
``ptz_pkg.module.Name``, ``ptz_pkg.module.Class.member``) and every module path (``dir/module.py``)
written in backticks in README.md and the pages of docs/ (the reference pages, ARCHITECTURE.md,
CONTRACTS.md) resolves in the sources;
so does every first-party dotted name a source file's docstrings and comments write.

Names are resolved with ``ast`` (nothing is imported): the longest prefix that is a module, then a
top-level definition, assignment or import of that module, then a member of that class.
"""

from __future__ import annotations

import ast
import re
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "ros2_ws" / "src"
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
CODE_SPAN = re.compile(r"`([^`\n]+)`")
DOTTED = re.compile(r"(?<![\w/.])ptz_[a-z]+(?:\.[A-Za-z_][A-Za-z0-9_]*)+(?![\w/])")
MODULE_PATH = re.compile(r"(?<![\w/.*])((?:[a-z_][a-z0-9_]*/)*[a-z_][a-z0-9_]*\.py)\b")
SOURCES = sorted(p for p in SRC.glob("*/*/**/*.py"))


def _module_file(dotted: str) -> Path | None:
    parts = dotted.split(".")
    base = SRC / parts[0] / Path(*parts)
    for f in (base.with_suffix(".py"), base / "__init__.py"):
        if f.is_file():
            return f
    return None


@cache
def _names(path: Path) -> dict[str, ast.AST]:
    """Top-level names of a module (defs, classes, assignments, imports), with their nodes."""
    tree = ast.parse(path.read_text(), str(path))
    out: dict[str, ast.AST] = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            out[node.name] = node
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for t in node.targets if isinstance(node, ast.Assign) else [node.target]:
                for n in ast.walk(t):
                    if isinstance(n, ast.Name):
                        out[n.id] = node
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            for a in node.names:
                out[(a.asname or a.name).split(".")[0]] = node
    return out


def _class_members(cls: ast.ClassDef) -> set[str]:
    out: set[str] = set()
    for node in cls.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            out.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out.add(node.target.id)
        elif isinstance(node, ast.Assign):
            out.update(n.id for t in node.targets for n in ast.walk(t) if isinstance(n, ast.Name))
    for node in ast.walk(cls):  # attributes set in methods (self.x = ...)
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "self":
            out.add(node.attr)
    return out


def _import_source(path: Path, node: ast.ImportFrom) -> str:
    """The dotted module a ``from ... import`` in ``path`` reads from (relative imports resolved)."""
    if not node.level:
        return node.module or ""
    pkg = path.parent.relative_to(path.parents[len(path.relative_to(SRC).parts) - 2]).parts
    base = list(pkg[: len(pkg) - node.level + 1])
    return ".".join(base + ([node.module] if node.module else []))


def resolves(dotted: str) -> bool:
    """Whether a first-party dotted name exists in the sources."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        f = _module_file(".".join(parts[:k]))
        if f is None:
            continue
        rest = parts[k:]
        if not rest:
            return True
        node = _names(f).get(rest[0])
        if node is None:
            return False
        if isinstance(node, ast.ImportFrom):  # a re-export: resolve it where it is defined
            return resolves(".".join([_import_source(f, node), *rest]))
        if len(rest) == 1:
            return True
        return isinstance(node, ast.ClassDef) and len(rest) == 2 and rest[1] in _class_members(node)
    return False


def _mentions() -> list[tuple[str, str, str]]:
    """(document, kind, name) of every dotted name and module path in a code span."""
    out = []
    for doc in DOCS:
        for span in CODE_SPAN.findall(doc.read_text()):
            out += [(doc.name, "name", m) for m in DOTTED.findall(span) if not m.endswith(".py")]
            out += [(doc.name, "path", m) for m in MODULE_PATH.findall(span)]
    return sorted(set(out))


MENTIONS = _mentions()


def _path_exists(path: str) -> bool:
    if (ROOT / path).exists():
        return True
    return any(str(s).endswith("/" + path) for s in SOURCES) or any(
        str(p).endswith("/" + path) for p in (ROOT / "tests").rglob("*.py")
    ) or any(str(p).endswith("/" + path) for p in (ROOT / "bench").rglob("*.py"))


def test_the_documents_name_modules():
    kinds = {k for _, k, _ in MENTIONS}
    assert kinds == {"name", "path"} and len(MENTIONS) > 50


@pytest.mark.parametrize("doc,kind,name", MENTIONS, ids=[f"{d}:{n}" for d, _, n in MENTIONS])
def test_every_named_module_exists(doc: str, kind: str, name: str):
    ok = resolves(name) if kind == "name" else _path_exists(name)
    assert ok, f"{doc} names `{name}`, which is not in the sources"


def _source_mentions() -> list[tuple[str, int, str]]:
    """(file, line, name) of every first-party dotted name in the project's Python files (generated
    message packages and module dunders aside)."""
    files = [*SOURCES, *(ROOT / "tests").rglob("*.py"), *(ROOT / "bench").rglob("*.py"),
             *(ROOT / "scripts").rglob("*.py")]
    out = []
    for f in files:
        if f == Path(__file__).resolve():
            continue
        for i, line in enumerate(f.read_text().splitlines(), 1):
            out += [(str(f.relative_to(ROOT)), i, m) for m in DOTTED.findall(line)
                    if not m.startswith("ptz_msgs.") and not m.endswith(".py") and ".__" not in m]
    return out


def test_every_dotted_name_in_the_sources_exists():
    bad = [f"{f}:{i}: {name}" for f, i, name in _source_mentions() if not resolves(name)]
    assert not bad, "names of modules or objects that do not exist:\n" + "\n".join(bad)


def test_the_resolver_rejects_what_does_not_exist():
    assert resolves("ptz_core.camera.PtzCamera.project")
    assert resolves("ptz_control.ilie_welch.metric")
    assert not resolves("ptz_control.policies")
    assert not resolves("ptz_core.camera.PtzCamera.no_such_method")
    assert not resolves("ptz_core.no_such_module.Thing")
    assert not _path_exists("ilie_welch/no_such_module.py")
