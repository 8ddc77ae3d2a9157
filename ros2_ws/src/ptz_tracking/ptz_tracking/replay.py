"""Out-of-order input for the tracker: buffer and replay.

Every measurement (and every clock tick of tracker.Tracker.advance_to) is logged with its time.  One
older than the filter time (but within ``max_lag_s``, the caller checks) is applied in time order by
restoring the newest state snapshot before it and re-applying the logged measurements after it;
snapshots are taken every ``snapshot_period_s`` of filter time, and log entries and snapshots older
than the lag are forgotten.  Births redone during a replay keep their original UUIDs (TrackIds keys
them by the detections that caused them), and a track that a replay starts from other detections
than before takes the id of the pre-replay track it replaces (GNN on position inside a 3D gate).
"""

from __future__ import annotations

import bisect
import math
from collections import Counter
from collections.abc import Callable

import numpy as np
from scipy.optimize import linear_sum_assignment

from ptz_core import kalman
from ptz_tracking.measurements import CameraFrame, ClockTick, GpsFix
from ptz_tracking.track_store import TrackIds, TrackState
from ptz_tracking.tracker_config import BIG_COST, TrackerConfig, chi2_quantile

Measurement = CameraFrame | GpsFix | ClockTick
Apply = Callable[[TrackState, Measurement], None]


class OutOfOrderReplay:
    """The measurement log and state snapshots of one tracker; ``submit`` applies in time order."""

    def __init__(self, config: TrackerConfig, state: TrackState, ids: TrackIds, stats: Counter) -> None:
        self.ids = ids
        self.stats = stats
        self.configure(config)
        self._log: list[tuple[float, int, Measurement]] = []  # (t_s, seq, measurement), time-ordered
        self._log_offset = 0  # absolute index of self._log[0]
        self._snaps: list[tuple[float, int, TrackState]] = [(-math.inf, 0, state.copy())]
        self._seq = 0


    def configure(self, config: TrackerConfig) -> None:
        """Lag window, snapshot period and merge gate of this configuration, from the next input on."""
        self.config = config
        self.merge_gate = chi2_quantile(3, config.merge_gate_probability)
    def __len__(self) -> int:
        """Logged measurements (the ones a replay may re-apply; bounded by max_lag_s)."""
        return len(self._log)

    def submit(self, state: TrackState, t_s: float, meas: Measurement, apply: Apply) -> None:
        """Apply meas (stamped t_s) to state through apply, in time order with the logged ones."""
        self._seq += 1
        if t_s >= state.t_s:
            self._maybe_snapshot(state, t_s)
            apply(state, meas)
            self._log.append((t_s, self._seq, meas))
        else:
            self._replay_with(state, t_s, meas, apply)
        self._trim(state)

    def _maybe_snapshot(self, state: TrackState, t_s: float) -> None:
        """Keep a copy of the state before applying a measurement at t_s, every snapshot_period_s."""
        last_t = self._snaps[-1][0]
        if t_s - last_t >= self.config.snapshot_period_s and state.t_s > -math.inf:
            self._snaps.append((state.t_s, self._log_offset + len(self._log), state.copy()))

    def _replay_with(self, state: TrackState, t_s: float, meas: Measurement, apply: Apply) -> None:
        """Restore the newest snapshot at or before t_s, re-apply the log after it with meas inserted."""
        self.stats["replays"] += 1
        # the snapshot must precede every log entry later than t_s
        times = [e[0] for e in self._log]
        pos = bisect.bisect_right(times, t_s)  # insertion point of the new measurement
        abs_pos = self._log_offset + pos
        k = len(self._snaps) - 1
        while k > 0 and self._snaps[k][1] > abs_pos:
            k -= 1
        _, snap_abs, snap = self._snaps[k]
        del self._snaps[k + 1 :]
        before = (state.ids(), state.X[:, :3].copy(), state.P[:, :3, :3].copy())
        state.restore(snap)
        rel = snap_abs - self._log_offset
        tail = [*self._log[rel:pos], (t_s, self._seq, meas), *self._log[pos:]]
        del self._log[rel:]
        for t_e, seq_e, m_e in tail:
            self._maybe_snapshot(state, t_e)
            apply(state, m_e)
            self._log.append((t_e, seq_e, m_e))
        self._keep_ids(state, *before)

    def _keep_ids(self, state: TrackState, old_ids: list[str], old_pos: np.ndarray, old_P: np.ndarray
                  ) -> None:
        """Give tracks born anew during a replay the id of the pre-replay track they replace.

        A late measurement can change which detection starts a track (so its birth key and UUID), but
        the track is the same: the id the outside world has seen stays (GNN on position, 3D gate).
        """
        new_ids = state.ids()
        lost = [i for i, tid in enumerate(old_ids) if tid not in set(new_ids)]
        fresh = [j for j, tid in enumerate(new_ids) if tid not in set(old_ids)]
        if not lost or not fresh:
            return
        diff = old_pos[lost][:, None] - state.X[fresh][:, None, :3].swapaxes(0, 1)
        d2 = kalman.mahalanobis_sq(diff, old_P[lost][:, None] + state.P[fresh][None, :, :3, :3])
        r, c = linear_sum_assignment(np.where(d2 < self.merge_gate, d2, BIG_COST))
        for i, j in zip(r, c, strict=True):
            if d2[i, j] >= self.merge_gate:
                continue
            new_id, old_id = new_ids[fresh[j]], old_ids[lost[i]]
            state.meta[fresh[j]].id = old_id
            state.units.rename(new_id, old_id)
            self.ids.rename(new_id, old_id)
            self.stats["ids_kept_in_replay"] += 1

    def _trim(self, state: TrackState) -> None:
        """Forget log entries and snapshots that can no longer be needed (older than the lag)."""
        horizon = state.t_s - self.config.max_lag_s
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
        self.ids.trim(horizon)
