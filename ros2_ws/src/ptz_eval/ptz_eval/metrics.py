"""Metrics of one run, read from its RunLog (ROS-free).

- Ilie-Welch metric over time (2012, Eq. 32): see ``ilie_welch_series`` (realised metric of the
  tracker's estimates under the settings the cameras actually executed, through the planner's own
  metric code ptz_control.ilie_welch.metric.evaluate) and ``reported_metric_series`` (what the policy reported
  on /plan; its meaning depends on the policy's objective).
- Tracking: MOTA / MOTP / IDSW / FP / FN with py-motmetrics and position RMSE of matched pairs, on
  a regular evaluation grid (tracks extrapolated from the latest tracker output, ground truth
  interpolated), matching threshold ``max_distance_m``.
- Coverage: share of target-seconds seen by >= 2 cameras, from ground-truth visible_from and from
  the detection log.
- Sommerlade, Reid et al. 2010, section VII: resolution (average increase in observed area over the
  unzoomed case, over every target in every frame), latency (time to first detect a new target) and
  fragmentation (observed segments per target: how often a target was out of view of all cameras
  and then reacquired).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ptz_control.ilie_welch.context import PlanningContext
from ptz_control.ilie_welch.metric import evaluate
from ptz_control.model import Occluders, PlannerConfig, ROIEstimate
from ptz_core.scenario import Scenario
from ptz_eval.mot import MotScorer
from ptz_eval.runlog import (
    MODE_FAULT,
    MODE_TRANSITIONING,
    STATUS_COASTING,
    STATUS_CONFIRMED,
    RunLog,
)


@dataclass(frozen=True)
class EvalParams:
    """Evaluation settings (all metrics)."""

    # MOT matching threshold (Euclidean, 3D, between the target's centre at half height and the track's
    # position): 2 m, the same as the tracker's own evaluation (ptz_eval.tracker_eval), so that the two
    # agree on the same camera settings; GPS-only tracks carry 1.5 m / 3 m (horizontal / vertical) noise.
    max_distance_m: float = 2.0
    eval_period_s: float = 0.2  # MOT grid period
    max_track_age_s: float = 1.0  # tracker output older than this at a grid time: no tracks there
    track_statuses: tuple[int, ...] = (STATUS_CONFIRMED, STATUS_COASTING)
    seen_hold_s: float = 0.5  # a detection makes its target "seen" for this long (fragmentation, coverage)
    metric_horizon_steps: int = 1  # horizon of the realised Ilie-Welch metric (cycles)
    # > 0: also the realised metric over this many cycles of executed settings (the planner's horizon,
    # horizon_steps; the suite's second definition) and its ratio to the policy's predicted metric
    plan_horizon_steps: int = 0
    metric_dt_s: float = 1.0  # cycle of the realised metric


# ----------------------------------------------------------------------------------------------
# Ground truth and tracks on a time grid
# ----------------------------------------------------------------------------------------------
def gt_period_s(log: RunLog) -> float:
    """Median spacing of the ground-truth instants (s); 0.1 when unknown."""
    t = np.unique(log.gt_t_s)
    return float(np.median(np.diff(t))) if t.size > 1 else 0.1


def gt_on_grid(log: RunLog, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ground truth interpolated at times t_s (K,).

    Returns (present (K, M) bool, positions (K, M, 3) m) for the M = len(target_ids) targets;
    a target is present between its first and last sample, except across sampling gaps longer
    than 2.5 ground-truth periods (it left the scene).
    """
    t_s = np.asarray(t_s, dtype=float)
    M = len(log.meta["target_ids"])
    present = np.zeros((t_s.size, M), dtype=bool)
    pos = np.full((t_s.size, M, 3), np.nan)
    max_gap = 2.5 * gt_period_s(log)
    tg = log.gt_t_s[log.gt_row]
    for m in range(M):
        sel = np.flatnonzero(log.gt_target == m)
        if sel.size == 0:
            continue
        order = np.argsort(tg[sel], kind="stable")
        ts, ps = tg[sel][order], log.gt_pos_m[sel][order]
        j = np.searchsorted(ts, t_s, side="right")
        lo = np.clip(j - 1, 0, ts.size - 1)
        hi = np.clip(j, 0, ts.size - 1)
        inside = (t_s >= ts[0] - 1e-9) & (t_s <= ts[-1] + 1e-9)
        gap_ok = (ts[hi] - ts[lo]) <= max_gap
        ok = inside & gap_ok
        present[:, m] = ok
        for ax in range(3):
            pos[ok, m, ax] = np.interp(t_s[ok], ts, ps[:, ax])
    return present, pos


