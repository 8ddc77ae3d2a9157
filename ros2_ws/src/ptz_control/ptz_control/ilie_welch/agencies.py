"""ROI clustering into agencies (Ilie & Welch 2012 section 4.2, Algorithm 2).

Distances are between predicted trajectories: Distance(r1, r2, H) is the largest horizontal
distance between the two ROIs' predicted positions over ticks 0..H, so ROIs that are close now but
heading apart are not grouped.  The distance from a ROI to an agency (and between agencies) is the
largest member distance (complete linkage), so an agency's diameter never exceeds D after a join.
The minimal-change heuristic has three steps: (1) each unassigned ROI joins the closest agency that
stays within D, else founds a new agency; (2) an agency wider than D (1 + hysteresis) repeatedly
loses the ROI farthest from the others, which goes to the closest agency that fits (or a new one);
(3) the two closest agencies merge while their union fits within D.  The hysteresis keeps
memberships stable under small motions.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np


def trajectory_distances(traj_m: np.ndarray) -> np.ndarray:
    """Distance(r1, r2, H) for all pairs: traj_m (R, T, 2 or 3) -> (R, R) max over T of xy distance."""
    xy = np.asarray(traj_m, float)[..., :2]
    d = np.linalg.norm(xy[:, None] - xy[None, :], axis=-1)  # (R, R, T)
    return d.max(axis=-1) if d.size else np.zeros((xy.shape[0], xy.shape[0]))


class AgencyClustering:
    """Stateful Algorithm 2: agencies persist across cycles (ids stable), memberships change minimally."""

    def __init__(self, diameter_m: float = 10.0, hysteresis: float = 0.25, prefix: str = "agency") -> None:
        self.D = float(diameter_m)
        self.hysteresis = float(hysteresis)
        self.prefix = prefix
        self.agencies: dict[str, list[str]] = {}
        self._next = 0

    def _new_id(self) -> str:
        aid = f"{self.prefix}_{self._next}"
        self._next += 1
        return aid

    def update(self, roi_ids: list[str], traj_m: np.ndarray) -> dict[str, list[str]]:
        """ROIClustering(D, H, R, A): roi_ids (R,), predicted trajectories traj_m (R, T, 3) -> agencies."""
        idx = {r: i for i, r in enumerate(roi_ids)}
        dist = trajectory_distances(traj_m)
        # forget ROIs that are gone, and empty agencies
        ag = {a: [r for r in m if r in idx] for a, m in self.agencies.items()}
        ag = {a: m for a, m in ag.items() if m}
        step = _Step(ag, dist, idx, self.D, self._new_id)
        assigned = {r for m in ag.values() for r in m}
        for r in roi_ids:  # (1) unassigned ROIs join the closest agency that fits, or found a new one
            if r not in assigned:
                step.add_to_closest(r)
        step.split(self.D * (1.0 + self.hysteresis))  # (2) split agencies that became too large
        ag = {a: m for a, m in ag.items() if m}
        step.ag = ag
        step.merge()  # (3) merge the closest agencies while the union fits within D
        self.agencies = {a: sorted(m, key=lambda r: idx[r]) for a, m in sorted(step.ag.items())}
        return {a: list(m) for a, m in self.agencies.items()}


class _Step:
    """One update's working state: agencies (id -> member ROI ids) and the ROI distances."""

    def __init__(
        self,
        ag: dict[str, list[str]],
        dist: np.ndarray,
        idx: dict[str, int],
        D: float,
        new_id: Callable[[], str],
    ) -> None:
        self.ag, self.dist, self.idx, self.D, self.new_id = ag, dist, idx, D, new_id

    def dist_to(self, r: str, members: list[str]) -> float:
        """Complete linkage: the largest distance from ROI r to a member."""
        return float(max(self.dist[self.idx[r], self.idx[m]] for m in members)) if members else 0.0

    def add_to_closest(self, r: str) -> None:
        """ROI r joins the closest agency it fits (within D), else founds a new one."""
        best, d_min = None, self.D
        for a in sorted(self.ag):
            if not self.ag[a]:
                continue
            d = self.dist_to(r, self.ag[a])
            if d <= d_min and (best is None or d < d_min):
                best, d_min = a, d
        if best is None:
            best = self.new_id()
            self.ag[best] = []
        self.ag[best].append(r)

    def split(self, d_split: float) -> None:
        """An agency wider than d_split repeatedly loses the ROI farthest from the others."""
        dist, idx = self.dist, self.idx
        for a in sorted(self.ag):
            while len(self.ag[a]) > 1:
                members = self.ag[a]
                pairs = [(dist[idx[p], idx[q]], p, q) for p, q in itertools.combinations(members, 2)]
                d12, r1, r2 = max(pairs, key=lambda x: x[0])
                if d12 <= d_split:
                    break
                rest = [m for m in members if m not in (r1, r2)]

                def mean_dist(r: str, rest: list[str] = rest, other: str = "") -> float:
                    pool = rest if rest else [other]
                    return float(np.mean([dist[idx[r], idx[m]] for m in pool]))

                far = r1 if mean_dist(r1, other=r2) >= mean_dist(r2, other=r1) else r2
                members.remove(far)
                self.add_to_closest(far)

    def merge(self) -> None:
        """The two closest agencies merge (the larger keeps its id) while their union fits within D."""
        dist, idx, ag = self.dist, self.idx, self.ag
        while len(ag) > 1:
            best: tuple[float, str, str] | None = None
            for a1, a2 in itertools.combinations(sorted(ag), 2):
                d = max(dist[idx[p], idx[q]] for p in ag[a1] for q in ag[a2])
                if best is None or d < best[0]:
                    best = (d, a1, a2)
            assert best is not None  # two agencies or more: some pair
            d, a1, a2 = best
            if d > self.D:
                break
            keep, drop = (a1, a2) if len(ag[a1]) >= len(ag[a2]) else (a2, a1)
            ag[keep] = ag[keep] + ag[drop]
            del ag[drop]
