"""ROS-free multi-target tracker fusing PTZ camera detections and GPS (Ilie & Welch 2012, section 3.2).

One extended Kalman filter per track over the shared motion model (ptz_core.motion, Table I) with the
shared batched filter steps (ptz_core.kalman: the planner's metric runs exactly the same predict and
covariance update).  All tracks share one filter time; every measurement (a whole camera frame or one
GPS fix) is one sensor's subfilter of the sequential Kalman filter (Eq. 20-28), applied in time order.
Tracker composes small components over one TrackState (track_store), in the manner of a
detect-associate-update-delete-initiate loop:

- replay.OutOfOrderReplay: measurements within ``max_lag_s`` of the filter time are applied in time
  order by buffer and replay; older ones are dropped and counted ("too_old");
- track_management.TrackManager: the time update (Eq. 15-16), M-of-N confirmation, coasting,
  deletion, duplicate merging and the existence probability;
- camera_association.CameraAssociator / CameraUpdater: a camera frame's gate, global nearest
  neighbour assignment, delayed commitment and the batched EKF update (Eq. 17-19) with Student-t
  pixel noise (Roth et al. 2013);
- gps_binding.GpsBinder: a GPS fix's sticky unit -> track binding and its linear update;
- initiation.Initiator: births from GPS fixes, two-camera triangulation and the ground plane.

Work per input is bounded: a frame above ``max_detections_per_frame`` is refused whole, at most
``max_births_per_frame`` of a frame's unexplained detections may start tracks and none while
``max_tracks`` exist. ``advance_to`` runs coasting and deletion on the clock when no input comes.

Ids are random RFC 4122 UUIDs (track_store.TrackIds), never reused.
"""

from __future__ import annotations

import copy
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ptz_core import kalman
from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel
from ptz_tracking.camera_association import CameraAssociator, CameraUpdater
from ptz_tracking.gps_binding import GpsBinder, gps_distance_m, gps_measurement, gps_update
from ptz_tracking.initiation import Initiator
from ptz_tracking.measurements import (
    CameraFrame,
    ClockTick,
    GpsFix,
    detection_validity,
    validate_frame_header,
    validate_gps,
)
from ptz_tracking.replay import OutOfOrderReplay
from ptz_tracking.track_management import TrackManager
from ptz_tracking.track_store import TrackIds, TrackState
from ptz_tracking.tracker_config import (
    FIXED_FIELDS,
    STATUS_COASTING,
    STATUS_CONFIRMED,
    STATUS_TENTATIVE,
    TrackerConfig,
)

__all__ = ["STATUS_COASTING", "STATUS_CONFIRMED", "STATUS_TENTATIVE", "TrackEstimate", "Tracker",
           "TrackerConfig"]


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


