"""CLEAR-MOT scoring (Bernardin & Stiefelhagen 2008) with py-motmetrics: the one MOT scorer of ptz-network,
used by the run metrics (ptz_eval.metrics.mot_metrics) and the tracker's own evaluation
(ptz_eval.tracker_eval).

Per evaluation frame the present ground-truth targets are matched to the hypotheses (tracks):
Hungarian assignment on 3D Euclidean distance, pairs farther than ``max_distance_m`` not allowed,
motmetrics' identity-keeping rule across frames. MOTP is the mean matched distance (m).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: the motmetrics metrics every score computes
CORE_METRICS = (
    "mota", "motp", "num_switches", "num_false_positives", "num_misses", "num_objects", "num_matches",
)  # fmt: skip


@dataclass
class MotScore:
    """Outcome of a scoring: the motmetrics values as computed (MOTA is NaN or -inf without ground truth,
    MOTP NaN without matches), the event table and the matched pairs in event order."""

    mota: float
    motp_m: float
    idsw: int
    fp: int
    fn: int
    num_objects: int
    num_matches: int
    summary: dict[str, float]  # every computed metric by motmetrics name
    events: Any  # py-motmetrics event table (MATCH / SWITCH / FP / MISS per frame index)
    matched_frames: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))  # (K,) frame index
    matched_gt_ids: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (K,) ground-truth id
    matched_distances_m: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (K,) m

    @property
    def rmse_m(self) -> float:
        """Root mean square matched distance, m (NaN without matches)."""
        d = self.matched_distances_m
        return float(np.sqrt(np.mean(d**2))) if d.size else float("nan")


class MotScorer:
    """Accumulates evaluation frames and scores them (module doc). Ids are integers (motmetrics keys its
    identity bookkeeping and IDF1 by them); frames are numbered 0, 1, ... in the order they are added."""

    def __init__(self, max_distance_m: float) -> None:
        import motmetrics as mm  # deferred: motmetrics imports pandas (import cost)

        self.max_distance_m = float(max_distance_m)
        self._mm = mm
        self._acc = mm.MOTAccumulator(auto_id=True)

    def add_frame(
        self, gt_ids: Sequence[int], gt_pos_m: np.ndarray, hyp_ids: Sequence[int], hyp_pos_m: np.ndarray
    ) -> None:
        """One evaluation frame: the present targets (ids, positions (M, 3) m) and the hypotheses (ids,
        positions (N, 3) m)."""
        d = np.linalg.norm(np.reshape(gt_pos_m, (-1, 3))[:, None, :] - np.reshape(hyp_pos_m, (-1, 3))[None],
                           axis=-1)
        self._acc.update(gt_ids, hyp_ids, np.where(d <= self.max_distance_m, d, np.nan))

    def score(self, extra_metrics: Sequence[str] = ()) -> MotScore:
        """Score the frames so far: CORE_METRICS plus ``extra_metrics`` (motmetrics names, all in
        MotScore.summary)."""
        names = list(CORE_METRICS) + [m for m in extra_metrics if m not in CORE_METRICS]
        row = self._mm.metrics.create().compute(self._acc, metrics=names, name="run").loc["run"]
        ev = self._acc.mot_events
        matched = ev[ev["Type"].isin(["MATCH", "SWITCH"])]
        return MotScore(
            mota=float(row["mota"]),
            motp_m=float(row["motp"]),
            idsw=int(row["num_switches"]),
            fp=int(row["num_false_positives"]),
            fn=int(row["num_misses"]),
            num_objects=int(row["num_objects"]),
            num_matches=int(row["num_matches"]),
            summary={k: float(v) for k, v in row.items()},
            events=ev,
            matched_frames=matched.index.get_level_values(0).to_numpy(),
            matched_gt_ids=matched["OId"].to_numpy(),
            matched_distances_m=matched["D"].to_numpy(dtype=float),
        )
