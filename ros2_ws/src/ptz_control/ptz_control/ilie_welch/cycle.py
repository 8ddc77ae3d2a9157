"""The Ilie & Welch 2012 planner: one planning cycle composed of the paper's algorithms.

Per cycle (section 4): the previous plans are carried over to this cycle's ticks; ROIs are clustered
into agencies (Algorithm 2, ilie_welch.agencies); cameras are assigned to agencies and given
BuildPlan's plans (Algorithm 3, ilie_welch.assignment; Algorithm 4, ilie_welch.build_plan); lazy
planning leaves decided steps in place (section 4.3, ilie_welch.lazy); local planning explores each
agency's first steps (Algorithms 5-7, ilie_welch.local_planning, settings by Algorithm 8); the
final plans are scored by Eq. 32 (ilie_welch.aggregation).  The wall-clock budget bounds the cycle.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from ptz_control.ilie_welch import lazy
from ptz_control.ilie_welch.agencies import AgencyClustering
from ptz_control.ilie_welch.aggregation import network_and_agencies_metrics
from ptz_control.ilie_welch.assignment import greedy_assignment
from ptz_control.ilie_welch.build_plan import plan_for
from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.ilie_welch.local_planning import AgencyJob, plan_agencies
from ptz_control.ilie_welch.objective import IlieWelchMetric, Objective
from ptz_control.ilie_welch.plans import current_step, is_available
from ptz_control.ilie_welch.tasks import ENTRY_ZONE_PREFIX
from ptz_control.model import (
    PURPOSE_CAPTURE,
    PURPOSE_PARK,
    PURPOSE_SURVEY,
    SEARCH_MODES,
    AgencyInfo,
    CameraPlan,
    PlannerConfig,
    PlanResult,
    Step,
)
from ptz_control.policy import PlanningProblem, Policy
from ptz_control.views import default_setting


@dataclass
class Agencies:
    """This cycle's agencies: members (ROI ids), their ROI indices in the context, their purposes."""

    members: dict[str, list[str]]
    rois: dict[str, tuple[int, ...]]
    purposes: dict[str, int]
    reclustered: bool  # Algorithm 2 ran this cycle (then so does global assignment)


@dataclass
class Search:
    """What local planning produced: the plans and how the search went."""

    plans: dict[str, CameraPlan]
    plans_evaluated: int
    mode_used: str
    budget_fallback: bool


