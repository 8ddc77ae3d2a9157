"""The Ilie-Welch metric of whole plans (Eq. 32 aggregated, section 3.3 and Algorithm 3).

Two aggregations: the network metric (every camera counts for every ROI: what the cameras really
achieve) and Metric(A, P) = sum over agencies of Metric({a}, P_a) (only an agency's own cameras
count for it: what global assignment and local planning minimise).  Rows already evaluated this
cycle come from the planning context's memo (PlanningContext.agency_row_metrics).
"""

from __future__ import annotations

import time

import numpy as np

from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.ilie_welch.objective import evaluate_with, evaluate_with_many
from ptz_control.ilie_welch.plans import timelines
from ptz_control.model import CameraPlan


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
    return evaluate_with(ctx, np.arange(len(ctx.rois)), np.arange(C), S, cap, per_roi=per_roi)


def agency_metrics_batch(
    ctx: PlanningContext,
    roi_idx: tuple[int, ...],
    rows: list[dict[str, CameraPlan]],
    holds: dict[str, np.ndarray],
) -> np.ndarray:
    """Metric({a}, P_a) of one agency for K alternative sets of its cameras' plans (Algorithm 1 over
    the agency's ROIs, only the agency's cameras measuring): rows[k] maps camera id -> plan."""
    out = agencies_metrics(ctx, [(roi_idx, row) for row in rows], holds)
    assert out is not None  # None only past a deadline, and there is none
    return out


def _agency_calls(
    ctx: PlanningContext,
    rows: list[tuple[tuple[int, ...], dict[str, CameraPlan]]],
    holds: dict[str, np.ndarray],
) -> tuple[list[tuple], list]:
    """metric.evaluate calls of agencies_metrics' rows, one per agency, and how to combine them.

    A call lists only the cameras its rows plan (in the network's order, the order of the sequential
    updates); a camera no row of the agency has measures nothing there, so leaving it out changes no
    value.  A plan's timeline is built once per call (descent rows share all but one plan)."""
    groups: dict[tuple[int, ...], list[int]] = {}
    for k, (rr, _) in enumerate(rows):
        groups.setdefault(tuple(rr), []).append(k)
    timelines: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    calls, meta = [], []
    for rr, ks in groups.items():
        g_used = sorted(set(rr))
        cams = sorted({ctx.cam_index[c] for k in ks for c in rows[k][1]})
        col = {ctx.camera_ids[j]: i for i, j in enumerate(cams)}
        S = np.zeros((len(ks), len(cams), ctx.H, 3))
        cap = np.zeros((len(ks), len(cams), ctx.H), dtype=bool)
        for i, k in enumerate(ks):
            for c, plan in rows[k][1].items():
                tl = timelines.get(id(plan))
                if tl is None:
                    tl = timelines[id(plan)] = plan.timeline(ctx.H, holds[c])
                S[i, col[c]], cap[i, col[c]] = tl
        calls.append((g_used, np.array(cams, dtype=int), S, cap))
        meta.append((rr, ks, g_used))
    return calls, meta


def _agency_sums(K: int, meta: list, per_all: list[np.ndarray]) -> np.ndarray:
    """Each row's metric: the sum of its agency's per-ROI terms (K,)."""
    out = np.zeros(K)
    for (_rr, ks, _g_used), per_g in zip(meta, per_all, strict=True):
        out[ks] = per_g.sum(axis=1)  # per_g covers exactly the agency's ROIs
    return out


class _RowKey:
    """What a row's metric depends on: the agency's ROIs and each of its cameras' steps and hold, with
    its hash computed once (it holds every step of the row: hashing it again at each look-up of the
    row cache cost more than some metric runs)."""

    __slots__ = ("hash", "key")

    def __init__(self, key: tuple) -> None:
        self.key = key
        self.hash = hash(key)

    def __hash__(self) -> int:
        return self.hash

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _RowKey) and self.hash == other.hash and self.key == other.key


def _row_key(row: tuple[tuple[int, ...], dict[str, CameraPlan]], holds: dict[str, np.ndarray]) -> _RowKey:
    """The cache key of a row (see _RowKey)."""
    rr, plans = row
    return _RowKey((
        tuple(rr),
        tuple(sorted((c, p.steps, np.asarray(holds[c], dtype=float).tobytes()) for c, p in plans.items())),
    ))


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
    cache = ctx.agency_row_metrics()
    keys = [_row_key(r, holds) for r in rows]
    if time.perf_counter() > deadline_s:
        return None
    _evaluate_rows(ctx, dict(zip(keys, rows, strict=True)), holds, cache)
    return np.array([cache[k] for k in keys])


def _evaluate_rows(
    ctx: PlanningContext,
    rows: dict[_RowKey, tuple],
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
    res = evaluate_with_many(ctx, [*extra, *calls], per_roi=True)
    for k, v in zip(todo, _agency_sums(len(todo), meta, res[len(extra) :]), strict=True):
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
    cache = ctx.agency_row_metrics()
    keys = [_row_key(r, hd) for r in rows]
    net = (np.arange(len(ctx.rois)), np.arange(C), S, cap)
    (per_roi,) = _evaluate_rows(ctx, dict(zip(keys, rows, strict=True)), hd, cache, extra=(net,))
    return per_roi[0], np.array([cache[k] for k in keys])
