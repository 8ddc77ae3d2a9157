"""Local planning per agency (Ilie & Welch 2012 section 4.3, Algorithms 5-7).

Myopic and lazy: only the first planning step of an *available* camera is explored (its end time,
FindChoices, Algorithm 7); later steps come from BuildPlan (Algorithm 4); unavailable cameras keep
their current step.  All combinations of the cameras' candidate plans are explored (the
backtracking of Algorithm 6, here as an enumerated Cartesian product evaluated in metric batches).

Modes: heuristic (BuildPlan only), selective (a few shorter, narrower first captures; the default)
and exhaustive (every end time).  A time budget bounds the cycle: if the requested mode's plan count
cannot fit (or the deadline passes), the next cheaper mode is used and the fallback is reported.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np

from ptz_control import metric
from ptz_control.assignment import build_plan, settings_for, widest_end
from ptz_control.context import PlanningContext
from ptz_control.model import PURPOSE_CAPTURE, SEARCH_MODES, CameraPlan, Step
from ptz_control.plans import prolong_capture, transition_ticks


@dataclass
class LocalResult:
    plans: dict[str, CameraPlan]
    metric: float
    plans_evaluated: int
    mode_used: str
    budget_fallback: bool


def find_choices(
    ctx: PlanningContext, cam: int, roi_idx: tuple[int, ...], from_setting: np.ndarray
) -> tuple[int, list[int]]:
    """FindChoices(c, a, start = 0, stop = H + 1) (Algorithm 7).

    Returns (dwell_start, end ticks e): the first capture, after the transition, may end at any e
    from the minimum dwell up to WidestFoVCaptureTime at which the agency is not occluded.
    """
    cfg = ctx.config
    stop = ctx.H + 1
    aim = settings_for(ctx, cam, roi_idx, 0, cfg.min_dwell_steps)
    d = min(transition_ticks(ctx, cam, from_setting, aim), stop)
    t_fov = widest_end(ctx, cam, roi_idx, d, stop)
    vis = ctx.agency_visible(cam, roi_idx)
    out = [e for e in range(min(d + cfg.min_dwell_steps, stop), t_fov + 1) if vis[min(e - 1, ctx.H)]]
    return d, out


def selective_subset(choices: list[int], n: int) -> list[int]:
    """A few spread choices, always including the shortest and the longest capture."""
    if len(choices) <= n:
        return list(choices)
    pick = np.unique(np.round(np.linspace(0, len(choices) - 1, n)).astype(int))
    return [choices[i] for i in pick]


def _first_step_plan(
    ctx: PlanningContext,
    cam: int,
    roi_idx: tuple[int, ...],
    agency_id: str,
    from_setting: np.ndarray,
    e: int,
    purpose: int,
) -> CameraPlan:
    """Plan whose first capture ends at e (ComputeSettings over it), completed by BuildPlan."""
    stop = ctx.H + 1
    aim = settings_for(ctx, cam, roi_idx, 0, e)
    d = min(transition_ticks(ctx, cam, from_setting, aim), stop)
    new = settings_for(ctx, cam, roi_idx, d, max(e, d + 1))
    d = min(transition_ticks(ctx, cam, from_setting, new), stop)
    e = min(max(e, d + 1), stop)
    first = Step(0, d, e, *map(float, new), agency_id, purpose)
    return build_plan(
        ctx,
        cam,
        roi_idx,
        agency_id,
        0,
        from_setting,
        prolong_step=None,
        first_steps=(first,),
        purpose=purpose,
    )


def candidate_plans(
    ctx: PlanningContext,
    cam: int,
    roi_idx: tuple[int, ...],
    agency_id: str,
    base: CameraPlan,
    from_setting: np.ndarray,
    available: bool,
    mode: str,
    purpose: int = PURPOSE_CAPTURE,
) -> list[CameraPlan]:
    """Candidate plans of one camera: BuildPlan's plan first, then the explored first steps."""
    out = [base]
    if not available or mode == "heuristic":
        return out
    # the lazy decision of section 4.3: keep the current settings (no transition) until e, then
    # BuildPlan; e from the minimum dwell up to as long as the agency stays in view
    stop = ctx.H + 1
    cover = prolong_capture(
        ctx, cam, Step(0, 0, 1, *map(float, from_setting), agency_id, purpose), roi_idx, stop
    )
    keep_ends = list(range(min(ctx.config.min_dwell_steps, stop), max(cover.dwell_end, 1) + 1))
    if mode == "selective":
        keep_ends = selective_subset(keep_ends, ctx.config.selective_choices)
    for e in keep_ends:
        keep = Step(0, 0, e, *map(float, from_setting), agency_id, purpose)
        kp = build_plan(ctx, cam, roi_idx, agency_id, 0, from_setting, first_steps=(keep,), purpose=purpose)
        if all(kp.steps != p.steps for p in out):
            out.append(kp)
    _, choices = find_choices(ctx, cam, roi_idx, from_setting)
    if mode == "selective":
        choices = selective_subset(choices, ctx.config.selective_choices)
    seen = {p.steps for p in out}
    for e in choices:
        p = _first_step_plan(ctx, cam, roi_idx, agency_id, from_setting, e, purpose)
        if p.steps not in seen:
            seen.add(p.steps)
            out.append(p)
    return out


