"""ROS-free resume state of the world node: a restarted world (SIGKILL, then the orchestrator's
restart) continues its sim clock and scenario from where they were instead of starting again at
scenario t = 0 with a new clock origin (a forward /clock jump of (1 - rate) x the elapsed wall time,
people back at their starts, every track replaced).

The state is a small JSON file (``world_node`` parameter ``resume_file``) written atomically (a
temporary file beside it, then ``os.replace``), so a kill at any instant leaves the old or the new
state, never a torn one.  It holds the ROS time of scenario t = 0 (``t0_ns``), the rate, whether
scenario time has started running, and a *bound* ``t_ns`` on the scenario time: the world never
publishes a /clock beyond the bound in the file, and writes a new bound (``t + rate x period``) when
time reaches it, so it writes at most once per ``RESUME_PERIOD_S`` of wall time.  A resumed world
starts at the bound: its /clock steps forward by at most ``rate x RESUME_PERIOD_S`` over the restart
and never goes back (GPS fixes due in that step are skipped, none is sent twice).  The file names
the scenario, seed and clock mode it was written for; a file for another run is refused.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import asdict, dataclass, replace
from pathlib import Path

RESUME_PERIOD_S = 0.2  # wall s between writes of the bound (the largest /clock step over a restart / rate)
RESUME_MATCH_S = 3.0  # wall s a resumed world holds its clock at most, for its publishers to be matched
FORMAT_VERSION = 1


class ResumeError(ValueError):
    """A resume file that cannot be used: unreadable, malformed or written for another run."""


@dataclass(frozen=True)
class ResumeState:
    """What a restarted world needs to continue (module doc); times in integer ns, no float drift."""

    scenario: str
    seed: int
    loop: bool
    publish_clock: bool
    lockstep: bool
    t0_ns: int  # ROS time of scenario t = 0
    t_ns: int  # bound on the scenario time published so far (the resumed world starts here)
    rate: float  # sim-time factor at the last write (a run-time ~/set_rate survives the restart)
    started: bool  # scenario time has run (False: killed during the start hold, which is redone)

    @property
    def t_s(self) -> float:
        return self.t_ns * 1e-9

    @property
    def t0_s(self) -> float:
        return self.t0_ns * 1e-9

    def check(self, **expected: object) -> None:
        """ResumeError when a field differs from the running world's (a file of another run)."""
        bad = [f"{k}: file {getattr(self, k)!r}, node {v!r}" for k, v in expected.items()
               if getattr(self, k) != v]
        if bad:
            raise ResumeError("resume file of another run (" + "; ".join(bad) + ")")


def save(path: str | os.PathLike[str], state: ResumeState) -> None:
    """Write ``state`` to ``path`` atomically (temporary file in the same folder, then rename)."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=target.parent)
    try:
        with os.fdopen(fd, "w") as f:
            json.dump({"version": FORMAT_VERSION, **asdict(state)}, f)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load(path: str | os.PathLike[str]) -> ResumeState | None:
    """The state in ``path``, None when there is no file; ResumeError when it cannot be used."""
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise ResumeError(f"cannot read {path}: {exc}") from exc
    try:
        doc = json.loads(text)
        if doc.pop("version") != FORMAT_VERSION:
            raise ResumeError(f"{path}: format version is not {FORMAT_VERSION}")
        state = ResumeState(**doc)
        ints = (state.seed, state.t0_ns, state.t_ns)
        if not all(type(v) is int for v in ints) or state.t_ns < 0 or state.t0_ns < 0 or \
                not (isinstance(state.rate, (int, float)) and math.isfinite(state.rate) and state.rate > 0):
            raise ResumeError(f"{path}: bad values {doc}")
    except (ValueError, TypeError, KeyError, AttributeError) as exc:
        if isinstance(exc, ResumeError):
            raise
        raise ResumeError(f"{path}: malformed ({exc!r})") from exc
    return replace(state, rate=float(state.rate))


class ResumeWriter:
    """Keeps the resume file's bound ahead of every published scenario time (module doc)."""

    def __init__(self, path: str | os.PathLike[str], state: ResumeState,
                 period_s: float = RESUME_PERIOD_S) -> None:
        self.path = Path(path)
        self.state = state
        self.period_s = float(period_s)
        self.writes = 0
        save(self.path, state)  # at once: a world killed before its first tick still resumes
        self.writes += 1

    def allow(self, t_s: float, rate: float, started: bool = True) -> None:
        """Call before publishing scenario time ``t_s``: writes a new bound when ``t_s`` passes the
        file's (or the start / rate changed), so the file always covers what was published."""
        t_ns = round(t_s * 1e9)
        st = self.state
        if t_ns <= st.t_ns and started == st.started and rate == st.rate:
            return
        bound = max(st.t_ns, t_ns + round(rate * self.period_s * 1e9)) if started else max(st.t_ns, t_ns)
        self.state = replace(st, t_ns=bound, rate=float(rate), started=started)
        save(self.path, self.state)
        self.writes += 1
