"""ROS-free multi-target tracker fusing PTZ camera detections and GPS (Ilie & Welch 2012, section 3.2).

One extended Kalman filter per track over the shared motion model (ptz_core.motion, Table I) with the
shared batched filter steps (ptz_core.kalman: the planner's metric runs exactly the same predict and
covariance update).  All tracks share one filter time; every measurement (a whole camera frame or one
GPS fix) is one sensor's subfilter of the sequential Kalman filter (Eq. 20-28), applied in time order:

- camera frame: predict all tracks to the exposure time, project them through the camera at its
  PTZ setting at exposure (PtzCamera.project / .jacobian, Eq. 9-14), gate with the chi-square bound
  on the squared Mahalanobis distance of the innovation, assign by global nearest neighbour
  (scipy.optimize.linear_sum_assignment on d^2 + ln det S), then a batched EKF update of every
  assigned track (Eq. 17-19), except pairs that are not ``ambiguity_likelihood_ratio`` times likelier
  than a one-step alternative assignment (delayed commitment inside crowds: the tracks coast through
  it on the motion model and GPS), or ``reacquire_likelihood_ratio`` times for a track no camera updated
  for ``coast_after_s`` (after a mutual occlusion the first pairing decides whom it follows).  A pairing
  must also beat the false-alarm hypothesis (the track's predicted pixel density above
  ``clutter_per_frame`` over the image: a loose track seen through a zoomed lens takes only detections
  near its prediction), and a track takes detections only when it is ``min_depth_sigmas`` depth sigmas
  in front of the camera (a loose track beside or behind it cannot be linearised); the pixel noise is
  Student-t with ``camera_noise_dof`` degrees of freedom, so a pairing far out in the gate updates with
  an inflated R (in a crowd such a detection is often another person's);
  unexplained detections start tracks (two-camera triangulation, or one camera plus the ground-plane
  assumption when that places the person within ``birth_ground_plane_max_sigma_m``; births are
  conditioned once on the centre-height prior);
- GPS fix: WGS-84 -> local ENU about the datum (first good fix if none is given), linear update
  (H selects position, section 3.1.2) of the track that carries the unit (bound on first association,
  by gating or by birth), 2D when the altitude is NaN.  A unit's binding is sticky: another unit takes
  it over only after ``gps_takeover_min_fixes`` fixes and once the holder's own fix left the track's
  gate; two units exchange their tracks when the exchanged pairing scores ``gps_swap_margin`` better.

Track management: tentative -> confirmed when M of the last N observation opportunities (frames whose
frustum holds the track, GPS fixes) were hits (a GPS-born track at its ``gps_birth_confirm_hits``-th hit,
kept like a confirmed track meanwhile: one fix can sit on a neighbour's spot); confirmed -> coasting after
``coast_after_s`` without update; deletion on silence or when the position uncertainty (sqrt of the max
diagonal, as the paper's SqrtMaxDiag) grows beyond ``max_position_sigma_m``; tentative duplicates of an
existing track merged.
Ids are random RFC 4122 UUIDs, never reused.

Out-of-order input: measurements older than the filter time but within ``max_lag_s`` are applied in
time order by buffer and replay (restore the newest state snapshot before the measurement, re-apply
the logged measurements after it); births redone during a replay keep their original UUIDs (keyed by
the detections that caused them).  Older measurements are dropped and counted ("too_old").
"""

from __future__ import annotations

import bisect
import copy
import math
import random
import uuid
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.special import chdtri

from ptz_core import geodesy, kalman
from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel
from ptz_tracking.geometry import intersect_plane_z, numeric_point_jacobian, pixel_rays, triangulate_two_rays
from ptz_tracking.measurements import (
    COVARIANCE_TYPE_DIAGONAL_KNOWN,
    COVARIANCE_TYPE_UNKNOWN,
    CameraFrame,
    GpsFix,
    detection_validity,
    validate_frame_header,
    validate_gps,
)

STATUS_TENTATIVE = 0
STATUS_CONFIRMED = 1
STATUS_COASTING = 2

_BIG_COST = 1e9


@dataclass
class TrackerConfig:
    """Tracker parameters (the node declares each with a description and range)."""

    motion_order: str = "PV"
    q_horizontal_m2_s3: float = 1.0  # white-noise density of the highest derivative, x and y
    q_vertical_m2_s3: float = 0.001  # ... and z (people keep their height); m^2/s with vertical_model P
    # "P": z is a random walk (Table I's P model, density q_vertical) in the PV state, vz held at 0 with
    # sigma vertical_velocity_sigma_m_s; "same": z follows motion_order like x and y
    vertical_model: str = "P"
    vertical_velocity_sigma_m_s: float = 0.05
    ground_plane: bool = False  # fix z at target_center_height_m in the motion model
    target_center_height_m: float = 0.85  # reference point (centre) height above ground
    center_height_sigma_m: float = 0.15  # spread of that height (ground-plane birth)
    gate_probability: float = 0.9973  # chi-square gate for camera innovations (2 dof)
    birth_suppress_probability: float = 0.99999  # a detection this close to a track never births
    gps_gate_probability: float = 0.9999  # chi-square gate for GPS association (3 dof)
    confirm_hits: int = 3  # M
    confirm_window: int = 5  # N
    coast_after_s: float = 0.5
    delete_after_s: float = 3.0
    tentative_delete_after_s: float = 0.5
    max_position_sigma_m: float = 5.0
    max_lag_s: float = 0.5
    max_future_s: float = 0.5
    max_age_s: float = 5.0  # with a clock (now_s): stamps older than now - max_age_s are dropped
    snapshot_period_s: float = 0.1
    gps_default_sigma_m: float = 3.0
    gps_birth_confirmed: bool = True
    # ... once it has this many hits (its birth fix is the first; camera pairings and the unit's later fixes
    # count).  One 1.5 m fix places a person only roughly: in a column it can land on a neighbour's spot, and
    # a track published from it would take that neighbour's identity.  Until then the track is tentative
    # (not published as confirmed) but kept, gated and merged like a confirmed one.  1: confirmed at birth
    gps_birth_confirm_hits: int = 2
    gps_score_forgetting: float = 0.7  # per-fix forgetting of the unit -> track association score
    birth_from_gps: bool = True
    birth_triangulation: bool = True
    birth_ground_plane: bool = True
    birth_window_s: float = 0.25
    birth_ground_plane_max_sigma_m: float = 2.0  # one-camera births only when this well placed horizontally
    birth_max_ray_gap_m: float = 0.5
    birth_min_depth_m: float = 0.5
    birth_max_depth_m: float = 300.0
    birth_z_range_m: tuple[float, float] = (0.2, 2.5)  # plausible centre heights of a triangulated birth
    initial_velocity_sigma_m_s: float = 1.5
    initial_vertical_velocity_sigma_m_s: float = 0.2  # ... of vz (people keep their centre height)
    merge_gate_probability: float = 0.99
    housekeeping_period_s: float = 0.05  # coasting / deletion / duplicate checks at most this often
    merge_max_distance_m: float = 2.0  # confirmed tracks merge only when this close (and inside the gate)
    merge_coobserved_window_s: float = 0.5  # ... and not if one camera frame this recent saw both
    # a camera detection updates its GNN track only when that pairing is at least this many times more
    # likely than the best alternative (a swap with another pair, or the other track / detection in the
    # gate taking it): ambiguous detections inside a crowd do not pull tracks onto each other (<= 1: off)
    ambiguity_likelihood_ratio: float = 3.0
    # expected false detections per camera frame (spread over the image): a detection updates a track only
    # where the track's predicted pixel density exceeds that clutter density (0: off)
    clutter_per_frame: float = 0.02
    # a track takes detections of a camera only when it is this many depth sigmas in front of it
    min_depth_sigmas: float = 3.0
    # ... and this many times for a track no camera updated for coast_after_s (GPS alone may have): its
    # re-acquisition after a (mutual) occlusion decides which person the track follows
    reacquire_likelihood_ratio: float = 10.0
    gps_takeover_min_fixes: int = 3  # a unit needs this many fixes before it may take another unit's track
    # two seasoned units exchange their tracks when the exchanged pairing's forgotten-average GPS cost
    # (d^2 + ln det S per fix) is lower by this much (inf: never)
    gps_swap_margin: float = 6.0
    # camera pixel noise as Student-t with this many degrees of freedom (nu) instead of Gaussian: an applied
    # pairing with squared Mahalanobis innovation d2 updates with R scaled by max(1, (nu + d2) / (nu + 2))
    # (the Student-t filter's weight, Roth et al. 2013, never below R).  A far-off detection of a crowd is
    # often someone else's (an untracked newcomer, or a neighbour whose own detection was missed), and a
    # full-weight update pulls the track along its loosely known depth onto that person.  Dimensionless,
    # >= 0; inf: Gaussian (every pairing at full weight)
    camera_noise_dof: float = 1.0
    seed: int | None = None  # UUID generator seed (None: OS entropy); tests fix it


