"""The one policy interface: who decides the cameras' plans.

Every camera-network policy (the Ilie-Welch planner, the baselines, the other papers' policies) is a
``Policy``: built once for a ``Site`` (the network's cameras and static scene) with a planner
configuration and a seed, then asked ``plan(problem) -> PlanResult`` once per planning cycle.  The
registry (ptz_control.registry) maps names to factories; nothing registers itself on import.
This module is a leaf: it depends only on the data types of ptz_control.model.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ptz_control.model import (
    SETTING_TOL,
    CameraPlan,
    CameraState,
    Occluders,
    PlannerConfig,
    PlanResult,
    ROIEstimate,
    Step,
)
from ptz_core.camera import PtzCamera


@dataclass
class Site:
    """What a policy is built for: the network's cameras and its static scene.

    extent_m: (xmin, xmax, ymin, ymax) of the ground, m (None: the cameras' extent +- 10 m);
    ground_z_m: ground height, m; scene_center_m (3,): where fixed cameras aim (None: the cameras'
    horizontal centroid at a person's centre height, 0.9 m); installed_ptz: camera id -> (3,) the
    view each camera is installed at (the scenario's initial_ptz; the ``fixed`` baseline holds it).
    """

    cameras: list[PtzCamera]
    occluders: Occluders = field(default_factory=Occluders)
    extent_m: np.ndarray | None = None
    ground_z_m: float = 0.0
    scene_center_m: np.ndarray | None = None
    installed_ptz: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.cameras = list(self.cameras)
        pos = np.array([c.position_m for c in self.cameras]).reshape(-1, 3)
        if self.scene_center_m is None:
            xy = pos[:, :2].mean(axis=0) if len(pos) else np.zeros(2)
            self.scene_center_m = np.array([*xy, 0.9])
        self.scene_center_m = np.asarray(self.scene_center_m, float)
        if self.extent_m is None:
            lo = (pos.min(axis=0) if len(pos) else np.zeros(3)) - 10.0
            hi = (pos.max(axis=0) if len(pos) else np.zeros(3)) + 10.0
            self.extent_m = np.array([lo[0], hi[0], lo[1], hi[1]])
        self.extent_m = np.asarray(self.extent_m, float)
        e = self.extent_m
        if e.shape != (4,) or e[1] <= e[0] or e[3] <= e[2]:
            raise ValueError("extent_m must be (xmin, xmax, ymin, ymax) with xmax > xmin, ymax > ymin")


@dataclass
class PlanningProblem:
    """One cycle's inputs: time, cameras (only those currently reporting), ROI estimates, states."""

    t_s: float
    cameras: list[PtzCamera]
    rois: list[ROIEstimate]
    camera_states: dict[str, CameraState] = field(default_factory=dict)
    occluders: Occluders = field(default_factory=Occluders)
    scene_center_m: np.ndarray = field(default_factory=lambda: np.zeros(3))


class Policy(ABC):
    """A camera-network policy; stateful across cycles (``reset`` forgets).

    Built for a site with a planner configuration and a seed; its own options are keyword arguments
    that reach ``setup`` (each policy declares them there), then ``reset`` starts a run.
    """

    name = "policy"

    def __init__(
        self, config: PlannerConfig | None = None, site: Site | None = None, seed: int = 0, **options: Any
    ) -> None:
        self.config = config or PlannerConfig()
        self.site = site or Site([])
        self.seed = int(seed)
        self.cameras = list(self.site.cameras)
        self.camera_ids = [c.camera_id for c in self.cameras]
        self.last_commanded: dict[str, np.ndarray] = {}
        self.setup(**options)
        self.reset()

    def setup(self) -> None:  # noqa: B027 - a hook: most policies have options, some none
        """Take the policy's own options (none here); called once, before the first ``reset``."""

    def reset(self) -> None:
        """Forget every decision (a new run)."""
        self.last_commanded = {}

    def configure(self, config: PlannerConfig) -> None:
        """Plan with these tunables from the next cycle on, keeping the decisions made so far (a
        parameter set at run time); a policy that derives state from the configuration updates it."""
        self.config = config

    def release(self, camera_id: str) -> None:
        """Forget the decisions for one camera (the planner pre-empted its transition,
        ptz_control.camera_watch): it is planned afresh from its reported state and re-commanded."""
        self.last_commanded.pop(camera_id, None)

    @abstractmethod
    def plan(self, problem: PlanningProblem) -> PlanResult:
        """Plan one cycle: the cameras' plans, the commands whose transition starts now, the metric."""

    def new_commands(self, plans: dict[str, CameraPlan]) -> dict[str, Step]:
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
