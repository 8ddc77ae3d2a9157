"""ROS-free bookkeeping of a supervised run: the restart policy, the heartbeat watchdog, the sim-time
account that never counts a clock jump, the messages the recorder says it lost, and the run's summary
and exit code.  The rclpy side (orchestrator.probe) feeds it; orchestrator.supervision acts on it."""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum

# Exit codes of a supervised run (docs/reliability.md).
EXIT_OK = 0  # the run ended as asked (duration, the replay's end, Ctrl-C) and nothing was lost
EXIT_FAILED = 1  # it could not start, a critical node kept failing, or the replay failed
EXIT_LOSSES = 3  # it ran to its end, but the recorder lost messages or a node had to be restarted


class Action(Enum):
    """What the orchestrator does with a node process that has exited."""

    FINISH = "finish"  # an ends_run node's clean exit: the run is over
    FAIL = "fail"  # the run fails (an ends_run node failed; a critical node kept failing)
    RESTART = "restart"
    LEAVE = "leave"  # a clean exit is a requested stop: the node stays stopped, the run goes on
    GIVE_UP = "give_up"  # a non-critical node that kept failing: the run goes on without it


def exit_action(code: int, *, critical: bool, ends_run: bool, watchdog: bool, restarts: int,
                max_restarts: int) -> Action:
    """The restart policy: a node the watchdog killed or that crashed (non-zero code) is restarted up to
    `max_restarts` times; a clean exit (0) is not restarted; only a critical node ends the network; an
    ends_run node's (the replay's) clean exit ends the run and any other exit fails it."""
    if ends_run:  # a finite node (the replay) is not run twice
        return Action.FINISH if code == 0 and not watchdog else Action.FAIL
    if code == 0 and not watchdog:
        return Action.LEAVE
    if restarts < max_restarts:
        return Action.RESTART
    return Action.FAIL if critical else Action.GIVE_UP


def restart_delay_s(restarts: int) -> float:
    """Back-off before restart number `restarts` + 1: the first at once (a world must resume in
    seconds), then 1, 2, 4, 8 s, so a node that fails at start does not spin."""
    return 0.0 if restarts <= 0 else float(min(2 ** (restarts - 1), 8))


class Heartbeats:
    """The last heartbeat (monotonic s of receipt) of each node, and who is silent past the deadline.

    A node is watched from its first heartbeat after each (re)start, so a slow start-up is never taken
    for a freeze. Two guards keep a loaded machine from restarting healthy nodes: when the orchestrator
    itself was not scheduled for a while (a gap between two checks of half the deadline or more) the
    clocks of every node move on by that gap; and when no watched node at all was heard within the
    deadline, nothing is declared silent (the orchestrator's own reception is in doubt, not theirs).
    """

    def __init__(self, deadline_s: float) -> None:
        self.deadline_s = deadline_s
        self.last_s: dict[str, float] = {}
        self.values: dict[str, str] = {}  # the last `heartbeat` value of each node
        self._last_check_s: float | None = None

    def beat(self, fqn: str, now_s: float, value: str = "") -> None:
        self.last_s[fqn] = now_s
        self.values[fqn] = value

    def forget(self, fqn: str) -> None:
        """A node (re)starts: unwatched until its first heartbeat."""
        self.last_s.pop(fqn, None)
        self.values.pop(fqn, None)

    def silent(self, now_s: float, fqns: Iterable[str]) -> list[tuple[str, float]]:
        """(fqn, seconds since its last heartbeat) of each watched node among `fqns` past the deadline."""
        if self.deadline_s <= 0:
            return []
        if self._last_check_s is not None:
            gap = now_s - self._last_check_s
            if gap >= self.deadline_s / 2:  # we were stalled: nobody's silence is measurable
                for k in self.last_s:
                    self.last_s[k] += gap
        self._last_check_s = now_s
        watched = {f: now_s - self.last_s[f] for f in fqns if f in self.last_s}
        if len(watched) > 1 and min(watched.values()) > self.deadline_s:
            return []
        return [(f, age) for f, age in watched.items() if age > self.deadline_s]


# A silent node whose main thread waited this fraction of its silence for a CPU, and ran less than
# STARVED_CPU_S meanwhile, is starved by a loaded machine, not frozen: the watchdog spares it.
STARVED_WAIT_FRACTION = 0.25
STARVED_CPU_S = 1.0


