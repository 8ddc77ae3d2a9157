"""Each ROS package under ros2_ws/src is complete: its package.xml declares every dependency its code
and its tests import, with the right kind; `colcon test` runs its tests with the repo's pytest settings;
it ships ``py.typed``.

Imports are read with ``ast`` (nothing is imported), at any depth, including ``pytest.importorskip``
and ``importlib.import_module`` of a literal name.  Kinds: a module-level import of a package module
needs an ``exec_depend`` (or ``depend``); an import inside a function (a test oracle, an optional
extra) an exec or test dependency; an import of its tests (the files its setup.cfg gives pytest, the
shared test helpers they import, the conftest files) an exec or test dependency.  Each import name maps
to a rosdep key (``ROSDEP_KEYS``), a ROS package (its own name: in the workspace or the ament index), or
a pip-only requirement (``PIP_ONLY``: no rosdep key exists), which package.xml notes as a comment
``<!-- pip exec_depend: NAME -->`` or ``<!-- pip test_depend: NAME -->``.  A declared dependency nothing
imports is an error too, except the few in ``NOT_IMPORTED``.
"""

from __future__ import annotations

import ast
import configparser
import os
import re
import shlex
import sys
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "ros2_ws" / "src"
TESTS = ROOT / "tests"

# import name -> rosdep key (rosdistro's rosdep/python.yaml); a "-pip" key is installed by pip
ROSDEP_KEYS = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "cv2": "python3-opencv",
    "matplotlib": "python3-matplotlib",
    "pytest": "python3-pytest",
    "rosbags": "python3-rosbags-pip",
    "filterpy": "python3-filterpy-pip",
}
# import name -> PyPI name, for the requirements rosdep has no key for
PIP_ONLY = {"zstandard": "zstandard", "lz4": "lz4", "mcap": "mcap", "motmetrics": "motmetrics",
            "foxglove": "foxglove-sdk", "websockets": "websockets", "google": "protobuf",
            "onvif": "onvif-zeep-async", "zeep": "zeep", "aiohttp": "aiohttp", "onnx": "onnx",
            "onnxruntime": "onnxruntime", "distributed": "distributed"}  # distributed: Dask's cluster
# declared, never imported by name: why
NOT_IMPORTED = {"rosidl_default_runtime": "an interface package's generated code loads it"}
# test folders that belong to no package: the whole graph, its faults and the code base (./scripts/test.sh
# runs them)
REPO_LEVEL_TESTS = {"faults", "graph", "structure"}
EXEC = ("depend", "exec_depend")
PIP_NOTE = re.compile(r"^\s*pip (exec|test)_depend:\s*([A-Za-z0-9_.-]+)")


@dataclass
class Package:
    name: str
    path: Path
    build_type: str
    deps: dict[str, set[str]] = field(default_factory=dict)  # tag -> keys; pip notes as "exec_pip"/"test_pip"

    def keys(self, *tags: str) -> set[str]:
        return set().union(*(self.deps.get(t, set()) for t in tags))

    @property
    def run(self) -> set[str]:
        return self.keys(*EXEC, "exec_pip")

    @property
    def test(self) -> set[str]:
        return self.keys("test_depend", "test_pip")


def _parse(xml: Path) -> Package:
    root = ET.parse(xml, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))).getroot()
    build_type = root.findtext("export/build_type") or "catkin"
    pkg = Package(root.findtext("name") or "", xml.parent, build_type)
    for el in root:
        if el.tag is ET.Comment:
            m = PIP_NOTE.match(el.text or "")
            if m:
                pkg.deps.setdefault(f"{m.group(1)}_pip", set()).add(m.group(2))
        elif isinstance(el.tag, str) and el.tag.endswith("depend"):
            pkg.deps.setdefault(el.tag, set()).add((el.text or "").strip())
    return pkg


PACKAGES = {p.name: p for p in (_parse(x) for x in sorted(SRC.glob("*/package.xml")))}
PYTHON_PACKAGES = sorted(n for n, p in PACKAGES.items() if p.build_type == "ament_python")


