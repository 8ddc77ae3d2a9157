"""Policies (who decides the cameras' plans) and objectives (how plans are scored).

``Policy`` is the base class every planner implements: ``plan(problem) -> PlanResult``; other
papers' planners plug in beside the Ilie-Welch one.  ``Objective`` scores K candidate plans; the
Ilie-Welch metric (Eq. 32) is the default, another objective can be given to IlieWelchPolicy.
Baselines: StaticPolicy (section 6.1.2 (1): cameras zoomed out, aimed at the scene centre) and
RandomPolicy (random targets and zooms, for sanity checks).
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from ptz_control import metric
from ptz_control.agencies import AgencyClustering
from ptz_control.assignment import (
    build_plan,
    greedy_assignment,
    network_and_agencies_metrics,
    network_metric,
    plan_for,
)
from ptz_control.context import Occluders, PlanningContext
from ptz_control.local_planning import AgencyJob, plan_agencies
from ptz_control.model import (
    PURPOSE_CAPTURE,
    PURPOSE_PARK,
    PURPOSE_SURVEY,
    AgencyInfo,
    CameraPlan,
    CameraState,
    PlannerConfig,
    PlanResult,
    ROIEstimate,
    Step,
)
from ptz_control.plans import SETTING_TOL, current_step, decision_due, hold_plan, is_available
from ptz_control.tasks import ENTRY_ZONE_PREFIX
from ptz_core.camera import PtzCamera


@dataclass
class PlanningProblem:
    """One cycle's inputs: time, cameras (only those currently reporting), ROI estimates, states."""

    t_s: float
    cameras: list[PtzCamera]
    rois: list[ROIEstimate]
    camera_states: dict[str, CameraState] = field(default_factory=dict)
    occluders: Occluders = field(default_factory=Occluders)
    scene_center_m: np.ndarray = field(default_factory=lambda: np.zeros(3))


class Objective(ABC):
    """Scores K plans of cameras cam_idx for ROIs roi_idx: smaller is better (see metric.evaluate)."""

    name = "objective"

    @abstractmethod
    def evaluate(self, ctx, roi_idx, cam_idx, settings, capture, per_roi: bool = False) -> np.ndarray: ...

    def evaluate_many(self, ctx, calls, per_roi: bool = False) -> list[np.ndarray]:
        """Several (roi_idx, cam_idx, settings, capture) calls; override to batch them."""
        return [self.evaluate(ctx, *c, per_roi=per_roi) for c in calls]


class IlieWelchMetric(Objective):
    """Eq. 32 (Algorithm 1) through the vectorised sequential Kalman filter."""

    name = "ilie_welch"

    def evaluate(self, ctx, roi_idx, cam_idx, settings, capture, per_roi: bool = False) -> np.ndarray:
        return metric.evaluate(ctx, roi_idx, cam_idx, settings, capture, per_roi=per_roi)

    def evaluate_many(self, ctx, calls, per_roi: bool = False) -> list[np.ndarray]:
        return metric.evaluate_many(ctx, calls, per_roi=per_roi)


class Policy(ABC):
    """A camera-network policy. Stateful across cycles (call reset() to forget)."""

    name = "policy"

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self.config = config or PlannerConfig()
        self.last_commanded: dict[str, np.ndarray] = {}

    def reset(self) -> None:
        self.last_commanded = {}

    @abstractmethod
    def plan(self, problem: PlanningProblem) -> PlanResult: ...

    # shared helpers -------------------------------------------------------------------------
    def _context(self, problem: PlanningProblem) -> PlanningContext:
        return PlanningContext(problem.cameras, problem.rois, self.config, problem.occluders)

    def _commands(self, plans: dict[str, CameraPlan]) -> dict[str, Step]:
        """Steps whose transition starts now and whose setting was not commanded already."""
        out = {}
        for cid, p in plans.items():
            s = p.step_at(0)
            if s is None or s.transition_start != 0:
                continue
            last = self.last_commanded.get(cid)
            if last is None or np.any(np.abs(s.setting - last) > SETTING_TOL):
                out[cid] = s
                self.last_commanded[cid] = s.setting
        return out


