"""A small scripted closed loop for behaviour tests: ROI estimates from scripted trajectories."""

from __future__ import annotations

from ptz_control import api
from ptz_control.model import CameraState


def run(planner: api.Planner, script, n_cycles: int, sigma_m: float = 0.5, gps_period_steps: int = 1):
    """script(t_s) -> list of (id, position (3,), velocity (3,), importance). Returns the results and
    the executed (setting, capturing) per camera per cycle."""
    states: dict[str, CameraState] = {}
    results, executed = [], []
    for k in range(n_cycles):
        t = float(k)
        rois = [
            api.make_roi(
                i, p, v, sigma_m=sigma_m, importance=u, gps_period_steps=gps_period_steps, gps_sigma_m=1.5
            )
            for i, p, v, u in script(t)
        ]
        res = planner.step(t, rois, states)
        results.append(res)
        ex = {}
        for c in planner.cameras:
            cid = c.camera_id
            hold = states[cid].setting if cid in states else res.plans[cid].steps[0].setting
            S, cap = res.plans[cid].timeline(1, hold)
            ex[cid] = (S[0], bool(cap[0]))
            states[cid] = CameraState(cid, *map(float, S[0]), transitioning=not cap[0])
        executed.append(ex)
    return results, executed


def agency_of(result, roi_id: str) -> str | None:
    for a in result.agencies:
        if roi_id in a.members:
            return a.id
    return None
