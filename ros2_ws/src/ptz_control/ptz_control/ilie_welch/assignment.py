"""Global assignment (Ilie & Welch 2012 section 4.2, Algorithm 3): GreedyAssignment of cameras to
agencies.

GreedyAssignment tries each available camera on every nearby agency (IsClose: range and a visible
tick) and on "no agency" (settings left unchanged), evaluating the metric of each option in one
batch: since every option has the same m_before, the paper's smallest ratio m_after / m_before is
the smallest m_after.  The camera stays on its current option unless another is better by more
than ``switch_margin`` (hysteresis).  The result is applied only if it beats prolonging the current
plans.  Each option's plan is BuildPlan's (ilie_welch.build_plan, Algorithm 4).
"""

from __future__ import annotations

import time

import numpy as np

from ptz_control.ilie_welch.aggregation import agencies_metrics
from ptz_control.ilie_welch.build_plan import plan_for
from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.model import CameraPlan, Step

#: cameras scored per round of GreedyAssignment after the first (the same choices for any value:
#: each camera's choice reads only its own rows and every agency's metric)
GREEDY_LOOKAHEAD = 4


def is_close(ctx: PlanningContext, cam: int, roi_idx: tuple[int, ...]) -> bool:
    """IsClose(c, a, H): the agency is within range and visible from the camera at some tick."""
    camera = ctx.cameras[cam]
    dist = np.linalg.norm(ctx.pos[list(roi_idx), 0] - camera.position_m, axis=-1).min()
    return bool(dist <= ctx.config.max_range_m and ctx.agency_visible(cam, roi_idx)[1:].any())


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
    return _Greedy(
        ctx, agency_rois, assignment, available, from_settings, cur_steps, purposes, deadline_s
    ).run()


