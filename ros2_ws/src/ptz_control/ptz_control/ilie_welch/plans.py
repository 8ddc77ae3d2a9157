"""Plans: planning steps (transition + dwell), availability, prolonging a capture (section 4.2-4.3).

Ticks are planning cycles relative to the current cycle (model.py).  A camera is *available*
(section 4.2) when its next tick starts a transition or an occlusion of its agency, when its dwell
has lasted the minimum (uninterruptible) duration, or when it has no plan; a camera mid-transition
or inside its minimum dwell keeps its current step.  With PlannerConfig.lazy (section 4.3) local
planning re-decides only the available cameras at the first cycle of a planning step
(``decision_due``).
"""

from __future__ import annotations

import math

import numpy as np

from ptz_control.context import PlanningContext
from ptz_control.model import PURPOSE_PARK, CameraPlan, CameraState, Step

SETTING_TOL = np.array([1e-3, 1e-3, 1e-2])  # pan rad, tilt rad, zoom: "the same setting"


def transition_ticks(ctx: PlanningContext, cam: int, from_ptz: np.ndarray, to_ptz: np.ndarray) -> int:
    """Whole cycles a move takes (camera slew speeds, PtzCamera.transition_time_s); 0 if no move.

    Cached per cycle by (camera, from, to): BuildPlan asks the same moves many times per cycle."""
    a, b = np.asarray(from_ptz, dtype=float), np.asarray(to_ptz, dtype=float)
    key = ("tt", cam, a.tobytes(), b.tobytes())
    out = ctx._cache.get(key)
    if out is None:
        if np.all(np.abs(b - a) <= SETTING_TOL):
            out = 0
        else:
            t_s = float(ctx.cameras[cam].transition_time_s(a, b))
            out = max(1, math.ceil(t_s / ctx.config.dt_s - 1e-9))
        ctx._cache[key] = out
    return out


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


def decision_due(
    ctx: PlanningContext,
    cam: int,
    state: CameraState | None,
    previous: CameraPlan | None,
    agency_rois: tuple[int, ...] | None,
) -> bool:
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


def prolong_capture(ctx: PlanningContext, cam: int, step: Step, roi_idx: tuple[int, ...], stop: int) -> Step:
    """ProlongCurrentCapture (Algorithm 4): extend the current dwell while the agency's predicted
    surrogate points stay in the frustum of its setting, up to the maximum dwell and ``stop``.
    The committed end (minimum dwell) is kept even when coverage ends earlier.
    """
    cfg = ctx.config
    limit = min(stop, step.dwell_start + cfg.max_dwell_steps)
    end = min(max(step.dwell_end, step.dwell_start + 1), stop)
    if end >= limit or not roi_idx:
        return _with_end(step, max(end, 1))
    pts = ctx.enclose_points[list(roi_idx)]  # (R', T, 2, 3)
    ticks = np.arange(end, limit)
    sub = pts[:, ticks].transpose(1, 0, 2, 3).reshape(ticks.size, -1, 3)
    inside = ctx.cameras[cam].in_frustum(sub.reshape(-1, 3), step.pan_rad, step.tilt_rad, step.zoom)
    covered = inside.reshape(ticks.size, -1).all(axis=1)
    n = int(np.argmin(covered)) if not covered.all() else covered.size
    return _with_end(step, end + n)


def _with_end(step: Step, end: int) -> Step:
    return Step(
        step.transition_start,
        step.dwell_start,
        end,
        step.pan_rad,
        step.tilt_rad,
        step.zoom,
        step.agency_id,
        step.purpose,
    )
