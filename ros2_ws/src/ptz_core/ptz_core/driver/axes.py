"""ROS-free motion of a PTZ head as its commands plan it (the simulated head's motion, and the plan-step
timeline a real driver follows): each axis slews at its max (or commanded) speed, and a
command's plan step is honoured (Ilie & Welch 2012 section 4.1: a transition starting at
transition_start, then a dwell until dwell_end).

The motion is analytic (axis position is a clamped linear function of time), so the transition takes
exactly max over axes of |distance| / speed (``PtzCamera.transition_time_s``), independent of how often
the driver samples it. No frames are captured while transitioning. An ``endless_pan`` head pans the
shorter way round and reports its pan wrapped to [-pi, pi).
"""

from __future__ import annotations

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