def default_setting(cam: PtzCamera, point_m: np.ndarray) -> np.ndarray:
    """Zoomed out, aimed at a point (clipped to the limits)."""
    pan, tilt = cam.look_at(point_m)
    p, t, z = cam.clip_setting(pan, tilt, cam.zoom_limits[0])
    return np.array([float(p), float(t), float(z)])


class StaticPolicy(Policy):
    """Fixed cameras: zoomed out and aimed at the scene centre (section 6.1.2 (1))."""

    name = "static"

    def plan(self, problem: PlanningProblem) -> PlanResult:
        t0 = time.perf_counter()
        ctx = self._context(problem)
        settings = [default_setting(c, problem.scene_center_m) for c in ctx.cameras]
        plans = {
            c.camera_id: hold_plan(c.camera_id, s, ctx.H) for c, s in zip(ctx.cameras, settings, strict=True)
        }
        m = float(network_metric(ctx, [[plans[c] for c in ctx.camera_ids]], settings)[0]) if ctx.rois else 0.0
        return PlanResult(
            problem.t_s,
            plans,
            [],
            m,
            policy=self.name,
            mode_requested="heuristic",
            mode_used="heuristic",
            plans_evaluated=1,
            compute_time_s=time.perf_counter() - t0,
            commands=self._commands(plans),
            objective=m,
        )


class RandomPolicy(Policy):
    """Each camera aims at a random ROI with a random zoom, re-drawn every ``period_steps`` cycles."""

    name = "random"

    def __init__(self, config: PlannerConfig | None = None, seed: int = 0, period_steps: int = 5) -> None:
        super().__init__(config)
        self.seed = seed
        self.period_steps = period_steps
        self.reset()

    def reset(self) -> None:
        super().reset()
        self.rng = np.random.default_rng(self.seed)
        self.cycle = 0
        self.current: dict[str, np.ndarray] = {}

    def plan(self, problem: PlanningProblem) -> PlanResult:
        t0 = time.perf_counter()
        ctx = self._context(problem)
        settings = []
        for c in ctx.cameras:
            s = self.current.get(c.camera_id)
            if s is None or self.cycle % self.period_steps == 0:
                target = ctx.pos[self.rng.integers(len(ctx.rois)), 0] if ctx.rois else problem.scene_center_m
                s = default_setting(c, target)
                s[2] = float(
                    np.clip(self.rng.uniform(c.zoom_limits[0], min(c.zoom_limits[1], 6.0)), *c.zoom_limits)
                )
                self.current[c.camera_id] = s
            settings.append(s)
        self.cycle += 1
        plans = {
            c.camera_id: hold_plan(c.camera_id, s, ctx.H, purpose=PURPOSE_CAPTURE)
            for c, s in zip(ctx.cameras, settings, strict=True)
        }
        m = float(network_metric(ctx, [[plans[c] for c in ctx.camera_ids]], settings)[0]) if ctx.rois else 0.0
        return PlanResult(
            problem.t_s,
            plans,
            [],
            m,
            policy=self.name,
            mode_requested="heuristic",
            mode_used="heuristic",
            plans_evaluated=1,
            compute_time_s=time.perf_counter() - t0,
            commands=self._commands(plans),
            objective=m,
        )


