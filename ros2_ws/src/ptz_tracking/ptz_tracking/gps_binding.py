"""GPS fix -> track: the ENU measurement, the sticky unit binding and the linear update.

A fix is converted from WGS-84 to local ENU about the datum (the first good fix if none is given)
and updates, linearly (H selects the position, Ilie & Welch 2012 section 3.1.2), the track that
carries the unit: bound on first association, by gating or by birth.  What the altitude does is
``gps_altitude``: a real receiver's altitude wanders tens of metres over minutes (a slowly varying
bias far above its horizontal noise) while its horizontal track stays good, so by default ("ground")
a fix is gated, scored and applied on east/north alone and z is held by the ground-plane prior (the
carrier's centre at ``target_center_height_m`` +- ``center_height_sigma_m``: ``ground_prior_update``);
"horizontal" leaves z to the cameras and the motion model; "3d" uses the altitude as reported (a
vertical excursion then fails the 3D gate and starts a new track, and a slow drift drags z along).  A
2D fix (NaN altitude) and the ground-plane motion model update east/north only.
A unit's binding is sticky: another unit takes it over only after ``gps_takeover_min_fixes`` fixes and
once the holder's own fix left the track's gate; two units exchange their tracks when the exchanged
pairing scores ``gps_swap_margin`` better.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from ptz_core import geodesy, kalman
from ptz_core.motion import MotionModel
from ptz_tracking.measurements import COVARIANCE_TYPE_DIAGONAL_KNOWN, COVARIANCE_TYPE_UNKNOWN, GpsFix
from ptz_tracking.track_store import TrackState
from ptz_tracking.tracker_config import TrackerConfig, chi2_quantile


@dataclass
class GpsMeasurement:
    """A fix in the map frame: the ENU position and covariance, the rows the gate and the update use, and
    the ground-plane prior applied after the update (gps_altitude ground)."""

    enu_m: np.ndarray  # (3,)
    cov_m2: np.ndarray  # (3, 3) ENU covariance
    has_alt: bool  # whether the altitude is used (False: a 2D fix, or gps_altitude ground / horizontal)
    z: np.ndarray  # (m,) measured position rows (m = 3 with the altitude, else 2: east, north)
    R: np.ndarray  # (m, m)
    H: np.ndarray  # (m, n)
    ground_prior: tuple[float, float] | None = None  # (centre height m, its sigma m)


def gps_measurement(fix: GpsFix, state: TrackState, config: TrackerConfig, model: MotionModel
                    ) -> GpsMeasurement:
    """The fix in the state's ENU frame; the first fix sets the datum when the tracker has none."""
    if state.datum is None:
        alt0 = fix.alt_m if np.isfinite(fix.alt_m) else 0.0
        state.datum = (fix.lat_deg, fix.lon_deg, alt0)
    finite_alt = bool(np.isfinite(fix.alt_m))
    alt = fix.alt_m if finite_alt else state.datum[2]
    enu = geodesy.wgs84_to_enu(fix.lat_deg, fix.lon_deg, alt, state.datum)
    if fix.covariance_type == COVARIANCE_TYPE_UNKNOWN:
        C = np.eye(3) * config.gps_default_sigma_m**2
    else:
        C = np.asarray(fix.cov_enu_m2, dtype=float).reshape(3, 3)
        if fix.covariance_type == COVARIANCE_TYPE_DIAGONAL_KNOWN:
            C = np.diag(np.diag(C))
    free_z = model.ground_plane_z is None
    rows = [0, 1, 2] if free_z and config.gps_altitude == "3d" and finite_alt else [0, 1]
    H = model.H_from_position(np.eye(3)[rows])  # (m, n)
    prior = None
    if free_z and config.gps_altitude == "ground":
        prior = (config.target_center_height_m, config.center_height_sigma_m)
    return GpsMeasurement(enu, C, len(rows) == 3, enu[rows], C[np.ix_(rows, rows)], H, prior)


def gps_distance_m(fix: GpsFix, datum: tuple[float, float, float] | None) -> float:
    """Distance of a fix from the datum (3D, horizontal for a 2D fix), m; 0 without a datum (the first
    fix then becomes it)."""
    if datum is None:
        return 0.0
    alt = fix.alt_m if np.isfinite(fix.alt_m) else datum[2]
    return float(np.linalg.norm(geodesy.wgs84_to_enu(fix.lat_deg, fix.lon_deg, alt, datum)))


def gps_update(state: TrackState, idx: int, gm: GpsMeasurement) -> None:
    """Kalman update of track idx with the fix (Eq. 17-19, linear H), then its ground-plane prior."""
    X, P = state.X, state.P
    xs, Ps, _, _ = kalman.update(X[idx], P[idx], gm.z, gm.H @ X[idx], gm.H, gm.R)
    X[idx], P[idx] = xs, Ps
    if gm.ground_prior is not None:
        ground_prior_update(state, idx, *gm.ground_prior)


def ground_prior_update(state: TrackState, idx: int, height_m: float, sigma_m: float) -> None:
    """People stand on the ground: their centre lies at height_m +- sigma_m.  When track idx's z variance
    has grown beyond sigma_m^2 (its z random walk with no vertical measurement, a GPS-only track), a
    pseudo-measurement z = height_m brings it back to exactly sigma_m^2 (measurement variance
    P sigma^2 / (P - sigma^2)): the prior bounds z's uncertainty without ever claiming more than it
    knows, which repeating it as an independent measurement at every fix would (and a z held by a
    camera, below sigma_m, is left alone)."""
    X, P = state.X, state.P
    var = sigma_m**2
    Pzz = float(P[idx, 2, 2])
    if not Pzz > var * (1.0 + 1e-9):
        return
    H = np.zeros((1, X.shape[1]))
    H[0, 2] = 1.0
    R = np.array([[Pzz * var / (Pzz - var)]])
    xs, Ps, _, _ = kalman.update(X[idx], P[idx], np.array([height_m]), H @ X[idx], H, R)
    X[idx], P[idx] = xs, Ps