def local_planning(
    ctx: PlanningContext,
    agency_id: str,
    roi_idx: tuple[int, ...],
    cams: list[int],
    base_plans: dict[str, CameraPlan],
    from_settings: dict[str, np.ndarray],
    available: dict[str, bool],
    mode: str,
    deadline_s: float,
    purpose: int = PURPOSE_CAPTURE,
) -> LocalResult:
    """LocalPlanning(C_a, a, h) (Algorithms 5-6) with the time budget's fallback."""
    ids = [ctx.camera_ids[c] for c in cams]
    if not cams:
        return LocalResult({}, 0.0, 0, mode, False)
    order = list(SEARCH_MODES)
    mode_i = order.index(mode)
    fallback = False
    cfg = ctx.config
    while True:
        m_used = order[mode_i]
        cands = [
            candidate_plans(
                ctx,
                c,
                roi_idx,
                agency_id,
                base_plans[cid],
                from_settings[cid],
                available[cid],
                m_used,
                purpose,
            )
            for c, cid in zip(cams, ids, strict=True)
        ]
        n_total = int(np.prod([len(c) for c in cands]))
        too_many = m_used == "exhaustive" and n_total > cfg.max_exhaustive_plans
        if mode_i > 0 and (too_many or time.perf_counter() > deadline_s):
            mode_i -= 1
            fallback = True
            continue
        break
    H = ctx.H
    tl = []
    for c_list, cid in zip(cands, ids, strict=True):
        S = np.empty((len(c_list), H, 3))
        cap = np.empty((len(c_list), H), dtype=bool)
        for k, p in enumerate(c_list):
            S[k], cap[k] = p.timeline(H, from_settings[cid])
        tl.append((S, cap))
    n_cams = len(cams)
    best = {"m": np.inf, "combo": (0,) * n_cams}
    n_eval = 0

    def run(chunk: list[tuple[int, ...]]) -> np.ndarray:
        nonlocal n_eval
        idx = np.array(chunk, dtype=int)  # (K, C')
        S = np.stack([tl[j][0][idx[:, j]] for j in range(n_cams)], axis=1)
        cap = np.stack([tl[j][1][idx[:, j]] for j in range(n_cams)], axis=1)
        m = metric.evaluate_with(ctx, list(roi_idx), cams, S, cap)
        n_eval += len(chunk)
        k = int(np.argmin(m))
        if m[k] < best["m"] - 1e-12:
            best["m"], best["combo"] = float(m[k]), tuple(chunk[k])
        return m

    if m_used == "heuristic" or n_total == 1:
        pass  # BuildPlan's plans (Algorithm 4); scored in the network metric
    elif m_used == "selective":
        # coordinate descent over the cameras' first steps: from the base plans, every single
        # camera's alternatives with the others fixed (one batch), then the combination of each
        # camera's best; repeated from the new best for up to selective_rounds rounds
        cur = (0,) * n_cams
        seen: set[tuple[int, ...]] = set()
        for _ in range(max(1, cfg.selective_rounds)):
            rows = [cur] + [
                tuple(k if jj == j else cur[jj] for jj in range(n_cams))
                for j in range(n_cams)
                for k in range(len(cands[j]))
                if k != cur[j]
            ]
            rows = [r for r in rows if r not in seen]
            if not rows:
                break
            m = run(rows)
            seen.update(rows)
            val = dict(zip(rows, m, strict=True))
            pick = []
            for j in range(n_cams):
                opts = [r for r in rows if all(r[jj] == cur[jj] for jj in range(n_cams) if jj != j)]
                pick.append(min(opts, key=lambda r: val[r])[j] if opts else cur[j])
            combo = tuple(pick)
            if combo not in seen:
                run([combo])
                seen.add(combo)
            if best["combo"] == cur:
                break
            cur = best["combo"]
    else:
        combos = itertools.product(*[range(len(c)) for c in cands])
        while True:
            chunk = list(itertools.islice(combos, cfg.chunk_plans))
            if not chunk:
                break
            run(chunk)
            if time.perf_counter() > deadline_s and n_eval < n_total:
                fallback = True  # budget exhausted: keep the best found so far (the base plans come first)
                break
    plans = {cid: cands[j][best["combo"][j]] for j, cid in enumerate(ids)}
    return LocalResult(plans, best["m"], n_eval, m_used, fallback)
