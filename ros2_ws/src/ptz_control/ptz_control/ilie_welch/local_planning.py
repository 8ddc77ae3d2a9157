"""Local planning per agency (Ilie & Welch 2012 section 4.3, Algorithms 5-7).

Myopic and lazy: only the first planning step of an *available* camera is explored (its end time,
FindChoices, Algorithm 7); later steps come from BuildPlan (Algorithm 4); unavailable cameras keep
their current step.  All combinations of the cameras' candidate plans are explored (the
backtracking of Algorithm 6, here as an enumerated Cartesian product evaluated in metric batches).

Modes: heuristic (BuildPlan only); selective (the default: BuildPlan's plan, a few lengths of
keeping the current settings and a few shorter, narrower first captures after a transition,
section 6.1.2; every combination of a small seed set, then a coordinate descent); exhaustive (every
end time of the first capture, after a transition or keeping the current settings, and every
combination).  A time budget bounds the cycle: if the requested mode's plan count cannot fit (or
the deadline passes), the next cheaper mode is used and the fallback is reported.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np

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
    # BuildPlan; e from the minimum dwell up to as long as the agency stays in view (exhaustive:
    # every e; selective: a few spread ones, ``selective_keeps``)
    stop = ctx.H + 1
    cover = prolong_capture(
        ctx, cam, Step(0, 0, 1, *map(float, from_setting), agency_id, purpose), roi_idx, stop
    )
    keep_ends = list(range(min(ctx.config.min_dwell_steps, stop), max(cover.dwell_end, 1) + 1))
    if mode == "selective":
        keep_ends = selective_subset(keep_ends, ctx.config.selective_keeps)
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


@dataclass
class AgencyJob:
    """Local planning input of one agency: its ROIs, cameras and their BuildPlan plans."""

    agency_id: str
    roi_idx: tuple[int, ...]
    cams: list[int]
    purpose: int = PURPOSE_CAPTURE


def _seed_combos(cands: list[list[CameraPlan]], n_choices: int, max_plans: int) -> list[tuple[int, ...]]:
    """Selective mode's seed combinations: per camera, its BuildPlan plan (index 0) and up to
    n_choices spread first-step choices (explored first steps after a transition: shortest and
    longest included), fewer when the product would exceed max_plans; all their combinations."""

    def choice_idx(plans: list[CameraPlan]) -> list[int]:
        return [i for i, p in enumerate(plans) if i > 0 and p.steps and p.steps[0].dwell_start > 0]

    n_free = sum(1 for c in cands if len(c) > 1)
    if n_free == 0 or n_choices < 1:
        return []
    k = n_choices
    while k > 0 and (k + 1) ** n_free > max_plans:
        k -= 1
    if k == 0:
        return []
    per_cam = [[0, *selective_subset(choice_idx(c), k)] for c in cands]
    return list(itertools.product(*per_cam))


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
    """LocalPlanning(C_a, a, h) (Algorithms 5-6) of one agency, with the time budget's fallback."""
    job = AgencyJob(agency_id, roi_idx, cams, purpose)
    return plan_agencies(ctx, [job], base_plans, from_settings, available, mode, deadline_s)[agency_id]


