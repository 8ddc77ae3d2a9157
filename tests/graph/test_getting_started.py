"""The getting-started README (issue 22 item 10): short, its links resolve, and every command of it runs
as written, in order, as a new user would run them."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from ptz_testing import REPO_ROOT

README = REPO_ROOT / "README.md"
PAGES = [README, *sorted((REPO_ROOT / "docs").glob("*.md"))]
# the test command itself: CI runs it (.ci/run), a test cannot run the suite it belongs to
NOT_RUN_HERE = {"./scripts/test.sh"}
# what the README's commands write (a recording never overwrites a bag): removed before they run
OUTPUTS = ["runs/first_bag", "runs/first_bag.mcap", "runs/lab.png", "runs/eval_hallway"]


def _commands() -> list[str]:
    """Every command line of the README's bash blocks, comments dropped, in order."""
    out = []
    for block in re.findall(r"```bash\n(.*?)```", README.read_text(), flags=re.S):
        for line in block.splitlines():
            cmd = line.split("  #")[0].strip()
            if cmd and not cmd.startswith("#"):
                out.append(cmd)
    return out


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(page) -> set[str]:
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    return {_slug(h) for h in re.findall(r"^#{1,6} (.*)$", text, flags=re.M)}


def test_the_readme_is_a_getting_started_page():
    lines = README.read_text().splitlines()
    assert len(lines) <= 150, f"README.md has {len(lines)} lines; reference material goes to docs/"
    cmds = _commands()
    assert cmds[:2] == ["./scripts/ptz eval --duration 60", "./scripts/test.sh"], cmds[:2]


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_every_relative_link_resolves(page):
    """A link to another page names a file that exists and, with #anchor, a heading it has."""
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"[a-z]+://", target):
            continue
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        assert dest.exists(), f"{page.name}: link to {target}: no such file"
        if anchor and dest.suffix == ".md":
            assert anchor in _anchors(dest), f"{page.name}: link to {target}: no such heading"


@pytest.mark.slow
@pytest.mark.ros
def test_every_readme_command_runs_as_written(ros):
    """Each command of the README, verbatim (with this test's ROS domain), exits 0; a run of the graph
    may also end with 3 (a message lost on a loaded machine) once it has reached its duration."""
    for rel in OUTPUTS:
        p = REPO_ROOT / rel
        shutil.rmtree(p) if p.is_dir() else p.unlink(missing_ok=True)
    cmds = [c for c in _commands() if c not in NOT_RUN_HERE]
    assert len(cmds) >= 8, cmds
    for cmd in cmds:
        out = subprocess.run(["bash", "-c", cmd], cwd=REPO_ROOT, env=ros.env, capture_output=True, text=True,
                             timeout=900)
        text = out.stdout + out.stderr
        graph_run = re.search(r"\./scripts/ptz (sim|record|replay) ", cmd) is not None
        ok = out.returncode == 0 or (graph_run and out.returncode == 3 and "stopping" in text)
        assert ok, f"`{cmd}` exited {out.returncode}:\n{text[-4000:]}"
    assert (REPO_ROOT / "runs/eval/report.md").is_file()
    assert (REPO_ROOT / "runs/first_bag/metadata.yaml").is_file()
    assert (REPO_ROOT / "runs/first_bag.mcap").stat().st_size > 0
    assert (REPO_ROOT / "runs/eval_hallway/summary.json").is_file()