class Tracker:
    """Multi-target tracker core.  Feed ``add_camera_frame`` / ``add_gps_fix``; read ``tracks``."""

    def __init__(
        self,
        cameras: dict[str, PtzCamera] | list[PtzCamera] | None = None,
        config: TrackerConfig | None = None,
        datum: Sequence[float] | np.ndarray | None = None,
    ) -> None:
        self.config = cfg = config or TrackerConfig()
        if isinstance(cameras, list | tuple):
            cameras = {c.camera_id: c for c in cameras}
        self.cameras: dict[str, PtzCamera] = {k: _with_pose_cache(c) for k, c in (cameras or {}).items()}
        self.model = _motion_model(cfg)
        if datum is not None:
            lat, lon, alt = (float(v) for v in datum)
            datum = (lat, lon, alt)
        self.state = TrackState.empty(self.model.state_dim, datum)
        self.rejections: Counter = Counter()
        self.stats: Counter = Counter()
        ids = TrackIds(cfg.seed)
        self.replay = OutOfOrderReplay(cfg, self.state, ids, self.stats)
        self.manager = TrackManager(cfg, self.model, self.cameras, self.stats)
        self.associator = CameraAssociator(cfg, self.model, self.stats)
        self.updater = CameraUpdater(cfg, self.stats)
        self.binder = GpsBinder(cfg, self.stats)
        self.initiator = Initiator(cfg, self.model, self.cameras, ids, self.stats)
        self._submitted: object = None  # the input being submitted (a replay re-applies others too)

    def reconfigure(self, config: TrackerConfig) -> None:
        """Use these tunables from the next input on (a parameter set at run time); the tracks stay.

        The motion model, the state layout and the id seed are fixed for a tracker's life
        (tracker_config.FIXED_FIELDS): a config that changes one is a ValueError.
        """
        moved = [f for f in FIXED_FIELDS if getattr(config, f) != getattr(self.config, f)]
        if moved:
            raise ValueError(f"a running tracker cannot change {', '.join(moved)}")
        self.config = config
        for part in (self.replay, self.manager, self.associator, self.binder):
            part.configure(config)
        self.updater.config = self.initiator.config = config

    # ------------------------------------------------------------------ public API
    @property
    def filter_time_s(self) -> float:
        """The time every track is predicted to (the latest applied measurement's), s."""
        return self.state.t_s

    @property
    def n_tracks(self) -> int:
        """Tracks of every status."""
        return self.state.n

    @property
    def datum(self) -> tuple[float, float, float] | None:
        """WGS-84 (lat_deg, lon_deg, alt_m) of the map origin: the given one, else the first good fix's."""
        return self.state.datum

    def add_camera(self, cam: PtzCamera) -> None:
        """Register (or replace, e.g. after a new CameraInfo) a camera model."""
        self.cameras[cam.camera_id] = _with_pose_cache(cam)

    def precheck(self, item: CameraFrame | GpsFix, now_s: float | None = None) -> str | None:
        """The rejection reason of an input by itself and its stamp (no filter state needed but the
        datum and the time window), or None: the feed runs it at receipt, so a refused input is never
        buffered; add_camera_frame / add_gps_fix run it again when they apply it."""
        cfg = self.config
        if isinstance(item, CameraFrame):
            reason = validate_frame_header(item, cfg.max_detections_per_frame)
            if reason is None and item.camera_id not in self.cameras:
                reason = "unknown_camera"
        else:
            reason = validate_gps(item)
            if reason is None and gps_distance_m(item, self.state.datum) > cfg.gps_max_distance_m:
                reason = "gps_too_far"
        return reason or self._check_time(item.t_s, now_s)

    def add_camera_frame(self, frame: CameraFrame, now_s: float | None = None) -> str | None:
        """Validate and apply one camera frame.  Returns None or the frame-level rejection reason."""
        reason = self.precheck(frame, now_s)
        if reason is not None:
            self.rejections[reason] += 1
            return reason
        cam = self.cameras[frame.camera_id]
        valid, reasons = detection_validity(frame, (cam.width_px, cam.height_px),
                                            self.config.off_image_margin_px)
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
        reason = self.precheck(fix, now_s)
        if reason is not None:
            self.rejections[reason] += 1
            return reason
        self.stats["gps_fixes"] += 1
        self._submit(fix.t_s, fix)
        return None

    def advance_to(self, t_s: float) -> None:
        """The clock reached t_s: when no input has moved the filter for housekeeping_period_s, predict
        to t_s and run coasting and deletion there (logged like an input, so a later out-of-order input
        replays it in order).  Without it a tracker whose input stopped would keep its tracks forever."""
        st = self.state
        if st.meta and t_s - st.t_s >= self.config.housekeeping_period_s:
            self.stats["clock_ticks"] += 1
            self._submit(t_s, ClockTick(t_s))

    def _submit(self, t_s: float, meas: CameraFrame | GpsFix | ClockTick) -> None:
        """Through the out-of-order replay; rejections inside _apply count for this input only."""
        self._submitted = meas
        try:
            self.replay.submit(self.state, t_s, meas, self._apply)
        finally:
            self._submitted = None

    def tracks(
        self, t_s: float | None = None, include_tentative: bool = True, updated_window_s: float = 0.5
    ) -> list[TrackEstimate]:
        """Track estimates predicted to t_s (default: the filter time; never before it).

        updated_by lists the sensors that updated the track within updated_window_s of its last update.
        """
        st = self.state
        if not st.meta:
            return []
        X, P = st.X, st.P
        t = st.t_s if t_s is None or t_s <= st.t_s else float(t_s)
        if t > st.t_s:
            X, P = kalman.predict(X, P, self.model.F(t - st.t_s), self.model.Q(t - st.t_s))
        A = self.model.n_axes
        nd = self.model.n_derivs
        out = []
        for i, m in enumerate(st.meta):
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
                    self.manager.existence(m, t),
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
        return self.state.ids(), self.state.X.copy(), self.state.P.copy(), self.state.t_s

    # ------------------------------------------------------------------ the filter loop
    def _check_time(self, t_s: float, now_s: float | None) -> str | None:
        """The rejection reason of a stamp against the clock now_s and the out-of-order window, or None."""
        if now_s is not None and t_s > now_s + self.config.max_future_s:
            return "future_stamp"
        if now_s is not None and t_s < now_s - self.config.max_age_s:
            return "too_old"  # stale against the clock, even before the filter has started
        if t_s < self.state.t_s - self.config.max_lag_s:
            return "too_old"
        return None

    def _apply(self, state: TrackState, meas: CameraFrame | GpsFix | ClockTick) -> None:
        """One measurement, in time order (the replay calls this again for re-applied ones)."""
        if isinstance(meas, CameraFrame):
            self._apply_frame(state, meas)
        elif isinstance(meas, GpsFix):
            self._apply_gps(state, meas)
        else:
            self.manager.advance(state, meas.t_s)

    def _refuse(self, meas: object, reason: str, n: int) -> None:
        """Count n refused births of meas (once: not again when a replay re-applies it)."""
        if n > 0 and meas is self._submitted:
            self.rejections[reason] += n

    def _birth_room(self, state: TrackState, meas: object, wanted: int, per_input: int) -> int:
        """How many of `wanted` births meas may make (per_input cap, max_tracks in all); the rest counted."""
        room = max(self.config.max_tracks - state.n, 0)
        k = min(wanted, per_input, room)
        if k < wanted:
            self._refuse(meas, "too_many_births" if per_input < min(wanted, room) else "too_many_tracks",
                         wanted - k)
        return k

    def _apply_frame(self, state: TrackState, fr: CameraFrame) -> None:
        """Predict, associate and update, record the opportunities, start tracks, merge duplicates."""
        self.manager.advance(state, fr.t_s)
        cam = self.cameras[fr.camera_id]
        Z = np.asarray(fr.uv_px, dtype=float).reshape(-1, 2)
        R = np.asarray(fr.cov_px2, dtype=float).reshape(-1, 2, 2)
        explained = np.zeros(Z.shape[0], dtype=bool)
        if state.n:
            a = self.associator.associate(state, fr, cam, Z, R)
            if a.pairs is not None:
                self.updater.update(state, a.pairs, Z, R, fr.t_s)
            opp, hit, gts = a.opportunities(fr.gt_ids)
            self.manager.record(state, opp, hit, fr.t_s, fr.camera_id, gts)
            explained = a.explained
        new = np.flatnonzero(~explained)
        if new.size:
            new = new[: self._birth_room(state, fr, new.size, self.config.max_births_per_frame)]
        if new.size:
            self.initiator.from_detections(state, fr, cam, new, Z, R)
        if state.merge_pending:
            state.merge_pending = False
            self.manager.merge_duplicates(state)

    def _apply_gps(self, state: TrackState, fix: GpsFix) -> None:
        """Predict, then update the unit's track or start one from the fix."""
        self.manager.advance(state, fix.t_s)
        gm = gps_measurement(fix, state, self.config, self.model)
        idx = self.binder.associate(state, fix.unit_id, gm)
        if idx is not None:
            gps_update(state, idx, gm)
            self.stats["gps_updates"] += 1
            self.manager.record(state, np.array([idx]), np.array([True]), fix.t_s, fix.unit_id, [fix.gt_id])
        elif self.config.birth_from_gps and self._birth_room(state, fix, 1, 1):
            m = self.initiator.from_gps(state, fix, gm.enu_m, gm.cov_m2, gm.has_alt)
            self.binder.bind(state, fix.unit_id, m.id)


