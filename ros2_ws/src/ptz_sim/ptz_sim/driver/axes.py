"""Lockstep pieces of the simulated driver (ROS-free): commands applied at their stamps to several copies
of one head (StampedCommands) and the gate that holds computing until a planning cycle's /plan is in
(PlanGate). The head's motion itself is the generic driver core's (ptz_core.driver.axes)."""

from __future__ import annotations

import bisect
import math

from numpy.typing import ArrayLike

from ptz_core.camera import FloatArray
from ptz_core.driver.axes import (  # noqa: F401  (re-exported: the simulated driver's names)
    MODE_DWELLING,
    MODE_FAULT,
    MODE_IDLE,
    MODE_TRANSITIONING,
    CommandResult,
    PtzAxes,
)


class StampedCommands:
    """Commands applied at their effective (stamp) time to several copies of one head (lockstep).

    The lockstep driver keeps one head copy per output timeline ("state" runs ahead of the delayed
    "frame" exposures); ``advance(which, t_s)`` applies to that copy, in (time, arrival) order, every
    queued command stamped before ``t_s``, so a command's effect does not depend on when it arrived.
    A command stamped before a time a copy already computed is applied to that copy at once
    (``push`` returns True: late).
    """

    def __init__(self, heads: dict[str, PtzAxes]) -> None:
        self.heads = heads
        self._cmds: list[tuple[float, int, tuple]] = []  # (effective time s, seq, command args)
        self._seq = 0
        self._cursor = dict.fromkeys(heads, 0)
        self._done_s = dict.fromkeys(heads, -math.inf)

    def push(self, eff_s: float, goal_ptz: ArrayLike, speeds: FloatArray | None,
             transition_start_s: float | None, dwell_end_s: float | None) -> bool:
        """Queue a command effective at ``eff_s``; True when some head had already passed it."""
        self._seq += 1
        args = (goal_ptz, speeds, transition_start_s, dwell_end_s)
        late = any(eff_s < d for d in self._done_s.values())
        pos = bisect.bisect_right([(e[0], e[1]) for e in self._cmds], (eff_s, self._seq))
        self._cmds.insert(pos, (eff_s, self._seq, args))
        for which, head in self.heads.items():
            if pos < self._cursor[which]:
                self._cursor[which] += 1  # already past its place: apply it to that head at once
                head.command(args[0], max(eff_s, self._done_s[which]), *args[1:])
        return late

    def advance(self, which: str, t_s: float) -> PtzAxes:
        """Apply to head ``which`` every queued command stamped before t_s; return that head."""
        head, k = self.heads[which], self._cursor[which]
        while k < len(self._cmds) and self._cmds[k][0] < t_s:
            eff_s, _, args = self._cmds[k]
            head.command(args[0], eff_s, *args[1:])
            k += 1
        self._cursor[which] = k
        self._done_s[which] = max(self._done_s[which], t_s)
        done = min(self._cursor.values())
        if done > 64:  # every head is past these
            del self._cmds[:done]
            for w in self._cursor:
                self._cursor[w] -= done
        return head


class PlanGate:
    """How far a lockstep driver may compute: up to the first planning cycle whose /plan is not in.

    The planner stamps its commands and its /plan with the cycle time T = t0_s + n * cycle_s and
    publishes the commands first. A driver that computes nothing stamped after T (states, exposures)
    before it has seen a /plan stamped >= T therefore applies every command of cycle T at T, however
    late it arrives; the state stamped T itself (which the planner needs for cycle T) is allowed.
    After ``wait_s`` wall seconds without that /plan the gate opens (the cycle is reported timed out).
    ``lead_s``: how far past a cycle computing may go before it waits (the world's barrier_lead_s).
    Times are ROS seconds (or any one time line).
    """

    def __init__(self, t0_s: float, cycle_s: float, wait_s: float, lead_s: float = 0.0) -> None:
        if not cycle_s > 0:
            raise ValueError(f"cycle_s must be > 0, got {cycle_s}")
        self.t0_s, self.cycle_s, self.wait_s = float(t0_s), float(cycle_s), float(wait_s)
        self.lead_s = float(lead_s)
        self.plan_s = -math.inf  # newest /plan stamp
        self._n = 0  # the next cycle whose /plan the gate waits for
        self._wait0: float | None = None

    def on_plan(self, t_s: float) -> None:
        self.plan_s = max(self.plan_s, float(t_s))

    def limit(self, now_s: float, wall_s: float) -> tuple[float, list[float]]:
        """(the latest stamp that may be computed now, <= now_s; the cycles that timed out)."""
        timed_out: list[float] = []
        while True:
            cycle_t = self.t0_s + self._n * self.cycle_s
            if self.plan_s >= cycle_t - 1e-6:
                self._n += 1
                self._wait0 = None
                continue
            hold = cycle_t + self.lead_s
            if now_s <= hold:
                return now_s, timed_out
            if self._wait0 is None:
                self._wait0 = wall_s
            if wall_s - self._wait0 > self.wait_s:
                timed_out.append(cycle_t)
                self._n += 1
                self._wait0 = None
                continue
            return hold, timed_out
