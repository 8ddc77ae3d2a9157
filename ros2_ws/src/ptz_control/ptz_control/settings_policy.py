"""Policies that choose one PTZ setting per camera per cycle (the baselines of Sommerlade & Reid
2010 and the other papers' policies), behind the one ``Policy`` interface.

A subclass implements ``decide(t_s, rois, current) -> (settings (C, 3), objective value)``; the
base turns it into single-step plans (transition from tick 0, dwell from tick 1 to
``dwell_steps + 1``), commands every camera each cycle and times the decision.  It is built for the
site's cameras; when the set of reporting cameras changes it is rebuilt for those (its state is
per camera).  Entry-zone ROIs (static, section 5.4 of the 2012 paper) are left out: these policies
explore the ground themselves.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from ptz_control.model import (
    PURPOSE_CAPTURE,
    PURPOSE_SURVEY,
    CameraPlan,
    CameraState,
    Occluders,
    PlanResult,
    ROIEstimate,
    Step,
)
from ptz_control.policy import PlanningProblem, Policy
from ptz_core.camera import PtzCamera


class SettingsPolicy(Policy):
    """One setting per camera per cycle (see module doc); ``cameras`` are the ones it decides for."""

    name = "settings"

    dwell_steps = 1  # cycles each chosen setting is planned to dwell

    # the site's properties the subclasses use
    @property
    def occluders(self) -> Occluders:
        return self.site.occluders

    @property
    def extent_m(self) -> np.ndarray:
        assert self.site.extent_m is not None  # Site.__post_init__ sets it
        return self.site.extent_m

    @property
    def ground_z_m(self) -> float:
        return float(self.site.ground_z_m)

    @property
    def dt_s(self) -> float:
        return float(self.config.dt_s)

    def _use(self, cameras: Sequence[PtzCamera]) -> None:
        """Decide for these cameras from now on (a new run for them)."""
        self.cameras = list(cameras)
        self.camera_ids = [c.camera_id for c in self.cameras]
        self.reset()

    def reset(self) -> None:
        """Forget all state (new run)."""
        super().reset()
        self.rng = np.random.default_rng(self.seed)

    def decide(
        self, t_s: float, rois: Sequence[ROIEstimate], current: np.ndarray
    ) -> tuple[np.ndarray, float]:
        """Settings (C, 3) [pan_rad, tilt_rad, zoom] of ``self.cameras`` and the objective value."""
        raise NotImplementedError

    def plan(self, problem: PlanningProblem) -> PlanResult:
        """One planning cycle -> PlanResult with one single-step plan per camera, all commanded."""
        t0 = time.perf_counter()
        if [c.camera_id for c in problem.cameras] != self.camera_ids:
            self._use(problem.cameras)
        rois = [r for r in problem.rois if not r.static]
        current = self.current_settings(list(problem.camera_states.values()))
        settings, value = self.decide(float(problem.t_s), rois, current)
        plans = {}
        for k, cid in enumerate(self.camera_ids):
            p, t, z = (float(v) for v in settings[k])
            purpose = PURPOSE_CAPTURE if rois else PURPOSE_SURVEY
            plans[cid] = CameraPlan(cid, None, (Step(0, 1, 1 + self.dwell_steps, p, t, z, None, purpose),))
        res = PlanResult(
            t_s=float(problem.t_s), plans=plans, agencies=[], metric=float(value), policy=self.name
        )
        res.commands = {cid: p.steps[0] for cid, p in plans.items()}
        res.compute_time_s = time.perf_counter() - t0
        return res

    def current_settings(self, states: Sequence[CameraState] | None) -> np.ndarray:
        """(C, 3) current settings from reported states (missing cameras: home, pan = tilt = 0, zoom 1)."""
        by_id = {s.camera_id: s for s in (states or [])}
        out = np.zeros((len(self.cameras), 3))
        for k, cam in enumerate(self.cameras):
            s = by_id.get(cam.camera_id)
            out[k] = s.setting if s is not None else cam.clip_setting(0.0, 0.0, cam.zoom_limits[0])
        return out

    @staticmethod
    def settings(result: PlanResult) -> np.ndarray:
        """(C, 3) settings of a result, in the policy's camera order."""
        return np.array([p.steps[0].setting for p in result.plans.values()])