class _Greedy:
    """The state of one GreedyAssignment: current and greedy assignments, their plans, trial plans."""

    def __init__(self, ctx: PlanningContext, agency_rois: dict[str, tuple[int, ...]],  # greedy_assignment's
                 assignment: dict[str, str | None], available: dict[str, bool],  # arguments (see there)
                 from_settings: dict[str, np.ndarray], cur_steps: dict[str, Step | None],
                 purposes: dict[str, int] | None, deadline_s: float) -> None:
        self.ctx, self.agency_rois, self.available = ctx, agency_rois, available
        self.from_settings, self.cur_steps, self.purposes = from_settings, cur_steps, purposes
        self.deadline_s = deadline_s
        ids = ctx.camera_ids
        assign = {c: (a if a in agency_rois else None) for c, a in ((c, assignment.get(c)) for c in ids)}
        for c in ids:  # an available camera that cannot see its agency at all over the horizon leaves it
            a = assign[c]
            if a is not None and available[c] and not is_close(ctx, ctx.cam_index[c], agency_rois[a]):
                assign[c] = None
        self.assign = assign
        self.assign_current = dict(assign)
        self.p_current = {c: self.option_plan(c, assign[c]) for c in ids}
        self.p_greedy = dict(self.p_current)
        self.trial: dict[str, dict[str, CameraPlan]] = {}

    def option_plan(self, c: str, a: str | None) -> CameraPlan:
        """BuildPlan's plan of camera c on option a (an agency, or None: settings left unchanged)."""
        return plan_for(
            self.ctx,
            self.ctx.cam_index[c],
            a,
            self.agency_rois,
            self.from_settings[c],
            self.cur_steps.get(c),
            self.available[c],
            self.assign_current[c],
            self.purposes,
        )

    def nearby(self, c: str) -> list[str]:
        """IsClose agencies of camera c other than its own, nearest first, at most max_agencies_per_camera.

        IsClose is tested lazily until enough agencies pass: the same agencies as filtering all then
        sorting (stable), without the visibility of the far ones."""
        ctx = self.ctx
        cam_pos = ctx.cameras[ctx.cam_index[c]].position_m
        by_dist = sorted(
            (a for a in self.agency_rois if a != self.assign[c]),
            key=lambda a: float(
                np.linalg.norm(ctx.pos[list(self.agency_rois[a]), 0] - cam_pos, axis=-1).min()
            ),
        )
        n_max = max(1, ctx.config.max_agencies_per_camera)
        near: list[str] = []
        for a in by_dist:
            if len(near) >= n_max:
                break
            if is_close(ctx, ctx.cam_index[c], self.agency_rois[a]):
                near.append(a)
        return near

    def candidates(self) -> list[str]:
        """The available cameras to try, with their trial plans on the nearby agencies; past the
        deadline the remaining cameras keep their agency."""
        close: dict[str, list[str]] = {}
        for c in self.ctx.camera_ids:
            if time.perf_counter() > self.deadline_s:
                break
            if self.available[c]:
                close[c] = self.nearby(c)
        for c in list(close):  # BuildPlan per trial option
            if time.perf_counter() > self.deadline_s:
                del close[c]
                continue
            self.trial[c] = {a: self.option_plan(c, a) for a in close[c]}
        return [c for c in close if close[c] or self.assign[c] is not None]

    def batch(
        self, pending: list[str]
    ) -> tuple[list[tuple[tuple[int, ...], dict[str, CameraPlan]]], list[tuple]]:
        """One row per agency: its metric now, without each pending member, with each pending candidate."""
        rows: list[tuple[tuple[int, ...], dict[str, CameraPlan]]] = []
        keys: list[tuple[str, str, str]] = []
        for a, rois in self.agency_rois.items():
            base = {c: self.p_greedy[c] for c in self.ctx.camera_ids if self.assign[c] == a}
            rows.append((rois, base))
            keys.append(("base", "", a))
            for c in pending:
                if self.assign[c] == a:
                    rows.append((rois, {k: v for k, v in base.items() if k != c}))
                    keys.append(("without", c, a))
                elif a in self.trial[c]:
                    rows.append((rois, {**base, c: self.trial[c][a]}))
                    keys.append(("with", c, a))
        return rows, keys

    def choose(
        self, c: str, total: float, base_m: dict[str, float], without: dict, with_c: dict
    ) -> tuple[str | None, float]:
        """Camera c's option and the total metric with it: the smallest m_after within bi = 1 + eps,
        with hysteresis (``switch_margin``)."""
        cur = self.assign[c]
        # total metric with camera c removed from its agency, then with c on each option
        m_without = total - (base_m[cur] - without[(c, cur)] if cur is not None else 0.0)
        opts: dict[str | None, float] = {None: m_without}
        if cur is not None:
            opts[cur] = total
        for a in self.trial[c]:
            opts[a] = m_without - base_m[a] + with_c[(c, a)]
        # bi = 1 + eps (Algorithm 3): an agency is acceptable when m_after <= (1 + eps) m_before,
        # the smallest ratio wins; ties go to the current agency, then to the agencies' order
        ok = [a for a in opts if a is not None and opts[a] <= total * (1.0 + 1e-9)]
        best: str | None = None
        if ok:  # ties (within 1e-9): the current agency, then the one with fewest cameras
            lo = min(opts[a] for a in ok)
            tied = [a for a in ok if opts[a] <= lo + 1e-9 * max(1.0, lo)]
            n_cams = {a: sum(1 for cc in self.ctx.camera_ids if self.assign[cc] == a) for a in tied}
            best = min(tied, key=lambda a: (a != cur, n_cams[a]))
        # hysteresis: keep the current agency unless the best is better by the margin
        if (
            cur is not None
            and best != cur
            and opts[best] > total * (1.0 - self.ctx.config.switch_margin) - 1e-9
        ):
            best = cur
        return best, opts[best]

    def move(self, c: str, best: str | None) -> None:
        """Put camera c on option ``best`` with its plan there."""
        self.assign[c] = best
        if best is not None and best in self.trial[c]:
            self.p_greedy[c] = self.trial[c][best]
        elif best == self.assign_current[c]:
            self.p_greedy[c] = self.p_current[c]
        else:
            self.p_greedy[c] = self.option_plan(c, None)

    def run(self) -> tuple[dict[str, str | None], dict[str, CameraPlan], int]:
        pending = self.candidates()
        n_eval = 0
        m_cur_total = m_greedy_total = None
        n_next = len(pending)  # the first round scores every candidate at once
        while pending and time.perf_counter() <= self.deadline_s:
            # a camera's choice needs only every agency's metric and its own options' rows: score the
            # next few cameras' (rows of agencies a move left unchanged come from the cache), not every
            # pending camera's rows on the agencies the last move changed, most of which the next
            # move would change again
            window, n_next = pending[:n_next], GREEDY_LOOKAHEAD
            rows, keys = self.batch(window)
            m = agencies_metrics(self.ctx, rows, self.from_settings, self.deadline_s)
            if m is None:  # out of budget inside the batch: keep the decisions taken so far
                break
            n_eval += len(rows)
            base_m: dict[str, float] = {}
            without: dict[tuple[str, str], float] = {}
            with_c: dict[tuple[str, str], float] = {}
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
            for c in window:  # the first camera that changes option ends the round
                consumed += 1
                best, m_best = self.choose(c, total, base_m, without, with_c)
                if best != self.assign[c]:
                    self.move(c, best)
                    m_greedy_total = m_best
                    break
            pending = pending[consumed:]
        if m_cur_total is None or m_greedy_total is None or m_greedy_total <= m_cur_total:
            return self.assign, self.p_greedy, n_eval
        return self.assign_current, self.p_current, n_eval