def _ament_packages() -> set[str]:
    """ROS packages installed outside the workspace (the venv's ament index)."""
    extra = os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)
    prefixes = [Path(sys.prefix), *(Path(p) for p in extra if p)]
    out: set[str] = set()
    for prefix in prefixes:
        index = prefix / "share" / "ament_index" / "resource_index" / "packages"
        if index.is_dir():
            out.update(f.name for f in index.iterdir())
    return out


AMENT = _ament_packages()


@dataclass(frozen=True)
class Import:
    name: str  # top-level module name
    where: str  # path:line
    kind: str  # "module" (import time), "deferred" (inside a function), "typing" (TYPE_CHECKING only)


def _literal_import(call: ast.Call) -> str | None:
    f = call.func
    fname = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
    if fname in ("importorskip", "import_module") and call.args and isinstance(call.args[0], ast.Constant):
        value = call.args[0].value
        return value if isinstance(value, str) else None
    return None


def _shown(path: Path) -> Path:
    return path.relative_to(ROOT) if path.is_relative_to(ROOT) else path


@cache
def _imports(path: Path) -> tuple[Import, ...]:
    tree = ast.parse(path.read_text(), str(path))
    out: list[Import] = []

    def visit(node: ast.AST, kind: str) -> None:
        for child in ast.iter_child_nodes(node):
            where = f"{_shown(path)}:{getattr(child, 'lineno', 0)}"
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                for sub in child.body:
                    visit(ast.Module(body=[sub], type_ignores=[]), "typing")
                for sub in child.orelse:
                    visit(ast.Module(body=[sub], type_ignores=[]), kind)
                continue
            if isinstance(child, ast.Import):
                out.extend(Import(a.name.split(".")[0], where, kind) for a in child.names)
            elif isinstance(child, ast.ImportFrom) and child.module and not child.level:
                out.append(Import(child.module.split(".")[0], where, kind))
            elif isinstance(child, ast.Call) and (name := _literal_import(child)):
                out.append(Import(name.split(".")[0], where, kind))
            inner = kind
            if kind == "module" and isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
                inner = "deferred"
            visit(child, inner)

    visit(tree, "module")
    return tuple(out)


def _pytest_section(pkg: Package) -> configparser.SectionProxy | None:
    cfg = configparser.ConfigParser()
    cfg.read(pkg.path / "setup.cfg")
    return cfg["tool:pytest"] if cfg.has_section("tool:pytest") else None


def _test_files(pkg: Package) -> list[Path]:
    """The test files `colcon test` hands pytest for this package: its testpaths less its --ignores."""
    sec = _pytest_section(pkg)
    if sec is None:
        return []
    ignored = {(pkg.path / a.split("=", 1)[1]).resolve() for a in shlex.split(sec.get("addopts", ""))
               if a.startswith("--ignore=")}
    files: set[Path] = set()
    for entry in sec.get("testpaths", "").split():
        for p in sorted(pkg.path.glob(entry)) if any(c in entry for c in "*?[") else [pkg.path / entry]:
            p = p.resolve()
            found = sorted(p.rglob("test_*.py")) if p.is_dir() else [p]
            files.update(f for f in found if f not in ignored and not any(d in ignored for d in f.parents))
    return sorted(files)


def _pythonpath() -> list[Path]:
    return [ROOT / p for p in PYTEST_INI["pythonpath"]]


def _helper(name: str) -> Path | None:
    """A shared test helper module (tests/ptz_testing.py, tests/control/cases.py, ...) by import name."""
    for d in _pythonpath():
        if (d / f"{name}.py").is_file():
            return d / f"{name}.py"
    return None


