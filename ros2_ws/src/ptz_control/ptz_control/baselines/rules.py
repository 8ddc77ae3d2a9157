"""Rule-based baselines of Sommerlade & Reid 2010 (section VII, Fig. 5), and the uniform policy interface
of the issue-7 policies (PSS, MI, potential game, rules).

Uniform interface (``SettingsPolicy``): built once per run with the network's cameras, the static
occluders and the ground extent, then called once per planning cycle::

    policy = make_policy("mi_2010", cameras, occluders=occ, extent_m=(xmin, xmax, ymin, ymax), dt_s=1.0)
    result = policy.plan(t_s, rois, states)   # -> ptz_control.model.PlanResult

``rois`` are the tracker's estimates (``ROIEstimate``: id, x (6,), P (6, 6)), ``states`` the cameras'
reported settings (``CameraState``).  The result holds one single-step ``CameraPlan`` per camera
(transition from tick 0, dwell from tick 1 to ``dwell_steps + 1``), the policy's objective value in
``metric`` and its name in ``policy``; ``policy.settings(result)`` gives the (C, 3) setting array.

Baselines (per camera, no coordination, as in the paper):
- ``scan``: cycle through pan/tilt set points covering the ground at a fixed zoom, a fixed dwell each;
- ``fcfs``: scan at zoom 2 and, when targets are known, zoom onto the first-come (longest-waiting)
  target for a fixed dwell, then serve the next in arrival order;
- ``random``: the same, choosing a random target.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import numpy as np

from ptz_control.context import Occluders
from ptz_control.model import (
    PURPOSE_CAPTURE,
    PURPOSE_SURVEY,
    CameraPlan,
    CameraState,
    PlanResult,
    ROIEstimate,
    Step,
)
from ptz_control.settings import compute_settings
from ptz_core import surrogate
from ptz_core.camera import PtzCamera

# ----------------------------------------------------------------------------- interface


class SettingsPolicy:
    """Base of the issue-7 policies: one PTZ setting per camera per cycle (see module docstring)."""

    name: ClassVar[str] = "base"

    def __init__(
        self,
        cameras: Sequence[PtzCamera],
        *,
        occluders: Occluders | None = None,
        extent_m: Sequence[float] | None = None,
        dt_s: float = 1.0,
        ground_z_m: float = 0.0,
        seed: int = 0,
        dwell_steps: int = 1,
    ) -> None:
        self.cameras = list(cameras)
        self.camera_ids = [c.camera_id for c in self.cameras]
        self.occluders = occluders or Occluders()
        if extent_m is None:
            pos = np.array([c.position_m for c in self.cameras]).reshape(-1, 3)
            lo, hi = pos.min(axis=0) - 10.0, pos.max(axis=0) + 10.0
            extent_m = (lo[0], hi[0], lo[1], hi[1])
        self.extent_m = np.asarray(extent_m, float)
        if (
            self.extent_m.shape != (4,)
            or self.extent_m[1] <= self.extent_m[0]
            or self.extent_m[3] <= self.extent_m[2]
        ):
            raise ValueError("extent_m must be (xmin, xmax, ymin, ymax) with xmax > xmin, ymax > ymin")
        if dt_s <= 0:
            raise ValueError("dt_s must be > 0")
        self.dt_s = float(dt_s)
        self.ground_z_m = float(ground_z_m)
        self.seed = int(seed)
        self.dwell_steps = int(dwell_steps)
        self.reset()

    def reset(self) -> None:
        """Forget all state (new run)."""
        self.rng = np.random.default_rng(self.seed)

    # subclasses implement this: settings (C, 3) and the objective value
    def decide(
        self, t_s: float, rois: Sequence[ROIEstimate], current: np.ndarray
    ) -> tuple[np.ndarray, float]:
        raise NotImplementedError

    def plan(
        self, t_s: float, rois: Sequence[ROIEstimate], states: Sequence[CameraState] | None = None
    ) -> PlanResult:
        """One planning cycle -> PlanResult with one single-step plan per camera."""
        current = self.current_settings(states)
        settings, value = self.decide(float(t_s), list(rois), current)
        plans = {}
        for k, cid in enumerate(self.camera_ids):
            p, t, z = (float(v) for v in settings[k])
            purpose = PURPOSE_CAPTURE if rois else PURPOSE_SURVEY
            plans[cid] = CameraPlan(cid, None, (Step(0, 1, 1 + self.dwell_steps, p, t, z, None, purpose),))
        return PlanResult(t_s=float(t_s), plans=plans, agencies=[], metric=float(value), policy=self.name)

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


_REGISTRY: dict[str, Callable[..., SettingsPolicy]] = {}


def register(name: str, factory: Callable[..., SettingsPolicy]) -> None:
    """Add a policy factory (called as factory(cameras, **kwargs)) under a name."""
    _REGISTRY[name] = factory


def available_policies() -> list[str]:
    """Names of the registered issue-7 policies (importing their modules registers them)."""
    _load_all()
    return sorted(_REGISTRY)


def make_policy(name: str, cameras: Sequence[PtzCamera], **kwargs: Any) -> SettingsPolicy:
    """Build a registered policy by name."""
    _load_all()
    if name not in _REGISTRY:
        raise KeyError(f"unknown policy '{name}': known {sorted(_REGISTRY)}")
    policy = _REGISTRY[name](cameras, **kwargs)
    policy.name = name  # the registered name (variants share a class)
    return policy


def _load_all() -> None:
    import ptz_control.mi_policy
    import ptz_control.potential_game
    import ptz_control.pss  # noqa: F401


# ----------------------------------------------------------------------------- shared geometry


def zoom_onto_person(cam: PtzCamera, position_m: np.ndarray, margin: float = 0.3) -> np.ndarray:
    """(3,) setting that frames a person (both surrogate cubes, Algorithm 8 of the planner) with a margin."""
    top, bottom = surrogate.top_bottom_points_m(np.asarray(position_m, float))
    p, t, z, _ = compute_settings(cam, np.stack([top, bottom]), margin=margin)
    return np.array([p, t, z])


def look_at_setting(cam: PtzCamera, point_m: np.ndarray, zoom: float) -> np.ndarray:
    """(3,) clipped setting putting a map point on the optical axis at a given zoom."""
    p, t = cam.look_at(point_m)
    return np.array(cam.clip_setting(p, t, zoom), dtype=float)


def ground_grid(extent_m: np.ndarray, cell_m: float, z_m: float) -> np.ndarray:
    """Centres (G, 3) of square ground cells of side cell_m over the extent, at height z_m."""
    xs = np.arange(extent_m[0] + cell_m / 2, extent_m[1], cell_m)
    ys = np.arange(extent_m[2] + cell_m / 2, extent_m[3], cell_m)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    return np.stack([X.ravel(), Y.ravel(), np.full(X.size, z_m)], axis=-1)


def scan_setpoints(
    cam: PtzCamera, extent_m: np.ndarray, zoom: float, ground_z_m: float = 0.0, max_range_m: float = 80.0
) -> np.ndarray:
    """Scan pattern (K, 3) of one camera at a fixed zoom: look-at points on a ground grid whose spacing is
    the view's ground footprint, reachable and in range, ordered by pan then tilt (boustrophedon)."""
    hfov = float(cam.hfov_rad(zoom))
    # footprint at a typical range: the extent's centre distance
    centre = np.array([(extent_m[0] + extent_m[1]) / 2, (extent_m[2] + extent_m[3]) / 2, ground_z_m])
    rng_m = max(np.linalg.norm(centre - cam.position_m), 3.0)
    spacing = max(2.0 * rng_m * np.tan(hfov / 2.0) * 0.8, 1.0)
    pts = ground_grid(extent_m, spacing, ground_z_m + 0.9)
    d = np.linalg.norm(pts - cam.position_m, axis=-1)
    pts = pts[(d <= max_range_m) & (d > 1.0)]
    if pts.shape[0] == 0:
        return np.array([[0.0, 0.0, zoom]])
    pan, tilt = cam.look_at(pts)
    ok = cam.within_limits(pan, tilt, zoom)
    if not ok.any():
        ok[:] = True
    pan, tilt = pan[ok], tilt[ok]
    # boustrophedon over pan bins
    bins = np.round(pan / max(hfov * 0.8, 1e-3)).astype(int)
    order = np.lexsort((np.where(bins % 2 == 0, tilt, -tilt), bins))
    sp = np.stack([pan[order], tilt[order], np.full(order.size, zoom)], axis=-1)
    # drop near-duplicates
    keep = [0]
    for i in range(1, sp.shape[0]):
        if np.max(np.abs(sp[i, :2] - sp[keep[-1], :2])) > 0.05:
            keep.append(i)
    return np.array([cam.clip_setting(*s) for s in sp[keep]], dtype=float)


