"""The planner's one-call Python API (no ROS): build cameras, occluders and ROI estimates in code,
call ``plan_network`` (one cycle) or step a ``Planner`` (a stateful loop), get the plans and metric.

Example::

    import numpy as np
    from ptz_core.camera import PtzCamera
    from ptz_control import api

    cams = [PtzCamera("cam0", np.array([-20.0, 0.0, 6.0])),
            PtzCamera("cam1", np.array([20.0, 0.0, 6.0]), R_map_mount=np.diag([-1.0, -1.0, 1.0]))]
    # people's centres (m), velocities (m/s), a GPS fix every cycle (section 6.1.1)
    rois = [api.make_roi("p1", [0.0, 1.0, 0.9], [1.0, 0.0, 0.0], sigma_m=0.5, gps_period_steps=1),
            api.make_roi("p2", [3.0, -2.0, 0.9], gps_period_steps=1)]
    boxes = [([5.0, -1.0, 0.0], [7.0, 1.0, 3.0])]           # (min, max) corners, metres
    result = api.plan_network(cams, rois, occluders=boxes)
    result.metric                                            # metres (Eq. 32), smaller is better
    result.plans["cam0"].steps[0]                            # first step: setting and ticks
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ptz_control.ilie_welch.tasks import EntryZoneSpec, apply_importance, entry_zone_rois
from ptz_control.model import PARAMS, CameraState, Occluders, PlannerConfig, PlanResult, ROIEstimate
from ptz_control.policy import PlanningProblem, Policy, Site
from ptz_control.registry import make_policy
from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel
from ptz_core.scenario import Scenario


def make_roi(
    roi_id: str, position_m: ArrayLike, velocity_m_s: ArrayLike = (0.0, 0.0, 0.0), sigma_m: float = 0.5,
    velocity_sigma_m_s: float = 0.5, importance: float = 1.0, gps_period_steps: int = 0,
    gps_sigma_m: float = 3.0, model: MotionModel | None = None, gps_vertical_sigma_m: float | None = None,
) -> ROIEstimate:
    """A ROI estimate from a position (the person's centre, m), a velocity and isotropic sigmas."""
    model = model or PlannerConfig().motion
    x = model.initial_state(np.asarray(position_m, float), np.asarray(velocity_m_s, float))
    P = model.initial_covariance(np.eye(3) * sigma_m**2, velocity_sigma_m_s=velocity_sigma_m_s)
    return ROIEstimate(
        roi_id,
        x,
        P,
        importance=importance,
        gps_period_steps=gps_period_steps,
        gps_sigma_m=gps_sigma_m,
        gps_vertical_sigma_m=gps_vertical_sigma_m,
    )


def _occluders(occluders: Occluders | Iterable[Any] | None) -> Occluders:
    if occluders is None:
        return Occluders()
    if isinstance(occluders, Occluders):
        return occluders
    return Occluders.from_boxes(occluders)


class Planner:
    """A stateful planning loop over one policy (agencies, assignments and plans persist).

    ``step`` plans one cycle at time t_s; call it every ``config.dt_s`` seconds.  The policy is
    built for the site (cameras, occluders, ground extent and height, scene centre) with ``seed``;
    entry zones (section 5.4) and importance / following (sections 5.1-5.2) are applied to the ROIs
    for every policy.
    """

    def __init__(
        self,
        cameras: Iterable[PtzCamera],
        occluders: Occluders | Iterable[Any] | None = None,
        config: PlannerConfig | None = None,
        policy: str | Policy = "ilie_welch",
        scene_center_m: np.ndarray | None = None,
        entry_zones: Iterable[EntryZoneSpec] = (),
        entry_zone_importance: float = PARAMS.default("entry_zone_importance"),
        importance: dict[str, float] | None = None,
        follow_id: str | None = None,
        follow_importance: float = PARAMS.default("follow_importance"),
        extent_m: np.ndarray | None = None,
        ground_z_m: float = 0.0,
        seed: int = 0,
        installed_ptz: dict[str, np.ndarray] | None = None,
    ) -> None:
        self.cameras = list(cameras)
        self.config = config or PlannerConfig()
        installed = dict(installed_ptz or {})
        self.site = Site(self.cameras, _occluders(occluders), extent_m, ground_z_m, scene_center_m, installed)
        self.policy = (
            policy if isinstance(policy, Policy) else make_policy(policy, self.config, self.site, seed)
        )
        self.occluders = self.site.occluders
        assert self.site.scene_center_m is not None  # Site.__post_init__ sets it
        self.scene_center_m: np.ndarray = self.site.scene_center_m
        self.entry_zones = list(entry_zones)
        self.entry_zone_importance = entry_zone_importance
        self.importance = importance
        self.follow_id = follow_id
        self.follow_importance = follow_importance

    def configure(self, config: PlannerConfig) -> None:
        """Plan with these tunables from the next ``step`` on (the policy keeps its decisions)."""
        self.config = config
        self.policy.configure(config)

    def step(
        self,
        t_s: float,
        rois: Iterable[ROIEstimate],
        camera_states: dict[str, CameraState] | None = None,
        cameras: Iterable[PtzCamera] | None = None,
    ) -> PlanResult:
        """Plan one cycle. ``cameras`` restricts planning to the cameras currently reporting."""
        rois = apply_importance(list(rois), self.importance, self.follow_id, self.follow_importance)
        if self.entry_zones:
            pos = np.array([r.x[:3] for r in rois]).reshape(-1, 3)
            rois = rois + entry_zone_rois(
                self.entry_zones, pos, self.config.motion, self.entry_zone_importance
            )
        cams = self.cameras if cameras is None else list(cameras)
        problem = PlanningProblem(
            float(t_s), cams, rois, dict(camera_states or {}), self.occluders, self.scene_center_m
        )
        return self.policy.plan(problem)


def scenario_planner(
    scenario: Scenario,
    config: PlannerConfig | None = None,
    policy: str | Policy = "ilie_welch",
    entry_zones: bool = False,
    seed: int = 0,
    **planner_kw: Any,
) -> Planner:
    """A Planner for a scenario: its cameras, occluders, ground extent and height (the scene centre
    is the scenario's scene_center_m, else the extent's centre, at 0.9 m), installed views (the
    cameras' initial_ptz), and with
    ``entry_zones`` its entry zones (section 5.4)."""
    ext = np.asarray(scenario.extent_m, float)
    xy = scenario.scene_center_m if scenario.scene_center_m is not None else ((ext[0] + ext[1]) / 2,
                                                                            (ext[2] + ext[3]) / 2)
    center = np.array([xy[0], xy[1], 0.9])
    zones = [EntryZoneSpec(z.id, z.center_m, z.radius_m) for z in scenario.entry_zones] if entry_zones else []
    return Planner(
        [c.model for c in scenario.cameras],
        Occluders.from_boxes(scenario.occluders),
        config,
        policy,
        scene_center_m=center,
        entry_zones=zones,
        extent_m=ext,
        ground_z_m=scenario.ground_z_m,
        seed=seed,
        installed_ptz={c.id: np.asarray(c.initial_ptz, float) for c in scenario.cameras},
        **planner_kw,
    )


def plan_network(
    cameras: Iterable[PtzCamera],
    rois: Iterable[ROIEstimate],
    occluders: Occluders | Iterable[Any] | None = None,
    camera_states: dict[str, CameraState] | None = None,
    config: PlannerConfig | None = None,
    policy: str = "ilie_welch",
    t_s: float = 0.0,
    **planner_kw: Any,
) -> PlanResult:
    """Plan one cycle from scratch (no memory): the plan of every camera and the network metric."""
    return Planner(cameras, occluders, config, policy, **planner_kw).step(t_s, rois, camera_states)
