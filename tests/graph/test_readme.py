"""The documentation stays true: README.md and the reference pages in docs/ (their planner API example
runs, the commands, scripts and benchmarks they name exist, the parameter tables are the schemas')."""

from __future__ import annotations

import re
import subprocess
import sys

import param_tables

from ptz_testing import REPO_ROOT

PAGES = [REPO_ROOT / "README.md", *sorted((REPO_ROOT / "docs").glob("*.md"))]
README = "\n".join(p.read_text() for p in PAGES)  # every page: the getting-started one and the reference


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README, flags=re.S)


def test_planner_api_example_runs_without_ros():
    block = next(b for b in _python_blocks() if "api.plan_network" in b)
    code = block + "\nassert result.metric > 0 and len(result.plans) == len(cameras)\nprint('ok')\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         cwd=REPO_ROOT)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("ok")
    assert "rclpy" not in code


def test_readme_subcommands_exist():
    help_text = subprocess.run([sys.executable, str(REPO_ROOT / "scripts" / "ptz_network.py"), "--help"],
                               capture_output=True, text=True, timeout=60).stdout
    for sub in set(re.findall(r"\./scripts/ptz (\w+)", README)):
        assert sub in help_text, f"README names `ptz {sub}`, which the script does not have"


def test_readme_scripts_and_benches_exist():
    for path in set(re.findall(r"`((?:bench|scripts)/[\w./-]+\.(?:py|sh))", README)):
        assert (REPO_ROOT / path).exists(), f"README names {path}, which does not exist"


def test_readme_console_commands_run_after_sourcing_env():
    """The README's bare commands (`ptz_eval ...` after `source scripts/env.sh`) are on PATH."""
    cmd = "source scripts/env.sh && ptz_eval --list-policies && command -v pss_score"
    out = subprocess.run(["bash", "-c", cmd],
                         capture_output=True, text=True, timeout=120, cwd=REPO_ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "selective" in out.stdout and "static" in out.stdout


def test_readme_parameter_tables_are_the_schemas():
    """docs/parameters.md's table of every node's parameters is what scripts/param_tables.py makes of the
    schemas (run it after changing a schema); every schema has its table."""
    page = param_tables.PAGE.read_text()
    assert param_tables.page_with_tables(page) == page, "run: python scripts/param_tables.py"
    for package, schema in param_tables.schemas():
        assert f"### `{schema.node}` ({package}, " in page
