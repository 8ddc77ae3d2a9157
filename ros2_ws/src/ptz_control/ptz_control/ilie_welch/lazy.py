"""Lazy planning (Ilie & Welch 2012 section 4.3): a camera's keep-or-transition decision is made at
the first cycle of its planning step and left in place in the later cycles of that step.

"only making this decision for the first cycle in a planning step. Subsequent cycles will simply
leave in place the result of the decision made during the first cycle" (section 4.3).  It is
decided again at its next step's first cycle, when its capture of the agency ends at the next tick
(an occlusion starts, section 4.2, or the agency leaves the step's field of view), when global
assignment moves it to another agency, or when its agency's ROI membership changes (section 4.2).
Without PlannerConfig.lazy every camera Algorithm 3 finds available re-decides every cycle.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ptz_control.ilie_welch.build_plan import build_plan
from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.ilie_welch.plans import current_step
from ptz_control.model import PURPOSE_PARK, CameraPlan, CameraState, Step


def decision_due(ctx: PlanningContext, cam: int, state: CameraState | None, previous: CameraPlan | None,
                 agency_rois: tuple[int, ...] | None) -> bool:
    """Lazy planning (section 4.3): is the keep-or-transition decision due this cycle?

    Only at the first cycle of a planning step: no plan yet, the current step ends at the next tick
    (the next step starts), the camera is parked (no agency's step in force), or its capture of the
    agency ends at the next tick: an occlusion starts (FindAvailableAgents' "start of ... an
    occlusion", section 4.2) or, with the updated predictions, the agency's points leave the
    step's field of view (the coverage that set the step's end, WidestFoVCaptureTime, is over).
    Otherwise the decision made at the step's first cycle is left in place.
    """
    if state is not None and state.transitioning:
        return False
    step = current_step(previous)
    if step is None or step.transition_start >= 1 or step.dwell_end <= 1:
        return True
    if step.purpose == PURPOSE_PARK:
        return True
    if not agency_rois or step.dwell_start > 1:
        return False
    if not ctx.agency_visible(cam, agency_rois)[1]:
        return True
    pts = ctx.enclose_points[list(agency_rois), 1].reshape(-1, 3)  # the agency at the next tick
    return not bool(ctx.cameras[cam].in_frustum(pts, step.pan_rad, step.tilt_rad, step.zoom).all())


def deciding(
    ctx: PlanningContext,
    lazy: bool,
    states: dict[str, CameraState],
    plans: dict[str, CameraPlan],
    agencies: dict[str, list[str]],
    agency_rois: dict[str, tuple[int, ...]],
    assignment: dict[str, str | None],
    available: dict[str, bool],
    previous_assignment: dict[str, str | None],
    previous_members: dict[str, frozenset[str]],
) -> dict[str, bool]:
    """Cameras whose first planning step local planning explores this cycle (Algorithm 5's
    C_avail.).  Not lazy: every available camera (Algorithm 3's availability).  Lazy: an available
    camera only when its decision is due (``decision_due``), when global assignment moved it to
    another agency, or when its agency's ROI membership changed (section 4.2: its cameras
    re-evaluate)."""
    if not lazy:
        return dict(available)
    out = {}
    for c in ctx.camera_ids:
        a = assignment[c]
        if not available[c] or a is None:
            out[c] = available[c]
            continue
        moved = previous_assignment.get(c) != a
        changed = previous_members.get(a) != frozenset(agencies[a])
        due = decision_due(ctx, ctx.cam_index[c], states.get(c), plans.get(c), agency_rois[a])
        out[c] = moved or changed or due
    return out


def keep_decisions(
    ctx: PlanningContext,
    base_plans: dict[str, CameraPlan],
    cur_steps: dict[str, Step | None],
    from_settings: dict[str, np.ndarray],
    assignment: dict[str, str | None],
    agency_rois: dict[str, tuple[int, ...]],
    purposes: dict[str, int],
    deciding_now: dict[str, bool],
) -> None:
    """Leave each assigned camera's current step in place (verbatim, as decided at its first cycle)
    when its decision is not due; BuildPlan (Algorithm 4) plans the steps after it."""
    for c in ctx.camera_ids:
        step, a = cur_steps[c], assignment[c]
        if a is None or deciding_now[c] or step is None:
            continue
        base_plans[c] = build_plan(
            ctx,
            ctx.cam_index[c],
            agency_rois[a],
            a,
            0,
            from_settings[c],
            first_steps=(replace(step, agency_id=a),),
            purpose=purposes[a],
        )