def tracks_on_grid(log: RunLog, t_s: float, params: EvalParams) -> tuple[np.ndarray, np.ndarray]:
    """Tracks (of the wanted statuses) at time t_s from the latest tracker output at or before it.

    Returns (track indices (N,), positions (N, 3) m extrapolated at constant velocity to t_s).
    """
    k = int(np.searchsorted(log.trk_t_s, t_s + 1e-9, side="right")) - 1
    if k < 0 or t_s - log.trk_t_s[k] > params.max_track_age_s:
        return np.zeros(0, dtype=int), np.zeros((0, 3))
    rows = log.tracks_at(k)
    rows = rows[np.isin(log.trk_status[rows], params.track_statuses)]
    dt = t_s - log.trk_t_s[k]
    return log.trk_track[rows], log.trk_pos_m[rows] + dt * log.trk_vel_m_s[rows]


def eval_grid(log: RunLog, period_s: float) -> np.ndarray:
    """Regular evaluation times over the ground truth's span."""
    if log.gt_t_s.size == 0:
        return np.zeros(0)
    t0, t1 = float(log.gt_t_s.min()), float(log.gt_t_s.max())
    n = int(np.floor((t1 - t0) / period_s + 1e-9)) + 1
    return t0 + period_s * np.arange(n)


# ----------------------------------------------------------------------------------------------
# MOT metrics and RMSE
# ----------------------------------------------------------------------------------------------
def mot_metrics(log: RunLog, params: EvalParams = EvalParams(),
                target_order: Sequence[str] | None = None) -> dict[str, float]:
    """CLEAR-MOT metrics (ptz_eval.mot) of the tracks against ground truth on the evaluation grid, and the
    RMSE of matched track positions (sqrt(mean squared matched distance), m); the ids are the targets'
    and tracks' indices in the log. Metrics undefined without ground truth (or matches) are NaN.

    target_order (summarize: the scenario's targets): the order the targets are scored in, whatever the
    log's numbering (a bag numbers them by first appearance); MOTP and RMSE sum the matched distances in
    it, so the same run scores the same to the last bit."""
    grid = eval_grid(log, params.eval_period_s)
    present, gpos = gt_on_grid(log, grid)
    scorer = MotScorer(params.max_distance_m)
    ids = log.target_ids
    rank = {t: i for i, t in enumerate(target_order or ())}
    order = np.array(sorted(range(len(ids)), key=lambda i: (rank.get(ids[i], len(rank)), i)), dtype=int)
    for k, t in enumerate(grid):
        oids = order[present[k, order]] if order.size else np.flatnonzero(present[k])
        hids, hpos = tracks_on_grid(log, float(t), params)
        scorer.add_frame(oids.tolist(), gpos[k, oids], hids.tolist(), hpos)
    s = scorer.score(extra_metrics=("num_fragmentations", "idf1"))
    n_obj = s.num_objects
    matched = s.matched_distances_m
    return {
        "mota": s.mota if n_obj else float("nan"),
        "motp_m": s.motp_m if matched.size else float("nan"),
        "idsw": s.idsw,
        "fp": s.fp,
        "fn": s.fn,
        "num_objects": n_obj,
        "num_matches": s.num_matches,
        "track_fragmentations": int(s.summary["num_fragmentations"]),
        "idf1": s.summary["idf1"] if n_obj else float("nan"),
        "rmse_m": s.rmse_m,
        "eval_frames": int(grid.size),
    }


# ----------------------------------------------------------------------------------------------
# Coverage
# ----------------------------------------------------------------------------------------------
def _gt_weights(log: RunLog) -> np.ndarray:
    """Duration (s) each ground-truth row stands for: the spacing to the next instant (last: median)."""
    t = log.gt_t_s
    if t.size == 0:
        return np.zeros(0)
    order = np.argsort(t, kind="stable")
    dt = np.empty_like(t)
    d = np.diff(t[order])
    dt[order] = np.append(d, np.median(d) if d.size else 1.0)
    return dt[log.gt_row]


