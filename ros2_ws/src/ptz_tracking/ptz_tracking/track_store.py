"""The tracker's whole mutable state in one object (track store) and the track ids.

TrackState holds everything a measurement changes: the filter time, the stacked EKF states X (N, n)
and covariances P (N, n, n) of the tracks with their bookkeeping (TrackMeta), the GPS units'
bindings, the detections waiting for a triangulation partner, the datum and the housekeeping
timers.  A replay snapshot is therefore one ``copy()``.  TrackIds issues the random RFC 4122 UUIDs
(never reused; the same id again for the same birth key, so a birth redone in a replay keeps it).
"""

from __future__ import annotations

import math
import random
import uuid
from collections import Counter
from dataclasses import dataclass, field, fields

import numpy as np

from ptz_tracking.tracker_config import STATUS_TENTATIVE


@dataclass
class TrackMeta:
    """One track's bookkeeping next to its rows of X and P."""

    id: str
    born_s: float
    status: int = STATUS_TENTATIVE
    history: list[bool] = field(default_factory=list)  # last N opportunities, hit or miss
    n_hits: int = 0
    last_update_s: float = 0.0
    updated_by: dict[str, float] = field(default_factory=dict)
    gt_counts: Counter = field(default_factory=Counter)
    camera_update_s: float = -math.inf  # last applied camera update (an ambiguous pairing is a hit only)
    gps_born: bool = False  # born from a GPS fix: tentative until gps_birth_confirm_hits, kept meanwhile

    @property
    def candidate(self) -> bool:
        """A tentative track that may still be clutter or a duplicate (M-of-N, short deletion, merged
        away first); a GPS-born one awaiting its next hit is a person and is kept like a confirmed one."""
        return self.status == STATUS_TENTATIVE and not self.gps_born

    def copy(self) -> TrackMeta:
        """An independent copy (the snapshot of a replay must not see later changes)."""
        return TrackMeta(
            self.id,
            self.born_s,
            self.status,
            list(self.history),
            self.n_hits,
            self.last_update_s,
            dict(self.updated_by),
            Counter(self.gt_counts),
            self.camera_update_s,
            self.gps_born,
        )


@dataclass(eq=False)  # identity semantics: list.remove must not compare numpy fields
class PendingDetection:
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


@dataclass
class UnitBindings:
    """Which track each GPS unit carries, and the evidence behind it (see gps_binding)."""

    track_of: dict[str, str] = field(default_factory=dict)  # unit -> track id
    scores: dict[str, dict[str, float]] = field(default_factory=dict)  # unit -> track id -> forgotten cost
    # per unit: squared Mahalanobis distance of its latest fix to the track it then held; its fix count
    fit: dict[str, float] = field(default_factory=dict)
    n_fixes: Counter = field(default_factory=Counter)

    def copy(self) -> UnitBindings:
        """An independent copy (for a replay snapshot)."""
        return UnitBindings(dict(self.track_of), {u: dict(v) for u, v in self.scores.items()}, dict(self.fit),
                            Counter(self.n_fixes))

    def forget(self, gone: set[str]) -> None:
        """Drop the bindings and scores of deleted tracks."""
        self.track_of = {u: tid for u, tid in self.track_of.items() if tid not in gone}
        for sc in self.scores.values():
            for tid in gone & sc.keys():
                del sc[tid]

    def rename(self, new_id: str, old_id: str) -> None:
        """A track now called new_id takes back its earlier id old_id (replay)."""
        for u, tid in list(self.track_of.items()):
            if tid == new_id:
                self.track_of[u] = old_id
        for sc in self.scores.values():
            if new_id in sc:
                sc[old_id] = sc.pop(new_id)


@dataclass
class TrackState:
    """The tracker's whole mutable state (one filter time for all tracks)."""

    X: np.ndarray  # (N, n) track states
    P: np.ndarray  # (N, n, n) their covariances
    meta: list[TrackMeta] = field(default_factory=list)
    units: UnitBindings = field(default_factory=UnitBindings)
    pending: list[PendingDetection] = field(default_factory=list)
    t_s: float = -math.inf  # filter time
    datum: tuple[float, float, float] | None = None  # WGS-84 origin of the local ENU map frame
    t_house_s: float = -math.inf  # last housekeeping (coasting, deletion)
    merge_pending: bool = False  # a birth or housekeeping asks for a duplicate check

    @classmethod
    def empty(cls, state_dim: int, datum: tuple[float, float, float] | None) -> TrackState:
        """No tracks yet, filter time -inf; datum None: the first good GPS fix sets it."""
        return cls(np.zeros((0, state_dim)), np.zeros((0, state_dim, state_dim)), datum=datum)

    @property
    def n(self) -> int:
        """Number of tracks."""
        return len(self.meta)

    def ids(self) -> list[str]:
        """Track ids in row order."""
        return [m.id for m in self.meta]

    def copy(self) -> TrackState:
        """A snapshot: arrays, bookkeeping and bindings copied (pending detections are never mutated)."""
        return TrackState(self.X.copy(), self.P.copy(), [m.copy() for m in self.meta], self.units.copy(),
                          list(self.pending), self.t_s, self.datum, self.t_house_s, self.merge_pending)

    def restore(self, snapshot: TrackState) -> None:
        """Become a copy of snapshot, which stays usable for a later replay."""
        s = snapshot.copy()
        for f in fields(self):
            setattr(self, f.name, getattr(s, f.name))

    def append(self, x: np.ndarray, P: np.ndarray, meta: TrackMeta) -> None:
        """A new track after the existing ones."""
        self.X = np.concatenate([self.X, x[None]])
        self.P = np.concatenate([self.P, P[None]])
        self.meta.append(meta)

    def delete(self, mask: np.ndarray) -> int:
        """Remove the tracks where mask (N,) is True, with their GPS bindings; returns how many went."""
        gone = {m.id for m, d in zip(self.meta, mask, strict=True) if d}
        self.X = self.X[~mask]
        self.P = self.P[~mask]
        self.meta = [m for m, d in zip(self.meta, mask, strict=True) if not d]
        self.units.forget(gone)
        return len(gone)


class TrackIds:
    """Random RFC 4122 version-4 track ids, never reused; one birth key keeps its id across replays."""

    def __init__(self, seed: int | None) -> None:
        self._rng = random.Random(seed)
        self._issued: set[str] = set()
        self._by_birth: dict[tuple, tuple[str, float]] = {}  # birth key -> (id, birth time s)

    def issue(self, key: tuple, t_s: float) -> str:
        """The id of the track born from key (the detections or fix that caused it) at t_s."""
        if key in self._by_birth:
            return self._by_birth[key][0]
        while True:
            tid = str(uuid.UUID(int=self._rng.getrandbits(128), version=4))
            if tid not in self._issued:
                break
        self._issued.add(tid)
        self._by_birth[key] = (tid, t_s)
        return tid

    def rename(self, new_id: str, old_id: str) -> None:
        """Births that issued new_id now stand for old_id (a replay kept the earlier id)."""
        for key, (tid, bt) in list(self._by_birth.items()):
            if tid == new_id:
                self._by_birth[key] = (old_id, bt)

    def trim(self, horizon_s: float) -> None:
        """Forget birth keys a replay can no longer redo (born a second before the replay horizon)."""
        if len(self._by_birth) > 256:
            old = [key for key, (_, bt) in self._by_birth.items() if bt < horizon_s - 1.0]
            for key in old:
                del self._by_birth[key]
