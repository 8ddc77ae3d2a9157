"""Where a run's misses come from (ROS-free): per camera and person, how often the person was in view,
detectable, detected and tracked, and a cause for every missed (person, evaluation instant).

The camera side re-evaluates the simulator's own detection model (ptz_core.measurement: frustum,
surrogate visibility with static and person-on-person occlusion, apparent height, detection
probability) at every logged frame's setting and the ground truth interpolated at its exposure, so it
says why a person was not detected (out of the frustum, occluded, too small / badly viewed, or an
unlucky draw of a probable detection) rather than only that they were not.  The tracking side takes the
CLEAR-MOT events of ptz_eval.metrics.mot_metrics' scoring (the same grid, matching and threshold) and
classifies each MISS by the evidence in the preceding ``hold_s``:

- ``no_view``: no camera had the person's centre in its frustum;
- ``occluded``: in some frustum, but hidden (visibility below the detector's min_visibility) in all;
- ``low_p``: visible, yet no frame gave a detection probability >= ``p_low`` (apparent height, i.e. view
  geometry or zoom);
- ``undetected``: a frame gave a probable detection, none came (chance);
- ``one_view``: detected, but by one camera only, and no track carries the person (camera births wait
  for a second view or a well placed ground-plane fit);
- ``no_track``: detected by two or more cameras and still no track carries the person (births failed);
- ``track_off``: a track carries the person (its detections' majority) but lies beyond the match
  distance or is matched to someone else (association / depth error).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ptz_core.measurement.batch import frame_geometry
from ptz_core.scenario import Scenario
from ptz_eval.metrics import EvalParams, eval_grid, gt_on_grid, tracks_on_grid
from ptz_eval.mot import MotScorer
from ptz_eval.runlog import RunLog

#: the miss causes, in the order they are tested (module doc)
CAUSES = ("no_view", "occluded", "low_p", "undetected", "one_view", "no_track", "track_off")


@dataclass
class CameraPersonStats:
    """Frame counts of one camera and person (frames the camera exposed while the person was present)."""

    frames: int = 0
    in_frustum: int = 0  # the centre inside the frustum
    visible: int = 0  # ... and visibility >= min_visibility
    detectable: int = 0  # ... and detection probability >= p_low
    expected: float = 0.0  # sum of the detection probabilities
    detected: int = 0
    detected_tracked: int = 0  # detections while a matched track carried the person

    def add(self, level: int, p: float, detected: bool, tracked: bool) -> None:
        """One frame of the person: level 1 present, 2 in frustum, 3 visible, 4 detectable."""
        self.frames += 1
        self.in_frustum += level >= 2
        self.visible += level >= 3
        self.detectable += level >= 4
        self.expected += p
        self.detected += detected
        self.detected_tracked += tracked

    def merge(self, o: CameraPersonStats) -> None:
        """Add another's counts."""
        self.frames += o.frames
        self.in_frustum += o.in_frustum
        self.visible += o.visible
        self.detectable += o.detectable
        self.expected += o.expected
        self.detected += o.detected
        self.detected_tracked += o.detected_tracked


@dataclass
class Diagnosis:
    """Per (camera, person) frame statistics and per person the evaluation instants by outcome."""

    camera_ids: list[str]
    target_ids: list[str]
    per_camera: dict[tuple[str, str], CameraPersonStats]
    # person -> {"present": n, "matched": n, cause: n for CAUSES}
    per_person: dict[str, dict[str, int]] = field(default_factory=dict)
    mota: float = float("nan")
    idsw: int = 0

    def totals(self) -> dict[str, int]:
        """Every person's outcome counts summed."""
        out: dict[str, int] = {}
        for d in self.per_person.values():
            for k, v in d.items():
                out[k] = out.get(k, 0) + v
        return out

    def camera_totals(self) -> dict[str, CameraPersonStats]:
        """Per camera, the person statistics summed over people."""
        out = {c: CameraPersonStats() for c in self.camera_ids}
        for (c, _), s in self.per_camera.items():
            out[c].merge(s)
        return out