def detection_counts_at_gt(log: RunLog, hold_s: float) -> np.ndarray:
    """Cameras that detected each ground-truth row's target within (t - hold_s, t]: (N, C) bool."""
    N, C = log.gt_row.size, log.n_cameras
    out = np.zeros((N, C), dtype=bool)
    if N == 0 or log.det_frame.size == 0:
        return out
    t_row = log.gt_t_s[log.gt_row]
    det_t = log.fr_t_s[log.det_frame]
    det_c = log.fr_cam[log.det_frame]
    for m in np.unique(log.gt_target):
        rows = np.flatnonzero(log.gt_target == m)
        sel = log.det_gt == m
        for c in range(C):
            ts = np.sort(det_t[sel & (det_c == c)])
            if ts.size == 0:
                continue
            # latest detection at or before t (with a little tolerance for float stamps)
            j = np.searchsorted(ts, t_row[rows] + 1e-6, side="right") - 1
            ok = j >= 0
            out[rows[ok], c] = (t_row[rows[ok]] - ts[j[ok]]) < hold_s
    return out


def coverage(log: RunLog, params: EvalParams = EvalParams()) -> dict[str, float]:
    """Share of target-seconds seen by >= 2 cameras (and >= 1), time-weighted over ground-truth rows.

    ``coverage2_gt`` / ``coverage1_gt``: from ground truth visible_from (in a camera's frustum,
    unoccluded, at its current setting); ``coverage2_det`` / ``coverage1_det``: from the detection
    log (a camera detected the target within the last ``seen_hold_s``).
    """
    w = _gt_weights(log)
    total = float(w.sum())
    if total <= 0:
        nan = float("nan")
        return {"coverage2_gt": nan, "coverage1_gt": nan, "coverage2_det": nan, "coverage1_det": nan,
                "target_seconds": 0.0}
    n_vis = log.gt_visible.sum(axis=1)
    n_det = detection_counts_at_gt(log, params.seen_hold_s).sum(axis=1)
    return {
        "coverage2_gt": float(w[n_vis >= 2].sum() / total),
        "coverage1_gt": float(w[n_vis >= 1].sum() / total),
        "coverage2_det": float(w[n_det >= 2].sum() / total),
        "coverage1_det": float(w[n_det >= 1].sum() / total),
        "target_seconds": total,
    }


# ----------------------------------------------------------------------------------------------
# Sommerlade et al. 2010, section VII
# ----------------------------------------------------------------------------------------------
def area_gain(hfov_rad: np.ndarray, max_hfov_rad: np.ndarray) -> np.ndarray:
    """Observed image area of a target relative to the unzoomed (widest) setting: (f(z) / f(1))^2.

    The focal length is (width/2) / tan(hfov/2), so the ratio is (tan(max_hfov/2) / tan(hfov/2))^2.
    """
    return (np.tan(0.5 * np.asarray(max_hfov_rad)) / np.tan(0.5 * np.asarray(hfov_rad))) ** 2


def resolution(log: RunLog) -> dict[str, float]:
    """Sommerlade (i): the average increase in resolution over all targets in every frame.

    For every camera frame and every target present at its exposure (ground truth), the target's
    observed area relative to the unzoomed case: area_gain of the frame's hfov when the frame
    detected it, 0 when not.  ``resolution`` is the mean over all (frame, present target) pairs;
    ``resolution_detected`` the mean over detections only.
    """
    F = log.fr_t_s.size
    if F == 0:
        return {"resolution": float("nan"), "resolution_detected": float("nan")}
    max_hfov = np.asarray(log.meta["max_hfov_rad"], dtype=float)[log.fr_cam]
    gain = area_gain(log.fr_hfov_rad, max_hfov)  # (F,)
    present, _ = gt_on_grid(log, log.fr_t_s)  # (F, M)
    M = present.shape[1]
    seen = np.zeros((F, M), dtype=bool)
    real = log.det_gt >= 0
    seen[log.det_frame[real], log.det_gt[real]] = True
    seen &= present
    n_pairs = int(present.sum())
    res = float((seen * gain[:, None]).sum() / n_pairs) if n_pairs else float("nan")
    res_det = float(gain[log.det_frame[real]].mean()) if real.any() else float("nan")
    return {"resolution": res, "resolution_detected": res_det}


