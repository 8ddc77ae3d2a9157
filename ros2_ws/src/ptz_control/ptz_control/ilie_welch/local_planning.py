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
from dataclasses import dataclass, field

import numpy as np

from ptz_control.ilie_welch.aggregation import agencies_metrics
from ptz_control.ilie_welch.build_plan import build_plan, prolong_capture, widest_end
from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.model import PURPOSE_CAPTURE, SEARCH_MODES, CameraPlan, Step, setting_tuple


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
    aim = ctx.settings_for(cam, roi_idx, 0, cfg.min_dwell_steps)
    d = min(ctx.transition_ticks(cam, from_setting, aim), stop)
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
    aim = ctx.settings_for(cam, roi_idx, 0, e)
    d = min(ctx.transition_ticks(cam, from_setting, aim), stop)
    new = ctx.settings_for(cam, roi_idx, d, max(e, d + 1))
    d = min(ctx.transition_ticks(cam, from_setting, new), stop)
    e = min(max(e, d + 1), stop)
    first = Step(0, d, e, *setting_tuple(new), agency_id, purpose)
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
        ctx, cam, Step(0, 0, 1, *setting_tuple(from_setting), agency_id, purpose), roi_idx, stop
    )
    keep_ends = list(range(min(ctx.config.min_dwell_steps, stop), max(cover.dwell_end, 1) + 1))
    if mode == "selective":
        keep_ends = selective_subset(keep_ends, ctx.config.selective_keeps)
    for e in keep_ends:
        keep = Step(0, 0, e, *setting_tuple(from_setting), agency_id, purpose)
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


