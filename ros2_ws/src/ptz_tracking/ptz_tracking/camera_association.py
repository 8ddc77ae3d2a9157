"""Camera frame -> tracks: gating, global nearest neighbour, delayed commitment, Student-t EKF update.

One camera frame is one sensor's subfilter of the sequential Kalman filter (Ilie & Welch 2012
section 3.2, Eq. 20-28).  The tracks, predicted to the exposure time, are projected through the
camera at its PTZ setting at exposure (PtzCamera.project / .jacobian, Eq. 9-14) and gated with the
chi-square bound on the squared Mahalanobis distance of the innovation; a pairing must also beat the
false-alarm hypothesis (the track's predicted pixel density above ``clutter_per_frame`` over the
image: a loose track seen through a zoomed lens takes only detections near its prediction), and a
track takes detections only when it is ``min_depth_sigmas`` depth sigmas in front of the camera (a
loose track beside or behind it cannot be linearised).  Detections are assigned by global nearest
neighbour (scipy.optimize.linear_sum_assignment on d^2 + ln det S), then every assigned track gets
a batched EKF update (Eq. 17-19), except pairs that are not ``ambiguity_likelihood_ratio`` times
likelier than a one-step alternative assignment (delayed commitment inside crowds: the tracks coast
through it on the motion model and GPS), or ``reacquire_likelihood_ratio`` times for a track no
camera updated for ``coast_after_s`` (after a mutual occlusion the first pairing decides whom it
follows).  The pixel noise is Student-t with ``camera_noise_dof`` degrees of freedom (Roth et al.
2013), so a pairing far out in the gate updates with an inflated R (in a crowd such a detection is
often another person's).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from ptz_core import kalman
from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel
from ptz_tracking.measurements import CameraFrame
from ptz_tracking.track_store import TrackState
from ptz_tracking.tracker_config import BIG_COST, TrackerConfig, chi2_quantile


def unambiguous(cost: np.ndarray, r: np.ndarray, c: np.ndarray, margin: float | np.ndarray) -> np.ndarray:
    """(A,) True where the GNN pair (r[a], c[a]) beats every one-step alternative by margin.

    cost (K, M) is -2 log-likelihood (d^2 + ln det S, BIG_COST outside the gate).  Alternatives of a pair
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


@dataclass
class CameraPairs:
    """The (B,) track-detection pairs of a frame to apply, with what their EKF update needs."""

    tracks: np.ndarray  # (B,) track indices
    dets: np.ndarray  # (B,) detection indices
    d2: np.ndarray  # (B,) squared Mahalanobis distance of the innovation
    uv_pred_px: np.ndarray  # (B, 2) predicted pixel
    H: np.ndarray  # (B, 2, n) measurement Jacobian


@dataclass
class FrameAssociation:
    """One frame against the tracks predicted to its exposure (indices into the state's tracks)."""

    inside: np.ndarray  # (N,) tracks in view (observation opportunities)
    explained: np.ndarray  # (M,) detections so close to a track that they start none
    hit_tracks: np.ndarray | None = None  # (A,) tracks of the gated GNN pairs (hits, applied or not)
    hit_dets: np.ndarray | None = None  # (A,) their detections; None: nothing gated
    pairs: CameraPairs | None = None  # the pairs to apply (the sure ones); None: nothing gated

    def opportunities(self, gt_ids: list[str] | None) -> tuple[np.ndarray, np.ndarray, list[str] | None]:
        """(tracks in view or assigned, hit flags, ground-truth id of each hit's detection or "")."""
        if self.hit_tracks is None:
            opp = np.flatnonzero(self.inside)
            hit = np.zeros(opp.size, dtype=bool)
        else:
            is_hit = np.zeros(self.inside.size, dtype=bool)
            is_hit[self.hit_tracks] = True
            opp = np.flatnonzero(self.inside | is_hit)
            hit = is_hit[opp]
        gts = None
        if gt_ids is not None:
            det_of = ({} if self.hit_tracks is None or self.hit_dets is None
                      else dict(zip(self.hit_tracks.tolist(), self.hit_dets.tolist(), strict=True)))
            gts = [gt_ids[det_of[i]] if i in det_of else "" for i in opp.tolist()]
        return opp, hit, gts