class GpsBinder:
    """Which track a GPS unit's fix updates: per-unit forgotten scores, sticky bindings, takeover, swaps."""

    def __init__(self, config: TrackerConfig, stats: Counter) -> None:
        self.stats = stats
        self.configure(config)

    def configure(self, config: TrackerConfig) -> None:
        """The GPS gates of this configuration, from the next fix on."""
        self.config = config
        self.gate2 = {k: chi2_quantile(k, config.gps_gate_probability) for k in (2, 3)}

    @staticmethod
    def bind(state: TrackState, unit: str, track_id: str) -> None:
        """Bind unit to the track its own fix just started."""
        state.units.track_of[unit] = track_id
        state.units.fit[unit] = 0.0

    def associate(self, state: TrackState, unit: str, gm: GpsMeasurement) -> int | None:
        """Pick the track a GPS unit's fix updates, or None (then the fix may start a track).

        The unit is carried by one target, so the choice is kept per unit as an exponentially forgotten
        average of d^2 + ln det S over its fixes (a sequential likelihood test): a single noisy fix cannot
        swap units between close targets, but a consistently better track wins within a few fixes.
        Candidates must pass the chi-square gate.  A track held by another unit is taken over only when
        that unit's own latest fix fell outside the track's gate (its carrier has left it), this unit has
        scored the track over at least ``gps_takeover_min_fixes`` fixes, and its score is clearly lower:
        a newcomer's first fixes next to an established track never steal that track's unit.
        """
        if not state.meta:
            return None
        b = state.units
        lam = self.config.gps_score_forgetting
        S = kalman.innovation_covariance(state.P, gm.H[None], gm.R[None])
        d2 = kalman.mahalanobis_sq(gm.z[None] - state.X @ gm.H.T, S)
        cost = d2 + np.log(np.linalg.det(S))
        ids = state.ids()
        old = b.scores.get(unit, {})
        scores = {tid: (lam * old[tid] + (1.0 - lam) * c) if tid in old else float(c)
                  for tid, c in zip(ids, cost.tolist(), strict=True)}
        b.scores[unit] = scores
        gate = self.gate2[gm.z.size]
        b.n_fixes[unit] += 1
        seasoned = b.n_fixes[unit] >= self.config.gps_takeover_min_fixes
        prev = b.track_of.get(unit)
        if seasoned and prev is not None:
            prev = self._swap_units(state, unit, prev, scores, d2, ids, gate)
        holder = {tid: u for u, tid in b.track_of.items() if u != unit}
        # the unit's own track keeps a looser gate: one outlying fix must not start a second track
        cands = [i for i in range(len(ids))
                 if (d2[i] < gate or (ids[i] == prev and d2[i] < 4.0 * gate))
                 and self._free_for(state, ids[i], holder, scores, seasoned, gate)]
        if not cands:
            return None
        best = min(cands, key=lambda i: scores[ids[i]])
        if prev is not None and prev != ids[best]:
            self.stats["gps_rebound"] += 1
        loser = holder.get(ids[best])
        if loser is not None:
            del b.track_of[loser]
            self.stats["gps_taken_over"] += 1
        b.track_of[unit] = ids[best]
        b.fit[unit] = float(d2[best])
        return best

    @staticmethod
    def _free_for(state: TrackState, tid: str, holder: dict[str, str], scores: dict[str, float],
                  seasoned: bool, gate: float) -> bool:
        """Whether the unit scoring scores may take track tid from its holder (if any)."""
        v = holder.get(tid)
        if v is None:
            return True
        left = state.units.fit.get(v, np.inf) >= gate
        return seasoned and left and state.units.scores.get(v, {}).get(tid, np.inf) > scores[tid] + 1.0

    def _swap_units(self, state: TrackState, unit: str, prev: str, scores: dict[str, float], d2: np.ndarray,
                    ids: list[str], gate: float) -> str:
        """Exchange the bindings of unit (on track prev) and another seasoned unit v (on track B) when the
        exchanged pairing is clearly likelier: scores (forgotten averages of d^2 + ln det S) with
        score_unit(B) + score_v(prev) + gps_swap_margin < score_unit(prev) + score_v(B).  Two units
        swapped while their carriers walked close together (cameras then keep each track on its person)
        never leave each other's gates, so the one-sided takeover would keep them swapped for good.
        Returns the unit's track after the test."""
        margin = self.config.gps_swap_margin
        if not math.isfinite(margin):
            return prev
        b = state.units
        holder = {tid: u for u, tid in b.track_of.items() if u != unit}
        own = scores.get(prev, math.inf)
        best, best_gain = None, margin
        for i, tid in enumerate(ids):
            v = holder.get(tid)
            if v is None or tid == prev or d2[i] >= gate:
                continue
            if b.n_fixes[v] < self.config.gps_takeover_min_fixes or b.fit.get(v, math.inf) >= gate:
                continue  # (a holder whose fix left its track is the one-sided takeover's case)
            sv = b.scores.get(v, {})
            if tid not in sv or prev not in sv:
                continue  # v has not scored both tracks yet (e.g. its track was born from its last fix)
            gain = own + sv[tid] - scores[tid] - sv[prev]
            if gain > best_gain:
                best, best_gain = (tid, v), gain
        if best is None:
            return prev
        tid, v = best
        b.track_of[v] = prev
        b.track_of[unit] = tid
        self.stats["gps_swapped"] += 1
        return tid