@dataclass
class TrackEstimate:
    """A track as published (state predicted to the requested time)."""

    id: str
    status: int
    existence_probability: float
    position_m: np.ndarray  # (3,)
    velocity_m_s: np.ndarray  # (3,)
    covariance: np.ndarray  # (6, 6) of [x, y, z, vx, vy, vz]
    last_update_s: float
    updated_by: list[str]
    ground_truth_id: str
    born_s: float


@dataclass
class _Meta:
    id: str
    born_s: float
    status: int = STATUS_TENTATIVE
    history: list[bool] = field(default_factory=list)  # last N opportunities, hit or miss
    n_hits: int = 0
    last_update_s: float = 0.0
    updated_by: dict[str, float] = field(default_factory=dict)
    gt_counts: Counter = field(default_factory=Counter)
    gps_unit: str | None = None
    camera_update_s: float = -math.inf  # last applied camera update (an ambiguous pairing is a hit only)
    gps_born: bool = False  # born from a GPS fix: tentative until gps_birth_confirm_hits, kept meanwhile

    @property
    def candidate(self) -> bool:
        """A tentative track that may still be clutter or a duplicate (M-of-N, short deletion, merged
        away first); a GPS-born one awaiting its next hit is a person and is kept like a confirmed one."""
        return self.status == STATUS_TENTATIVE and not self.gps_born

    def copy(self) -> _Meta:
        return _Meta(
            self.id,
            self.born_s,
            self.status,
            list(self.history),
            self.n_hits,
            self.last_update_s,
            dict(self.updated_by),
            Counter(self.gt_counts),
            self.gps_unit,
            self.camera_update_s,
            self.gps_born,
        )


@dataclass(eq=False)  # identity semantics: list.remove must not compare numpy fields
class _Pending:
    """An unexplained detection waiting for a partner from another camera (triangulation birth)."""

    t_s: float
    camera_id: str
    origin_m: np.ndarray
    dir_m: np.ndarray
    key: tuple
    gt_id: str
    uv_px: np.ndarray
    cov_px2: np.ndarray
    pan: float
    tilt: float
    zoom: float


def _unambiguous(cost: np.ndarray, r: np.ndarray, c: np.ndarray, margin: float | np.ndarray) -> np.ndarray:
    """(A,) True where the GNN pair (r[a], c[a]) beats every one-step alternative by margin.

    cost (K, M) is -2 log-likelihood (d^2 + ln det S, _BIG_COST outside the gate).  Alternatives of a pair
    (a 2-opt neighbourhood of the assignment, each with the same numbers of misses and false alarms, so
    their costs compare directly): swapping detections with another assigned pair, the track taking an
    unassigned detection instead, or an unassigned track taking the detection.  A gap below margin means
    the likelihood ratio is below exp(margin / 2): the pairing is not worth committing to.
    """
    base = cost[r, c]  # (A,)
    gap = np.full(r.size, np.inf)
    if r.size > 1:
        swap = cost[r[:, None], c[None, :]] + cost[r[None, :], c[:, None]] - base[:, None] - base[None, :]
        np.fill_diagonal(swap, np.inf)
        gap = np.minimum(gap, swap.min(axis=1))
    free_d = np.ones(cost.shape[1], dtype=bool)
    free_d[c] = False
    if free_d.any():
        gap = np.minimum(gap, cost[r][:, free_d].min(axis=1) - base)
    free_t = np.ones(cost.shape[0], dtype=bool)
    free_t[r] = False
    if free_t.any():
        gap = np.minimum(gap, cost[free_t][:, c].min(axis=0) - base)
    return gap >= margin


def _with_pose_cache(cam: PtzCamera) -> PtzCamera:
    """A shallow copy of cam whose R_cam_map remembers its last scalar (pan, tilt).

    project, jacobian and the birth back-projection of one frame all rebuild the same rotation; for a
    static or dwelling camera it is the same for many frames.  The copy leaves the caller's object alone.
    """
    c = copy.copy(cam)
    base = type(cam).R_cam_map
    memo: dict[tuple[float, float], np.ndarray] = {}

    def R_cam_map(pan, tilt):
        if (isinstance(pan, float | int) and isinstance(tilt, float | int)) or (
            np.ndim(pan) == 0 and np.ndim(tilt) == 0
        ):
            key = (float(pan), float(tilt))
            R = memo.get(key)
            if R is None:
                if len(memo) > 64:
                    memo.clear()
                R = memo[key] = base(c, pan, tilt)
            return R
        return base(c, pan, tilt)

    c.R_cam_map = R_cam_map
    return c