class IlieWelchPolicy(Policy):
    """The Ilie & Welch 2012 planner: Algorithm 2 agencies, Algorithm 3 global assignment, Algorithms
    5-7 local planning per agency, Algorithm 8 settings, scored by Eq. 32 (or another Objective).
    """

    name = "ilie_welch"

    def __init__(self, config: PlannerConfig | None = None, objective: Objective | None = None) -> None:
        super().__init__(config)
        self.objective = objective or IlieWelchMetric()
        self.reset()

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

    def plan(self, problem: PlanningProblem) -> PlanResult:
        cfg = self.config
        t0 = time.perf_counter()
        # the final network evaluation after local planning is not interruptible: reserve the time it
        # took last cycle so the whole cycle, not only the search, stays within budget_s
        budget = max(0.0, cfg.budget_s - self.tail_s)
        deadline = t0 + budget
        # carry the previous plans over to this cycle's ticks
        if self.last_t_s is not None:
            shift = round((problem.t_s - self.last_t_s) / cfg.dt_s)
            if shift > 0:
                self.plans = {c: p.shifted(shift) for c, p in self.plans.items()}
        self.last_t_s = problem.t_s
        ctx = self._context(problem)
        ctx.objective = self.objective
        ids = ctx.camera_ids
        # current settings: reported state, else the plan's, else zoomed out at the scene centre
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
        # Algorithm 2 (with the predicted trajectories)
        run_global = self.cycle % max(1, cfg.global_period_cycles) == 0
        known = {r for m in self.clustering.agencies.values() for r in m}
        if (
            run_global
            or any(r not in known for r in ctx.roi_ids)
            or any(r not in ctx.roi_index for r in known)
        ):
            agencies = self.clustering.update(ctx.roi_ids, ctx.pos)
            run_global = True
        else:
            agencies = {a: list(m) for a, m in self.clustering.agencies.items()}
        agency_rois = {a: tuple(ctx.roi_index[r] for r in m) for a, m in agencies.items()}
        purposes = {
            a: PURPOSE_SURVEY if all(r.startswith(ENTRY_ZONE_PREFIX) for r in m) else PURPOSE_CAPTURE
            for a, m in agencies.items()
        }
        assignment = {
            c: (self.assignment.get(c) if self.assignment.get(c) in agency_rois else None) for c in ids
        }
        available = {
            c: is_available(
                ctx,
                ctx.cam_index[c],
                problem.camera_states.get(c),
                self.plans.get(c),
                agency_rois.get(assignment[c]) if assignment[c] else None,
            )
            for c in ids
        }
        n_eval = 0
        greedy_cut = False
        if run_global and ctx.rois:
            g_deadline = t0 + budget * cfg.global_budget_fraction
            assignment, base_plans, n = greedy_assignment(
                ctx, agency_rois, assignment, available, from_settings, cur_steps, purposes, g_deadline
            )
            n_eval += n
            greedy_cut = time.perf_counter() > g_deadline
        else:
            base_plans = {
                c: plan_for(
                    ctx,
                    ctx.cam_index[c],
                    assignment[c],
                    agency_rois,
                    from_settings[c],
                    cur_steps[c],
                    available[c],
                    assignment[c],
                    purposes,
                )
                for c in ids
            }
        # lazy planning (section 4.3): local planning re-decides only the cameras whose decision is due
        deciding = self._deciding(ctx, problem, agencies, agency_rois, assignment, available)
        for c in ids:
            step = cur_steps[c]
            a = assignment[c]
            if not cfg.lazy or a is None or deciding[c] or step is None:
                continue
            # leave the current step in place (verbatim, as decided at its first cycle); BuildPlan after it
            kept = Step(
                step.transition_start,
                step.dwell_start,
                step.dwell_end,
                step.pan_rad,
                step.tilt_rad,
                step.zoom,
                a,
                step.purpose,
            )
            base_plans[c] = build_plan(
                ctx,
                ctx.cam_index[c],
                agency_rois[a],
                a,
                0,
                from_settings[c],
                first_steps=(kept,),
                purpose=purposes[a],
            )
        # Algorithms 5-7 per agency
        final = dict(base_plans)
        mode_used = cfg.search_mode
        fallback = greedy_cut  # global assignment stopped at its share of the budget
        order = ["heuristic", "selective", "exhaustive"]
        jobs = [
            AgencyJob(a, rois, [ctx.cam_index[c] for c in ids if assignment[c] == a], purposes[a])
            for a, rois in agency_rois.items()
        ]
        jobs = [j for j in jobs if j.cams]
        for res in plan_agencies(
            ctx, jobs, base_plans, from_settings, deciding, cfg.search_mode, deadline
        ).values():
            final.update(res.plans)
            n_eval += res.plans_evaluated
            fallback |= res.budget_fallback
            if order.index(res.mode_used) < order.index(mode_used):
                mode_used = res.mode_used
        t_tail = time.perf_counter()
        holds = [from_settings[c] for c in ids]
        obj_rows = [
            (rois, {c: final[c] for c in ids if assignment[c] == a}) for a, rois in agency_rois.items()
        ]
        if ctx.rois:  # the network metric (every camera counts) and the objective, in one filter run
            per_roi, obj = network_and_agencies_metrics(ctx, [final[c] for c in ids], holds, obj_rows)
            m, objective = float(per_roi.sum()), float(obj.sum())
        else:
            per_roi, m, objective = np.zeros(0), 0.0, 0.0
        infos = []
        for a, members in agencies.items():
            idx = list(agency_rois[a])
            pts = ctx.pos[idx, 0]
            cen = pts.mean(axis=0)
            diam = (
                float(np.max(np.linalg.norm(pts[:, None, :2] - pts[None, :, :2], axis=-1)))
                if len(idx) > 1
                else 0.0
            )
            infos.append(AgencyInfo(a, list(members), [c for c in ids if assignment[c] == a], cen, diam))
        agency_metrics = {a.id: float(per_roi[list(agency_rois[a.id])].sum()) for a in infos}
        for c in ids:
            if assignment[c] is None and final[c].steps and final[c].steps[0].purpose != PURPOSE_PARK:
                final[c] = CameraPlan(c, None, final[c].steps)
        self.plans = final
        self.assignment = assignment
        self.members = {a: frozenset(m) for a, m in agencies.items()}
        self.cycle += 1
        self.tail_s = time.perf_counter() - t_tail
        return PlanResult(
            problem.t_s,
            final,
            infos,
            m,
            policy=self.name,
            mode_requested=cfg.search_mode,
            mode_used=mode_used,
            budget_fallback=fallback,
            global_assignment_ran=run_global,
            plans_evaluated=n_eval,
            compute_time_s=time.perf_counter() - t0,
            commands=self._commands(final),
            agency_metrics=agency_metrics,
            objective=objective,
            deciding=tuple(c for c in ids if assignment[c] is not None and deciding[c]),
        )

    def _deciding(
        self,
        ctx: PlanningContext,
        problem: PlanningProblem,
        agencies: dict[str, list[str]],
        agency_rois: dict[str, tuple[int, ...]],
        assignment: dict[str, str | None],
        available: dict[str, bool],
    ) -> dict[str, bool]:
        """Cameras whose first planning step local planning explores this cycle (Algorithm 5's
        C_avail.).  Without ``lazy``: every available camera (Algorithm 3's availability).  With
        ``lazy`` (section 4.3): an available camera only when its decision is due (decision_due: its
        step's first cycle or an occlusion starting), when global assignment moved it to another
        agency, or when its agency's ROI membership changed (section 4.2: its cameras re-evaluate)."""
        if not self.config.lazy:
            return dict(available)
        out = {}
        for c in ctx.camera_ids:
            a = assignment[c]
            if not available[c] or a is None:
                out[c] = available[c]
                continue
            moved = self.assignment.get(c) != a
            changed = self.members.get(a) != frozenset(agencies[a])
            due = decision_due(
                ctx, ctx.cam_index[c], problem.camera_states.get(c), self.plans.get(c), agency_rois[a]
            )
            out[c] = moved or changed or due
        return out


POLICIES = {"ilie_welch": IlieWelchPolicy, "static": StaticPolicy, "random": RandomPolicy}


def _register_other_papers() -> None:
    """Add the other papers' policies (PSS, MI, potential game, rule baselines) to POLICIES."""
    from ptz_control import rule_policies  # late import: rule_policies imports this module

    rule_policies.register_with_planner()


def policy_names() -> list[str]:
    """Every selectable policy: the planner's own and the other papers' (issue 7)."""
    _register_other_papers()
    return sorted(POLICIES)


def make_policy(name: str, config: PlannerConfig | None = None, **kw) -> Policy:
    """Policy by name: ilie_welch (default), static, random, or any of `policy_names()`."""
    if name not in POLICIES:
        _register_other_papers()
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}; one of {sorted(POLICIES)}")
    return POLICIES[name](config, **kw)