def _motion_model(cfg: TrackerConfig) -> MotionModel:
    """The configured motion model (Table I)."""
    return MotionModel(
        cfg.motion_order,
        q=[cfg.q_horizontal_m2_s3, cfg.q_horizontal_m2_s3, cfg.q_vertical_m2_s3],
        ground_plane_z=cfg.target_center_height_m if cfg.ground_plane else None,
        ground_plane_sigma_m=cfg.center_height_sigma_m,
        vertical_random_walk_sigma_v_m_s=(cfg.vertical_velocity_sigma_m_s
                                          if cfg.vertical_model == "P" and cfg.motion_order == "PV"
                                          else None),
    )


def _with_pose_cache(cam: PtzCamera) -> PtzCamera:
    """A shallow copy of cam whose R_cam_map remembers its last scalar (pan, tilt).

    project, jacobian and the birth back-projection of one frame all rebuild the same rotation; for a
    static or dwelling camera it is the same for many frames.  The copy leaves the caller's object alone.
    """
    c = copy.copy(cam)
    base = type(cam).R_cam_map
    memo: dict[tuple[float, float], np.ndarray] = {}

    def R_cam_map(pan: float | np.ndarray, tilt: float | np.ndarray) -> np.ndarray:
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

    # the copy's own memoising R_cam_map (docstring), for the float / array PTZ values the tracker passes
    c.R_cam_map = R_cam_map  # type: ignore[method-assign, assignment]
    return c