def _test_sources(pkg: Package) -> list[Path]:
    """Its test files, every conftest.py above them and the helper modules they import, transitively."""
    todo = list(_test_files(pkg))
    for f in list(todo):
        todo += [d / "conftest.py" for d in f.parents
                 if d.is_relative_to(TESTS) and (d / "conftest.py").is_file()]
    seen: list[Path] = []
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.append(f)
        todo += [h for i in _imports(f) if (h := _helper(i.name)) is not None]
    return sorted(seen)


def _key(name: str, pkg: Package) -> str | None:
    """The dependency an import name needs, None when none (stdlib, itself, a test helper)."""
    if name in sys.stdlib_module_names or name == pkg.name or _helper(name) or name == "conftest":
        return None
    if name in PACKAGES:
        return name
    if name in ROSDEP_KEYS:
        return ROSDEP_KEYS[name]
    if name in PIP_ONLY:
        return PIP_ONLY[name]
    if name in AMENT:
        return name
    raise AssertionError(f"{pkg.name} imports {name!r}: add its rosdep key to ROSDEP_KEYS or PIP_ONLY here")


def _module_imports(pkg: Package) -> list[Import]:
    return [i for f in sorted((pkg.path / pkg.name).rglob("*.py")) for i in _imports(f)]


def _runtime_closure(name: str, seen: set[str] | None = None) -> set[str]:
    """The workspace packages a package run-depends on, recursively."""
    seen = set() if seen is None else seen
    for dep in PACKAGES[name].run & PACKAGES.keys():
        if dep not in seen:
            seen.add(dep)
            _runtime_closure(dep, seen)
    return seen


def _pyproject_pytest() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]


PYTEST_INI = _pyproject_pytest()


def test_the_packages_are_found():
    assert {"ptz_core", "ptz_common", "ptz_msgs"} <= PACKAGES.keys() and len(PYTHON_PACKAGES) >= 7


def test_the_import_reader_sees_every_kind_of_import(tmp_path: Path):
    src = tmp_path / "m.py"
    src.write_text("import a.b\nfrom typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import t\n"
                   "def f():\n    from d import x\n    pytest.importorskip('e')\n")
    got = {(i.name, i.kind) for i in _imports(src)}
    assert got == {("a", "module"), ("typing", "module"), ("t", "typing"),
                   ("d", "deferred"), ("e", "deferred")}


@pytest.mark.parametrize("name", PYTHON_PACKAGES)
def test_every_import_of_a_packages_modules_is_declared_with_its_kind(name: str):
    pkg = PACKAGES[name]
    missing = []
    for i in _module_imports(pkg):
        key = _key(i.name, pkg)
        allowed = {"module": pkg.run, "deferred": pkg.run | pkg.test,
                   "typing": pkg.run | pkg.test | pkg.keys("build_depend")}[i.kind]
        if key is not None and key not in allowed:
            want = "exec_depend" if i.kind == "module" else "exec_depend or test_depend"
            missing.append(f"{i.where}: import {i.name} needs {want} {key}")
    assert missing == []


@pytest.mark.parametrize("name", PYTHON_PACKAGES)
def test_every_import_of_a_packages_tests_is_declared(name: str):
    pkg = PACKAGES[name]
    missing = [f"{i.where}: import {i.name} needs test_depend {key}"
               for f in _test_sources(pkg) for i in _imports(f)
               if (key := _key(i.name, pkg)) is not None and key not in pkg.run | pkg.test]
    assert missing == []


@pytest.mark.parametrize("name", PYTHON_PACKAGES)
def test_every_declared_dependency_is_imported(name: str):
    pkg = PACKAGES[name]
    used_run = {_key(i.name, pkg) for i in _module_imports(pkg)}
    used_test = used_run | {_key(i.name, pkg) for f in _test_sources(pkg) for i in _imports(f)}
    unused = sorted((pkg.run - used_run) | (pkg.test - used_test) - NOT_IMPORTED.keys())
    assert unused == [], f"{name}/package.xml declares dependencies nothing imports"
    both = sorted(pkg.run & pkg.test)
    assert both == [], f"{name}/package.xml declares these both exec and test dependencies"


