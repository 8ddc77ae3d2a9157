"""ROS-free motion of a simulated PTZ head: each axis slews at its max (or commanded) speed, and a
command's plan step is honoured (Ilie & Welch 2012 section 4.1: a transition starting at
transition_start, then a dwell until dwell_end).

The motion is analytic (axis position is a clamped linear function of time), so the transition takes
exactly max over axes of |distance| / speed (``PtzCamera.transition_time_s``), independent of how often
the driver samples it. No frames are captured while transitioning. An ``endless_pan`` head pans the
shorter way round and reports its pan wrapped to [-pi, pi).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ptz_core.camera import FloatArray, PtzCamera, wrap_pi

MODE_IDLE = 0
MODE_TRANSITIONING = 1
MODE_DWELLING = 2
MODE_FAULT = 3


@dataclass
class CommandResult:
    """What the axes made of a command: the (clipped) goal, when the move starts and how long it takes."""

    goal_ptz: FloatArray  # (3,) pan_rad, tilt_rad, zoom
    clipped: bool  # the goal was outside the limits and was clipped
    start_t_s: float
    transition_time_s: float
    speeds: FloatArray  # (3,) used speeds, rad/s, rad/s, x/s

    @property
    def end_t_s(self) -> float:
        return self.start_t_s + self.transition_time_s


class PtzAxes:
    """Pan, tilt and zoom axes of one camera following absolute commands."""

    def __init__(self, cam: PtzCamera, initial_ptz: FloatArray, t_s: float = 0.0) -> None:
        self.cam = cam
        p, t, z = cam.clip_setting(*np.asarray(initial_ptz, dtype=float))
        start = np.array([float(p), float(t), float(z)])
        self._from = start.copy()
        self._goal = start.copy()
        self._to = start.copy()
        self._start_t_s = float(t_s)
        self._durations = np.zeros(3)
        self._speeds = cam.axis_speeds.copy()
        self._dwell_end_s = 0.0
        self._prev_dwell_end_s = 0.0

    # ------------------------------------------------------------------ commands
    def command(
        self,
        goal_ptz: ArrayLike,
        t_now_s: float,
        speeds: FloatArray | None = None,
        transition_start_s: float | None = None,
        dwell_end_s: float | None = None,
    ) -> CommandResult:
        """Start a move to ``goal_ptz`` (3,) [pan_rad, tilt_rad, zoom].

        The head stops where it is at ``t_now_s`` and waits there until ``transition_start_s`` (None or
        a past time: start now). ``speeds`` (3,): 0 / negative / NaN means the axis's max; faster than
        the max is clipped to it. A goal outside the limits is clipped (``clipped`` is set). Raises
        ValueError for a non-finite goal (the driver rejects and counts it).
        """
        goal = np.asarray(goal_ptz, dtype=float).reshape(3)
        if not np.all(np.isfinite(goal)):
            raise ValueError(f"goal must be finite, got {goal.tolist()}")
        here = self.setting_at(t_now_s)
        self._prev_dwell_end_s = self._dwell_end_s if self._dwell_end_s > t_now_s else 0.0
        clipped_goal, clipped = self.cam.clip_goal(goal)
        vmax = self.cam.axis_speeds
        v = vmax.copy() if speeds is None else np.asarray(speeds, dtype=float).reshape(3)
        v = np.where(np.isfinite(v) & (v > 0), np.minimum(v, vmax), vmax)
        start = (
            float(t_now_s) if transition_start_s is None else max(float(t_now_s), float(transition_start_s))
        )
        self._from = here
        self._goal = clipped_goal
        self._to = clipped_goal.copy()  # the goal along the way the head moves (pan may pass +-pi)
        if self.cam.endless_pan:
            self._to[0] = here[0] + float(wrap_pi(clipped_goal[0] - here[0]))
        self._start_t_s = start
        self._speeds = v
        self._durations = np.abs(self._to - here) / v
        self._dwell_end_s = float(dwell_end_s) if dwell_end_s is not None else 0.0
        return CommandResult(clipped_goal, clipped, start, float(self._durations.max()), v)

    # ------------------------------------------------------------------ state
    @property
    def goal_ptz(self) -> FloatArray:
        return self._goal.copy()

    @property
    def transition_end_s(self) -> float:
        return self._start_t_s + float(self._durations.max())

    @property
    def dwell_end_s(self) -> float:
        return self._dwell_end_s

    def setting_at(self, t_s: float) -> FloatArray:
        """Pan, tilt, zoom (3,) at time ``t_s`` (not before the last command's issue time)."""
        elapsed = np.clip(float(t_s) - self._start_t_s, 0.0, self._durations)
        out = self._from + np.sign(self._to - self._from) * self._speeds * elapsed
        if self.cam.endless_pan:
            out[0] = float(wrap_pi(out[0]))
        return out

    def transitioning(self, t_s: float) -> bool:
        """True while any axis is moving (no frames are captured then)."""
        return self._start_t_s <= t_s < self.transition_end_s

    def mode_at(self, t_s: float) -> int:
        if self.transitioning(t_s):
            return MODE_TRANSITIONING
        if t_s < self._start_t_s:
            return MODE_DWELLING if t_s < self._prev_dwell_end_s else MODE_IDLE
        return MODE_DWELLING if t_s < self._dwell_end_s else MODE_IDLE

    def time_to_goal_s(self, t_s: float) -> float:
        return max(0.0, self.transition_end_s - float(t_s))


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
