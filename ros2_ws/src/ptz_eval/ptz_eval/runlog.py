"""The run log: everything the metrics need from one run, as flat numpy arrays (ROS-free).

Both ways of running a policy fill the same log: the in-process runner (ptz_eval.runner) appends
what its loop produces, and the bag reader (ptz_eval.bag) appends what the ROS graph published
(/ground_truth, /tracks, /plan, /<cam>/ptz/state, /<cam>/detections).  Metrics read only this log,
so the two ways are evaluated by the same code.

Layout (ragged per-time data flattened with a row index into the time array):

- ground truth, at G instants: ``gt_t_s`` (G,); per (instant, target) N rows: ``gt_row`` (N,) index
  into gt_t_s, ``gt_target`` (N,) index into ``meta["target_ids"]``, ``gt_pos_m`` (N, 3) centre
  positions, ``gt_vel_m_s`` (N, 3), ``gt_visible`` (N, C) bool, visible_from per camera.
- tracks, at T tracker outputs: ``trk_t_s`` (T,); rows ``trk_row``, ``trk_track`` (index into
  ``meta["track_ids"]``), ``trk_pos_m`` (., 3), ``trk_vel_m_s`` (., 3), ``trk_cov`` (., 6, 6),
  ``trk_status`` (uint8, Track.STATUS_*), ``trk_existence``, ``trk_gt`` (target index or -1).
- plans, at P cycles: ``plan_t_s``, ``plan_metric`` (the policy's reported objective),
  ``plan_mode_used`` (uint8), ``plan_budget_fallback``, ``plan_compute_s``, ``plan_n_agencies``;
  agencies: ``ag_row`` (index into plan_t_s), ``ag_centroid_m`` (., 3), ``ag_diameter_m``,
  ``ag_cameras`` (., C) bool, ``ag_n_members``; the cameras' planned steps: ``st_row`` (index into
  plan_t_s), ``st_cam`` (camera index), ``st_transition_start_s``, ``st_dwell_start_s``,
  ``st_dwell_end_s`` (clock times, as the planner node stamps them: ptz_control.model.timed_step),
  ``st_pan_rad``, ``st_tilt_rad``, ``st_zoom``, ``st_purpose`` (uint8, PlanStep.PURPOSE_*).
- camera states (one row per PtzState): ``cs_t_s``, ``cs_cam`` (camera index), ``cs_pan_rad``,
  ``cs_tilt_rad``, ``cs_zoom``, ``cs_hfov_rad``, ``cs_mode`` (uint8, PtzState.MODE_*).
- detection frames (one row per DetectionArray): ``fr_t_s`` (exposure), ``fr_cam``, ``fr_pan_rad``,
  ``fr_tilt_rad``, ``fr_zoom``, ``fr_hfov_rad``, ``fr_n``; detections: ``det_frame`` (index into
  frames), ``det_gt`` (target index, -1 = clutter / unknown), ``det_uv_px`` (., 2),
  ``det_height_px``, ``det_width_px``.

``meta`` (JSON-able dict): scenario, seed, policy, source ("inprocess" | "bag"), duration_s,
camera_ids, target_ids, track_ids, max_hfov_rad (per camera), cycle_s and free-form extras.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

MODE_IDLE = 0
MODE_TRANSITIONING = 1
MODE_DWELLING = 2
MODE_FAULT = 3

STATUS_TENTATIVE = 0
STATUS_CONFIRMED = 1
STATUS_COASTING = 2

# (dtype, trailing shape) of each array; "C" = number of cameras
_F, _I, _U1, _B = ("f8", ()), ("i8", ()), ("u1", ()), ("?", ())
_F3, _BC = ("f8", (3,)), ("?", ("C",))
_FIELDS: dict[str, tuple[str, tuple]] = {
    # ground truth at G instants, and its (instant, target) rows
    "gt_t_s": _F, "gt_row": _I, "gt_target": _I, "gt_pos_m": _F3, "gt_vel_m_s": _F3, "gt_visible": _BC,
    # tracker outputs, and their (output, track) rows
    "trk_t_s": _F, "trk_row": _I, "trk_track": _I, "trk_pos_m": _F3, "trk_vel_m_s": _F3,
    "trk_cov": ("f8", (6, 6)), "trk_status": _U1, "trk_existence": _F, "trk_gt": _I,
    # planning cycles, their agencies and the cameras' planned steps
    "plan_t_s": _F, "plan_metric": _F, "plan_mode_used": _U1, "plan_budget_fallback": _B,
    "plan_compute_s": _F, "plan_n_agencies": _I,
    "ag_row": _I, "ag_centroid_m": _F3, "ag_diameter_m": _F, "ag_cameras": _BC, "ag_n_members": _I,
    "st_row": _I, "st_cam": _I, "st_transition_start_s": _F, "st_dwell_start_s": _F, "st_dwell_end_s": _F,
    "st_pan_rad": _F, "st_tilt_rad": _F, "st_zoom": _F, "st_purpose": _U1,
    # camera states (one row per PtzState)
    "cs_t_s": _F, "cs_cam": _I, "cs_pan_rad": _F, "cs_tilt_rad": _F, "cs_zoom": _F, "cs_hfov_rad": _F,
    "cs_mode": _U1,
    # detection frames (one row per DetectionArray) and their detections
    "fr_t_s": _F, "fr_cam": _I, "fr_pan_rad": _F, "fr_tilt_rad": _F, "fr_zoom": _F, "fr_hfov_rad": _F,
    "fr_n": _I,
    "det_frame": _I, "det_gt": _I, "det_uv_px": ("f8", (2,)), "det_height_px": _F, "det_width_px": _F,
}


@dataclass
class RunLog:
    """One run's logged data: ``meta`` plus the arrays of ``_FIELDS`` (see the module docstring)."""

    meta: dict[str, Any]
    arrays: dict[str, np.ndarray]

    def __getattr__(self, name: str) -> np.ndarray:
        arrays = self.__dict__.get("arrays")
        if arrays is not None and name in arrays:
            return arrays[name]
        raise AttributeError(name)

    @property
    def camera_ids(self) -> list[str]:
        return list(self.meta["camera_ids"])

    @property
    def target_ids(self) -> list[str]:
        return list(self.meta["target_ids"])

    @property
    def track_ids(self) -> list[str]:
        return list(self.meta["track_ids"])

    @property
    def n_cameras(self) -> int:
        return len(self.meta["camera_ids"])

    def save(self, path: str | Path) -> Path:
        """Write ``<path>`` (.npz, meta stored as a JSON string under ``meta_json``)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, Any] = {"meta_json": np.array(json.dumps(self.meta)), **self.arrays}
        np.savez_compressed(path, **arrays)
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")

    @classmethod
    def load(cls, path: str | Path) -> RunLog:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta_json"]))
            arrays = {k: z[k] for k in z.files if k != "meta_json"}
        C = len(meta["camera_ids"])
        for name, (dtype, shape) in _FIELDS.items():  # logs from older versions: missing fields empty
            if name not in arrays:
                arrays[name] = np.zeros((0, *[C if s == "C" else s for s in shape]), dtype=dtype)
        return cls(meta, arrays)

    def window(self, t0_s: float, t1_s: float) -> RunLog:
        """A copy holding only the data stamped in [t0_s, t1_s] (e.g. to skip a graph's start-up)."""
        a = self.arrays
        out = {k: v.copy() for k, v in a.items()}

        def keep(prefix_t: str, row_key: str | None, row_fields: list[str], own_fields: list[str]) -> None:
            t = a[prefix_t]
            sel = (t >= t0_s - 1e-9) & (t <= t1_s + 1e-9)
            new_index = np.cumsum(sel) - 1
            for f in own_fields:
                out[f] = a[f][sel]
            if row_key is not None:
                rs = sel[a[row_key]] if a[row_key].size else np.zeros(0, dtype=bool)
                for f in row_fields:
                    out[f] = a[f][rs]
                out[row_key] = new_index[a[row_key][rs]]

        keep("gt_t_s", "gt_row", ["gt_target", "gt_pos_m", "gt_vel_m_s", "gt_visible"], ["gt_t_s"])
        keep("trk_t_s", "trk_row", ["trk_track", "trk_pos_m", "trk_vel_m_s", "trk_cov", "trk_status",
                                    "trk_existence", "trk_gt"], ["trk_t_s"])
        keep("plan_t_s", "ag_row", ["ag_centroid_m", "ag_diameter_m", "ag_cameras", "ag_n_members"],
             ["plan_t_s", "plan_metric", "plan_mode_used", "plan_budget_fallback", "plan_compute_s",
              "plan_n_agencies"])
        keep("plan_t_s", "st_row", ["st_cam", "st_transition_start_s", "st_dwell_start_s", "st_dwell_end_s",
                                    "st_pan_rad", "st_tilt_rad", "st_zoom", "st_purpose"], [])
        keep("fr_t_s", "det_frame", ["det_gt", "det_uv_px", "det_height_px", "det_width_px"],
             ["fr_t_s", "fr_cam", "fr_pan_rad", "fr_tilt_rad", "fr_zoom", "fr_hfov_rad", "fr_n"])
        cs = (a["cs_t_s"] >= t0_s - 1e-9) & (a["cs_t_s"] <= t1_s + 1e-9)
        for f in ("cs_t_s", "cs_cam", "cs_pan_rad", "cs_tilt_rad", "cs_zoom", "cs_hfov_rad", "cs_mode"):
            out[f] = a[f][cs]
        meta = dict(self.meta, window_s=[float(t0_s), float(t1_s)])
        return RunLog(meta, out)

    def gt_at(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Ground truth at instant k: (target indices (M,), positions (M, 3), visible (M, C))."""
        sel = self.arrays["gt_row"] == k
        return self.arrays["gt_target"][sel], self.arrays["gt_pos_m"][sel], self.arrays["gt_visible"][sel]

    def tracks_at(self, k: int) -> np.ndarray:
        """Row indices of tracker output k."""
        return np.flatnonzero(self.arrays["trk_row"] == k)

    def camera_setting_at(self, t_s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Zero-order hold of the logged camera states at times t_s (K,).

        Returns (settings (K, C, 3) [pan, tilt, zoom], mode (K, C) uint8); before a camera's first
        state: NaN settings and MODE_FAULT.
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        C = self.n_cameras
        out = np.full((t.size, C, 3), np.nan)
        mode = np.full((t.size, C), MODE_FAULT, dtype=np.uint8)
        a = self.arrays
        for c in range(C):
            idx = np.flatnonzero(a["cs_cam"] == c)
            if idx.size == 0:
                continue
            idx = idx[np.argsort(a["cs_t_s"][idx], kind="stable")]
            j = np.searchsorted(a["cs_t_s"][idx], t + 1e-9, side="right") - 1
            ok = j >= 0
            rows = idx[np.clip(j, 0, None)]
            out[ok, c, 0] = a["cs_pan_rad"][rows][ok]
            out[ok, c, 1] = a["cs_tilt_rad"][rows][ok]
            out[ok, c, 2] = a["cs_zoom"][rows][ok]
            mode[ok, c] = a["cs_mode"][rows][ok]
        return out, mode


@dataclass
class RunLogBuilder:
    """Collects a run's data row by row; ``finish()`` turns it into a RunLog."""

    camera_ids: list[str]
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._cols: dict[str, list] = {k: [] for k in _FIELDS}
        self._cam_index = {c: i for i, c in enumerate(self.camera_ids)}
        self._targets: dict[str, int] = {}
        self._tracks: dict[str, int] = {}

    # -- id tables --------------------------------------------------------------------------
    def target_index(self, target_id: str) -> int:
        """Index of a ground-truth id ('' -> -1), registering new ids in order of appearance."""
        if not target_id:
            return -1
        return self._targets.setdefault(target_id, len(self._targets))

    def _track_index(self, track_id: str) -> int:
        return self._tracks.setdefault(track_id, len(self._tracks))

    def _visible_mask(self, cameras: list[str]) -> list[bool]:
        m = [False] * len(self.camera_ids)
        for c in cameras:
            i = self._cam_index.get(c)
            if i is not None:
                m[i] = True
        return m

    # -- appenders --------------------------------------------------------------------------
    def add_ground_truth(self, t_s: float, ids: list[str], positions_m: np.ndarray,
                         velocities_m_s: np.ndarray, visible_from: list[list[str]]) -> None:
        """One ground-truth instant: M targets' ids, positions (M, 3), velocities (M, 3), visibility."""
        k = len(self._cols["gt_t_s"])
        self._cols["gt_t_s"].append(float(t_s))
        pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
        vel = np.asarray(velocities_m_s, dtype=float).reshape(-1, 3)
        for i, tid in enumerate(ids):
            self._row(gt_row=k, gt_target=self.target_index(tid), gt_pos_m=pos[i], gt_vel_m_s=vel[i],
                      gt_visible=self._visible_mask(list(visible_from[i])))

    def add_tracks(self, t_s: float, ids: list[str], positions_m: np.ndarray, velocities_m_s: np.ndarray,
                   covariances: np.ndarray, status: list[int], existence: list[float],
                   gt_ids: list[str]) -> None:
        """One tracker output (TrackArray): per track id, position (3,), velocity, 6x6 covariance..."""
        k = len(self._cols["trk_t_s"])
        self._cols["trk_t_s"].append(float(t_s))
        pos = np.asarray(positions_m, dtype=float).reshape(-1, 3)
        vel = np.asarray(velocities_m_s, dtype=float).reshape(-1, 3)
        cov = np.asarray(covariances, dtype=float).reshape(-1, 6, 6)
        for i, tid in enumerate(ids):
            self._row(trk_row=k, trk_track=self._track_index(tid), trk_pos_m=pos[i], trk_vel_m_s=vel[i],
                      trk_cov=cov[i], trk_status=int(status[i]), trk_existence=float(existence[i]),
                      trk_gt=self.target_index(gt_ids[i]))

    def add_plan(self, t_s: float, metric: float, mode_used: int, budget_fallback: bool,
                 compute_time_s: float, agencies: list[tuple[np.ndarray, float, list[str], int]],
                 steps: Sequence[tuple[str, float, float, float, float, float, float, int]] = ()) -> None:
        """One planning cycle; agencies as (centroid_m (3,), diameter_m, camera_ids, n_members); the
        cameras' steps as (camera_id, transition_start_s, dwell_start_s, dwell_end_s, pan_rad, tilt_rad,
        zoom, purpose)."""
        k = len(self._cols["plan_t_s"])
        self._row(plan_t_s=float(t_s), plan_metric=float(metric), plan_mode_used=int(mode_used),
                  plan_budget_fallback=bool(budget_fallback), plan_compute_s=float(compute_time_s),
                  plan_n_agencies=len(agencies))
        for centroid, diameter, cams, n_members in agencies:
            self._row(ag_row=k, ag_centroid_m=np.asarray(centroid, dtype=float).reshape(3),
                      ag_diameter_m=float(diameter), ag_cameras=self._visible_mask(list(cams)),
                      ag_n_members=int(n_members))
        for cam_id, t0, t1, t2, pan, tilt, zoom, purpose in steps:
            self._row(st_row=k, st_cam=self._cam_index.get(cam_id, -1), st_transition_start_s=float(t0),
                      st_dwell_start_s=float(t1), st_dwell_end_s=float(t2), st_pan_rad=float(pan),
                      st_tilt_rad=float(tilt), st_zoom=float(zoom), st_purpose=int(purpose))

    def add_camera_state(self, t_s: float, camera_id: str, pan_rad: float, tilt_rad: float, zoom: float,
                         hfov_rad: float, mode: int) -> None:
        """One PtzState of one camera (unknown cameras are ignored)."""
        c = self._cam_index.get(camera_id)
        if c is None:
            return
        self._row(cs_t_s=t_s, cs_cam=c, cs_pan_rad=pan_rad, cs_tilt_rad=tilt_rad, cs_zoom=zoom,
                  cs_hfov_rad=hfov_rad, cs_mode=mode)

    def add_frame(self, t_s: float, camera_id: str, pan_rad: float, tilt_rad: float, zoom: float,
                  hfov_rad: float, gt_ids: list[str], uv_px: np.ndarray, height_px: np.ndarray,
                  width_px: np.ndarray) -> None:
        """One DetectionArray: the camera's setting at exposure and its D detections."""
        c = self._cam_index.get(camera_id)
        if c is None:
            return
        f = len(self._cols["fr_t_s"])
        self._row(fr_t_s=t_s, fr_cam=c, fr_pan_rad=pan_rad, fr_tilt_rad=tilt_rad, fr_zoom=zoom,
                  fr_hfov_rad=hfov_rad, fr_n=len(gt_ids))
        uv = np.asarray(uv_px, dtype=float).reshape(-1, 2)
        h = np.asarray(height_px, dtype=float).reshape(-1)
        w = np.asarray(width_px, dtype=float).reshape(-1)
        for i, g in enumerate(gt_ids):
            self._row(det_frame=f, det_gt=self.target_index(g), det_uv_px=uv[i], det_height_px=h[i],
                      det_width_px=w[i])

    def _row(self, **values: Any) -> None:
        """Append one row: a value per column."""
        for k, v in values.items():
            self._cols[k].append(v)

    def finish(self) -> RunLog:
        C = len(self.camera_ids)
        arrays = {}
        for name, (dtype, shape) in _FIELDS.items():
            shp = tuple(C if s == "C" else s for s in shape)
            col = self._cols[name]
            # one entry per row: len(col) rows, also when a row is empty (a bag with no camera: C = 0)
            arrays[name] = (np.array(col, dtype=dtype).reshape((len(col), *shp)) if col
                            else np.zeros((0, *shp), dtype=dtype))
        meta = dict(self.meta)
        meta["camera_ids"] = list(self.camera_ids)
        meta["target_ids"] = list(self._targets)
        meta["track_ids"] = list(self._tracks)
        return RunLog(meta, arrays)