class Tracker:
    """Multi-target tracker core.  Feed ``add_camera_frame`` / ``add_gps_fix``; read ``tracks``."""

    def __init__(
        self,
        cameras: dict[str, PtzCamera] | list[PtzCamera] | None = None,
        config: TrackerConfig | None = None,
        datum: tuple[float, float, float] | None = None,
    ) -> None:
        self.config = cfg = config or TrackerConfig()
        if isinstance(cameras, list | tuple):
            cameras = {c.camera_id: c for c in cameras}
        self.cameras: dict[str, PtzCamera] = {k: _with_pose_cache(c) for k, c in (cameras or {}).items()}
        self.datum = None if datum is None else tuple(float(v) for v in datum)
        self.model = MotionModel(
            cfg.motion_order,
            q=[cfg.q_horizontal_m2_s3, cfg.q_horizontal_m2_s3, cfg.q_vertical_m2_s3],
            ground_plane_z=cfg.target_center_height_m if cfg.ground_plane else None,
            ground_plane_sigma_m=cfg.center_height_sigma_m,
            vertical_random_walk_sigma_v_m_s=(cfg.vertical_velocity_sigma_m_s
                                              if cfg.vertical_model == "P" and cfg.motion_order == "PV"
                                              else None),
        )
        n = self.model.state_dim
        # chi-square quantiles (chdtri(k, 1 - p) = chi2.ppf(p, k); scipy.special, not scipy.stats, whose
        # import costs about 0.35 s per process)
        self._gate2 = float(chdtri(2, 1.0 - cfg.gate_probability))
        self._suppress2 = float(chdtri(2, 1.0 - cfg.birth_suppress_probability))
        self._gps_gate = {k: float(chdtri(k, 1.0 - cfg.gps_gate_probability)) for k in (2, 3)}
        self._merge_gate = float(chdtri(3, 1.0 - cfg.merge_gate_probability))
        ratio = cfg.ambiguity_likelihood_ratio
        self._ambiguity_cost = 2.0 * math.log(ratio) if ratio > 1.0 else math.inf
        reacq = max(cfg.reacquire_likelihood_ratio, ratio)
        self._reacquire_cost = 2.0 * math.log(reacq) if reacq > 1.0 else math.inf
        self._rng = random.Random(cfg.seed)
        self._fq_cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self._issued: set[str] = set()
        # filter state
        self._t = -math.inf
        self._t_house = -math.inf
        self._merge_pending = False
        self._X = np.zeros((0, n))
        self._P = np.zeros((0, n, n))
        self._meta: list[_Meta] = []
        self._unit_track: dict[str, str] = {}
        self._unit_scores: dict[str, dict[str, float]] = {}
        # per unit: squared Mahalanobis distance of its latest fix to the track it then held; its fix count
        self._unit_fit: dict[str, float] = {}
        self._unit_nfix: Counter = Counter()
        self._pending: list[_Pending] = []
        # replay machinery
        self._log: list[tuple[float, int, object]] = []  # (t_s, seq, measurement), time-ordered
        self._log_offset = 0  # absolute index of self._log[0]
        self._snaps: list[tuple[float, int, tuple]] = [(-math.inf, 0, self._state())]
        self._seq = 0
        self._birth_ids: dict[tuple, tuple[str, float]] = {}
        self._replaying = False
        self.rejections: Counter = Counter()
        self.stats: Counter = Counter()

    # ------------------------------------------------------------------ public API
    @property
    def filter_time_s(self) -> float:
        return self._t

    @property
    def n_tracks(self) -> int:
        return len(self._meta)

    def add_camera(self, cam: PtzCamera) -> None:
        """Register (or replace, e.g. after a new CameraInfo) a camera model."""
        self.cameras[cam.camera_id] = _with_pose_cache(cam)

    def add_camera_frame(self, frame: CameraFrame, now_s: float | None = None) -> str | None:
        """Validate and apply one camera frame.  Returns None or the frame-level rejection reason."""
        reason = validate_frame_header(frame)
        if reason is None and frame.camera_id not in self.cameras:
            reason = "unknown_camera"
        if reason is None:
            reason = self._check_time(frame.t_s, now_s)
        if reason is not None:
            self.rejections[reason] += 1
            return reason
        valid, reasons = detection_validity(frame)
        self.rejections.update(reasons)
        if not valid.all():
            frame = CameraFrame(
                frame.camera_id,
                frame.t_s,
                frame.pan_rad,
                frame.tilt_rad,
                frame.zoom,
                np.asarray(frame.uv_px, dtype=float)[valid],
                np.asarray(frame.cov_px2, dtype=float)[valid],
                None if frame.gt_ids is None else [g for g, v in zip(frame.gt_ids, valid, strict=True) if v],
                frame.frame_index,
            )
        self.stats["frames"] += 1
        self.stats["detections"] += frame.n
        self._submit(frame.t_s, frame)
        return None

    def add_gps_fix(self, fix: GpsFix, now_s: float | None = None) -> str | None:
        """Validate and apply one GPS fix.  Returns None or the rejection reason."""
        reason = validate_gps(fix) or self._check_time(fix.t_s, now_s)
        if reason is not None:
            self.rejections[reason] += 1
            return reason
        self.stats["gps_fixes"] += 1
        self._submit(fix.t_s, fix)
        return None

    def tracks(
        self, t_s: float | None = None, include_tentative: bool = True, updated_window_s: float = 0.5
    ) -> list[TrackEstimate]:
        """Track estimates predicted to t_s (default: the filter time; never before it).

        updated_by lists the sensors that updated the track within updated_window_s of its last update.
        """
        if not self._meta:
            return []
        X, P = self._X, self._P
        t = self._t if t_s is None or t_s <= self._t else float(t_s)
        if t > self._t:
            X, P = kalman.predict(X, P, self.model.F(t - self._t), self.model.Q(t - self._t))
        A = self.model.n_axes
        nd = self.model.n_derivs
        out = []
        for i, m in enumerate(self._meta):
            if not include_tentative and m.status == STATUS_TENTATIVE:
                continue
            cov = np.zeros((6, 6))
            k = min(2, nd) * A
            cov[:k, :k] = P[i, :k, :k]
            vel = X[i, A : 2 * A] if nd >= 2 else np.zeros(3)
            gt = m.gt_counts.most_common(1)[0][0] if m.gt_counts else ""
            out.append(
                TrackEstimate(
                    m.id,
                    m.status,
                    self._existence(m, t),
                    X[i, :A].copy(),
                    np.array(vel, dtype=float),
                    cov,
                    m.last_update_s,
                    sorted(s for s, ts in m.updated_by.items() if ts >= m.last_update_s - updated_window_s),
                    gt,
                    m.born_s,
                )
            )
        return out

    def state_arrays(self) -> tuple[list[str], np.ndarray, np.ndarray, float]:
        """(ids, x (N, n), P (N, n, n), filter time): the planner's starting point (x0-, P0-)."""
        return [m.id for m in self._meta], self._X.copy(), self._P.copy(), self._t

    # ------------------------------------------------------------------ time ordering
    def _check_time(self, t_s: float, now_s: float | None) -> str | None:
        if now_s is not None and t_s > now_s + self.config.max_future_s:
            return "future_stamp"
        if now_s is not None and t_s < now_s - self.config.max_age_s:
            return "too_old"  # stale against the clock, even before the filter has started
        if t_s < self._t - self.config.max_lag_s:
            return "too_old"
        return None

    def _submit(self, t_s: float, meas: object) -> None:
        self._seq += 1
        if t_s >= self._t:
            self._maybe_snapshot(t_s)
            self._apply(meas)
            self._log.append((t_s, self._seq, meas))
        else:
            self._replay_with(t_s, meas)
        self._trim()

    def _maybe_snapshot(self, t_s: float) -> None:
        last_t = self._snaps[-1][0]
        if t_s - last_t >= self.config.snapshot_period_s and self._t > -math.inf:
            self._snaps.append((self._t, self._log_offset + len(self._log), self._state()))

    def _replay_with(self, t_s: float, meas: object) -> None:
        """Buffer and replay: restore the newest snapshot at or before t_s, re-apply the log after it."""
        self.stats["replays"] += 1
        # the snapshot must precede every log entry later than t_s
        times = [e[0] for e in self._log]
        pos = bisect.bisect_right(times, t_s)  # insertion point of the new measurement
        abs_pos = self._log_offset + pos
        k = len(self._snaps) - 1
        while k > 0 and self._snaps[k][1] > abs_pos:
            k -= 1
        _, snap_abs, state = self._snaps[k]
        del self._snaps[k + 1 :]
        before = ([m.id for m in self._meta], self._X[:, :3].copy(), self._P[:, :3, :3].copy())
        self._restore(state)
        rel = snap_abs - self._log_offset
        tail = [*self._log[rel:pos], (t_s, self._seq, meas), *self._log[pos:]]
        del self._log[rel:]
        self._replaying = True
        try:
            for t_e, seq_e, m_e in tail:
                self._maybe_snapshot(t_e)
                self._apply(m_e)
                self._log.append((t_e, seq_e, m_e))
        finally:
            self._replaying = False
        self._keep_ids_across_replay(*before)

    def _keep_ids_across_replay(self, old_ids: list[str], old_pos: np.ndarray, old_P: np.ndarray) -> None:
        """Give tracks born anew during a replay the id of the pre-replay track they replace.

        A late measurement can change which detection starts a track (so its birth key and UUID), but
        the track is the same: the id the outside world has seen stays (GNN on position, 3D gate).
        """
        new_ids = [m.id for m in self._meta]
        lost = [i for i, tid in enumerate(old_ids) if tid not in set(new_ids)]
        fresh = [j for j, tid in enumerate(new_ids) if tid not in set(old_ids)]
        if not lost or not fresh:
            return
        diff = old_pos[lost][:, None] - self._X[fresh][:, None, :3].swapaxes(0, 1)
        d2 = kalman.mahalanobis_sq(diff, old_P[lost][:, None] + self._P[fresh][None, :, :3, :3])
        r, c = linear_sum_assignment(np.where(d2 < self._merge_gate, d2, _BIG_COST))
        for i, j in zip(r, c, strict=True):
            if d2[i, j] >= self._merge_gate:
                continue
            new_id, old_id = new_ids[fresh[j]], old_ids[lost[i]]
            self._meta[fresh[j]].id = old_id
            for u, tid in list(self._unit_track.items()):
                if tid == new_id:
                    self._unit_track[u] = old_id
            for key, (tid, bt) in list(self._birth_ids.items()):
                if tid == new_id:
                    self._birth_ids[key] = (old_id, bt)
            for sc in self._unit_scores.values():
                if new_id in sc:
                    sc[old_id] = sc.pop(new_id)
            self.stats["ids_kept_in_replay"] += 1

    def _trim(self) -> None:
        """Forget log entries and snapshots that can no longer be needed (older than the lag)."""
        horizon = self._t - self.config.max_lag_s
        # keep the newest snapshot at or before the horizon and everything after it
        k = 0
        for i, (st, _, _) in enumerate(self._snaps):
            if st <= horizon:
                k = i
        if k > 0:
            del self._snaps[:k]
        drop = self._snaps[0][1] - self._log_offset
        if drop > 0:
            del self._log[:drop]
            self._log_offset += drop
        if len(self._birth_ids) > 256:
            old = [key for key, (_, bt) in self._birth_ids.items() if bt < horizon - 1.0]
            for key in old:
                del self._birth_ids[key]

    def _state(self) -> tuple:
        return (
            self._t,
            self._X.copy(),
            self._P.copy(),
            [m.copy() for m in self._meta],
            dict(self._unit_track),
            {u: dict(v) for u, v in self._unit_scores.items()},
            list(self._pending),
            self.datum,
            self._t_house,
            self._merge_pending,
            dict(self._unit_fit),
            Counter(self._unit_nfix),
        )

    def _restore(self, s: tuple) -> None:
        (self._t, X, P, meta, units, scores, pending, self.datum, self._t_house, self._merge_pending, fit,
         nfix) = s
        self._unit_fit, self._unit_nfix = dict(fit), Counter(nfix)
        self._unit_scores = {u: dict(v) for u, v in scores.items()}
        self._X, self._P = X.copy(), P.copy()
        self._meta = [m.copy() for m in meta]
        self._unit_track = dict(units)
        self._pending = list(pending)

    # ------------------------------------------------------------------ filter core
    def _apply(self, meas: object) -> None:
        if isinstance(meas, CameraFrame):
            self._apply_frame(meas)
        else:
            self._apply_gps(meas)

    def _advance(self, t_s: float) -> None:
        """Predict every track to t_s (Eq. 15-16); every housekeeping_period_s also set coasting and
        delete silent or too uncertain tracks (and ask for a duplicate check)."""
        if self._meta and t_s > self._t:
            dt = t_s - self._t
            FQ = self._fq_cache.get(dt)
            if FQ is None:  # cameras at fixed rates repeat the same few intervals
                if len(self._fq_cache) > 256:
                    self._fq_cache.clear()
                FQ = self._fq_cache[dt] = (self.model.F(dt), self.model.Q(dt))
            self._X, self._P = kalman.predict(self._X, self._P, *FQ)
        if t_s > self._t:
            self._t = t_s
        if not self._meta or t_s - self._t_house < self.config.housekeeping_period_s:
            return
        self._t_house = t_s
        self._merge_pending = True
        cfg = self.config
        sigma2 = np.max(np.diagonal(self._P[:, :3, :3], axis1=1, axis2=2), axis=1)
        keep = np.ones(len(self._meta), dtype=bool)
        for i, m in enumerate(self._meta):
            silent = t_s - m.last_update_s
            if silent > (cfg.tentative_delete_after_s if m.candidate else cfg.delete_after_s):
                keep[i] = False
            elif silent > cfg.coast_after_s and m.status != STATUS_TENTATIVE:
                m.status = STATUS_COASTING
        keep &= sigma2 <= cfg.max_position_sigma_m**2
        if not keep.all():
            self._delete(~keep)

    def _delete(self, mask: np.ndarray) -> None:
        gone = {m.id for m, d in zip(self._meta, mask, strict=True) if d}
        self.stats["deleted"] += len(gone)
        self._X = self._X[~mask]
        self._P = self._P[~mask]
        self._meta = [m for m, d in zip(self._meta, mask, strict=True) if not d]
        self._unit_track = {u: tid for u, tid in self._unit_track.items() if tid not in gone}
        for sc in self._unit_scores.values():
            for tid in gone & sc.keys():
                del sc[tid]

    def _new_id(self, key: tuple, t_s: float) -> str:
        if key in self._birth_ids:
            return self._birth_ids[key][0]
        while True:
            tid = str(uuid.UUID(int=self._rng.getrandbits(128), version=4))
            if tid not in self._issued:
                break
        self._issued.add(tid)
        self._birth_ids[key] = (tid, t_s)
        return tid

    def _birth(self, key: tuple, t_s: float, pos_m: np.ndarray, pos_cov: np.ndarray, status: int,
               sensor: str, gt_id: str) -> None:
        x = self.model.initial_state(pos_m)
        P = self.model.initial_covariance(pos_cov, velocity_sigma_m_s=self.config.initial_velocity_sigma_m_s)
        if (self.model.n_derivs >= 2 and self.model.ground_plane_z is None
                and self.model.vertical_random_walk_sigma_v_m_s is None):
            # people walk on the ground: their centre hardly moves vertically.  A loose vertical velocity
            # lets a far camera's depth error leak into z (the ray's slope couples them) and drift the track
            vz = self.model.n_axes + 2
            P[vz, vz] = self.config.initial_vertical_velocity_sigma_m_s**2
        m = _Meta(self._new_id(key, t_s), t_s, status, [True], 1, t_s, {sensor: t_s})
        if sensor in self.cameras:
            m.camera_update_s = t_s
        if gt_id:
            m.gt_counts[gt_id] += 1
        self._X = np.concatenate([self._X, x[None]])
        self._P = np.concatenate([self._P, P[None]])
        self._meta.append(m)
        self.stats["births"] += 1
        self._merge_pending = True

    def _record(self, idx: np.ndarray, hit: np.ndarray, t_s: float, sensor: str,
                gt_ids: list[str] | None = None) -> None:
        """Book-keeping of observation opportunities idx (K,) with hit flags; confirmation M of N."""
        W, M = self.config.confirm_window, self.config.confirm_hits
        meta = self._meta
        dead = None
        gts = gt_ids if gt_ids is not None else [""] * len(idx)
        for i, h, g in zip(idx.tolist(), hit.tolist(), gts, strict=True):
            m = meta[i]
            hist = m.history
            hist.append(h)
            if len(hist) > W:
                del hist[0]
            if h:
                m.n_hits += 1
                m.last_update_s = t_s
                m.updated_by[sensor] = t_s
                if g:
                    m.gt_counts[g] += 1
                if (m.status != STATUS_TENTATIVE or sum(hist) >= M
                        or (m.gps_born and m.n_hits >= self.config.gps_birth_confirm_hits)):
                    m.status = STATUS_CONFIRMED
            elif m.candidate and len(hist) >= W and sum(hist) < M:
                # a tentative track that cannot reach M hits in its window any more dies
                if dead is None:
                    dead = np.zeros(len(meta), dtype=bool)
                dead[i] = True
        if dead is not None:
            self._delete(dead)

    def _apply_frame(self, fr: CameraFrame) -> None:
        self._advance(fr.t_s)
        cam = self.cameras[fr.camera_id]
        Z = np.asarray(fr.uv_px, dtype=float).reshape(-1, 2)
        R = np.asarray(fr.cov_px2, dtype=float).reshape(-1, 2, 2)
        M, N = Z.shape[0], len(self._meta)
        explained = np.zeros(M, dtype=bool)
        if N:
            X, P = self._X, self._P
            pos = X[:, :3]
            pan, tilt, zoom = fr.pan_rad, fr.tilt_rad, fr.zoom
            uvp, depth, J_all = cam.project_with_jacobian(pos, pan, tilt, zoom)  # (N,2), (N,), (N,2,3)
            u, v = uvp[:, 0], uvp[:, 1]
            # uv is finite in front of the camera (comparisons with NaN do not warn); the projection is only
            # linearisable when the track is surely in front: a loose track straddling the camera's plane
            # (say a GPS-born one beside or behind it) would project to thousands of px of uncertainty and
            # gate every detection of the frame
            ok = depth > 0.1
            k_depth = self.config.min_depth_sigmas
            if k_depth > 0.0:
                ax = cam.R_cam_map(pan, tilt)[2]  # the optical axis in the map frame (R_cam_map is cached)
                ok &= depth * depth > k_depth * k_depth * ((P[:, :3, :3] @ ax) @ ax)
            inside = ok & (u >= 0) & (u <= cam.width_px) & (v >= 0) & (v <= cam.height_px)
            assigned_t = assigned_d = None
            if M and ok.any():
                all_ok = bool(ok.all())
                oi = None if all_ok else np.flatnonzero(ok)
                P_o, up, J = (P, uvp, J_all) if all_ok else (P[oi], uvp[oi], J_all[oi])
                H = self.model.H_from_position(J)  # (K,2,n)
                HPH = kalman.innovation_covariance(P_o, H, 0.0)  # (K,2,2)
                # S_km = H P H^T + R_m (K, M) per entry, 2x2 inverse in closed form (S, R symmetric)
                s00 = HPH[:, 0, 0, None] + R[None, :, 0, 0]
                s01 = HPH[:, 0, 1, None] + R[None, :, 0, 1]
                s11 = HPH[:, 1, 1, None] + R[None, :, 1, 1]
                y0 = Z[None, :, 0] - up[:, 0, None]
                y1 = Z[None, :, 1] - up[:, 1, None]
                det = s00 * s11 - s01 * s01
                d2 = (s11 * y0 * y0 - 2.0 * s01 * y0 * y1 + s00 * y1 * y1) / det
                logdet = np.log(det)
                if self.config.clutter_per_frame > 0.0:
                    # a pairing must also beat the false-alarm hypothesis, N(y; 0, S) > clutter density per
                    # px^2: a loose track seen through a zoomed lens spreads over hundreds of px, so a far-off
                    # detection in its gate is likelier a false alarm (or someone else) than that person
                    lam = self.config.clutter_per_frame / (cam.width_px * cam.height_px)
                    gated = d2 < np.minimum(self._gate2, -2.0 * math.log(2.0 * math.pi * lam) - logdet)
                else:
                    gated = d2 < self._gate2
                explained = (d2 < self._suppress2).any(axis=0)
                if gated.any():
                    cost = np.where(gated, d2 + logdet, _BIG_COST)
                    r, c = linear_sum_assignment(cost)
                    good = gated[r, c]
                    if not good.all():
                        r, c = r[good], c[good]
                    ti = r if all_ok else oi[r]
                    assigned_t, assigned_d = ti, c
                    # a pair can only be ambiguous if its track gates another detection or its detection
                    # another track (every other alternative costs _BIG_COST): the common sparse case is free
                    if (self._ambiguity_cost < math.inf and r.size
                            and ((gated.sum(axis=1) > 1)[r] | (gated.sum(axis=0) > 1)[c]).any()):
                        sure = self._sure_pairs(cost, r, c, oi)
                        if not sure.all():
                            self.stats["camera_ambiguous"] += int((~sure).sum())
                            r, c, ti = r[sure], c[sure], ti[sure]
                    if r.size:
                        Rc = R[c]
                        nu = self.config.camera_noise_dof
                        if math.isfinite(nu):
                            # Student-t pixel noise: a detection far out in the gate weighs less (see config)
                            w = (nu + d2[r, c]) / (nu + 2.0)
                            if (w > 1.0).any():
                                Rc = Rc * np.maximum(w, 1.0)[:, None, None]
                                self.stats["camera_downweighted"] += int((w > 1.0).sum())
                        xs, Ps, _, _ = kalman.update(X[ti], P[ti], Z[c], up[r], H[r], Rc)
                        X[ti] = xs
                        P[ti] = Ps
                        for i in ti.tolist():
                            self._meta[i].camera_update_s = fr.t_s
                    self.stats["camera_updates"] += len(r)
            # opportunities: tracks inside the frame, plus assigned ones
            if assigned_t is None:
                opp = np.flatnonzero(inside)
                hit = np.zeros(opp.size, dtype=bool)
            else:
                is_hit = np.zeros(N, dtype=bool)
                is_hit[assigned_t] = True
                opp = np.flatnonzero(inside | is_hit)
                hit = is_hit[opp]
            gts = None
            if fr.gt_ids is not None:
                det_of = {} if assigned_t is None else dict(zip(assigned_t.tolist(), assigned_d.tolist(),
                                                                strict=True))
                gts = [fr.gt_ids[det_of[i]] if i in det_of else "" for i in opp.tolist()]
            self._record(opp, hit, fr.t_s, fr.camera_id, gts)
        new = np.flatnonzero(~explained)
        if new.size:
            self._births_from_detections(fr, cam, new, Z, R)
        if self._merge_pending:
            self._merge_pending = False
            self._merge_duplicates()

    def _sure_pairs(self, cost: np.ndarray, r: np.ndarray, c: np.ndarray,
                    oi: np.ndarray | None) -> np.ndarray:
        """(A,) which GNN pairs of this frame to apply (delayed commitment, see _unambiguous).

        Tentative tracks are no alternative and always take their GNN detection: a fresh duplicate must
        not starve the track it duplicates (the merge removes it)."""
        rows = np.arange(cost.shape[0]) if oi is None else oi
        tent = np.array([self._meta[i].candidate for i in rows.tolist()], dtype=bool)
        alt = np.where(tent[:, None], _BIG_COST, cost)
        margin: float | np.ndarray = self._ambiguity_cost
        if self._reacquire_cost > self._ambiguity_cost:
            t0 = self._t - self.config.coast_after_s
            coast = np.array([self._meta[i].camera_update_s < t0 for i in rows[r].tolist()], dtype=bool)
            if coast.any():
                margin = np.where(coast, self._reacquire_cost, self._ambiguity_cost)
        return _unambiguous(alt, r, c, margin) | tent[r]

    def _births_from_detections(self, fr: CameraFrame, cam: PtzCamera, idx: np.ndarray, Z: np.ndarray,
                                R: np.ndarray) -> None:
        cfg = self.config
        self._pending = [p for p in self._pending if fr.t_s - p.t_s <= cfg.birth_window_s]
        dirs = pixel_rays(cam, Z[idx], fr.pan_rad, fr.tilt_rad, fr.zoom)
        origin = cam.position_m
        for k, j in enumerate(idx):
            key = (fr.camera_id, fr.t_s, int(j))
            gt = fr.gt_ids[j] if fr.gt_ids is not None else ""
            if cfg.birth_triangulation and self._try_triangulation(fr, cam, key, dirs[k], Z[j], R[j], gt):
                continue
            if cfg.birth_ground_plane and self._ground_plane_birth(fr, cam, key, dirs[k], Z[j], R[j], gt):
                continue
            if cfg.birth_triangulation:
                self._pending.append(_Pending(fr.t_s, fr.camera_id, origin, dirs[k], key, gt, Z[j], R[j],
                                              fr.pan_rad, fr.tilt_rad, fr.zoom))

    def _try_triangulation(self, fr, cam, key, d, z, Rz, gt) -> bool:
        cfg = self.config
        cands = [p for p in self._pending if p.camera_id != fr.camera_id]
        if not cands:
            return False
        o1 = np.stack([p.origin_m for p in cands])
        d1 = np.stack([p.dir_m for p in cands])
        mid, gap, s1, s2 = triangulate_two_rays(o1, d1, cam.position_m[None], d[None])
        lo, hi = cfg.birth_min_depth_m, cfg.birth_max_depth_m
        zlo, zhi = cfg.birth_z_range_m
        # a plausible person: both rays forward, they nearly meet, and at a body-centre height (ghost
        # intersections of two different people's rays mostly land under ground or in the air)
        okm = ((gap < cfg.birth_max_ray_gap_m) & (s1 > lo) & (s2 > lo) & (s1 < hi) & (s2 < hi)
               & (mid[:, 2] >= zlo) & (mid[:, 2] <= zhi))
        if not okm.any():
            return False
        b = int(np.argmin(np.where(okm, gap, np.inf)))
        p = cands[b]
        cam1 = self.cameras[p.camera_id]
        # covariance: propagate both pixel covariances through the triangulation numerically
        def tri_a(uv):
            da = pixel_rays(cam1, uv, p.pan, p.tilt, p.zoom)
            return triangulate_two_rays(cam1.position_m[None], da, cam.position_m[None], d[None])[0]

        def tri_b(uv):
            db = pixel_rays(cam, uv, fr.pan_rad, fr.tilt_rad, fr.zoom)
            return triangulate_two_rays(cam1.position_m[None], p.dir_m[None], cam.position_m[None], db)[0]

        Ja = numeric_point_jacobian(tri_a, p.uv_px[None])[0]
        Jb = numeric_point_jacobian(tri_b, z[None])[0]
        motion = (cfg.initial_velocity_sigma_m_s * (fr.t_s - p.t_s)) ** 2 + gap[b] ** 2 + 0.05**2
        cov = Ja @ p.cov_px2 @ Ja.T + Jb @ Rz @ Jb.T + np.eye(3) * motion
        pos, cov = self._with_height_prior(mid[b], cov)
        self._pending.remove(p)
        self._birth(("tri", p.key, key), fr.t_s, pos, cov, STATUS_TENTATIVE, fr.camera_id, gt)
        if p.gt_id:
            self._meta[-1].gt_counts[p.gt_id] += 1
        self._meta[-1].updated_by[p.camera_id] = p.t_s
        self.stats["births_triangulation"] += 1
        return True

    def _with_height_prior(self, pos_m: np.ndarray, cov_m2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Condition a birth estimate on the centre-height prior z ~ N(target_center_height_m,
        center_height_sigma_m^2): a scalar Kalman update on z (Eq. 17-19 with H = e_z).  Far cameras'
        depth errors are strongly correlated with z along their rays, so the prior also tightens depth.
        Applied once per track (a prior, not a repeated measurement), so the filter stays consistent."""
        cfg = self.config
        if self.model.ground_plane_z is not None:
            return pos_m, cov_m2
        s = cov_m2[2, 2] + cfg.center_height_sigma_m**2
        k = cov_m2[:, 2] / s
        pos = pos_m + k * (cfg.target_center_height_m - pos_m[2])
        cov = cov_m2 - np.outer(k, cov_m2[2, :])
        return pos, 0.5 * (cov + cov.T)

    def _ground_plane_birth(self, fr, cam, key, d, z, Rz, gt) -> bool:
        cfg = self.config
        h = cfg.target_center_height_m
        pt, s = intersect_plane_z(cam.position_m, d[None], h)
        if not (cfg.birth_min_depth_m < s[0] < cfg.birth_max_depth_m):
            return False

        def on_plane(uv, hh=h):
            rays = pixel_rays(cam, uv, fr.pan_rad, fr.tilt_rad, fr.zoom)
            return intersect_plane_z(cam.position_m, rays, hh)[0]

        Ju = numeric_point_jacobian(on_plane, z[None])[0]
        dh = 0.05
        Jh = (on_plane(z[None], h + dh) - on_plane(z[None], h - dh))[0] / (2 * dh)
        cov = Ju @ Rz @ Ju.T + np.outer(Jh, Jh) * cfg.center_height_sigma_m**2 + np.eye(3) * 0.05**2
        if np.linalg.eigvalsh(cov[:2, :2])[-1] > cfg.birth_ground_plane_max_sigma_m**2:
            # a far, grazing view: the height prior fixes the depth too loosely (the ray meets the plane at a
            # shallow angle); such a track would gobble its neighbours' detections.  Wait for a second camera
            # (triangulation) or a GPS fix instead.
            self.stats["births_ground_plane_declined"] += 1
            return False
        self._birth(("gp", key), fr.t_s, pt[0], cov, STATUS_TENTATIVE, fr.camera_id, gt)
        self.stats["births_ground_plane"] += 1
        return True

    def _merge_duplicates(self) -> None:
        """Delete tracks that duplicate another (3D Mahalanobis gate on the position difference).

        Of a duplicate pair the weaker goes: a tentative track before a confirmed one, then the one with
        the larger position uncertainty (a coasting copy drifting onto a well-measured track).  Two
        confirmed tracks merge only closer than merge_max_distance_m, never when two different GPS units
        hold them and never when one camera frame recently gave each its own detection (two people
        crossing, not duplicates); a GPS binding moves to the survivor.
        """
        N = len(self._meta)
        if N < 2:
            return
        pos = self._X[:, :3]
        Pp = self._P[:, :3, :3]
        diff = pos[:, None] - pos[None]  # (N,N,3)
        # cheap exclusion: d^2 >= |diff|^2 / trace(S), so pairs with |diff|^2 > gate * trace(S) cannot merge
        tr3 = np.trace(Pp, axis1=1, axis2=2)
        e2 = np.einsum("ijk,ijk->ij", diff, diff)
        cand = e2 <= self._merge_gate * (tr3[:, None] + tr3[None])
        np.fill_diagonal(cand, False)
        if not cand.any():
            return
        ci, cj = np.nonzero(cand)
        d2 = np.full((N, N), np.inf)
        d2[ci, cj] = kalman.mahalanobis_sq(diff[ci, cj], Pp[ci] + Pp[cj])
        if not (d2 < self._merge_gate).any():
            return
        # (a GPS-born track awaiting its second hit is an established person, not a tentative duplicate)
        tent = np.array([m.candidate for m in self._meta], dtype=bool)
        unc = np.trace(Pp, axis1=1, axis2=2)
        # weakness rank: tentative first, then larger uncertainty
        weak = tent[:, None] & ~tent[None] | ((tent[:, None] == tent[None]) & (unc[:, None] > unc[None]))
        # two people cannot stand closer than merge_max_distance_m: beyond that only tentatives merge
        near = e2 <= self.config.merge_max_distance_m**2
        ok = (d2 < self._merge_gate) & weak & (near | tent[:, None])
        mask = np.zeros(N, dtype=bool)
        unit_of = {tid: u for u, tid in self._unit_track.items()}
        meta = self._meta
        for i, j in zip(*np.nonzero(ok), strict=True):
            if mask[j] or mask[i]:
                continue
            ui, uj = unit_of.get(meta[i].id), unit_of.get(meta[j].id)
            if ui is not None and uj is not None:
                continue  # carried by two different GPS units: two people
            mi, mj = meta[i], meta[j]
            if not tent[i] and not tent[j] and self._co_observed(mi, mj):
                continue  # one camera frame recently gave each its own detection: two people side by side
            if not tent[i] and (ui is not None or (uj is None and mi.born_s < mj.born_s)):
                # the weaker copy is the established identity (older or GPS-bound): it survives with the
                # better state, so a late duplicate that got confirmed first never replaces the id
                self._X[i], self._P[i] = self._X[j], self._P[j]
                mi.last_update_s = max(mi.last_update_s, mj.last_update_s)
                for sensor, ts in mj.updated_by.items():
                    mi.updated_by[sensor] = max(ts, mi.updated_by.get(sensor, ts))
                mi.gt_counts.update(mj.gt_counts)
                mi.camera_update_s = max(mi.camera_update_s, mj.camera_update_s)
                mi.status = STATUS_CONFIRMED if STATUS_CONFIRMED in (mi.status, mj.status) else mi.status
                if uj is not None:
                    self._unit_track[uj] = mi.id
                    unit_of[mi.id] = uj
                mask[j] = True
                continue
            if ui is not None:  # the survivor is the same person: it inherits the unit
                self._unit_track[ui] = mj.id
                unit_of[mj.id] = ui
            mask[i] = True
        if mask.any():
            self.stats["merged"] += int(mask.sum())
            self._delete(mask)

    def _co_observed(self, a: _Meta, b: _Meta) -> bool:
        """True when some camera frame within merge_coobserved_window_s assigned a detection to each of
        the two tracks (a person gives one detection per frame, so duplicates never share a frame; two
        people crossing do)."""
        t0 = self._t - self.config.merge_coobserved_window_s
        return any(ts >= t0 and b.updated_by.get(s) == ts and s in self.cameras
                   for s, ts in a.updated_by.items())

    def _apply_gps(self, fix: GpsFix) -> None:
        cfg = self.config
        self._advance(fix.t_s)
        if self.datum is None:
            alt0 = fix.alt_m if np.isfinite(fix.alt_m) else 0.0
            self.datum = (fix.lat_deg, fix.lon_deg, alt0)
        has_alt = bool(np.isfinite(fix.alt_m))
        alt = fix.alt_m if has_alt else self.datum[2]
        enu = geodesy.wgs84_to_enu(fix.lat_deg, fix.lon_deg, alt, self.datum)
        if fix.covariance_type == COVARIANCE_TYPE_UNKNOWN:
            C = np.eye(3) * cfg.gps_default_sigma_m**2
        else:
            C = np.asarray(fix.cov_enu_m2, dtype=float).reshape(3, 3)
            if fix.covariance_type == COVARIANCE_TYPE_DIAGONAL_KNOWN:
                C = np.diag(np.diag(C))
        rows = [0, 1, 2] if has_alt and self.model.ground_plane_z is None else [0, 1]
        z = enu[rows]
        Rm = C[np.ix_(rows, rows)]
        H = self.model.H_from_position(np.eye(3)[rows])  # (m, n)
        idx = self._associate_gps(fix.unit_id, z, H, Rm, len(rows))
        if idx is not None:
            xs, Ps, _, _ = kalman.update(self._X[idx], self._P[idx], z, H @ self._X[idx], H, Rm)
            self._X[idx], self._P[idx] = xs, Ps
            self.stats["gps_updates"] += 1
            self._record(np.array([idx]), np.array([True]), fix.t_s, fix.unit_id, [fix.gt_id])
            return
        if not cfg.birth_from_gps:
            return
        pos = enu.copy()
        cov = C.copy()
        # people stand on the ground: fuse the (poor) GPS altitude with the centre-height prior
        h, vh = cfg.target_center_height_m, cfg.center_height_sigma_m**2
        vg = cov[2, 2] if has_alt else np.inf
        pos[2] = h if not np.isfinite(vg) else (pos[2] * vh + h * vg) / (vh + vg)
        cov[2, :] = cov[:, 2] = 0.0
        cov[2, 2] = vh if not np.isfinite(vg) else vh * vg / (vh + vg)
        confirmed = cfg.gps_birth_confirmed and cfg.gps_birth_confirm_hits <= 1
        status = STATUS_CONFIRMED if confirmed else STATUS_TENTATIVE
        self._birth(("gps", fix.unit_id, fix.t_s), fix.t_s, pos, cov, status, fix.unit_id, fix.gt_id)
        self._meta[-1].gps_born = cfg.gps_birth_confirmed and not confirmed
        self._unit_track[fix.unit_id] = self._meta[-1].id
        self._unit_fit[fix.unit_id] = 0.0
        self.stats["births_gps"] += 1

    def _associate_gps(self, unit: str, z: np.ndarray, H: np.ndarray, Rm: np.ndarray, dof: int) -> int | None:
        """Pick the track a GPS unit's fix updates, or None (then the fix may start a track).

        The unit is carried by one target, so the choice is kept per unit as an exponentially forgotten
        average of d^2 + ln det S over its fixes (a sequential likelihood test): a single noisy fix cannot
        swap units between close targets, but a consistently better track wins within a few fixes.
        Candidates must pass the chi-square gate.  A track held by another unit is taken over only when
        that unit's own latest fix fell outside the track's gate (its carrier has left it), this unit has
        scored the track over at least ``gps_takeover_min_fixes`` fixes, and its score is clearly lower:
        a newcomer's first fixes next to an established track never steal that track's unit.
        """
        if not self._meta:
            return None
        lam = self.config.gps_score_forgetting
        S = kalman.innovation_covariance(self._P, H[None], Rm[None])
        d2 = kalman.mahalanobis_sq(z[None] - self._X @ H.T, S)
        cost = d2 + np.log(np.linalg.det(S))
        ids = [m.id for m in self._meta]
        old = self._unit_scores.get(unit, {})
        scores = {tid: (lam * old[tid] + (1.0 - lam) * c) if tid in old else float(c)
                  for tid, c in zip(ids, cost.tolist(), strict=True)}
        self._unit_scores[unit] = scores
        holder = {tid: u for u, tid in self._unit_track.items() if u != unit}
        gate = self._gps_gate[dof]
        self._unit_nfix[unit] += 1
        seasoned = self._unit_nfix[unit] >= self.config.gps_takeover_min_fixes

        def free_for_me(tid: str) -> bool:
            v = holder.get(tid)
            if v is None:
                return True
            left = self._unit_fit.get(v, np.inf) >= gate
            return seasoned and left and self._unit_scores.get(v, {}).get(tid, np.inf) > scores[tid] + 1.0

        prev = self._unit_track.get(unit)
        if seasoned and prev is not None:
            prev = self._swap_units(unit, prev, scores, d2, ids, gate, holder)
            holder = {tid: u for u, tid in self._unit_track.items() if u != unit}
        # the unit's own track keeps a looser gate: one outlying fix must not start a second track
        cands = [i for i in range(len(ids))
                 if (d2[i] < gate or (ids[i] == prev and d2[i] < 4.0 * gate)) and free_for_me(ids[i])]
        if not cands:
            return None
        best = min(cands, key=lambda i: scores[ids[i]])
        if prev is not None and prev != ids[best]:
            self.stats["gps_rebound"] += 1
        loser = holder.get(ids[best])
        if loser is not None:
            del self._unit_track[loser]
            self.stats["gps_taken_over"] += 1
        self._unit_track[unit] = ids[best]
        self._unit_fit[unit] = float(d2[best])
        return best

    def _swap_units(self, unit: str, prev: str, scores: dict[str, float], d2: np.ndarray, ids: list[str],
                    gate: float, holder: dict[str, str]) -> str:
        """Exchange the bindings of unit (on track prev) and another seasoned unit v (on track B) when the
        exchanged pairing is clearly likelier: scores (forgotten averages of d^2 + ln det S) with
        score_unit(B) + score_v(prev) + gps_swap_margin < score_unit(prev) + score_v(B).  Two units
        swapped while their carriers walked close together (cameras then keep each track on its person)
        never leave each other's gates, so the one-sided takeover would keep them swapped for good.
        Returns the unit's track after the test."""
        margin = self.config.gps_swap_margin
        if not math.isfinite(margin):
            return prev
        own = scores.get(prev, math.inf)
        best, best_gain = None, margin
        for i, tid in enumerate(ids):
            v = holder.get(tid)
            if v is None or tid == prev or d2[i] >= gate:
                continue
            if (self._unit_nfix[v] < self.config.gps_takeover_min_fixes
                    or self._unit_fit.get(v, math.inf) >= gate):
                continue  # (a holder whose fix left its track is the one-sided takeover's case)
            sv = self._unit_scores.get(v, {})
            if tid not in sv or prev not in sv:
                continue  # v has not scored both tracks yet (e.g. its track was born from its last fix)
            gain = own + sv[tid] - scores[tid] - sv[prev]
            if gain > best_gain:
                best, best_gain = (tid, v), gain
        if best is None:
            return prev
        tid, v = best
        self._unit_track[v] = prev
        self._unit_track[unit] = tid
        self.stats["gps_swapped"] += 1
        return tid

    def _existence(self, m: _Meta, t_s: float) -> float:
        cfg = self.config
        frac = (sum(m.history) + 1.0) / (len(m.history) + 2.0)
        if m.status == STATUS_TENTATIVE:
            return float(min(0.5, frac * min(1.0, m.n_hits / max(cfg.confirm_hits, 1))))
        return float(max(0.5, frac) * math.exp(-max(0.0, t_s - m.last_update_s) / cfg.delete_after_s))