def _target_spans(log: RunLog) -> dict[int, tuple[float, float]]:
    """First and last ground-truth time of each target."""
    tg = log.gt_t_s[log.gt_row]
    out = {}
    for m in np.unique(log.gt_target):
        t = tg[log.gt_target == m]
        out[int(m)] = (float(t.min()), float(t.max()))
    return out


def latency(log: RunLog) -> dict[str, float]:
    """Sommerlade (ii): average time from a target's appearance to its first detection (s).

    Targets never detected are left out of ``latency_s`` and counted in ``never_detected``;
    ``latency_censored_s`` counts them with their whole presence time.  ``track_latency_s``: time
    to the first confirmed track carrying the target's ground-truth id.
    """
    spans = _target_spans(log)
    det_t = log.fr_t_s[log.det_frame] if log.det_frame.size else np.zeros(0)
    lat, cens, trk_lat = [], [], []
    never = 0
    confirmed = log.trk_status == STATUS_CONFIRMED
    trk_t = log.trk_t_s[log.trk_row] if log.trk_row.size else np.zeros(0)
    for m, (t0, t1) in spans.items():
        ts = det_t[(log.det_gt == m) & (det_t >= t0 - 1e-6)]
        if ts.size:
            lat.append(float(ts.min() - t0))
            cens.append(lat[-1])
        else:
            never += 1
            cens.append(t1 - t0)
        tt = trk_t[confirmed & (log.trk_gt == m) & (trk_t >= t0 - 1e-6)]
        if tt.size:
            trk_lat.append(float(tt.min() - t0))
    nan = float("nan")
    return {
        "latency_s": float(np.mean(lat)) if lat else nan,
        "latency_censored_s": float(np.mean(cens)) if cens else nan,
        "never_detected": never,
        "track_latency_s": float(np.mean(trk_lat)) if trk_lat else nan,
    }


def count_segments(seen: np.ndarray) -> int:
    """Number of maximal runs of True in a 1-D boolean series."""
    s = np.asarray(seen, dtype=bool)
    if s.size == 0:
        return 0
    return int(s[0]) + int(np.count_nonzero(s[1:] & ~s[:-1]))


def fragmentation(log: RunLog, params: EvalParams = EvalParams()) -> dict[str, float]:
    """Sommerlade (iii): how often a target was out of view of all cameras and then reacquired.

    A target is seen at a ground-truth instant when some camera detected it within the last
    ``seen_hold_s``.  Per target, the number of observed segments over its presence;
    ``fragmentation`` is their mean over targets seen at least once (1 = never lost once found),
    ``reacquisitions`` the mean of (segments - 1).  The _gt variants use visible_from instead.
    """
    det = np.asarray(detection_counts_at_gt(log, params.seen_hold_s).any(axis=1))
    vis = np.asarray(log.gt_visible.any(axis=1))
    tg = log.gt_t_s[log.gt_row]
    out = {}
    for suffix, seen in (("", det), ("_gt", vis)):
        segs = []
        for m in np.unique(log.gt_target):
            rows = np.flatnonzero(log.gt_target == m)
            rows = rows[np.argsort(tg[rows], kind="stable")]
            n = count_segments(seen[rows])
            if n:
                segs.append(n)
        out["fragmentation" + suffix] = float(np.mean(segs)) if segs else float("nan")
        out["reacquisitions" + suffix] = float(np.mean(segs) - 1) if segs else float("nan")
    return out


# ----------------------------------------------------------------------------------------------
# Ilie-Welch metric over time
# ----------------------------------------------------------------------------------------------
def reported_metric_series(log: RunLog) -> tuple[np.ndarray, np.ndarray]:
    """The policy's own reported objective per cycle (NetworkPlan.metric): (t_s (P,), metric (P,))."""
    return log.plan_t_s.copy(), log.plan_metric.copy()