class CameraAssociator:
    """Gate, GNN and delayed commitment of one camera frame's detections to the tracks."""

    def __init__(self, config: TrackerConfig, model: MotionModel, stats: Counter) -> None:
        self.model = model
        self.stats = stats
        self.configure(config)

    def configure(self, config: TrackerConfig) -> None:
        """Gates and commitment thresholds of this configuration, from the next frame on."""
        self.config = config
        self.gate2 = chi2_quantile(2, config.gate_probability)
        self.suppress2 = chi2_quantile(2, config.birth_suppress_probability)
        ratio = config.ambiguity_likelihood_ratio
        self.ambiguity_cost = 2.0 * math.log(ratio) if ratio > 1.0 else math.inf
        reacq = max(config.reacquire_likelihood_ratio, ratio)
        self.reacquire_cost = 2.0 * math.log(reacq) if reacq > 1.0 else math.inf

    def associate(self, state: TrackState, fr: CameraFrame, cam: PtzCamera, Z: np.ndarray,
                  R: np.ndarray) -> FrameAssociation:
        """Z (M, 2) detections [px] with covariances R (M, 2, 2) [px^2] against the N >= 1 tracks."""
        uvp, J_all, ok, inside = self._project(state, fr, cam)
        if not (Z.shape[0] and ok.any()):
            return FrameAssociation(inside, np.zeros(Z.shape[0], dtype=bool))
        all_ok = bool(ok.all())
        oi = None if all_ok else np.flatnonzero(ok)
        P_o, up, J = (state.P, uvp, J_all) if all_ok else (state.P[oi], uvp[oi], J_all[oi])
        H = self.model.H_from_position(J)  # (K,2,n)
        HPH = kalman.innovation_covariance(P_o, H, 0.0)  # (K,2,2)
        d2, logdet, gated = self._gate(cam, HPH, up, Z, R)
        explained = np.asarray((d2 < self.suppress2).any(axis=0))
        if not gated.any():
            return FrameAssociation(inside, explained)
        cost = np.where(gated, d2 + logdet, BIG_COST)
        r, c = linear_sum_assignment(cost)
        good = gated[r, c]
        if not good.all():
            r, c = r[good], c[good]
        ti = r if oi is None else oi[r]
        hit_tracks, hit_dets = ti, c
        # a pair can only be ambiguous if its track gates another detection or its detection another track
        # (every other alternative costs BIG_COST): the common sparse case is free
        if (self.ambiguity_cost < math.inf and r.size
                and ((gated.sum(axis=1) > 1)[r] | (gated.sum(axis=0) > 1)[c]).any()):
            sure = self.sure_pairs(state, cost, r, c, oi)
            if not sure.all():
                self.stats["camera_ambiguous"] += int((~sure).sum())
                r, c, ti = r[sure], c[sure], ti[sure]
        pairs = CameraPairs(ti, c, d2[r, c], up[r], H[r])
        return FrameAssociation(inside, explained, hit_tracks, hit_dets, pairs)

    def _project(self, state: TrackState, fr: CameraFrame, cam: PtzCamera
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Predicted pixels (N, 2), Jacobians (N, 2, 3), linearisable (N,) and in-view (N,) tracks."""
        pan, tilt, zoom = fr.pan_rad, fr.tilt_rad, fr.zoom
        uvp, depth, J_all = cam.project_with_jacobian(state.X[:, :3], pan, tilt, zoom)  # (N,2), (N,), (N,2,3)
        u, v = uvp[:, 0], uvp[:, 1]
        # uv is finite in front of the camera (comparisons with NaN do not warn); the projection is only
        # linearisable when the track is surely in front: a loose track straddling the camera's plane
        # (say a GPS-born one beside or behind it) would project to thousands of px of uncertainty and
        # gate every detection of the frame
        ok = depth > 0.1
        k_depth = self.config.min_depth_sigmas
        if k_depth > 0.0:
            ax = cam.R_cam_map(pan, tilt)[2]  # the optical axis in the map frame (R_cam_map is cached)
            ok &= depth * depth > k_depth * k_depth * ((state.P[:, :3, :3] @ ax) @ ax)
        inside = ok & (u >= 0) & (u <= cam.width_px) & (v >= 0) & (v <= cam.height_px)
        return uvp, J_all, ok, inside

    def _gate(self, cam: PtzCamera, HPH: np.ndarray, up: np.ndarray, Z: np.ndarray, R: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(K, M) squared Mahalanobis distances d2, ln det S and the gate (chi-square and clutter test)."""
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
            # a pairing must also beat the false-alarm hypothesis, N(y; 0, S) > clutter density per px^2: a
            # loose track seen through a zoomed lens spreads over hundreds of px, so a far-off detection in
            # its gate is likelier a false alarm (or someone else) than that person
            lam = self.config.clutter_per_frame / (cam.width_px * cam.height_px)
            gated = d2 < np.minimum(self.gate2, -2.0 * math.log(2.0 * math.pi * lam) - logdet)
        else:
            gated = d2 < self.gate2
        return d2, logdet, gated

    def sure_pairs(self, state: TrackState, cost: np.ndarray, r: np.ndarray, c: np.ndarray,
                   oi: np.ndarray | None) -> np.ndarray:
        """(A,) which GNN pairs of this frame to apply (delayed commitment, see unambiguous).

        cost (K, M) rows are the tracks oi (None: all).  Tentative tracks are no alternative and always
        take their GNN detection: a fresh duplicate must not starve the track it duplicates (the merge
        removes it)."""
        rows = np.arange(cost.shape[0]) if oi is None else oi
        tent = np.array([state.meta[i].candidate for i in rows.tolist()], dtype=bool)
        alt = np.where(tent[:, None], BIG_COST, cost)
        margin: float | np.ndarray = self.ambiguity_cost
        if self.reacquire_cost > self.ambiguity_cost:
            t0 = state.t_s - self.config.coast_after_s
            coast = np.array([state.meta[i].camera_update_s < t0 for i in rows[r].tolist()], dtype=bool)
            if coast.any():
                margin = np.where(coast, self.reacquire_cost, self.ambiguity_cost)
        return unambiguous(alt, r, c, margin) | tent[r]


class CameraUpdater:
    """The batched EKF update of a frame's applied pairs (Eq. 17-19) with Student-t pixel noise."""

    def __init__(self, config: TrackerConfig, stats: Counter) -> None:
        self.config = config
        self.stats = stats

    def update(self, state: TrackState, pairs: CameraPairs, Z: np.ndarray, R: np.ndarray, t_s: float) -> None:
        """Update the paired tracks with their detections Z (M, 2) [px], covariances R (M, 2, 2)."""
        ti, c = pairs.tracks, pairs.dets
        if ti.size:
            Rc = R[c]
            nu = self.config.camera_noise_dof
            if math.isfinite(nu):
                # Student-t pixel noise (Roth et al. 2013): a pairing with squared Mahalanobis innovation d2
                # updates with R scaled by max(1, (nu + d2) / (nu + 2)), a far-off detection weighs less
                w = (nu + pairs.d2) / (nu + 2.0)
                if (w > 1.0).any():
                    Rc = Rc * np.maximum(w, 1.0)[:, None, None]
                    self.stats["camera_downweighted"] += int((w > 1.0).sum())
            X, P = state.X, state.P
            xs, Ps, _, _ = kalman.update(X[ti], P[ti], Z[c], pairs.uv_pred_px, pairs.H, Rc)
            X[ti] = xs
            P[ti] = Ps
            for i in ti.tolist():
                state.meta[i].camera_update_s = t_s
        self.stats["camera_updates"] += len(ti)