def starved(cpu_s: float, wait_s: float, silent_s: float) -> bool:
    """Whether a node silent for `silent_s` is starved rather than frozen, from its main thread's CPU
    time `cpu_s` and run-queue wait `wait_s` over its silence (Linux /proc/<pid>/schedstat).

    Frozen (SIGSTOP, blocked in a lock): neither ran nor waited for a CPU. Hung in a callback: ran (a
    heartbeat takes milliseconds; a second of CPU without one is a loop). Starved: wanted a CPU most
    of the time and hardly got one: it beats again as soon as the load lets it.
    """
    return wait_s >= STARVED_WAIT_FRACTION * silent_s and cpu_s < STARVED_CPU_S


@dataclass
class ClockJump:
    """A /clock step the run's duration does not count."""

    from_s: float
    to_s: float
    wall_gap_s: float

    def describe(self) -> str:
        way = "back" if self.to_s < self.from_s else "forward"
        return (f"sim clock jumped {way} from {self.from_s:.3f} to {self.to_s:.3f} s "
                f"({self.to_s - self.from_s:+.3f} s in {self.wall_gap_s:.2f} s wall); not counted")


class SimClockAccount:
    """Elapsed sim time of a run, from the first /clock seen, that never counts a jump.

    A step counts when it goes forward by at most twice what the clock's rate allows in the wall time
    between the two messages plus `slack_s`; the rate is the larger of the nominal one and the rate
    measured over the last window of `window_s` wall seconds (so a /world/set_rate is followed). A
    bigger forward step or a backward one is a ClockJump; so is the first step after the clock's
    publisher restarted (`source_restarted`) when it moves by more than `slack_s` (a world that resumed
    from its last published time does not). After a backward jump the time already counted is not
    counted again: the account grows only past the furthest time seen.
    """

    def __init__(self, rate: float, slack_s: float = 1.0, window_s: float = 2.0) -> None:
        self.rate = max(rate, 1e-9)
        self.slack_s = slack_s
        self.window_s = window_s
        self.elapsed_s = 0.0
        self.jumps: list[ClockJump] = []
        self._last: tuple[float, float] | None = None  # (sim s, wall s) of the previous message
        self._furthest_s = 0.0
        self._anchor: tuple[float, float] | None = None
        self._measured_rate = 0.0
        self._restarted = False

    def source_restarted(self) -> None:
        """The clock's publisher (the world) exited: its next message starts again, wherever it is."""
        self._restarted = True

    @property
    def started(self) -> bool:
        return self._last is not None

    def update(self, t_s: float, wall_s: float) -> ClockJump | None:
        """Account one /clock message; the jump when it was one."""
        if self._last is None:
            self._last = self._anchor = (t_s, wall_s)
            self._furthest_s = t_s
            return None
        last_t, last_wall = self._last
        self._last = (t_s, wall_s)
        dt, dwall = t_s - last_t, max(wall_s - last_wall, 0.0)
        allowed = 2.0 * max(self.rate, self._measured_rate) * dwall + self.slack_s
        if self._restarted:  # nothing ran while the publisher was down: it resumes, or it jumped
            self._restarted = False
            is_jump = abs(dt) > self.slack_s
        else:
            is_jump = dt < -1e-6 or dt > allowed
        if is_jump:
            jump = ClockJump(last_t, t_s, dwall)
            self.jumps.append(jump)
            self._furthest_s = max(self._furthest_s, t_s) if dt > 0 else self._furthest_s
            self._anchor = (t_s, wall_s)
            return jump
        if t_s > self._furthest_s:
            self.elapsed_s += t_s - self._furthest_s
            self._furthest_s = t_s
        anchor_t, anchor_wall = self._anchor or (t_s, wall_s)
        if wall_s - anchor_wall >= self.window_s:
            self._measured_rate = max(t_s - anchor_t, 0.0) / (wall_s - anchor_wall)
            self._anchor = (t_s, wall_s)
        return None


# what the recorder says it lost: its /diagnostics value, or its last log line
LOST_KEYS = ("count.lost", "dropped")
_LOST_LINE = re.compile(r"\blost (\d+) messages?\b|\b(\d+) message\(s\) (?:were|was) lost\b")


def lost_from_values(values: Mapping[str, str]) -> int | None:
    """Messages lost as a recorder's diagnostics report them (`count.lost`, else `dropped`)."""
    for key in LOST_KEYS:
        if key in values:
            try:
                return int(float(values[key]))
            except ValueError:
                return None
    return None


def lost_from_line(line: str) -> int | None:
    """Messages lost as a recorder's log line reports them ("lost N messages", "N message(s) were lost")."""
    m = _LOST_LINE.search(line)
    return None if m is None else int(m.group(1) or m.group(2))


