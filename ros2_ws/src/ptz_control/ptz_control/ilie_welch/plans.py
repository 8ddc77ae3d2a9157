"""Plan steps (Ilie & Welch 2012 section 4.2): holding a setting, timelines for the metric, and
availability.

Ticks are planning cycles relative to the current cycle (ptz_control.model).  A camera is *available*
(section 4.2) when its next tick starts a transition or an occlusion of its agency, when its dwell
has lasted the minimum (uninterruptible) duration, or when it has no plan; a camera mid-transition
or inside its minimum dwell keeps its current step.
"""

from __future__ import annotations

import numpy as np

from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.model import PURPOSE_PARK, CameraPlan, CameraState, Step


def hold_plan(
    camera_id: str,
    setting: np.ndarray,
    horizon: int,
    agency_id: str | None = None,
    purpose: int = PURPOSE_PARK,
) -> CameraPlan:
    """Keep the current setting for the whole horizon (settings left unchanged, Algorithm 3)."""
    p, t, z = (float(v) for v in setting)
    return CameraPlan(camera_id, agency_id, (Step(0, 0, horizon + 1, p, t, z, agency_id, purpose),))


def timelines(
    plans: list[CameraPlan], holds: list[np.ndarray], horizon: int
) -> tuple[np.ndarray, np.ndarray]:
    """Stack plans into metric inputs: settings (C, H, 3), capture (C, H)."""
    S = np.empty((len(plans), horizon, 3))
    cap = np.empty((len(plans), horizon), dtype=bool)
    for i, (p, h) in enumerate(zip(plans, holds, strict=True)):
        S[i], cap[i] = p.timeline(horizon, h)
    return S, cap


def current_step(plan: CameraPlan | None) -> Step | None:
    """The step in force now (tick 0) of a plan carried over from the previous cycle."""
    if plan is None:
        return None
    return plan.step_at(0)


def is_available(
    ctx: PlanningContext,
    cam: int,
    state: CameraState | None,
    previous: CameraPlan | None,
    agency_rois: tuple[int, ...] | None,
) -> bool:
    """Availability of a camera for (re)planning this cycle (section 4.2)."""
    if state is not None and state.transitioning:
        return False
    step = current_step(previous)
    if step is None:
        return True
    if step.transition_start >= 1 or step.dwell_end <= 1:
        return True  # next tick starts a transition / the step is over
    if step.dwell_start > 0:
        return False  # mid-transition according to the plan
    if -step.dwell_start + 1 >= ctx.config.min_dwell_steps:
        return True  # minimum dwell passed
    if agency_rois:
        vis = ctx.agency_visible(cam, agency_rois)
        if not vis[1]:
            return True  # next tick starts an occlusion
    return step.purpose == PURPOSE_PARK
