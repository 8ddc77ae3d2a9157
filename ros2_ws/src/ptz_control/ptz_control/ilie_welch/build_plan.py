"""BuildPlan (Ilie & Welch 2012 section 4.2, Algorithm 4): a camera's heuristic plan for an agency.

BuildPlan assumes the worst case: transition, then capture for as long as the widest FoV holds the
agency's predicted points (WidestFoVCaptureTime, capped by the maximum dwell), with settings from
ComputeSettings (Algorithm 8, memoised by the planning context); when an occlusion of the agency is
predicted first, the capture ends there and the next transition is planned to end when the
occlusion ends (transitions during occlusions).  ProlongCurrentCapture extends a capture in force.
Static occlusions and dynamic ones (other people) come from the PlanningContext.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.ilie_welch.plans import hold_plan
from ptz_control.model import PURPOSE_CAPTURE, PURPOSE_PARK, CameraPlan, Step, setting_tuple


def widest_end(ctx: PlanningContext, cam: int, roi_idx: tuple[int, ...], d: int, stop: int) -> int:
    """WidestFoVCaptureTime(c, a, d, stop): end of the longest dwell from d (at most the maximum
    dwell) whose predicted points all fit the camera's widest FoV; at least the minimum dwell.
    """
    cfg = ctx.config
    lo = min(d + cfg.min_dwell_steps, stop)
    if d >= ctx.H + 1:
        return lo
    fits = ctx.settings_table(cam, roi_idx)[1][d]
    n = min(len(fits), stop - d)
    ok = fits[:n]
    n_fit = int(np.argmin(ok)) if not ok.all() else n
    return max(lo, d + n_fit)


def next_occlusion_start(ctx: PlanningContext, cam: int, roi_idx: tuple[int, ...], t: int, stop: int) -> int:
    """First tick >= t at which the whole agency is occluded for the camera (stop if none)."""
    vis = ctx.agency_visible(cam, roi_idx)[t:stop]
    occ = np.flatnonzero(~vis)
    return t + int(occ[0]) if occ.size else stop


def next_occlusion_end(ctx: PlanningContext, cam: int, roi_idx: tuple[int, ...], t: int, stop: int) -> int:
    """First tick >= t at which some of the agency is visible again (stop if none)."""
    vis = ctx.agency_visible(cam, roi_idx)[t:stop]
    ok = np.flatnonzero(vis)
    return t + int(ok[0]) if ok.size else stop


def prolong_capture(ctx: PlanningContext, cam: int, step: Step, roi_idx: tuple[int, ...], stop: int) -> Step:
    """ProlongCurrentCapture (Algorithm 4): extend the current dwell while the agency's predicted
    surrogate points stay in the frustum of its setting, up to the maximum dwell and ``stop``.
    The committed end (minimum dwell) is kept even when coverage ends earlier.
    """
    cfg = ctx.config
    limit = min(stop, step.dwell_start + cfg.max_dwell_steps)
    end = min(max(step.dwell_end, step.dwell_start + 1), stop)
    if end >= limit or not roi_idx:
        return replace(step, dwell_end=max(end, 1))
    pts = ctx.enclose_points[list(roi_idx)]  # (R', T, 2, 3)
    ticks = np.arange(end, limit)
    sub = pts[:, ticks].transpose(1, 0, 2, 3).reshape(ticks.size, -1, 3)
    inside = ctx.cameras[cam].in_frustum(sub.reshape(-1, 3), step.pan_rad, step.tilt_rad, step.zoom)
    covered = inside.reshape(ticks.size, -1).all(axis=1)
    n = int(np.argmin(covered)) if not covered.all() else covered.size
    return replace(step, dwell_end=end + n)


def build_plan(
    ctx: PlanningContext,
    cam: int,
    roi_idx: tuple[int, ...],
    agency_id: str | None,
    start: int,
    from_setting: np.ndarray,
    prolong_step: Step | None = None,
    first_steps: tuple[Step, ...] = (),
    purpose: int = PURPOSE_CAPTURE,
) -> CameraPlan:
    """BuildPlan(c, a, start, stop = H + 1, prolong) (Algorithm 4).

    ``prolong_step`` (the current capture) is prolonged first when given; ``first_steps`` are kept
    verbatim before planning (local planning's explored first step).
    """
    cfg = ctx.config
    stop = ctx.H + 1
    camera_id = ctx.camera_ids[cam]
    steps: list[Step] = list(first_steps)
    t = start
    setting = np.asarray(from_setting, dtype=float)
    if prolong_step is not None:
        s = prolong_capture(ctx, cam, prolong_step, roi_idx, stop)
        if s.dwell_end > 1:
            steps.append(s)
            t = s.dwell_end
        # else the capture is spent: its last dwell tick is now (tick 0), which the metric does not
        # score (ticks 1..H); keeping it would only push every later step one tick back
        setting = s.setting
    elif steps:
        t, setting = steps[-1].dwell_end, steps[-1].setting
    if not roi_idx:
        return CameraPlan(camera_id, agency_id, tuple(steps))
    guard = 0
    while t < stop and guard < 4 * stop:
        guard += 1
        aim = ctx.settings_for(cam, roi_idx, t, t + cfg.min_dwell_steps)
        tr = ctx.transition_ticks(cam, setting, aim)
        d = min(t + tr, stop)
        if d >= stop:
            steps.append(Step(t, stop, stop, *setting_tuple(aim), agency_id, purpose))
            break
        occ_start = next_occlusion_start(ctx, cam, roi_idx, d, stop)
        if occ_start == d:  # occluded when the dwell would start: move so it ends with the occlusion
            occ_end = next_occlusion_end(ctx, cam, roi_idx, d, stop)
            if occ_end >= stop:
                break
            t_next = max(t + 1, occ_end - tr)
            if steps and steps[-1].dwell_end < t_next:  # hold the previous capture until then
                steps[-1] = replace(steps[-1], dwell_end=t_next)
            t = t_next
            continue
        t_fov = widest_end(ctx, cam, roi_idx, d, stop)
        e = max(min(t_fov, occ_start), min(d + cfg.min_dwell_steps, stop))
        new = ctx.settings_for(cam, roi_idx, d, e)
        tr2 = ctx.transition_ticks(cam, setting, new)
        if tr2 > tr:
            d = min(t + tr2, stop)
            e = max(e, min(d + cfg.min_dwell_steps, stop))
        if t_fov < occ_start or occ_start >= stop:
            nxt = e
        else:
            occ_end = next_occlusion_end(ctx, cam, roi_idx, occ_start, stop)
            nxt = max(e, occ_end - tr2) if occ_end < stop else stop
        steps.append(Step(t, d, nxt, *setting_tuple(new), agency_id, purpose))
        setting, t = new, nxt
    return CameraPlan(camera_id, agency_id, tuple(steps))


def plan_for(
    ctx: PlanningContext,
    cam: int,
    agency_id: str | None,
    agency_rois: dict[str, tuple[int, ...]],
    from_setting: np.ndarray,
    cur_step: Step | None,
    available: bool,
    current_agency: str | None,
    purposes: dict[str, int] | None = None,
) -> CameraPlan:
    """The heuristic plan of one camera for one option (an agency, or None = leave unchanged)."""
    camera_id = ctx.camera_ids[cam]
    if agency_id is None:
        if not available and cur_step is not None:
            return CameraPlan(camera_id, None, (cur_step,))
        return hold_plan(camera_id, from_setting, ctx.H, None, PURPOSE_PARK)
    rois = agency_rois[agency_id]
    purpose = (purposes or {}).get(agency_id, PURPOSE_CAPTURE)
    keep = cur_step if cur_step is not None and (not available or agency_id == current_agency) else None
    if keep is not None and keep.agency_id != agency_id and not available:
        keep = replace(keep, agency_id=agency_id)
    return build_plan(ctx, cam, rois, agency_id, 0, from_setting, prolong_step=keep, purpose=purpose)