@dataclass
class NodeRecord:
    """What happened to one node during a run (kept across its restarts)."""

    fqn: str
    restarts: list[str] = field(default_factory=list)  # why each restart happened
    watchdog_actions: int = 0
    lost_before: int = 0  # messages lost by earlier runs of this process (a recorder)
    lost_now: int = 0  # ... by the current one (the larger of its diagnostics and its log)
    left: str = ""  # why it was not restarted (a clean exit, it kept failing)
    records: bool = False  # a recorder: its losses are the run's

    def note_lost(self, n: int | None) -> None:
        if n is not None:
            self.lost_now = max(self.lost_now, n)

    def new_run(self) -> None:
        """The process starts again: what its last run lost stays counted."""
        self.lost_before += self.lost_now
        self.lost_now = 0

    @property
    def lost(self) -> int:
        return self.lost_before + self.lost_now


def summary(records: Iterable[NodeRecord], jumps: Iterable[ClockJump]) -> tuple[list[str], bool]:
    """The end-of-run summary lines and whether the run lost anything (restarts, losses, given up)."""
    records = list(records)
    restarted = [f"{r.fqn} x{len(r.restarts)} ({', '.join(r.restarts)})" for r in records if r.restarts]
    watchdog = sum(r.watchdog_actions for r in records)
    recorders = [r for r in records if r.records]
    lost = sum(r.lost for r in recorders)
    lines = [f"restarts: {', '.join(restarted) if restarted else 'none'}",
             f"watchdog actions: {watchdog}"]
    if recorders:
        lines.append(f"messages lost: {lost} (recorder: {', '.join(f'{r.fqn} {r.lost}' for r in recorders)})")
    else:
        lines.append("messages lost: n/a (no recorder)")
    left = [f"{r.fqn} ({r.left})" for r in records if r.left]
    if left:
        lines.append(f"not restarted: {', '.join(left)}")
    jumps = list(jumps)
    if jumps:
        lines.append(f"sim clock jumps not counted in the duration: {len(jumps)}")
    degraded = bool(restarted) or lost > 0 or any("kept failing" in r.left for r in records)
    return lines, degraded


class CameraHearing:
    """Which cameras of a live network the orchestrator hears (their ptz/state), said as it changes.

    `ptz live` starts no drivers: a user starts them. Without this a network with no driver running
    said nothing. report() gives the lines to log: each camera when first heard, one that falls
    silent for `silent_s`, and while any is silent, every `every_s` a line naming those it waits for.
    """

    def __init__(self, cameras: Sequence[str], silent_s: float = 5.0, every_s: float = 5.0) -> None:
        self.cameras = list(cameras)
        self.silent_s, self.every_s = silent_s, every_s
        self.last: dict[str, float] = {}  # camera -> monotonic s of its latest ptz/state
        self._said_silent: set[str] = set()
        self._announced: set[str] = set()
        self._next_s: float | None = None
        self.faults: dict[str, str] = {}
        self._fault_lines: list[str] = []

    def heard(self, camera: str, now_s: float) -> None:
        self.last[camera] = now_s

    def fault(self, camera: str, reason: str) -> None:
        """The camera's driver reports its device in fault (``reason``) or answering (""): said when it
        changes (a real camera's driver is heard while its device is not)."""
        if reason != self.faults.get(camera, ""):
            self.faults[camera] = reason
            self._fault_lines.append(f"{camera}: its device does not answer: {reason}" if reason
                                     else f"{camera}: its device answers")

    def silent(self, now_s: float) -> list[str]:
        return [c for c in self.cameras if now_s - self.last.get(c, -math.inf) > self.silent_s]

    def report(self, now_s: float) -> list[str]:
        lines, self._fault_lines = self._fault_lines, []
        for cam in self.cameras:
            t = self.last.get(cam)
            if t is not None and cam not in self._announced:
                self._announced.add(cam)
                lines.append(f"{cam} heard (its ptz/state)")
            if t is not None and now_s - t > self.silent_s and cam not in self._said_silent:
                self._said_silent.add(cam)
                lines.append(f"{cam} is silent: no ptz/state for {now_s - t:.1f} s")
            elif t is not None and now_s - t <= self.silent_s and cam in self._said_silent:
                self._said_silent.discard(cam)
                lines.append(f"{cam} heard again")
        if self._next_s is None:
            self._next_s = now_s + self.every_s  # the first summary after a first chance to hear them
        waiting = self.silent(now_s)
        if waiting and now_s >= self._next_s:
            self._next_s = now_s + self.every_s
            lines.append(f"heard {len(self.cameras) - len(waiting)} of {len(self.cameras)} cameras; waiting "
                         f"for {', '.join(waiting)} (is its driver running, in this namespace and domain?)")
        return lines