def plan_agencies(
    ctx: PlanningContext,
    jobs: list[AgencyJob],
    base_plans: dict[str, CameraPlan],
    from_settings: dict[str, np.ndarray],
    available: dict[str, bool],
    mode: str,
    deadline_s: float,
) -> dict[str, LocalResult]:
    """Local planning of every agency (independent subproblems, section 4), their metric
    evaluations batched together: each agency is scored with Metric({a}, P_a) (its own cameras)."""
    from ptz_control.assignment import agencies_metrics

    cfg = ctx.config
    order = list(SEARCH_MODES)
    out: dict[str, LocalResult] = {}
    state = {}
    for job in jobs:
        ids = [ctx.camera_ids[c] for c in job.cams]
        if not ids:
            out[job.agency_id] = LocalResult({}, 0.0, 0, mode, False)
            continue
        mode_i = order.index(mode)
        fallback = False
        while True:
            m_used = order[mode_i]
            cands = [
                candidate_plans(
                    ctx,
                    c,
                    job.roi_idx,
                    job.agency_id,
                    base_plans[cid],
                    from_settings[cid],
                    available[cid],
                    m_used,
                    job.purpose,
                )
                for c, cid in zip(job.cams, ids, strict=True)
            ]
            n_total = int(np.prod([len(c) for c in cands]))
            too_many = m_used == "exhaustive" and n_total > cfg.max_exhaustive_plans
            if mode_i > 0 and (too_many or time.perf_counter() > deadline_s):
                mode_i -= 1
                fallback = True
                continue
            break
        state[job.agency_id] = {
            "job": job,
            "ids": ids,
            "cands": cands,
            "mode": m_used,
            "fallback": fallback,
            "best_m": np.inf,
            "best": (0,) * len(ids),
            "n_eval": 0,
            "n_total": n_total,
            "seen": {},
        }

    def run(batch: list[tuple[str, tuple[int, ...]]]) -> None:
        """Evaluate (agency, combo) rows in one metric call; keep each agency's best."""
        if not batch:
            return
        rows = []
        for aid, combo in batch:
            st = state[aid]
            rows.append(
                (st["job"].roi_idx, {cid: st["cands"][j][combo[j]] for j, cid in enumerate(st["ids"])})
            )
        m = agencies_metrics(ctx, rows, from_settings)
        for (aid, combo), v in zip(batch, m, strict=True):
            st = state[aid]
            st["n_eval"] += 1
            st["seen"][combo] = float(v)
            if v < st["best_m"] - 1e-12:
                st["best_m"], st["best"] = float(v), combo

    # selective, 1: every combination (Algorithm 6's backtracking) of a small seed set per camera:
    # its BuildPlan plan and a few spread first-step choices (narrower, shorter captures than
    # BuildPlan's widest one), so joint moves of several cameras are found; 2: coordinate descent
    # over all its candidates (single-camera alternatives, then the combination of the best ones),
    # round by round from the best plan found so far
    sel = [a for a, st in state.items() if st["mode"] == "selective" and st["n_total"] > 1]
    seeds = []  # evaluated in the same metric run as the first descent round's alternatives
    for aid in sel:
        st = state[aid]
        for combo in _seed_combos(st["cands"], cfg.selective_seed_choices, cfg.selective_seed_plans):
            seeds.append((aid, combo))
    for _ in range(max(1, cfg.selective_rounds)):
        batch, seeds = seeds, []
        queued = set(batch)
        for aid in sel:
            st = state[aid]
            cur, n = st["best"], len(st["ids"])
            rows = [cur] + [
                tuple(k if jj == j else cur[jj] for jj in range(n))
                for j in range(n)
                for k in range(len(st["cands"][j]))
                if k != cur[j]
            ]
            for r in rows:
                if r not in st["seen"] and (aid, r) not in queued:
                    queued.add((aid, r))
                    batch.append((aid, r))
        if not batch:
            break
        if time.perf_counter() > deadline_s:  # budget spent: keep the best found so far
            for aid in sel:
                state[aid]["fallback"] = True
            break
        starts = {aid: state[aid]["best"] for aid in sel}
        run(batch)
        combos = []
        for aid in sel:
            st = state[aid]
            cur, n = starts[aid], len(st["ids"])
            pick = []
            for j in range(n):
                opts = [r for r in st["seen"] if all(r[jj] == cur[jj] for jj in range(n) if jj != j)]
                pick.append(min(opts, key=lambda r: st["seen"][r])[j] if opts else cur[j])
            combo = tuple(pick)
            if combo not in st["seen"]:
                combos.append((aid, combo))
        run(combos)
        sel = [aid for aid in sel if state[aid]["best"] != starts[aid]]
    # exhaustive: every combination (Algorithm 6's backtracking), in chunks, within the budget
    for aid, st in state.items():
        if st["mode"] != "exhaustive" or st["n_total"] <= 1:
            continue
        combos = itertools.product(*[range(len(c)) for c in st["cands"]])
        while True:
            chunk = list(itertools.islice(combos, cfg.chunk_plans))
            if not chunk:
                break
            run([(aid, c) for c in chunk])
            if time.perf_counter() > deadline_s and st["n_eval"] < st["n_total"]:
                st["fallback"] = True  # budget exhausted: keep the best found so far
                break
    for aid, st in state.items():
        plans = {cid: st["cands"][j][st["best"][j]] for j, cid in enumerate(st["ids"])}
        out[aid] = LocalResult(plans, st["best_m"], st["n_eval"], st["mode"], st["fallback"])
    return out
