"""ROS-free liveness of the planner's cameras: which report, which went silent, and whose transition
the planner must pre-empt.

A camera whose ptz/state is older than ``state_timeout_s`` is *stale*: it is left out of planning and
named in the planner's diagnostics (so is a camera never heard from once the planner has run that
long).  A reporting camera that is transitioning with a time to goal beyond the planning horizon (a
slew of 1e-6 rad/s from some other commander: weeks), or still transitioning after the end of the
plan step it was last commanded (``grace_s`` later), would otherwise sit "unavailable" forever:
Algorithm 3 never re-plans a moving camera.  Such a camera is *pre-empted*: planned as if stopped
where it is, its policy's decisions for it forgotten (``Policy.release``), and re-commanded this
cycle (``recommand``) with a fresh plan step.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ptz_control.model import CameraState, PlanResult, Step


@dataclass
class Review:
    """One cycle's view of the cameras (module doc)."""

    states: dict[str, CameraState]  # the reporting cameras' states to plan with (pre-empted: stopped)
    stale: list[str] = field(default_factory=list)  # silent past state_timeout_s, in the cameras' order
    preempted: dict[str, str] = field(default_factory=dict)  # camera -> why its transition is pre-empted


class CameraWatch:
    """Receive times and last commanded steps of a planner's cameras (module doc); times in s of one
    clock (the node's)."""

    def __init__(self, camera_ids: list[str], start_s: float | None = None) -> None:
        self.camera_ids = list(camera_ids)
        self.start_s = start_s  # None: the first review's time (a sim clock may not have started yet)
        self.heard_s: dict[str, float] = {}
        self.states: dict[str, CameraState] = {}
        self.step_end_s: dict[str, float] = {}  # dwell end of the step last commanded to each camera

    def on_state(self, camera_id: str, t_s: float, state: CameraState) -> None:
        self.heard_s[camera_id], self.states[camera_id] = float(t_s), state

    def on_command(self, camera_id: str, dwell_end_s: float) -> None:
        self.step_end_s[camera_id] = float(dwell_end_s)

    def stale(self, now_s: float, state_timeout_s: float) -> list[str]:
        """Cameras silent for longer than ``state_timeout_s`` (never heard: once the watch is that old;
        heard before the watch's start, e.g. while a sim clock read 0: as at its start)."""
        if self.start_s is None:
            self.start_s = float(now_s)
        start = self.start_s
        heard = {c: max(self.heard_s.get(c, start), start) for c in self.camera_ids}
        return [c for c in self.camera_ids if now_s - heard[c] > state_timeout_s]

    def review(self, now_s: float, state_timeout_s: float, horizon_s: float, grace_s: float,
               states: dict[str, CameraState] | None = None) -> Review:
        """The cameras to plan with at ``now_s``: ``states`` (default: the latest of every camera heard
        within ``state_timeout_s``) with every overlong transition pre-empted."""
        stale = self.stale(now_s, state_timeout_s)
        if states is None:
            states = {c: self.states[c] for c in self.camera_ids if c in self.states and c not in stale}
        out = Review(dict(states), stale)
        for cid, st in states.items():
            if not st.transitioning:
                continue
            end = self.step_end_s.get(cid)
            if st.time_to_goal_s > horizon_s:
                why = f"time to goal {st.time_to_goal_s:.3g} s beyond the {horizon_s:g} s horizon"
            elif end is not None and now_s > end + grace_s:
                why = f"still transitioning {now_s - end:.1f} s after its commanded step ended"
            else:
                continue
            out.preempted[cid] = why
            out.states[cid] = CameraState(cid, st.pan_rad, st.tilt_rad, st.zoom)  # planned stopped
        return out


def recommand(result: PlanResult, preempted: dict[str, str],
              states: dict[str, CameraState]) -> dict[str, Step]:
    """The commands of a cycle with every pre-empted camera re-commanded: its plan's step in force now
    (starting now) when the policy did not command it anyway, else a hold where it is."""
    out = dict(result.commands)
    for cid in preempted:
        if cid in out:
            continue
        plan = result.plans.get(cid)
        step = plan.step_at(0) if plan is not None else None
        if step is None:
            st = states[cid]
            out[cid] = Step(0, 0, 1, st.pan_rad, st.tilt_rad, st.zoom)
        else:
            out[cid] = Step(0, max(step.dwell_start, 0), max(step.dwell_end, 1), step.pan_rad, step.tilt_rad,
                            step.zoom, step.agency_id, step.purpose)
    return out
