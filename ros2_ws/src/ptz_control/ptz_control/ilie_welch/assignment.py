"""Global assignment: BuildPlan (Algorithm 4) and greedy camera-to-agency assignment (Algorithm 3).

BuildPlan assumes the worst case: transition, then capture for as long as the widest FoV holds the
agency's predicted points (WidestFoVCaptureTime, capped by the maximum dwell), with settings from
ComputeSettings (Algorithm 8); when an occlusion of the agency is predicted first, the capture ends
there and the next transition is planned to end when the occlusion ends (transitions during
occlusions).  Static occlusions and dynamic ones (other people) come from PlanningContext.

GreedyAssignment tries each available camera on every nearby agency (IsClose: range and a visible
tick) and on "no agency" (settings left unchanged), evaluating the network metric of each option
in one batch: since every option has the same m_before, the paper's smallest ratio m_after /
m_before is the smallest m_after.  The camera stays on its current option unless another is better
by more than ``switch_margin`` (hysteresis).  The result is applied only if it beats prolonging the
current plans.
"""

from __future__ import annotations

import time

import numpy as np

from ptz_control import metric
from ptz_control.context import PlanningContext
from ptz_control.model import PURPOSE_CAPTURE, PURPOSE_PARK, CameraPlan, Step
from ptz_control.plans import hold_plan, prolong_capture, timelines, transition_ticks
from ptz_control.settings import compute_settings, compute_settings_table


