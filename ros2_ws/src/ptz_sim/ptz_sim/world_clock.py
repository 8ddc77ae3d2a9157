"""ROS-free clock barrier of the lockstep world (``./scripts/ptz sim --lockstep``).

The world's sim clock may not pass a planning cycle T = n * cycle_s (plus ``barrier_lead_s``) until a
/plan stamped >= T is in (at most ``barrier_timeout_s`` wall seconds per cycle), so the commands of
cycle T reach the drivers before they expose after T however long planning took; and it runs at most
``pace_lead_s`` ahead of the newest /tracks stamp and every camera's newest ptz/state stamp, so a
loaded machine slows the sim clock instead of making inputs late.  Times are scenario seconds.
"""

from __future__ import annotations

import math

from ptz_sim.driver.axes import PlanGate


class CycleBarrier:
    """Holds a free-running sim time back to what the graph's outputs allow (module doc)."""

    def __init__(self, n_cameras: int, cycle_s: float, barrier_lead_s: float, barrier_timeout_s: float,
                 pace_lead_s: float) -> None:
        self.n_cameras = int(n_cameras)
        self.pace_lead_s = float(pace_lead_s)
        self.tracks_s = -math.inf  # newest /tracks stamp
        self.state_s: dict[str, float] = {}  # per camera, newest ptz/state stamp
        # the per-cycle wait for /plan is the drivers' gate on the scenario time line
        self._gate = PlanGate(0.0, cycle_s, barrier_timeout_s, lead_s=barrier_lead_s)

    @property
    def plan_s(self) -> float:
        """Newest /plan stamp (-inf before the first)."""
        return self._gate.plan_s

    def on_plan(self, t_s: float) -> None:
        self._gate.on_plan(t_s)

    def on_tracks(self, t_s: float) -> None:
        self.tracks_s = max(self.tracks_s, t_s)

    def on_state(self, camera_id: str, t_s: float) -> None:
        self.state_s[camera_id] = max(self.state_s.get(camera_id, -math.inf), t_s)

    def limit(self, t_s: float, wall_s: float) -> tuple[float, list[float]]:
        """The sim time allowed now (<= t_s) at wall time ``wall_s``, and the cycles whose /plan timed
        out (the clock went on past them)."""
        pace = [self.tracks_s, *self.state_s.values()]
        if len(self.state_s) == self.n_cameras and all(math.isfinite(v) for v in pace):
            t_s = min(t_s, min(pace) + self.pace_lead_s)
        return self._gate.limit(t_s, wall_s)
