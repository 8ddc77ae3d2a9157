"""ROS-free input assembly of a lockstep planning cycle (planner_node ``cycle_on_tracks``).

A cycle runs for the TrackArray stamped on the cycle grid T = k * cycle, with every camera's state
stamped T (the in-process runner's order: the tracks and head states as of T).  It waits for those
states at most ``wait_s`` (wall); then it plans with what it has: a camera's newest state before T
(counted ``state_not_on_cycle``), cameras silent for longer than the state timeout left out.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ptz_control.model import CameraState


@dataclass
class LockstepCycle:
    """Pending cycle and per-camera state history (stamps in ns)."""

    cycle_ns: int
    wait_s: float = 10.0
    max_history: int = 400
    states: dict[str, dict[int, CameraState]] = field(default_factory=dict)
    pending: tuple[int, Any, float] | None = None  # (T ns, tracks, wall s when it came)
    last_cycle_ns: int = -1

    def add_state(self, camera_id: str, t_ns: int, state: CameraState) -> None:
        hist = self.states.setdefault(camera_id, {})
        hist[t_ns] = state
        if len(hist) > self.max_history:
            for k in sorted(hist)[: self.max_history // 2]:
                del hist[k]

    def offer_tracks(self, t_ns: int, tracks: Any, wall_s: float) -> None:
        """A track array; it starts a cycle when stamped on the grid after the last cycle."""
        if t_ns % self.cycle_ns == 0 and t_ns > self.last_cycle_ns:
            self.pending = (t_ns, tracks, wall_s)

    def take(self, cameras: list[str], wall_s: float, state_timeout_ns: int
             ) -> tuple[int, Any, dict[str, CameraState], list[str]] | None:
        """The pending cycle once ready (every camera's state stamped >= T, or ``wait_s`` passed):
        (T ns, tracks, states per camera, counters to bump); None while it waits or none is pending."""
        if self.pending is None:
            return None
        t_ns, tracks, since = self.pending
        ready = all(self.states.get(c) and max(self.states[c]) >= t_ns for c in cameras)
        if not ready and wall_s - since < self.wait_s:
            return None
        counts = [] if ready else ["cycle_states_missing"]
        states: dict[str, CameraState] = {}
        for c in cameras:
            hist = self.states.get(c)
            if not hist or max(hist) < t_ns - state_timeout_ns:
                continue
            if t_ns in hist:
                states[c] = hist[t_ns]
                continue
            older = [k for k in hist if k <= t_ns]
            if older:
                counts.append("state_not_on_cycle")
                states[c] = hist[max(older)]
        self.pending = None
        self.last_cycle_ns = t_ns
        return t_ns, tracks, states, counts