def reachable(cam: PtzCamera, positions_m: np.ndarray, max_range_m: float) -> np.ndarray:
    """(M,) bool: the camera can point at the position (pan/tilt limits) and it is within range."""
    pos = np.asarray(positions_m, float).reshape(-1, 3)
    if pos.shape[0] == 0:
        return np.zeros(0, bool)
    pan, tilt = cam.look_at(pos)
    d = np.linalg.norm(pos - cam.position_m, axis=-1)
    return cam.within_limits(pan, tilt, cam.zoom_limits[0]) & (d <= max_range_m)


# ----------------------------------------------------------------------------- baselines


class ScanPolicy(SettingsPolicy):
    """Independent scanning at a fixed zoom (the paper's scan@z): each camera steps through its scan
    pattern, ``scan_dwell_steps`` cycles per set point."""

    name = "scan"

    def __init__(
        self,
        cameras: Sequence[PtzCamera],
        *,
        zoom: float = 2.0,
        scan_dwell_steps: int = 1,
        max_range_m: float = 80.0,
        **kw: Any,
    ) -> None:
        self.zoom = float(zoom)
        self.scan_dwell_steps = max(int(scan_dwell_steps), 1)
        self.max_range_m = float(max_range_m)
        super().__init__(cameras, **kw)
        self.patterns = [
            scan_setpoints(
                c, self.extent_m, float(np.clip(self.zoom, *c.zoom_limits)), self.ground_z_m, self.max_range_m
            )
            for c in self.cameras
        ]

    def reset(self) -> None:
        super().reset()
        self.cycle = 0

    def scan_setting(self, k: int, step: int) -> np.ndarray:
        pat = self.patterns[k]
        # cameras start at different phases so they do not scan in lock step
        return pat[
            (step // self.scan_dwell_steps + k * max(len(pat) // max(len(self.cameras), 1), 1)) % len(pat)
        ]

    def decide(
        self, t_s: float, rois: Sequence[ROIEstimate], current: np.ndarray
    ) -> tuple[np.ndarray, float]:
        out = np.array([self.scan_setting(k, self.cycle) for k in range(len(self.cameras))])
        self.cycle += 1
        return out, 0.0


class TargetSelectionPolicy(ScanPolicy):
    """Scan at zoom 2; when targets are known, zoom onto one for a fixed dwell (fcfs@2 / random@2).

    rule "fcfs": the reachable target waiting longest since it was first seen or last served;
    rule "random": a uniformly random reachable target.  Each camera decides alone.
    """

    name = "fcfs"

    def __init__(
        self,
        cameras: Sequence[PtzCamera],
        *,
        rule: str = "fcfs",
        target_dwell_steps: int = 3,
        zoom: float = 2.0,
        **kw: Any,
    ) -> None:
        if rule not in ("fcfs", "random"):
            raise ValueError("rule must be 'fcfs' or 'random'")
        self.rule = rule
        self.target_dwell_steps = max(int(target_dwell_steps), 1)
        super().__init__(cameras, zoom=zoom, **kw)
        self.name = rule  # type: ignore[misc]

    def reset(self) -> None:
        super().reset()
        self.first_seen: dict[str, float] = {}
        self.last_served: dict[str, float] = {}
        self.busy: list[tuple[str, int] | None] = [None] * len(self.cameras)  # (target id, cycles left)
        self.scan_step = [0] * len(self.cameras)

    def decide(
        self, t_s: float, rois: Sequence[ROIEstimate], current: np.ndarray
    ) -> tuple[np.ndarray, float]:
        for r in rois:
            self.first_seen.setdefault(r.id, t_s)
        by_id = {r.id: r for r in rois}
        out = np.empty((len(self.cameras), 3))
        taken: set[str] = set()
        for k, cam in enumerate(self.cameras):
            job = self.busy[k]
            if job is not None and (job[0] not in by_id or job[1] <= 0):
                job = None
            if job is None and rois:
                ids = [r.id for r in rois if r.id not in taken]
                pos = np.array([by_id[i].x[:3] for i in ids]).reshape(-1, 3)
                ok = reachable(cam, pos, self.max_range_m)
                cands = [i for i, o in zip(ids, ok, strict=True) if o]
                if cands:
                    if self.rule == "fcfs":
                        tid = min(cands, key=lambda i: (self.last_served.get(i, self.first_seen[i]), i))
                    else:
                        tid = cands[int(self.rng.integers(len(cands)))]
                    job = (tid, self.target_dwell_steps)
                    self.last_served[tid] = t_s
            if job is None:
                out[k] = self.scan_setting(k, self.scan_step[k])
                self.scan_step[k] += 1
                self.busy[k] = None
            else:
                out[k] = zoom_onto_person(cam, by_id[job[0]].x[:3])
                taken.add(job[0])
                self.busy[k] = (job[0], job[1] - 1)
                if job[1] - 1 <= 0:
                    self.last_served[job[0]] = t_s
        return out, 0.0


register("scan", ScanPolicy)
register("fcfs", lambda cams, **kw: TargetSelectionPolicy(cams, rule="fcfs", **kw))
register("random_target", lambda cams, **kw: TargetSelectionPolicy(cams, rule="random", **kw))


# ----------------------------------------------------------------------------- planner registry


def _planner_adapter_class():
    from ptz_control import policies as planner_policies

    class PlannerPolicyAdapter(planner_policies.Policy):
        """An issue-7 policy behind the planner's ``Policy.plan(PlanningProblem)`` interface.

        The inner policy is (re)built when the set of reporting cameras changes; entry-zone (static)
        ROIs are left out (the MI policy explores the ground grid itself).
        """

        policy_name = "issue7"

        def __init__(self, config=None, **kw: Any) -> None:
            super().__init__(config)
            self.kw = kw
            self._inner: SettingsPolicy | None = None
            self._ids: list[str] | None = None
            self.name = self.policy_name

        def reset(self) -> None:
            super().reset()
            self._inner = None

        def plan(self, problem):
            ids = [c.camera_id for c in problem.cameras]
            if self._inner is None or ids != self._ids:
                self._inner = make_policy(
                    self.policy_name,
                    problem.cameras,
                    occluders=problem.occluders,
                    dt_s=self.config.dt_s,
                    **self.kw,
                )
                self._ids = ids
            rois = [r for r in problem.rois if not r.static]
            res = self._inner.plan(problem.t_s, rois, list(problem.camera_states.values()))
            res.policy = self.policy_name
            return res

    return planner_policies, PlannerPolicyAdapter


def register_with_planner() -> list[str]:
    """Add every issue-7 policy to the planner's registry (ptz_control.policies.POLICIES) under its name,
    so ``policies.make_policy(name, config, **kw)`` and the planner node's ``policy`` parameter find it.
    Returns the names added."""
    planner_policies, base = _planner_adapter_class()
    added = []
    for name in available_policies():
        if name in planner_policies.POLICIES:
            continue
        planner_policies.POLICIES[name] = type(f"Adapter_{name}", (base,), {"policy_name": name})
        added.append(name)
    return added