@dataclass
class _Search:
    """One agency's search: its candidate plans per camera and the combinations evaluated so far."""

    job: AgencyJob
    ids: list[str]
    cands: list[list[CameraPlan]]
    mode: str
    fallback: bool
    n_total: int
    best_m: float = np.inf
    best: tuple[int, ...] = ()
    n_eval: int = 0
    seen: dict[tuple[int, ...], float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.best = (0,) * len(self.ids)

    def row(self, combo: tuple[int, ...]) -> tuple[tuple[int, ...], dict[str, CameraPlan]]:
        """The agency row (its ROIs, {camera id: plan}) of one combination of candidates."""
        return self.job.roi_idx, {cid: self.cands[j][combo[j]] for j, cid in enumerate(self.ids)}


def _search_for(
    ctx: PlanningContext,
    job: AgencyJob,
    base_plans: dict[str, CameraPlan],
    from_settings: dict[str, np.ndarray],
    available: dict[str, bool],
    mode: str,
    deadline_s: float,
) -> _Search:
    """The agency's candidate plans in the requested mode, or the next cheaper one when exhaustive's
    product is over max_exhaustive_plans or the deadline has passed (a budget fallback)."""
    ids = [ctx.camera_ids[c] for c in job.cams]
    mode_i = SEARCH_MODES.index(mode)
    fallback = False
    while True:
        m_used = SEARCH_MODES[mode_i]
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
        too_many = m_used == "exhaustive" and n_total > ctx.config.max_exhaustive_plans
        if mode_i > 0 and (too_many or time.perf_counter() > deadline_s):
            mode_i -= 1
            fallback = True
            continue
        return _Search(job, ids, cands, m_used, fallback, n_total)


def _evaluate(
    ctx: PlanningContext,
    searches: dict[str, _Search],
    batch: list[tuple[str, tuple[int, ...]]],
    from_settings: dict[str, np.ndarray],
) -> None:
    """Evaluate (agency, combination) rows in one metric call (Metric({a}, P_a)); keep each agency's best."""
    if not batch:
        return
    m = agencies_metrics(ctx, [searches[aid].row(combo) for aid, combo in batch], from_settings)
    assert m is not None  # None only past a deadline, and there is none
    for (aid, combo), v in zip(batch, m, strict=True):
        st = searches[aid]
        st.n_eval += 1
        st.seen[combo] = float(v)
        if v < st.best_m - 1e-12:
            st.best_m, st.best = float(v), combo


def _descent_rows(st: _Search) -> list[tuple[int, ...]]:
    """The best combination so far and every single-camera change of it."""
    cur, n = st.best, len(st.ids)
    return [cur] + [
        tuple(k if jj == j else cur[jj] for jj in range(n))
        for j in range(n)
        for k in range(len(st.cands[j]))
        if k != cur[j]
    ]


def _best_single_moves(st: _Search, start: tuple[int, ...]) -> tuple[int, ...]:
    """Each camera's best alternative with the others at ``start``, combined (coordinate descent)."""
    n = len(st.ids)
    pick = []
    for j in range(n):
        opts = [r for r in st.seen if all(r[jj] == start[jj] for jj in range(n) if jj != j)]
        pick.append(min(opts, key=lambda r: st.seen[r])[j] if opts else start[j])
    return tuple(pick)


def _selective(ctx: PlanningContext, searches: dict[str, _Search], from_settings: dict[str, np.ndarray],
               deadline_s: float) -> None:
    """Selective search: 1. every combination (Algorithm 6's backtracking) of a small seed set per
    camera (its BuildPlan plan and a few spread first-step choices: narrower, shorter captures than
    BuildPlan's widest one), so joint moves of several cameras are found; 2. coordinate descent over
    all its candidates (single-camera alternatives, then the combination of the best ones), round by
    round from the best plan found so far.  The seeds share the first descent round's metric run."""
    cfg = ctx.config
    sel = [a for a, st in searches.items() if st.mode == "selective" and st.n_total > 1]
    seeds = [
        (aid, combo)
        for aid in sel
        for combo in _seed_combos(searches[aid].cands, cfg.selective_seed_choices, cfg.selective_seed_plans)
    ]
    for _ in range(max(1, cfg.selective_rounds)):
        batch, seeds = seeds, []
        queued = set(batch)
        for aid in sel:
            st = searches[aid]
            for r in _descent_rows(st):
                if r not in st.seen and (aid, r) not in queued:
                    queued.add((aid, r))
                    batch.append((aid, r))
        if not batch:
            break
        if time.perf_counter() > deadline_s:  # budget spent: keep the best found so far
            for aid in sel:
                searches[aid].fallback = True
            break
        starts = {aid: searches[aid].best for aid in sel}
        _evaluate(ctx, searches, batch, from_settings)
        combos = []
        for aid in sel:
            combo = _best_single_moves(searches[aid], starts[aid])
            if combo not in searches[aid].seen:
                combos.append((aid, combo))
        _evaluate(ctx, searches, combos, from_settings)
        sel = [aid for aid in sel if searches[aid].best != starts[aid]]


def _exhaustive(ctx: PlanningContext, searches: dict[str, _Search], from_settings: dict[str, np.ndarray],
                deadline_s: float) -> None:
    """Exhaustive search: every combination (Algorithm 6's backtracking), in chunks, within the budget."""
    for aid, st in searches.items():
        if st.mode != "exhaustive" or st.n_total <= 1:
            continue
        combos = itertools.product(*[range(len(c)) for c in st.cands])
        while True:
            chunk = list(itertools.islice(combos, ctx.config.chunk_plans))
            if not chunk:
                break
            _evaluate(ctx, searches, [(aid, c) for c in chunk], from_settings)
            if time.perf_counter() > deadline_s and st.n_eval < st.n_total:
                st.fallback = True  # budget exhausted: keep the best found so far
                break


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
    out: dict[str, LocalResult] = {}
    searches: dict[str, _Search] = {}
    for job in jobs:
        if not job.cams:
            out[job.agency_id] = LocalResult({}, 0.0, 0, mode, False)
            continue
        searches[job.agency_id] = _search_for(
            ctx, job, base_plans, from_settings, available, mode, deadline_s
        )
    _selective(ctx, searches, from_settings, deadline_s)
    _exhaustive(ctx, searches, from_settings, deadline_s)
    for aid, st in searches.items():
        plans = {cid: st.cands[j][st.best[j]] for j, cid in enumerate(st.ids)}
        out[aid] = LocalResult(plans, st.best_m, st.n_eval, st.mode, st.fallback)
    return out
