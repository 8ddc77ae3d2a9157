"""Track management: time update, M-of-N confirmation, coasting, deletion, duplicate merging, existence.

All tracks share one filter time and are predicted together over the shared motion model
(ptz_core.motion, Table I) with the shared batched filter step (ptz_core.kalman, Eq. 15-16; the
planner's metric runs exactly the same predict).  A track is tentative -> confirmed when M of the
last N observation opportunities (frames whose frustum holds the track, GPS fixes) were hits (a
GPS-born track at its ``gps_birth_confirm_hits``-th hit, kept like a confirmed track meanwhile: one
fix can sit on a neighbour's spot); confirmed -> coasting after ``coast_after_s`` without update;
deleted on silence or when the position uncertainty (sqrt of the max diagonal, as the paper's
SqrtMaxDiag) grows beyond ``max_position_sigma_m``; tentative duplicates of an existing track are
merged.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from ptz_core import kalman
from ptz_core.camera import PtzCamera
from ptz_core.motion import MotionModel
from ptz_tracking.track_store import TrackMeta, TrackState
from ptz_tracking.tracker_config import (
    STATUS_COASTING,
    STATUS_CONFIRMED,
    STATUS_TENTATIVE,
    TrackerConfig,
    chi2_quantile,
)


class TrackManager:
    """Prediction, track status, deletion and merging of a TrackState."""

    def __init__(self, config: TrackerConfig, model: MotionModel, cameras: dict[str, PtzCamera],
                 stats: Counter) -> None:
        self.model = model
        self.cameras = cameras  # the tracker's camera registry (a sensor id that is a camera's)
        self.stats = stats
        self._fq_cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self.configure(config)

    def configure(self, config: TrackerConfig) -> None:
        """Confirmation, coasting, deletion and merging of this configuration, from the next update on."""
        self.config = config
        self.merge_gate = chi2_quantile(3, config.merge_gate_probability)

    def advance(self, state: TrackState, t_s: float) -> None:
        """Predict every track to t_s (Eq. 15-16); every housekeeping_period_s also set coasting and
        delete silent or too uncertain tracks (and ask for a duplicate check)."""
        if state.meta and t_s > state.t_s:
            dt = t_s - state.t_s
            FQ = self._fq_cache.get(dt)
            if FQ is None:  # cameras at fixed rates repeat the same few intervals
                if len(self._fq_cache) > 256:
                    self._fq_cache.clear()
                FQ = self._fq_cache[dt] = (self.model.F(dt), self.model.Q(dt))
            state.X, state.P = kalman.predict(state.X, state.P, *FQ)
        if t_s > state.t_s:
            state.t_s = t_s
        if not state.meta or t_s - state.t_house_s < self.config.housekeeping_period_s:
            return
        state.t_house_s = t_s
        state.merge_pending = True
        self._housekeeping(state, t_s)

    def _housekeeping(self, state: TrackState, t_s: float) -> None:
        """Set coasting, delete silent tracks and those too uncertain to be useful (SqrtMaxDiag).

        A track a GPS unit is bound to is held through the receiver's outages (bursts of lost fixes): deleted
        after gps_hold_s of silence, and not for its uncertainty before (no hold with gps_hold_s <=
        delete_after_s: such a track is deleted as any other)."""
        cfg = self.config
        sigma2 = np.max(np.diagonal(state.P[:, :3, :3], axis1=1, axis2=2), axis=1)
        keep = sigma2 <= cfg.max_position_sigma_m**2
        held = set(state.units.track_of.values()) if cfg.gps_hold_s > cfg.delete_after_s else set()
        for i, m in enumerate(state.meta):
            silent = t_s - m.last_update_s
            if m.candidate:
                limit = cfg.tentative_delete_after_s
            elif m.id in held:
                limit = cfg.gps_hold_s
                keep[i] = True  # whatever its sigma
            else:
                limit = cfg.delete_after_s
            if silent > limit:
                keep[i] = False
            elif silent > cfg.coast_after_s and m.status != STATUS_TENTATIVE:
                m.status = STATUS_COASTING
        if not keep.all():
            self.delete(state, ~keep)

    def delete(self, state: TrackState, mask: np.ndarray) -> None:
        """Delete the tracks where mask (N,) is True, counted in stats."""
        self.stats["deleted"] += state.delete(mask)

    def record(self, state: TrackState, idx: np.ndarray, hit: np.ndarray, t_s: float, sensor: str,
               gt_ids: list[str] | None = None) -> None:
        """Book-keeping of observation opportunities idx (K,) with hit flags; confirmation M of N."""
        W, M = self.config.confirm_window, self.config.confirm_hits
        meta = state.meta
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
            self.delete(state, dead)

    def merge_duplicates(self, state: TrackState) -> None:
        """Delete tracks that duplicate another (3D Mahalanobis gate on the position difference).

        Of a duplicate pair the weaker goes: a tentative track before a confirmed one, then the one with
        the larger position uncertainty (a coasting copy drifting onto a well-measured track).  Two
        confirmed tracks merge only closer than merge_max_distance_m, never when two different GPS units
        hold them and never when one camera frame recently gave each its own detection (two people
        crossing, not duplicates); a GPS binding moves to the survivor.
        """
        N = state.n
        if N < 2:
            return
        pos = state.X[:, :3]
        Pp = state.P[:, :3, :3]
        diff = pos[:, None] - pos[None]  # (N,N,3)
        # cheap exclusion: d^2 >= |diff|^2 / trace(S), so pairs with |diff|^2 > gate * trace(S) cannot merge
        tr3 = np.trace(Pp, axis1=1, axis2=2)
        e2 = np.einsum("ijk,ijk->ij", diff, diff)
        cand = e2 <= self.merge_gate * (tr3[:, None] + tr3[None])
        np.fill_diagonal(cand, False)
        if not cand.any():
            return
        ci, cj = np.nonzero(cand)
        d2 = np.full((N, N), np.inf)
        d2[ci, cj] = kalman.mahalanobis_sq(diff[ci, cj], Pp[ci] + Pp[cj])
        if not (d2 < self.merge_gate).any():
            return
        # (a GPS-born track awaiting its second hit is an established person, not a tentative duplicate)
        tent = np.array([m.candidate for m in state.meta], dtype=bool)
        unc = np.trace(Pp, axis1=1, axis2=2)
        # weakness rank: tentative first, then larger uncertainty
        weak = tent[:, None] & ~tent[None] | ((tent[:, None] == tent[None]) & (unc[:, None] > unc[None]))
        # two people cannot stand closer than merge_max_distance_m: beyond that only tentatives merge
        near = e2 <= self.config.merge_max_distance_m**2
        ok = (d2 < self.merge_gate) & weak & (near | tent[:, None])
        mask = self._merge_pairs(state, ok, tent)
        if mask.any():
            self.stats["merged"] += int(mask.sum())
            self.delete(state, mask)

    def _merge_pairs(self, state: TrackState, ok: np.ndarray, tent: np.ndarray) -> np.ndarray:
        """(N,) the tracks to delete of the duplicate pairs ok (N, N) (i the weaker of (i, j))."""
        mask = np.zeros(state.n, dtype=bool)
        track_of = state.units.track_of
        unit_of = {tid: u for u, tid in track_of.items()}
        meta = state.meta
        for i, j in zip(*np.nonzero(ok), strict=True):
            if mask[j] or mask[i]:
                continue
            ui, uj = unit_of.get(meta[i].id), unit_of.get(meta[j].id)
            if ui is not None and uj is not None:
                continue  # carried by two different GPS units: two people
            mi, mj = meta[i], meta[j]
            if not tent[i] and not tent[j] and self._co_observed(state, mi, mj):
                continue  # one camera frame recently gave each its own detection: two people side by side
            if not tent[i] and (ui is not None or (uj is None and mi.born_s < mj.born_s)):
                # the weaker copy is the established identity (older or GPS-bound): it survives with the
                # better state, so a late duplicate that got confirmed first never replaces the id
                state.X[i], state.P[i] = state.X[j], state.P[j]
                _absorb(mi, mj)
                if uj is not None:
                    track_of[uj] = mi.id
                    unit_of[mi.id] = uj
                mask[j] = True
                continue
            if ui is not None:  # the survivor is the same person: it inherits the unit
                track_of[ui] = mj.id
                unit_of[mj.id] = ui
            mask[i] = True
        return mask

    def _co_observed(self, state: TrackState, a: TrackMeta, b: TrackMeta) -> bool:
        """True when some camera frame within merge_coobserved_window_s assigned a detection to each of
        the two tracks (a person gives one detection per frame, so duplicates never share a frame; two
        people crossing do)."""
        t0 = state.t_s - self.config.merge_coobserved_window_s
        return any(ts >= t0 and b.updated_by.get(s) == ts and s in self.cameras
                   for s, ts in a.updated_by.items())

    def existence(self, m: TrackMeta, t_s: float) -> float:
        """The track's existence probability at t_s: its hit rate, decaying with its silence."""
        cfg = self.config
        frac = (sum(m.history) + 1.0) / (len(m.history) + 2.0)
        if m.status == STATUS_TENTATIVE:
            return float(min(0.5, frac * min(1.0, m.n_hits / max(cfg.confirm_hits, 1))))
        return float(max(0.5, frac) * math.exp(-max(0.0, t_s - m.last_update_s) / cfg.delete_after_s))


def _absorb(survivor: TrackMeta, dup: TrackMeta) -> None:
    """The surviving identity of a merged pair takes the duplicate's updates."""
    survivor.last_update_s = max(survivor.last_update_s, dup.last_update_s)
    for sensor, ts in dup.updated_by.items():
        survivor.updated_by[sensor] = max(ts, survivor.updated_by.get(sensor, ts))
    survivor.gt_counts.update(dup.gt_counts)
    survivor.camera_update_s = max(survivor.camera_update_s, dup.camera_update_s)
    if STATUS_CONFIRMED in (survivor.status, dup.status):
        survivor.status = STATUS_CONFIRMED