def _window_table(ctx: PlanningContext, cam: int, roi_idx: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """ComputeSettings for every dwell (d, d + 1 .. d + max_dwell) of the agency, one batch per
    (camera, agency) and cycle: settings (T, L, 3) and fits (T, L) ([d, l] ends at d + l + 1)."""
    key = ("table", cam, roi_idx)
    if key not in ctx._cache:
        T = ctx.H + 1
        pts = ctx.enclose_points[list(roi_idx)].transpose(1, 0, 2, 3).reshape(T, -1, 3)
        ctx._cache[key] = compute_settings_table(
            ctx.cameras[cam], pts, ctx.config.max_dwell_steps, ctx.config.fov_margin
        )
    return ctx._cache[key]


def settings_for(ctx: PlanningContext, cam: int, roi_idx: tuple[int, ...], d: int, e: int) -> np.ndarray:
    """ComputeSettings(c, a, d, e) (Algorithm 8) for ticks d..e-1 (clamped to the horizon)."""
    T = ctx.H + 1
    d = min(max(d, 0), T - 1)
    e = min(max(e, d + 1), T)
    if e - d <= ctx.config.max_dwell_steps:
        return _window_table(ctx, cam, roi_idx)[0][d, e - d - 1]
    key = ("set", cam, roi_idx, d, e)
    if key not in ctx._cache:
        pts = ctx.enclose_points[list(roi_idx), d:e].reshape(-1, 3)
        p, t, z, _ = compute_settings(ctx.cameras[cam], pts, ctx.config.fov_margin)
        ctx._cache[key] = np.array([p, t, z])
    return ctx._cache[key]


def widest_end(ctx: PlanningContext, cam: int, roi_idx: tuple[int, ...], d: int, stop: int) -> int:
    """WidestFoVCaptureTime(c, a, d, stop): end of the longest dwell from d (at most the maximum
    dwell) whose predicted points all fit the camera's widest FoV; at least the minimum dwell.
    """
    cfg = ctx.config
    lo = min(d + cfg.min_dwell_steps, stop)
    if d >= ctx.H + 1:
        return lo
    fits = _window_table(ctx, cam, roi_idx)[1][d]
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
        aim = settings_for(ctx, cam, roi_idx, t, t + cfg.min_dwell_steps)
        tr = transition_ticks(ctx, cam, setting, aim)
        d = min(t + tr, stop)
        if d >= stop:
            steps.append(Step(t, stop, stop, *map(float, aim), agency_id, purpose))
            break
        occ_start = next_occlusion_start(ctx, cam, roi_idx, d, stop)
        if occ_start == d:  # occluded when the dwell would start: move so it ends with the occlusion
            occ_end = next_occlusion_end(ctx, cam, roi_idx, d, stop)
            if occ_end >= stop:
                break
            t_next = max(t + 1, occ_end - tr)
            if steps and steps[-1].dwell_end < t_next:  # hold the previous capture until then
                last = steps[-1]
                steps[-1] = Step(
                    last.transition_start,
                    last.dwell_start,
                    t_next,
                    last.pan_rad,
                    last.tilt_rad,
                    last.zoom,
                    last.agency_id,
                    last.purpose,
                )
            t = t_next
            continue
        t_fov = widest_end(ctx, cam, roi_idx, d, stop)
        e = max(min(t_fov, occ_start), min(d + cfg.min_dwell_steps, stop))
        new = settings_for(ctx, cam, roi_idx, d, e)
        tr2 = transition_ticks(ctx, cam, setting, new)
        if tr2 > tr:
            d = min(t + tr2, stop)
            e = max(e, min(d + cfg.min_dwell_steps, stop))
        if t_fov < occ_start or occ_start >= stop:
            nxt = e
        else:
            occ_end = next_occlusion_end(ctx, cam, roi_idx, occ_start, stop)
            nxt = max(e, occ_end - tr2) if occ_end < stop else stop
        steps.append(Step(t, d, nxt, *map(float, new), agency_id, purpose))
        setting, t = new, nxt
    return CameraPlan(camera_id, agency_id, tuple(steps))


def network_metric(
    ctx: PlanningContext, plans: list[list[CameraPlan]], holds: list[np.ndarray], per_roi: bool = False
) -> np.ndarray:
    """Metric of K network plans (each a plan per camera of ctx) over all ROIs: (K,)."""
    C = len(ctx.cameras)
    K = len(plans)
    S = np.empty((K, C, ctx.H, 3))
    cap = np.empty((K, C, ctx.H), dtype=bool)
    for k, row in enumerate(plans):
        S[k], cap[k] = timelines(row, holds, ctx.H)
    return metric.evaluate_with(ctx, np.arange(len(ctx.rois)), np.arange(C), S, cap, per_roi=per_roi)


def is_close(ctx: PlanningContext, cam: int, roi_idx: tuple[int, ...]) -> bool:
    """IsClose(c, a, H): the agency is within range and visible from the camera at some tick."""
    camera = ctx.cameras[cam]
    dist = np.linalg.norm(ctx.pos[list(roi_idx), 0] - camera.position_m, axis=-1).min()
    return bool(dist <= ctx.config.max_range_m and ctx.agency_visible(cam, roi_idx)[1:].any())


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
        keep = Step(
            keep.transition_start,
            keep.dwell_start,
            keep.dwell_end,
            keep.pan_rad,
            keep.tilt_rad,
            keep.zoom,
            agency_id,
            keep.purpose,
        )
    return build_plan(ctx, cam, rois, agency_id, 0, from_setting, prolong_step=keep, purpose=purpose)


def agency_metrics_batch(
    ctx: PlanningContext,
    roi_idx: tuple[int, ...],
    rows: list[dict[str, CameraPlan]],
    holds: dict[str, np.ndarray],
) -> np.ndarray:
    """Metric({a}, P_a) of one agency for K alternative sets of its cameras' plans (Algorithm 1 over
    the agency's ROIs, only the agency's cameras measuring): rows[k] maps camera id -> plan."""
    return agencies_metrics(ctx, [(roi_idx, row) for row in rows], holds)


def _agency_calls(
    ctx: PlanningContext,
    rows: list[tuple[tuple[int, ...], dict[str, CameraPlan]]],
    holds: dict[str, np.ndarray],
) -> tuple[list[tuple], list]:
    """metric.evaluate calls of agencies_metrics' rows, one per agency, and how to combine them."""
    ids = ctx.camera_ids
    groups: dict[tuple[int, ...], list[int]] = {}
    for k, (rr, _) in enumerate(rows):
        groups.setdefault(tuple(rr), []).append(k)
    calls, meta = [], []
    for rr, ks in groups.items():
        g_used = sorted(set(rr))
        S = np.empty((len(ks), len(ids), ctx.H, 3))
        cap = np.zeros((len(ks), len(ids), ctx.H), dtype=bool)
        for i, k in enumerate(ks):
            row = rows[k][1]
            for j, c in enumerate(ids):
                if c in row:
                    S[i, j], cap[i, j] = row[c].timeline(ctx.H, holds[c])
                else:
                    S[i, j] = holds[c]
        calls.append((g_used, np.arange(len(ids)), S, cap))
        meta.append((rr, ks, g_used))
    return calls, meta


def _agency_sums(K: int, meta: list, per_all: list[np.ndarray]) -> np.ndarray:
    """Each row's metric: the sum of its agency's per-ROI terms (K,)."""
    out = np.zeros(K)
    for (_rr, ks, _g_used), per_g in zip(meta, per_all, strict=True):
        out[ks] = per_g.sum(axis=1)  # per_g covers exactly the agency's ROIs
    return out


def _row_cache(ctx: PlanningContext) -> dict:
    """This cycle's Metric({a}, P_a) of every agency row evaluated so far, by ``_row_key``."""
    key = ("agency_rows", id(getattr(ctx, "objective", None)))
    cache = ctx._cache.get(key)
    if cache is None:
        cache = ctx._cache[key] = {}
    return cache


def _row_key(row: tuple[tuple[int, ...], dict[str, CameraPlan]], holds: dict[str, np.ndarray]) -> tuple:
    """What a row's metric depends on: the agency's ROIs and each of its cameras' steps and hold."""
    rr, plans = row
    return (
        tuple(rr),
        tuple(sorted((c, p.steps, np.asarray(holds[c], dtype=float).tobytes()) for c, p in plans.items())),
    )


def agencies_metrics(
    ctx: PlanningContext,
    rows: list[tuple[tuple[int, ...], dict[str, CameraPlan]]],
    holds: dict[str, np.ndarray],
    deadline_s: float = float("inf"),
) -> np.ndarray | None:
    """Metric({a}, P_a) for K (agency ROIs, {camera id: plan}) rows: (K,).

    Rows are grouped by agency and each group is evaluated on its own agency's ROIs only (the
    filters are independent per ROI, so this equals evaluating every row on all ROIs and masking);
    all groups go through one filter run (metric.evaluate_with_many).  Rows already evaluated this
    cycle (greedy assignment and local planning ask many of them again) come from a per-cycle
    cache, so a batch whose rows are all known costs no filter run.  Past ``deadline_s``
    (time.perf_counter, checked before the run) returns None: the caller is out of budget.
    """
    if not rows:
        return np.zeros(0)
    cache = _row_cache(ctx)
    keys = [_row_key(r, holds) for r in rows]
    if time.perf_counter() > deadline_s:
        return None
    _evaluate_rows(ctx, dict(zip(keys, rows, strict=True)), holds, cache)
    return np.array([cache[k] for k in keys])


def _evaluate_rows(
    ctx: PlanningContext,
    rows: dict[tuple, tuple],
    holds: dict[str, np.ndarray],
    cache: dict,
    extra: tuple = (),
) -> list[np.ndarray]:
    """Evaluate the rows (key -> row) not in ``cache`` in one filter run and store their metrics
    there; ``extra`` metric calls share the run and their per-ROI results are returned."""
    todo = {k: r for k, r in rows.items() if k not in cache}
    if not todo and not extra:
        return []
    calls, meta = _agency_calls(ctx, list(todo.values()), holds)
    res = metric.evaluate_with_many(ctx, [*extra, *calls], per_roi=True)
    for k, v in zip(todo, _agency_sums(len(todo), meta, res[len(extra):]), strict=True):
        cache[k] = float(v)
    return res[: len(extra)]


def network_and_agencies_metrics(
    ctx: PlanningContext,
    plans: list[CameraPlan],
    holds: list[np.ndarray],
    rows: list[tuple[tuple[int, ...], dict[str, CameraPlan]]],
) -> tuple[np.ndarray, np.ndarray]:
    """``network_metric(ctx, [plans], holds, per_roi=True)[0]`` (R,) and ``agencies_metrics(ctx,
    rows, ...)`` (K,) of one cycle's final plans, in one filter run."""
    C = len(ctx.cameras)
    S = np.empty((1, C, ctx.H, 3))
    cap = np.empty((1, C, ctx.H), dtype=bool)
    S[0], cap[0] = timelines(plans, holds, ctx.H)
    hd = dict(zip(ctx.camera_ids, holds, strict=True))
    # the agencies' rows are mostly those local planning and greedy assignment chose (cached)
    cache = _row_cache(ctx)
    keys = [_row_key(r, hd) for r in rows]
    net = (np.arange(len(ctx.rois)), np.arange(C), S, cap)
    (per_roi,) = _evaluate_rows(ctx, dict(zip(keys, rows, strict=True)), hd, cache, extra=(net,))
    return per_roi[0], np.array([cache[k] for k in keys])


def greedy_assignment(
    ctx: PlanningContext,
    agency_rois: dict[str, tuple[int, ...]],
    assignment: dict[str, str | None],
    available: dict[str, bool],
    from_settings: dict[str, np.ndarray],
    cur_steps: dict[str, Step | None],
    purposes: dict[str, int] | None = None,
    deadline_s: float = float("inf"),
) -> tuple[dict[str, str | None], dict[str, CameraPlan], int]:
    """GreedyAssignment(A, C, H) (Algorithm 3). Returns (assignment, heuristic plans, plans evaluated).

    Past ``deadline_s`` (time.perf_counter) the cameras not decided yet keep their current agency.

    Metric(A, P) = sum over agencies of Metric({a}, P_a): only a camera's own agency counts its
    measurements, so an unassigned camera contributes nothing.  Each available camera, in order, is
    tried on every nearby agency (BuildPlan, prolonging its current capture on its own agency); it
    goes where the ratio m_after / m_before is smallest provided it is at most bi = 1 + eps (so a
    camera that does not hurt may join and a second one can then triangulate), stays on its agency
    unless another is better by more than ``switch_margin``, and is left unassigned (settings
    unchanged) when no nearby agency accepts it (IsClose: none within range and visible).
    The greedy result is applied only if it beats
    prolonging the current plans.
    """
    ids = ctx.camera_ids
    holds = dict(from_settings)
    assign = {c: (a if a in agency_rois else None) for c, a in ((c, assignment.get(c)) for c in ids)}
    for c in ids:  # an available camera that cannot see its agency at all over the horizon leaves it
        a = assign[c]
        if a is not None and available[c] and not is_close(ctx, ctx.cam_index[c], agency_rois[a]):
            assign[c] = None
    assign_current = dict(assign)

    def option_plan(c: str, a: str | None) -> CameraPlan:
        i = ctx.cam_index[c]
        return plan_for(
            ctx,
            i,
            a,
            agency_rois,
            from_settings[c],
            cur_steps.get(c),
            available[c],
            assign_current[c],
            purposes,
        )

    p_current = {c: option_plan(c, assign[c]) for c in ids}
    p_greedy = dict(p_current)
    n_eval = 0
    margin = ctx.config.switch_margin
    eps = 1e-9
    close = {}
    for c in ids:
        if time.perf_counter() > deadline_s:  # budget spent: the remaining cameras keep their agency
            break
        if not available[c]:
            continue
        cam_pos = ctx.cameras[ctx.cam_index[c]].position_m
        # nearest first (stable sort), IsClose tested lazily until enough agencies pass: the same
        # agencies as filtering all then sorting, without the visibility of the far ones
        by_dist = sorted(
            (a for a in agency_rois if a != assign[c]),
            key=lambda a: float(np.linalg.norm(ctx.pos[list(agency_rois[a]), 0] - cam_pos, axis=-1).min()),
        )
        n_max = max(1, ctx.config.max_agencies_per_camera)
        near = []
        for a in by_dist:
            if len(near) >= n_max:
                break
            if is_close(ctx, ctx.cam_index[c], agency_rois[a]):
                near.append(a)
        close[c] = near
    trial: dict[str, dict[str, CameraPlan]] = {}
    for c in list(close):  # BuildPlan per trial option; past the deadline the rest keep their agency
        if time.perf_counter() > deadline_s:
            del close[c]
            continue
        trial[c] = {a: option_plan(c, a) for a in close[c]}

    def members(a: str, asg: dict[str, str | None], plans: dict[str, CameraPlan]) -> dict[str, CameraPlan]:
        return {c: plans[c] for c in ids if asg[c] == a}

    pending = [c for c in close if close[c] or assign[c] is not None]
    m_cur_total = None
    m_greedy_total = None
    while pending and time.perf_counter() <= deadline_s:
        # one batch per agency: its metric now, without each pending member, with each pending candidate
        base_m: dict[str, float] = {}
        without: dict[tuple[str, str], float] = {}
        with_c: dict[tuple[str, str], float] = {}
        rows: list[tuple[tuple[int, ...], dict[str, CameraPlan]]] = []
        keys: list[tuple[str, str, str]] = []
        for a, rois in agency_rois.items():
            base = members(a, assign, p_greedy)
            rows.append((rois, base))
            keys.append(("base", "", a))
            for c in pending:
                if assign[c] == a:
                    rows.append((rois, {k: v for k, v in base.items() if k != c}))
                    keys.append(("without", c, a))
                elif a in trial[c]:
                    rows.append((rois, {**base, c: trial[c][a]}))
                    keys.append(("with", c, a))
        m = agencies_metrics(ctx, rows, holds, deadline_s)
        if m is None:  # out of budget inside the batch: keep the decisions taken so far
            break
        n_eval += len(rows)
        for (kind, c, aa), v in zip(keys, m, strict=True):
            if kind == "base":
                base_m[aa] = float(v)
            elif kind == "without":
                without[(c, aa)] = float(v)
            else:
                with_c[(c, aa)] = float(v)
        total = sum(base_m.values())
        if m_cur_total is None:
            m_cur_total = total
        m_greedy_total = total
        consumed = 0
        for c in pending:
            consumed += 1
            cur = assign[c]
            # total metric with camera c removed from its agency, then with c on each option
            m_without = total - (base_m[cur] - without[(c, cur)] if cur is not None else 0.0)
            opts: dict[str | None, float] = {None: m_without}
            if cur is not None:
                opts[cur] = total
            for a in trial[c]:
                opts[a] = m_without - base_m[a] + with_c[(c, a)]
            # bi = 1 + eps (Algorithm 3): an agency is acceptable when m_after <= (1 + eps) m_before,
            # the smallest ratio wins; ties go to the current agency, then to the agencies' order
            ok = [a for a in opts if a is not None and opts[a] <= total * (1.0 + 1e-9)]
            if ok:  # ties (within 1e-9): the current agency, then the one with fewest cameras
                lo = min(opts[a] for a in ok)
                tied = [a for a in ok if opts[a] <= lo + 1e-9 * max(1.0, lo)]
                n_cams = {a: sum(1 for cc in ids if assign[cc] == a) for a in tied}
                best = min(tied, key=lambda a: (a != cur, n_cams[a]))
            else:
                best = None
            # hysteresis: keep the current agency unless the best is better by the margin
            if cur is not None and best != cur and opts[best] > total * (1.0 - margin) - eps:
                best = cur
            if best == cur:
                continue
            assign[c] = best
            p_greedy[c] = (
                trial[c][best]
                if best is not None and best in trial[c]
                else (
                    p_current[c]
                    if best == assign_current[c]
                    else plan_for(
                        ctx,
                        ctx.cam_index[c],
                        None,
                        agency_rois,
                        from_settings[c],
                        cur_steps.get(c),
                        available[c],
                        assign_current[c],
                        purposes,
                    )
                )
            )
            m_greedy_total = opts[best]
            break
        pending = pending[consumed:]
    if m_cur_total is None or m_greedy_total is None or m_greedy_total <= m_cur_total:
        return assign, p_greedy, n_eval
    return assign_current, p_current, n_eval