def executed_timeline(log: RunLog, t0_s: float, H: int, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """The settings the cameras actually had at ticks t0 + dt .. t0 + H dt (from their PtzState log).

    Returns (settings (C, H, 3), capture (C, H) bool): capture is False while a camera was
    transitioning (or before its first state / in fault).  Past the end of the log the last state holds.
    """
    ticks = t0_s + dt_s * np.arange(1, H + 1)
    st, mode = log.camera_setting_at(ticks)  # (H, C, 3), (H, C)
    capture = (mode != MODE_TRANSITIONING) & (mode != MODE_FAULT) & np.isfinite(st).all(axis=-1)
    st = np.where(np.isfinite(st), st, np.array([0.0, 0.0, 1.0]))
    return np.moveaxis(st, 0, 1), capture.T


def ilie_welch_series(log: RunLog, scenario: Scenario, params: EvalParams = EvalParams(),
                      planner_config: PlannerConfig | None = None) -> dict[str, np.ndarray]:
    """Realised Ilie-Welch metric (Eq. 32) at every planning cycle, through ptz_control.ilie_welch.metric.

    At each cycle time t (the logged plan times; a 1 s grid when there are none) the ROIs are the
    tracker's current estimates (latest output at or before t, of the evaluated statuses, state
    predicted to t); the camera plan is what the cameras actually executed over the next
    ``metric_horizon_steps`` cycles (settings and transitions from the PtzState log); the metric is
    ptz_control.ilie_welch.metric.evaluate on a PlanningContext of the scenario's cameras and occluders, with
    GPS of the tracked targets at the scenario's GPS rates.  Units: m (sum over ROIs, mean over
    time steps and model points: u_r = 1, v_t = 1/H, w_p = 1/2).

    Returns {"t_s": (P,), "metric": (P,), "per_target": (P,) metric / number of ROIs,
    "n_rois": (P,)}.
    """
    H = int(params.metric_horizon_steps)
    cfg = (planner_config or PlannerConfig()).with_(horizon_steps=H, dt_s=params.metric_dt_s)
    # the scenario's cameras that the log knows, and their columns in the log
    cams = [c.model for c in scenario.cameras if c.model.camera_id in log.camera_ids]
    order = [log.camera_ids.index(c.camera_id) for c in cams]
    occ = Occluders.from_boxes(scenario.occluders)
    gps_by_target = {g.target_id: g for g in getattr(scenario, "gps_units", [])}
    times = log.plan_t_s if log.plan_t_s.size else eval_grid(log, params.metric_dt_s)
    target_ids = log.target_ids
    out_m, out_n = np.zeros(times.size), np.zeros(times.size, dtype=int)
    F_cache: dict[float, np.ndarray] = {}
    for i, t in enumerate(times):
        k = int(np.searchsorted(log.trk_t_s, t + 1e-9, side="right")) - 1
        if k < 0:
            continue
        rows = log.tracks_at(k)
        rows = rows[np.isin(log.trk_status[rows], params.track_statuses)]
        if rows.size == 0:
            continue
        dt = float(t - log.trk_t_s[k])
        x = np.concatenate([log.trk_pos_m[rows], log.trk_vel_m_s[rows]], axis=1)
        P = log.trk_cov[rows]
        if dt > 1e-9:
            if dt not in F_cache:
                F_cache[dt] = cfg.motion.F(dt)
            F, Q = F_cache[dt], cfg.motion.Q(dt)
            x = x @ F.T
            P = F @ P @ F.T + Q
        rois = []
        for j, r in enumerate(rows):
            g = int(log.trk_gt[r])
            unit = gps_by_target.get(target_ids[g]) if g >= 0 else None
            period = 0
            if unit is not None and unit.rate_hz > 0:
                period = max(1, round(1.0 / (unit.rate_hz * cfg.dt_s)))
            rois.append(ROIEstimate(id=str(r), x=x[j], P=P[j], gps_period_steps=period,
                                    gps_sigma_m=float(unit.noise_std_m) if unit else 3.0))
        ctx = PlanningContext(cams, rois, cfg, occ)
        settings, capture = executed_timeline(log, float(t), H, cfg.dt_s)
        settings, capture = settings[order], capture[order]
        m = evaluate(ctx, np.arange(len(rois)), np.arange(len(order)), settings[None], capture[None])
        out_m[i] = float(m[0])
        out_n[i] = len(rois)
    per = np.where(out_n > 0, out_m / np.maximum(out_n, 1), np.nan)
    return {"t_s": np.asarray(times, dtype=float), "metric": out_m, "per_target": per, "n_rois": out_n}


def summarize(log: RunLog, scenario: Scenario | None = None, params: EvalParams = EvalParams(),
              planner_config: PlannerConfig | None = None) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Every scalar metric of a run (the comparison table's row) and the metric time series."""
    row: dict[str, float] = {}
    series: dict[str, np.ndarray] = {}
    t_rep, m_rep = reported_metric_series(log)
    series["reported_t_s"], series["reported_metric"] = t_rep, m_rep
    row["reported_metric_mean"] = float(np.mean(m_rep)) if m_rep.size else float("nan")
    if scenario is not None:
        s = ilie_welch_series(log, scenario, params, planner_config)
        series.update({"metric_t_s": s["t_s"], "metric": s["metric"], "metric_per_target": s["per_target"],
                       "metric_n_rois": s["n_rois"]})
        has = s["n_rois"] > 0
        row["metric_mean"] = float(np.mean(s["metric"][has])) if has.any() else float("nan")
        row["metric_per_target_mean"] = float(np.nanmean(s["per_target"])) if has.any() else float("nan")
        if params.plan_horizon_steps > 0:
            row.update(_horizon_metric(log, scenario, params, planner_config, series))
    row.update(mot_metrics(log, params, scenario.target_ids if scenario is not None else None))
    row.update(coverage(log, params))
    row.update(resolution(log))
    row.update(latency(log))
    row.update(fragmentation(log, params))
    row.update(cycle_time(log))
    if log.plan_compute_s.size:
        row["budget_fallbacks"] = int(np.sum(log.plan_budget_fallback))
    return row, series


def _horizon_metric(log: RunLog, scenario: Scenario, params: EvalParams, planner_config: PlannerConfig | None,
                    series: dict[str, np.ndarray]) -> dict[str, float]:
    """The realised metric over the planner's horizon (``plan_horizon_steps`` cycles of the settings the
    cameras executed, the same ilie_welch_series) and the prediction calibration: per cycle, that against
    the policy's reported metric of the plan it chose (its prediction over the same horizon, for the
    Ilie-Welch policies, static and fixed); ``calibration_median_ratio`` is the median of realised /
    predicted over the cycles where both are positive.  Adds the series to ``series``."""
    hp = replace(params, metric_horizon_steps=params.plan_horizon_steps)
    s = ilie_welch_series(log, scenario, hp, planner_config)
    series.update({"metric_horizon_t_s": s["t_s"], "metric_horizon": s["metric"],
                   "metric_horizon_n_rois": s["n_rois"]})
    has = s["n_rois"] > 0
    out = {"metric_horizon_mean": float(np.mean(s["metric"][has])) if has.any() else float("nan"),
           "calibration_median_ratio": float("nan"), "calibration_cycles": 0}
    if log.plan_t_s.size and s["t_s"].size == log.plan_t_s.size:  # the cycles are the plan times
        pred = np.asarray(log.plan_metric, dtype=float)
        ok = has & np.isfinite(pred) & (pred > 0) & (s["metric"] > 0)
        series["calibration_predicted"], series["calibration_realised"] = pred[ok], s["metric"][ok]
        if ok.any():
            out["calibration_median_ratio"] = float(np.median(s["metric"][ok] / pred[ok]))
            out["calibration_cycles"] = int(ok.sum())
    return out


def cycle_time(log: RunLog) -> dict[str, float]:
    """The policy's decision time per planning cycle (s), from the logged plan compute times.

    ``plan_compute_s`` is what the policy reported for each cycle (``NetworkPlan.compute_time_s`` in a
    bag; in-process the runner records the policy's own figure, or the wall time around the policy call
    when it reports none).  Cycles with no finite positive figure (a hold policy) are left out.
    Returns cycle_time_median_s, cycle_time_p90_s, cycle_time_max_s, plan_compute_mean_s, cycles_timed.
    """
    c = np.asarray(log.plan_compute_s, dtype=float)
    c = c[np.isfinite(c) & (c > 0)]
    if c.size == 0:
        nan = float("nan")
        return {"cycle_time_median_s": nan, "cycle_time_p90_s": nan, "cycle_time_max_s": nan,
                "plan_compute_mean_s": nan, "cycles_timed": 0}
    return {"cycle_time_median_s": float(np.median(c)), "cycle_time_p90_s": float(np.percentile(c, 90)),
            "cycle_time_max_s": float(np.max(c)), "plan_compute_mean_s": float(np.mean(c)),
            "cycles_timed": int(c.size)}