@pytest.mark.parametrize("name", PYTHON_PACKAGES)
def test_no_test_dependency_closes_a_cycle(name: str):
    """colcon orders packages by every dependency kind: a test_depend on a package that run-depends on
    this one makes `colcon build` fail. Such a test belongs to that package's `colcon test` run."""
    cyclic = sorted(d for d in PACKAGES[name].test & PACKAGES.keys() if name in _runtime_closure(d))
    assert cyclic == []


@pytest.mark.parametrize("name", sorted(PACKAGES))
def test_pip_only_requirements_are_pinned(name: str):
    pkg = PACKAGES[name]
    reqs = {re.split(r"[=<>\s]", ln)[0].lower() for ln in (ROOT / "requirements.txt").read_text().splitlines()
            if ln and not ln.startswith("#")}
    pip = pkg.keys("exec_pip", "test_pip") | {k.removeprefix("python3-").removesuffix("-pip")
                                              for k in pkg.keys(*EXEC, "test_depend") if k.endswith("-pip")}
    assert sorted(p for p in pip if p.lower() not in reqs) == []


@pytest.mark.parametrize("name", PYTHON_PACKAGES)
def test_colcon_test_runs_the_packages_tests_with_the_repos_pytest_settings(name: str):
    """colcon runs pytest in the package folder (PytestPythonTestingStep: cwd = the package, no paths),
    and only for a package whose setup.py has a pytest test requirement; pytest then takes the package's
    setup.cfg [tool:pytest], whose settings must be the repo's (pyproject.toml), paths made relative."""
    pkg = PACKAGES[name]
    setup_py = (pkg.path / "setup.py").read_text()
    extra = re.search(r"extras_require=\{\s*\"test\":\s*\[\s*\"pytest\"\s*\]", setup_py)
    assert extra, f"{name}/setup.py: no pytest in extras_require['test']: colcon would not run pytest"
    sec = _pytest_section(pkg)
    assert sec is not None, f"{name}/setup.cfg has no [tool:pytest]"
    up = os.path.relpath(ROOT, pkg.path)
    assert sec.get("pythonpath", "").split() == [f"{up}/{p}" for p in PYTEST_INI["pythonpath"]]
    addopts = [a for a in shlex.split(sec.get("addopts", "")) if not a.startswith("--ignore=")]
    assert addopts == shlex.split(PYTEST_INI["addopts"])
    markers = [m.strip() for m in sec.get("markers", "").strip().splitlines()]
    assert markers == PYTEST_INI["markers"]
    assert all(p.startswith(f"{up}/tests/") for p in sec.get("testpaths", "").split())


def test_every_test_file_is_run_by_exactly_one_package():
    """Every test of a package area runs once under `colcon test`; only the repo-level areas run by
    ./scripts/test.sh alone."""
    runs: dict[Path, list[str]] = {}
    for name in PYTHON_PACKAGES:
        for f in _test_files(PACKAGES[name]):
            runs.setdefault(f, []).append(name)
    everything = [f for f in sorted(TESTS.glob("*/**/test_*.py"))
                  if f.relative_to(TESTS).parts[0] not in REPO_LEVEL_TESTS]
    assert [str(f.relative_to(ROOT)) for f in everything if f not in runs] == []
    assert {str(f.relative_to(ROOT)): p for f, p in runs.items() if len(p) > 1} == {}


@pytest.mark.parametrize("name", PYTHON_PACKAGES)
def test_the_package_ships_py_typed(name: str):
    pkg = PACKAGES[name]
    assert (pkg.path / name / "py.typed").is_file()
    tree = ast.parse((pkg.path / "setup.py").read_text())
    data = [kw.value for node in ast.walk(tree) if isinstance(node, ast.Call)
            for kw in node.keywords if kw.arg == "package_data"]
    assert data and "py.typed" in ast.literal_eval(data[0]).get(name, []), "not in setup.py package_data"