def _tracking_side(log: RunLog, params: EvalParams
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Any]:
    """(grid (K,), present (K, M), matched (K, M), carried (K, M), MotScore): the metrics' CLEAR-MOT
    scoring, which person each instant matched, and whom some published track carried (the majority
    ground-truth id of its detections)."""
    M = len(log.target_ids)
    grid = eval_grid(log, params.eval_period_s)
    present, gpos = gt_on_grid(log, grid)
    scorer = MotScorer(params.max_distance_m)
    carried = np.zeros((grid.size, M), dtype=bool)
    for k, t in enumerate(grid):
        oids = np.flatnonzero(present[k])
        hids, hpos = tracks_on_grid(log, float(t), params)
        scorer.add_frame(oids.tolist(), gpos[k, oids], hids.tolist(), hpos)
        kk = int(np.searchsorted(log.trk_t_s, t + 1e-9, side="right")) - 1
        if kk >= 0 and hids.size:
            rows = log.tracks_at(kk)
            g = log.trk_gt[rows[np.isin(log.trk_status[rows], params.track_statuses)]]
            carried[k, g[g >= 0]] = True
    score = scorer.score()
    ev = score.events
    matched = np.zeros((grid.size, M), dtype=bool)
    mev = ev[ev["Type"].isin(["MATCH", "SWITCH"])]
    matched[mev.index.get_level_values(0).to_numpy(), mev["OId"].to_numpy(dtype=int)] = True
    return grid, present, matched, carried, score


def _camera_side(log: RunLog, sc: Scenario, grid: np.ndarray, matched: np.ndarray, p_low: float
                 ) -> tuple[dict[tuple[str, str], CameraPersonStats], np.ndarray]:
    """Per (camera, person) statistics and per (frame, person) the level reached: 0 absent, 1 present,
    2 in frustum, 3 visible, 4 detectable, 5 detected.  Every logged frame is re-evaluated by the
    simulator's model (ptz_core.measurement.batch.frame_geometry) at the interpolated ground truth."""
    cams, tids = log.camera_ids, log.target_ids
    heights = np.array([sc.target_heights_m[sc.target_ids.index(t)] if t in sc.target_ids else 1.7
                        for t in tids])
    specs = {c.model.camera_id: c for c in sc.cameras}
    fr_present, fr_pos = gt_on_grid(log, log.fr_t_s)
    det_by_frame: dict[int, set[int]] = {}
    for f, g in zip(log.det_frame.tolist(), log.det_gt.tolist(), strict=True):
        if g >= 0:
            det_by_frame.setdefault(f, set()).add(g)
    per_cam = {(c, t): CameraPersonStats() for c in cams for t in tids}
    level = np.zeros((log.fr_t_s.size, len(tids)), dtype=np.int8)
    for f in range(log.fr_t_s.size):
        ms = np.flatnonzero(fr_present[f])
        if ms.size == 0:
            continue
        spec = specs[cams[int(log.fr_cam[f])]]
        inside, vis, p = frame_geometry(spec.model, spec.detection, float(log.fr_pan_rad[f]),
                                        float(log.fr_tilt_rad[f]), float(log.fr_zoom[f]), fr_pos[f, ms],
                                        heights[ms], sc.static_occluders)
        dets = det_by_frame.get(f, set())
        kf = int(np.clip(np.searchsorted(grid, log.fr_t_s[f]) - 1, 0, max(grid.size - 1, 0)))
        for j, m in enumerate(ms.tolist()):
            seen = vis[j] >= spec.detection.min_visibility
            lv = 1 + int(inside[j]) * (1 + int(seen) * (1 + int(p[j] >= p_low)))
            det = m in dets
            per_cam[(spec.model.camera_id, tids[m])].add(lv, float(p[j]), det, det and bool(matched[kf, m]))
            level[f, m] = 5 if det else lv
    return per_cam, level


