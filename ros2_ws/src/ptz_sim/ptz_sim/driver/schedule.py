"""ROS-free time grids of the simulated driver, shared by the lockstep driver node and the in-process
runner (ptz_eval.runner), so both expose and report the head at the same instants.

Exposures are on the grid t_k = start + k / frame_rate, k >= 1 (no frame at scenario t = 0); the
slot k keys the frame's noise (ptz_core.measurement.frame_rng).  Head states are on the grid
start + j / state_rate, j >= 0.  ``LockstepSchedule`` says, at each clock reading, which exposures
and states are due: an exposure once the clock is ``frame_delay_s`` past it, frames before states (a
state stamped S is computed after every frame exposed at or before S - frame_delay_s, so the world's
pacing on states also paces on frames), at most ``MAX_BURST`` slots behind (a clock jump skips the
older ones), and nothing after a planning cycle whose /plan is not in (ptz_sim.driver.axes.PlanGate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ptz_sim.driver.axes import PlanGate

MAX_BURST = 100  # more due slots than this at one reading: the clock jumped, the older ones are skipped
CLOCK_TOLERANCE = 1e-6  # a clock reading this close (in slots) below a grid time counts as on it
FIRST_FRAME_SLOT = 1  # frames from scenario t > 0
FIRST_STATE_SLOT = 0  # a state at scenario t = 0


@dataclass(frozen=True)
class TimeGrid:
    """Instants start_s + k / rate_hz (s)."""

    start_s: float
    rate_hz: float

    def time_s(self, k: int) -> float:
        """The k-th grid time, s."""
        return self.start_s + k / self.rate_hz

    def index_at(self, t_s: float) -> int:
        """The last slot at or before the clock reading ``t_s`` (within CLOCK_TOLERANCE)."""
        return math.floor((t_s - self.start_s) * self.rate_hz + CLOCK_TOLERANCE)

    def slot(self, t_s: float) -> int:
        """The slot of a grid time ``t_s`` (the nearest)."""
        return round((t_s - self.start_s) * self.rate_hz)

    def times_until(self, t_end_s: float, first: int = 0) -> np.ndarray:
        """Grid times of slots first, first + 1, ... up to ``t_end_s`` (inclusive), s."""
        n = int(np.floor((t_end_s - self.start_s) * self.rate_hz + 1e-9)) + 1
        return self.start_s + np.arange(n)[first:] / self.rate_hz


@dataclass
class Due:
    """What a lockstep driver computes at one clock reading, in this order: frames, then states."""

    frames: list[tuple[int, float]] = field(default_factory=list)  # (slot k, exposure time t_k s)
    states: list[float] = field(default_factory=list)  # state stamps, s
    frames_skipped: int = 0  # exposure slots skipped because the clock jumped
    plan_timeouts: list[float] = field(default_factory=list)  # cycles whose /plan did not come


class LockstepSchedule:
    """Which exposures and states of one lockstep driver are due at each clock reading (module doc)."""

    def __init__(self, start_s: float, frame_rate_hz: float, state_rate_hz: float, frame_delay_s: float,
                 gate: PlanGate | None = None) -> None:
        self.frames = TimeGrid(start_s, frame_rate_hz)
        self.states = TimeGrid(start_s, state_rate_hz)
        self.frame_delay_s = float(frame_delay_s)
        self.gate = gate
        self._next_k: int | None = None
        self._next_j: int | None = None

    def due(self, now_s: float, wall_s: float) -> Due:
        """The frames and states to compute at clock reading ``now_s`` (wall time ``wall_s`` times the
        plan gate's wait); each is returned once."""
        out = Due()
        if now_s <= 0.0:
            return out
        if self.gate is not None:
            now_s, out.plan_timeouts = self.gate.limit(now_s, wall_s)
        k_now = self.frames.index_at(now_s - self.frame_delay_s)
        if self._next_k is None:
            self._next_k = max(FIRST_FRAME_SLOT, k_now)  # a restart: from now
        if k_now - self._next_k > MAX_BURST:
            out.frames_skipped = k_now - self._next_k
            self._next_k = k_now
        out.frames = [(k, self.frames.time_s(k)) for k in range(self._next_k, k_now + 1)]
        self._next_k = max(self._next_k, k_now + 1)
        j_now = self.states.index_at(now_s)
        if self._next_j is None:
            self._next_j = max(FIRST_STATE_SLOT, j_now)
        if j_now - self._next_j > MAX_BURST:
            self._next_j = j_now  # no burst of old states
        out.states = [self.states.time_s(j) for j in range(self._next_j, j_now + 1)]
        self._next_j = max(self._next_j, j_now + 1)
        return out
