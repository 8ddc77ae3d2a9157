"""ROS-free closed loop of a policy on a scenario (for evaluations and benchmarks).

ROI estimates each cycle: the ground-truth position and velocity (ptz_core.scenario) with a
covariance carried by a per-target Kalman filter using the shared ptz_core.kalman code: predict
over the cycle, then the zero-innovation update (Eq. 29-31) by every camera that was dwelling at its
executed setting with the target in its frustum and unoccluded (same ms and R as the metric), and
the GPS fix at its rate.  This isolates the planner from tracker noise: the planner sees what the
tracker's covariance would be under the cameras it commanded.  The cameras execute the plan: at
each tick a camera has the setting and capture flag of its plan's timeline.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np

from ptz_control import api
from ptz_control.ilie_welch import camera_terms
from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.model import CameraState, Occluders, PlannerConfig, PlanResult, ROIEstimate, setting_tuple
from ptz_core import kalman
from ptz_core.camera import PtzCamera
from ptz_core.scenario import Scenario


@dataclass
class LoopRecord:
    t_s: float
    result: PlanResult
    shadow: dict[str, PlanResult] = field(default_factory=dict)  # other modes on the same inputs


def run_loop(
    scenario: Scenario,
    planner: api.Planner,
    n_cycles: int | None = None,
    shadow_modes: tuple[str, ...] = (),
    init_sigma_m: float = 1.0,
    t0_s: float = 0.0,
) -> list[LoopRecord]:
    """Run the closed loop for n_cycles (default: the scenario's duration / dt)."""
    cfg = planner.config
    dt = cfg.dt_s
    n_cycles = int(scenario.duration_s / dt) if n_cycles is None else n_cycles
    model = cfg.motion
    gps = {g.target_id: g for g in scenario.gps_units}
    P_of: dict[str, np.ndarray] = {}
    cams = planner.cameras
    ids = [c.camera_id for c in cams]
    states: dict[str, CameraState] = {}
    for spec in scenario.cameras:
        p, t, z = spec.initial_ptz
        states[spec.id] = CameraState(spec.id, float(p), float(t), float(z))
    executed: dict[str, tuple[np.ndarray, bool]] = {c: (states[c].setting, True) for c in ids}
    records = []
    for k in range(n_cycles):
        t_s = t0_s + k * dt
        tid, pos, vel = scenario.target_states(t_s)
        # covariance of each present target after the last cycle's measurements
        rois = []
        if tid:
            x = model.initial_state(pos, vel)
            Ps = []
            for t in tid:
                if t not in P_of:
                    P_of[t] = model.initial_covariance(np.eye(3) * init_sigma_m**2, velocity_sigma_m_s=1.0)
                Ps.append(P_of[t])
            for i, t in enumerate(tid):
                g = gps.get(t)
                period = max(1, round(1.0 / (g.rate_hz * dt))) if g is not None and g.rate_hz > 0 else 0
                rois.append(
                    ROIEstimate(
                        t,
                        x[i],
                        Ps[i],
                        gps_period_steps=period,
                        gps_sigma_m=g.noise_std_m if g is not None else 3.0,
                        gps_vertical_sigma_m=g.vertical_noise_std_m if g is not None else None,
                    )
                )
        shadows: dict[str, PlanResult] = {}
        for mode in shadow_modes:
            shadow = copy.deepcopy(planner)
            shadow.policy.config = shadow.config = cfg.with_(search_mode=mode)
            shadows[mode] = shadow.step(t_s, rois, states)
        res = planner.step(t_s, rois, states)
        records.append(LoopRecord(t_s, res, shadows))
        # execute tick 1 of the plans; propagate the targets' covariances to the next cycle
        nxt = {}
        for c in ids:
            hold = states[c].setting
            S, cap = res.plans[c].timeline(1, hold)
            nxt[c] = (S[0], bool(cap[0]))
            goal_step = res.plans[c].step_at(1)
            goal = setting_tuple(goal_step.setting if goal_step is not None else S[0])
            states[c] = CameraState(c, *setting_tuple(S[0]), transitioning=not cap[0], goal=goal)
        executed = nxt
        if tid:
            _propagate(cams, planner.occluders, cfg, rois, executed, P_of)
    return records


def _propagate(cams: list[PtzCamera], occluders: Occluders, cfg: PlannerConfig, rois: list[ROIEstimate],
               executed: dict[str, tuple[np.ndarray, bool]], P_of: dict[str, np.ndarray]) -> None:
    """One cycle of the per-target covariance filter under the executed camera settings (Eq. 16, 31)."""
    one = cfg.with_(horizon_steps=1)
    ctx = PlanningContext(cams, rois, one, occluders)
    ids = [c.camera_id for c in cams]
    S = np.array([[executed[c][0]] for c in ids])[None]  # (1, C, 1, 3)
    cap = np.array([[executed[c][1]] for c in ids])[None]  # (1, C, 1)
    n = one.motion.state_dim
    P = ctx.P0[:, None].repeat(2, axis=1)[None]  # (1, R, 2, n, n)
    _, P = kalman.predict(np.zeros(n), P, ctx.F, ctx.Q)
    R_pix = ctx.r_px2[..., 1:, None, None] * np.eye(2)  # (C, R, 2, 1, 2, 2)
    for j in range(len(ids)):
        J, ms = camera_terms.measurement_terms(ctx, np.arange(len(rois)), j, S[:, j], cap[:, j])
        if not ms.any():
            continue
        Hs = np.zeros((*J.shape[:-1], n))
        Hs[..., one.motion.position_index] = J
        P = kalman.update_covariance(P, Hs[:, 0], R_pix[j][:, :, 0], success_prob=ms[:, 0])  # Eq. 31
    g = ctx.gps_mask[:, 0]
    if g.any():
        Hg = one.motion.H_from_position(np.eye(3))
        Rg = ctx.gps_sigma3_m[g][:, :, None] ** 2 * np.eye(3)
        P[:, g] = kalman.update_covariance(P[:, g], Hg, Rg[None, :, None])
    # the person's state: keep the better-observed cube's covariance (both cubes share the state)
    score = np.trace(P[0][..., :3, :3], axis1=-2, axis2=-1)  # (R, 2)
    best = np.argmin(score, axis=1)
    for i, r in enumerate(rois):
        P_of[r.id] = P[0, i, best[i]]


@dataclass
class ModeAgreement:
    """How often one search mode picked exhaustive's plan (Ilie & Welch 2012 section 6.1.2, Fig. 10)
    over the cycles where exhaustive was tractable (it did not fall back or run out of budget)."""

    mode: str
    cycles: int  # cycles of the loop
    tractable: int  # cycles compared
    same: int  # cycles within tol_m of exhaustive's objective
    mean_difference_m: float  # mean objective difference (mode - exhaustive) where they differ
    median_difference_m: float
    relative_difference: float  # mean of that difference / exhaustive's objective
    same_network: int  # the same test on the network metric (every camera counts for every ROI)
    mean_network_difference_m: float

    @property
    def share(self) -> float:
        return self.same / self.tractable if self.tractable else float("nan")


def exhaustive_tractable(rec: LoopRecord) -> bool:
    """Did the exhaustive shadow really search exhaustively (no fallback to a cheaper mode, no budget
    cut)?  Only such cycles are compared, as the paper left out its intractable ones."""
    ex = rec.shadow["exhaustive"]
    return ex.mode_used == "exhaustive" and not ex.budget_fallback


def mode_agreement(records: list[LoopRecord], mode: str, tol_m: float = 1e-3) -> ModeAgreement:
    """Agreement of ``mode`` (the loop's own mode, or a shadow mode) with the exhaustive shadow.

    A cycle counts as the same plan when the objectives (Metric(A, P), what the search minimises)
    are within ``tol_m``: exhaustive's plan or one as good to 1 mm."""
    tract = [r for r in records if exhaustive_tractable(r)]

    def res(r: LoopRecord) -> PlanResult:
        return r.shadow.get(mode, r.result)

    ex_obj = np.array([r.shadow["exhaustive"].objective for r in tract])
    d = np.array([res(r).objective for r in tract]) - ex_obj
    same = np.abs(d) <= tol_m
    dn = np.array([res(r).metric - r.shadow["exhaustive"].metric for r in tract])
    same_n = np.abs(dn) <= tol_m
    diff = d[~same]
    return ModeAgreement(
        mode,
        len(records),
        len(tract),
        int(same.sum()),
        float(diff.mean()) if diff.size else 0.0,
        float(np.median(diff)) if diff.size else 0.0,
        float((diff / ex_obj[~same]).mean()) if diff.size else 0.0,
        int(same_n.sum()),
        float(np.abs(dn[~same_n]).mean()) if (~same_n).any() else 0.0,
    )