def diagnose(log: RunLog, sc: Scenario, params: EvalParams | None = None, hold_s: float = 0.5,
             p_low: float = 0.3) -> Diagnosis:
    """The run's diagnosis (module doc): frames re-evaluated with the scenario's detection models, misses
    from the CLEAR-MOT events on the metrics' grid (params: the metrics' defaults when None)."""
    params = params or EvalParams()
    tids = log.target_ids
    grid, present, matched, carried, score = _tracking_side(log, params)
    per_cam, level = _camera_side(log, sc, grid, matched, p_low)
    # every MISS classified by the frames of the last hold_s
    per_person = {t: {"present": 0, "matched": 0, **dict.fromkeys(CAUSES, 0)} for t in tids}
    order = np.argsort(log.fr_t_s, kind="stable")
    ft = log.fr_t_s[order]
    by_level = {0: "no_view", 1: "no_view", 2: "occluded", 3: "low_p", 4: "undetected"}
    for k, t in enumerate(grid):
        lo, hi = np.searchsorted(ft, t - hold_s + 1e-9), np.searchsorted(ft, t + 1e-9, side="right")
        win = order[lo:hi]
        for m in np.flatnonzero(present[k]).tolist():
            d = per_person[tids[m]]
            d["present"] += 1
            if matched[k, m]:
                d["matched"] += 1
                continue
            lv = level[win, m]
            best = int(lv.max()) if lv.size else 0
            if best < 5:
                cause = by_level[best]
            elif carried[k, m]:
                cause = "track_off"
            else:
                cause = "one_view" if np.unique(log.fr_cam[win[lv == 5]]).size < 2 else "no_track"
            d[cause] += 1
    return Diagnosis(log.camera_ids, tids, per_cam, per_person, float(score.mota), int(score.idsw))


def _pct(a: float, b: float) -> str:
    return "-" if b <= 0 else f"{100.0 * a / b:.0f}"


def markdown(diags: Sequence[Diagnosis], title: str = "") -> str:
    """Tables of one or more runs' diagnoses summed (same scenario): per camera (% of person-frames in
    frustum / visible / detectable / detected, detections while tracked), per person (% of instants
    matched and each miss cause)."""
    d0 = diags[0]
    lines = [f"**{title}**", ""] if title else []
    lines += ["| camera | person-frames | in frustum % | visible % | p >= p_low % | expected det % "
              "| detected % |",
              "|---|---|---|---|---|---|---|"]
    cam_tot = [d.camera_totals() for d in diags]
    for c in d0.camera_ids:
        s = CameraPersonStats()
        for ct in cam_tot:
            s.merge(ct[c])
        n = s.frames
        cells = (s.in_frustum, s.visible, s.detectable, s.expected, s.detected)
        lines.append(f"| {c} | {n} | " + " | ".join(_pct(v, n) for v in cells) + " |")
    lines += ["", "| person | instants | matched % | " + " | ".join(f"{c} %" for c in CAUSES) + " |",
              "|---|---|---|" + "---|" * len(CAUSES)]
    tot: dict[str, int] = {}
    for t in d0.target_ids:
        agg: dict[str, int] = {}
        for d in diags:
            for k, v in d.per_person.get(t, {}).items():
                agg[k] = agg.get(k, 0) + v
                tot[k] = tot.get(k, 0) + v
        n = agg.get("present", 0)
        lines.append(f"| {t} | {n} | {_pct(agg.get('matched', 0), n)} | "
                     + " | ".join(_pct(agg.get(c, 0), n) for c in CAUSES) + " |")
    n = tot.get("present", 0)
    lines.append(f"| all | {n} | {_pct(tot.get('matched', 0), n)} | "
                 + " | ".join(_pct(tot.get(c, 0), n) for c in CAUSES) + " |")
    return "\n".join(lines)