class IlieWelchPolicy(Policy):
    """Algorithm 2 agencies, Algorithm 3 global assignment, Algorithms 5-7 local planning per agency,
    Algorithm 8 settings, scored by Eq. 32 (or another Objective)."""

    name = "ilie_welch"

    def setup(self, objective: Objective | None = None) -> None:
        """``objective``: what the search minimises (default: the Ilie-Welch metric, Eq. 32)."""
        self.objective = objective or IlieWelchMetric()

    def reset(self) -> None:
        super().reset()
        cfg = self.config
        self.clustering = AgencyClustering(cfg.cluster_diameter_m, cfg.cluster_hysteresis)
        self.plans: dict[str, CameraPlan] = {}
        self.assignment: dict[str, str | None] = {}
        self.members: dict[str, frozenset[str]] = {}  # last cycle's agency memberships (lazy planning)
        self.last_t_s: float | None = None
        self.cycle = 0
        self.tail_s = 0.0  # time of the last cycle's final evaluation, reserved out of the budget

    def configure(self, config: PlannerConfig) -> None:
        """New tunables from the next cycle on; the agencies keep their members under the new D, and the
        plans carried over (lazy decisions) end within the new horizon (ticks up to H + 1)."""
        super().configure(config)
        self.clustering.D = float(config.cluster_diameter_m)
        self.clustering.hysteresis = float(config.cluster_hysteresis)
        end = config.horizon_steps + 1
        self.plans = {cid: replace(plan, steps=tuple(
            replace(s, dwell_start=min(s.dwell_start, end), dwell_end=min(s.dwell_end, end))
            for s in plan.steps if s.transition_start < end)) for cid, plan in self.plans.items()}

    def release(self, camera_id: str) -> None:
        """Also its carried-over plan: lazy planning would keep a step the camera never reached."""
        super().release(camera_id)
        self.plans.pop(camera_id, None)

    def plan(self, problem: PlanningProblem) -> PlanResult:
        cfg = self.config
        t0 = time.perf_counter()
        # the final network evaluation after local planning is not interruptible: reserve the time it
        # took last cycle so the whole cycle, not only the search, stays within budget_s
        budget = max(0.0, cfg.budget_s - self.tail_s)
        self._carry_over(problem.t_s)
        ctx = PlanningContext(problem.cameras, problem.rois, cfg, problem.occluders)
        ctx.objective = self.objective
        from_settings, cur_steps = self._start_settings(ctx, problem)
        ag = self._agencies(ctx)
        assignment = {c: (a if (a := self.assignment.get(c)) in ag.rois else None) for c in ctx.camera_ids}
        available = {
            c: is_available(
                ctx,
                ctx.cam_index[c],
                problem.camera_states.get(c),
                self.plans.get(c),
                ag.rois.get(a) if (a := assignment[c]) else None,
            )
            for c in ctx.camera_ids
        }
        if ag.reclustered and ctx.rois:  # Algorithm 3, within its share of the budget
            g_deadline = t0 + budget * cfg.global_budget_fraction
            assignment, base_plans, n_eval = greedy_assignment(
                ctx, ag.rois, assignment, available, from_settings, cur_steps, ag.purposes, g_deadline
            )
            greedy_cut = time.perf_counter() > g_deadline
        else:
            base_plans = {
                c: plan_for(
                    ctx,
                    ctx.cam_index[c],
                    assignment[c],
                    ag.rois,
                    from_settings[c],
                    cur_steps[c],
                    available[c],
                    assignment[c],
                    ag.purposes,
                )
                for c in ctx.camera_ids
            }
            n_eval, greedy_cut = 0, False
        deciding = lazy.deciding(
            ctx,
            cfg.lazy,
            problem.camera_states,
            self.plans,
            ag.members,
            ag.rois,
            assignment,
            available,
            self.assignment,
            self.members,
        )
        if cfg.lazy:
            lazy.keep_decisions(
                ctx, base_plans, cur_steps, from_settings, assignment, ag.rois, ag.purposes, deciding
            )
        search = self._local_planning(ctx, ag, assignment, base_plans, from_settings, deciding, t0 + budget)
        t_tail = time.perf_counter()
        result = self._result(problem.t_s, ctx, ag, assignment, search, from_settings)
        result.budget_fallback |= greedy_cut  # global assignment stopped at its share of the budget
        result.plans_evaluated += n_eval
        result.deciding = tuple(c for c in ctx.camera_ids if assignment[c] is not None and deciding[c])
        self.plans = result.plans
        self.assignment = assignment
        self.members = {a: frozenset(m) for a, m in ag.members.items()}
        self.cycle += 1
        self.tail_s = time.perf_counter() - t_tail
        result.compute_time_s = time.perf_counter() - t0
        result.commands = self.new_commands(result.plans)
        return result

    # ------------------------------------------------------------------ the cycle's parts
    def _carry_over(self, t_s: float) -> None:
        """Shift the previous plans to this cycle's ticks (tick 0 is now)."""
        if self.last_t_s is not None:
            shift = round((t_s - self.last_t_s) / self.config.dt_s)
            if shift > 0:
                self.plans = {c: p.shifted(shift) for c, p in self.plans.items()}
        self.last_t_s = t_s

    def _start_settings(
        self, ctx: PlanningContext, problem: PlanningProblem
    ) -> tuple[dict[str, np.ndarray], dict[str, Step | None]]:
        """Each camera's setting plans start from (its reported state or goal, else its plan's, else
        zoomed out at the scene centre) and the step in force now."""
        from_settings: dict[str, np.ndarray] = {}
        cur_steps: dict[str, Step | None] = {}
        for c in ctx.cameras:
            cid = c.camera_id
            st = problem.camera_states.get(cid)
            step = current_step(self.plans.get(cid))
            cur_steps[cid] = step
            if st is not None:
                goal = st.goal if st.transitioning and st.goal is not None else None
                from_settings[cid] = np.asarray(goal, float) if goal is not None else st.setting
            elif step is not None:
                from_settings[cid] = step.setting
            else:
                from_settings[cid] = default_setting(c, problem.scene_center_m)
        return from_settings, cur_steps

    def _agencies(self, ctx: PlanningContext) -> Agencies:
        """Algorithm 2 on the predicted trajectories, every global_period_cycles or when the ROIs changed."""
        run_global = self.cycle % max(1, self.config.global_period_cycles) == 0
        known = {r for m in self.clustering.agencies.values() for r in m}
        if (
            run_global
            or any(r not in known for r in ctx.roi_ids)
            or any(r not in ctx.roi_index for r in known)
        ):
            members = self.clustering.update(ctx.roi_ids, ctx.pos)
            run_global = True
        else:
            members = {a: list(m) for a, m in self.clustering.agencies.items()}
        rois = {a: tuple(ctx.roi_index[r] for r in m) for a, m in members.items()}
        purposes = {
            a: PURPOSE_SURVEY if all(r.startswith(ENTRY_ZONE_PREFIX) for r in m) else PURPOSE_CAPTURE
            for a, m in members.items()
        }
        return Agencies(members, rois, purposes, run_global)

    def _local_planning(
        self,
        ctx: PlanningContext,
        ag: Agencies,
        assignment: dict[str, str | None],
        base_plans: dict[str, CameraPlan],
        from_settings: dict[str, np.ndarray],
        deciding: dict[str, bool],
        deadline_s: float,
    ) -> Search:
        """Algorithms 5-7 per agency (one metric batch for all agencies); the cheapest mode any agency
        fell back to is the cycle's mode."""
        mode = self.config.search_mode
        out = Search(dict(base_plans), 0, mode, False)
        jobs = [
            AgencyJob(
                a, rois, [ctx.cam_index[c] for c in ctx.camera_ids if assignment[c] == a], ag.purposes[a]
            )
            for a, rois in ag.rois.items()
        ]
        jobs = [j for j in jobs if j.cams]
        for res in plan_agencies(ctx, jobs, base_plans, from_settings, deciding, mode, deadline_s).values():
            out.plans.update(res.plans)
            out.plans_evaluated += res.plans_evaluated
            out.budget_fallback |= res.budget_fallback
            if SEARCH_MODES.index(res.mode_used) < SEARCH_MODES.index(out.mode_used):
                out.mode_used = res.mode_used
        return out

    def _result(
        self,
        t_s: float,
        ctx: PlanningContext,
        ag: Agencies,
        assignment: dict[str, str | None],
        search: Search,
        from_settings: dict[str, np.ndarray],
    ) -> PlanResult:
        """The network metric (every camera counts) and the objective in one filter run, the
        agencies' summaries, and the plans (unassigned cameras' plans belong to no agency)."""
        ids = ctx.camera_ids
        final = search.plans
        holds = [from_settings[c] for c in ids]
        obj_rows = [(rois, {c: final[c] for c in ids if assignment[c] == a}) for a, rois in ag.rois.items()]
        if ctx.rois:
            per_roi, obj = network_and_agencies_metrics(ctx, [final[c] for c in ids], holds, obj_rows)
            m, objective = float(per_roi.sum()), float(obj.sum())
        else:
            per_roi, m, objective = np.zeros(0), 0.0, 0.0
        infos = []
        for a, members in ag.members.items():
            idx = list(ag.rois[a])
            pts = ctx.pos[idx, 0]
            diam = (
                float(np.max(np.linalg.norm(pts[:, None, :2] - pts[None, :, :2], axis=-1)))
                if len(idx) > 1
                else 0.0
            )
            infos.append(
                AgencyInfo(a, list(members), [c for c in ids if assignment[c] == a], pts.mean(axis=0), diam)
            )
        for c in ids:
            if assignment[c] is None and final[c].steps and final[c].steps[0].purpose != PURPOSE_PARK:
                final[c] = CameraPlan(c, None, final[c].steps)
        cfg = self.config
        return PlanResult(
            t_s, final, infos, m, policy=self.name, mode_requested=cfg.search_mode,
            mode_used=search.mode_used, budget_fallback=search.budget_fallback,
            global_assignment_ran=ag.reclustered, plans_evaluated=search.plans_evaluated, objective=objective,
            agency_metrics={a.id: float(per_roi[list(ag.rois[a.id])].sum()) for a in infos},
        )
