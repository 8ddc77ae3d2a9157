"""Fixed-view baselines scored by the Ilie-Welch metric: static cameras (Ilie & Welch 2012 section
6.1.2 (1): zoomed out, aimed at the scene centre), the installed views of a real fixed network
(``fixed``), random views (a sanity check), and no planner at all (the cameras keep their initial
settings, as a graph without a planner node)."""

from __future__ import annotations

import time

import numpy as np

from ptz_control.ilie_welch.aggregation import network_metric
from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.ilie_welch.plans import hold_plan
from ptz_control.model import PURPOSE_CAPTURE, PURPOSE_PARK, PlanResult
from ptz_control.policy import PlanningProblem, Policy
from ptz_control.views import default_setting


class FixedViewPolicy(Policy):
    """Each cycle one setting per camera, held over the horizon and scored by Eq. 32."""

    purpose = PURPOSE_PARK

    def views(self, problem: PlanningProblem, ctx: PlanningContext) -> list[np.ndarray]:
        """The (3,) setting of every camera of the context, this cycle."""
        raise NotImplementedError

    def plan(self, problem: PlanningProblem) -> PlanResult:
        t0 = time.perf_counter()
        ctx = PlanningContext(problem.cameras, problem.rois, self.config, problem.occluders)
        settings = self.views(problem, ctx)
        plans = {
            c.camera_id: hold_plan(c.camera_id, s, ctx.H, purpose=self.purpose)
            for c, s in zip(ctx.cameras, settings, strict=True)
        }
        m = float(network_metric(ctx, [[plans[c] for c in ctx.camera_ids]], settings)[0]) if ctx.rois else 0.0
        return PlanResult(
            problem.t_s,
            plans,
            [],
            m,
            policy=self.name,
            plans_evaluated=1,
            compute_time_s=time.perf_counter() - t0,
            commands=self.new_commands(plans),
            objective=m,
        )


class StaticPolicy(FixedViewPolicy):
    """Fixed cameras: zoomed out and aimed at the scene centre (section 6.1.2 (1))."""

    name = "static"

    def views(self, problem: PlanningProblem, ctx: PlanningContext) -> list[np.ndarray]:
        return [default_setting(c, problem.scene_center_m) for c in ctx.cameras]


class InstalledViewPolicy(FixedViewPolicy):
    """Each camera held at its installed view (``Site.installed_ptz``, the scenario's initial_ptz), what
    a real fixed network does; a camera without one aims zoomed out at the scene centre (as static).

    Unlike ``hold`` it commands that view and is scored, so it is a baseline in the comparison."""

    name = "fixed"

    def views(self, problem: PlanningProblem, ctx: PlanningContext) -> list[np.ndarray]:
        out = []
        for c in ctx.cameras:
            s = self.site.installed_ptz.get(c.camera_id)
            if s is None:
                out.append(default_setting(c, problem.scene_center_m))
            else:
                p, t, z = c.clip_setting(*np.asarray(s, dtype=float))
                out.append(np.array([float(p), float(t), float(z)]))
        return out


class RandomPolicy(FixedViewPolicy):
    """Each camera aims at a random ROI with a random zoom, re-drawn every ``period_steps`` cycles."""

    name = "random"
    purpose = PURPOSE_CAPTURE

    def setup(self, period_steps: int = 5) -> None:
        """``period_steps``: cycles between two draws."""
        self.period_steps = period_steps

    def reset(self) -> None:
        super().reset()
        self.rng = np.random.default_rng(self.seed)
        self.cycle = 0
        self.current: dict[str, np.ndarray] = {}

    def views(self, problem: PlanningProblem, ctx: PlanningContext) -> list[np.ndarray]:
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
        return settings


class HoldPolicy(Policy):
    """No planner: no plans, no commands; the cameras keep their initial settings."""

    name = "hold"

    def plan(self, problem: PlanningProblem) -> PlanResult:
        return PlanResult(
            t_s=float(problem.t_s), plans={}, agencies=[], metric=float("nan"), policy=self.name
        )
