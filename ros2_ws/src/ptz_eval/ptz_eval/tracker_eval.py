"""In-process evaluation of the tracker core on a scenario (no ROS): simulate, track, score.

Detections come from the simulator's ROS-free ptz_core.measurement.simulate_frame (the driver node
uses the same function), GPS fixes from the scenario's GpsUnitSpec (rate, horizontal/vertical noise,
dropout, the error processes of ptz_core.gps; a recorded unit's fixes as recorded).  Cameras are "wide
static": zoom 1, each fixed where it sees the most of the scenario's activity.
Scores: position RMSE over matched (track, target) pairs and CLEAR-MOT (MOTA, MOTP, IDSW, FP, FN)
against ground truth, by the shared scorer ptz_eval.mot.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ptz_core import geodesy
from ptz_core.gps import GpsErrorProcess, error_rng
from ptz_core.measurement import simulate_frame
from ptz_core.scenario import Scenario
from ptz_eval.mot import MotScorer
from ptz_tracking.measurements import COVARIANCE_TYPE_DIAGONAL_KNOWN, CameraFrame, GpsFix
from ptz_tracking.tracker import STATUS_TENTATIVE, Tracker, TrackerConfig


def wide_static_settings(sc: Scenario, sample_period_s: float = 2.0) -> dict[str, tuple[float, float, float]]:
    """Zoom-1 (widest) fixed setting per camera, aimed like an operator would: the pan/tilt (10 deg grid
    within the limits) whose frustum holds the most trajectory samples of the scenario's people
    (every sample_period_s) that no static occluder hides from the camera."""
    pts = []
    for t in np.arange(0.0, sc.duration_s, sample_period_s):
        _, pos, _ = sc.target_states(float(t))
        pts.append(pos)
    P = np.concatenate(pts) if pts else np.zeros((0, 3))
    out = {}
    for spec in sc.cameras:
        cam = spec.model
        if len(sc.occluders):
            Pv = P[~sc.static_occluders.segments_blocked(np.broadcast_to(cam.position_m, P.shape), P)]
        else:
            Pv = P
        pans = np.arange(cam.pan_limits_rad[0], cam.pan_limits_rad[1] + 1e-9, np.radians(10.0))
        tilts = np.arange(cam.tilt_limits_rad[0], min(cam.tilt_limits_rad[1], 0.0) + 1e-9, np.radians(5.0))
        pg, tg = np.meshgrid(pans, tilts, indexing="ij")
        inside = cam.in_frustum(Pv, pg, tg, np.ones_like(pg), margin_px=20.0)  # (Np, Nt, K)
        score = inside.sum(axis=-1)
        i, j = np.unravel_index(int(np.argmax(score)), score.shape)
        out[cam.camera_id] = (float(pg[i, j]), float(tg[i, j]), 1.0)
    return out


@dataclass
class EvalResult:
    """Outcome of one evaluation run."""

    rmse_m: float
    n_matched: int
    mota: float
    motp_m: float
    idsw: int
    fp: int
    fn: int
    n_gt: int
    summary: dict = field(default_factory=dict)
    tracker: Tracker | None = None
    errors_m: dict = field(default_factory=dict)  # (eval frame index, target id) -> position error, m
    events: object = None  # py-motmetrics event table (MATCH / SWITCH / FP / MISS per eval frame)
    eval_times_s: list = field(default_factory=list)  # time of each eval frame index
    gt_names: dict = field(default_factory=dict)  # motmetrics object id -> target id
    hyp_names: dict = field(default_factory=dict)  # motmetrics hypothesis id -> track id


def measurement_stream(sc: Scenario, use_cameras: bool, use_gps: bool, seed: int,
                       settings: dict[str, tuple[float, float, float]] | None = None,
                       duration_s: float | None = None) -> list[CameraFrame | GpsFix]:
    """Time-ordered camera frames and GPS fixes of the scenario."""
    rng = np.random.default_rng(seed)
    settings = settings or wide_static_settings(sc)
    T = float(duration_s if duration_s is not None else sc.duration_s)
    events: list[tuple[float, int, tuple[Any, ...]]] = []  # (t, order, ("cam", ...) or ("gps", unit))
    if use_cameras:
        for ci, spec in enumerate(sc.cameras):
            pan, tilt, zoom = settings[spec.id]
            phase = rng.uniform(0, 1.0 / spec.frame_rate_hz)
            for k, t in enumerate(np.arange(phase, T, 1.0 / spec.frame_rate_hz)):
                events.append((float(t), ci, ("cam", spec, k, pan, tilt, zoom)))
    errors = {u.id: GpsErrorProcess(u.errors, u.noise_std_m, u.vertical_noise_std_m, error_rng(seed, ui))
              for ui, u in enumerate(sc.gps_units)}
    if use_gps:
        for ui, unit in enumerate(sc.gps_units):
            if unit.recorded is not None:  # its fixes at their recorded times
                times = unit.recorded.t_s
                events += [(float(t), 1000 + ui, ("rec", unit, j)) for j, t in enumerate(times) if t < T]
                continue
            phase = rng.uniform(0, 1.0 / unit.rate_hz)
            for t in np.arange(phase, T, 1.0 / unit.rate_hz):
                events.append((float(t), 1000 + ui, ("gps", unit)))
    events.sort(key=lambda e: (e[0], e[1]))
    out: list[CameraFrame | GpsFix] = []
    for t, _, ev in events:
        ids, pos, _, heights = sc.target_states_with_heights(t)
        if ev[0] == "cam":
            _, spec, k, pan, tilt, zoom = ev
            fd = simulate_frame(spec.model, spec.detection, pan, tilt, zoom, ids, pos, heights,
                                sc.static_occluders, rng)
            out.append(CameraFrame(spec.id, t, pan, tilt, zoom, fd.uv_px, fd.covariance_px2,
                                   list(fd.ground_truth_ids), k))
        elif ev[0] == "rec":
            _, unit, j = ev
            rec = unit.recorded
            out.append(GpsFix(unit.id, t, float(rec.lat_deg[j]), float(rec.lon_deg[j]), float(rec.alt_m[j]),
                              rec.cov_enu_m2[j].copy(), int(rec.covariance_type[j]), 0, unit.target_id))
        else:
            unit = ev[1]
            err = errors[unit.id].at(t)  # its own stream: the draws below are those of an iid unit
            if unit.target_id not in ids or rng.random() < unit.dropout_prob or err.outage:
                continue
            p = pos[ids.index(unit.target_id)]
            sig = np.array([unit.noise_std_m, unit.noise_std_m, unit.vertical_noise_std_m])
            enu = p + sig * rng.standard_normal(3) + err.offset_m
            assert sc.datum is not None  # the loader refuses GPS units on a site without one
            lat, lon, alt = geodesy.enu_to_wgs84(enu, sc.datum)
            out.append(GpsFix(unit.id, t, float(lat), float(lon), float(alt), err.reported_cov_m2,
                              COVARIANCE_TYPE_DIAGONAL_KNOWN, 0, unit.target_id))
    return out


def _rmse_m(errors_m: list[float]) -> float:
    """Root mean square of position errors, m (NaN for none)."""
    return float(np.sqrt(np.mean([e**2 for e in errors_m]))) if errors_m else float("nan")


def evaluate(sc: Scenario, use_cameras: bool = True, use_gps: bool = True, seed: int = 0,
             config: TrackerConfig | None = None, eval_rate_hz: float = 5.0, match_distance_m: float = 2.0,
             duration_s: float | None = None, confirmed_only: bool = True) -> EvalResult:
    """Run the tracker on the scenario and score it (ptz_eval.mot: Euclidean distance, metres)."""
    cfg = config or TrackerConfig(seed=seed)
    settings = wide_static_settings(sc)
    tr = Tracker([c.model for c in sc.cameras], cfg,
                 datum=None if sc.datum is None else tuple(float(v) for v in sc.datum))
    stream = measurement_stream(sc, use_cameras, use_gps, seed, settings, duration_s)
    scorer = MotScorer(match_distance_m)
    T = float(duration_s if duration_s is not None else sc.duration_s)
    eval_times = list(np.arange(1.0, T, 1.0 / eval_rate_hz))
    gt_num: dict[str, int] = {}
    hyp_num: dict[str, int] = {}
    k = 0
    for t_eval in eval_times:
        while k < len(stream) and stream[k].t_s <= t_eval:
            m = stream[k]
            if isinstance(m, CameraFrame):
                tr.add_camera_frame(m)
            else:
                tr.add_gps_fix(m)
            k += 1
        ids, pos, _ = sc.target_states(t_eval)
        tracks = [t for t in tr.tracks(t_eval) if not (confirmed_only and t.status == STATUS_TENTATIVE)]
        tp = np.array([t.position_m for t in tracks]).reshape(-1, 3)
        # the scorer's ids are numbers: the ids' order of first appearance
        oids = [gt_num.setdefault(i, len(gt_num)) for i in ids]
        hids = [hyp_num.setdefault(t.id, len(hyp_num)) for t in tracks]
        scorer.add_frame(oids, pos, hids, tp)
    s = scorer.score()
    gt_name = {v: k2 for k2, v in gt_num.items()}
    errors = {(int(fid), gt_name[int(o)]): float(d)
              for fid, o, d in zip(s.matched_frames, s.matched_gt_ids, s.matched_distances_m, strict=True)
              if np.isfinite(d)}
    return EvalResult(
        rmse_m=_rmse_m(list(errors.values())),
        n_matched=len(errors),
        mota=s.mota,
        motp_m=s.motp_m,
        idsw=s.idsw,
        fp=s.fp,
        fn=s.fn,
        n_gt=s.num_objects,
        summary=s.summary,
        tracker=tr,
        errors_m=errors,
        events=s.events,
        eval_times_s=[float(t) for t in eval_times],
        gt_names=gt_name,
        hyp_names={v: k2 for k2, v in hyp_num.items()},
    )


def common_rmse(results: list[EvalResult]) -> tuple[float, ...]:
    """Position RMSE of each result over the (time, target) samples that every result matched."""
    common = set.intersection(*(set(r.errors_m) for r in results))
    return (*(_rmse_m([r.errors_m[k] for k in common]) for r in results), len(common))
