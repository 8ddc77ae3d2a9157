"""The PSS metric of Ilie, Welch & Macenko 2008 as a policy's objective: per cycle, coordinate ascent
over each camera's candidates (look at each person and at their centroid, times zoom levels, plus
the current setting), maximising Eq. 10 for the people's predicted positions."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ptz_control.model import ROIEstimate
from ptz_control.other_papers.pss import PssConfig, PssMetric
from ptz_control.settings_policy import SettingsPolicy


class PssPolicy(SettingsPolicy):
    """PSS as the planner's objective: per cycle, coordinate ascent over each camera's candidates
    (look at each person and at their centroid, times zoom levels, plus the current setting),
    maximising Eq. 10 for the people's predicted positions; ``sweeps`` passes over the cameras."""

    name = "pss_2008"

    def setup(
        self, pss: PssConfig | None = None, zoom_levels: tuple[float, ...] = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0),
        sweeps: int = 2,
    ) -> None:
        """PSS tunables (its points: the cube centres), the zoom levels tried, coordinate sweeps."""
        self.pss = pss or PssConfig(points="centres")
        self.zoom_levels = tuple(zoom_levels)
        self.sweeps = int(sweeps)

    def reset(self) -> None:
        super().reset()
        self.metric = PssMetric(self.cameras, self.pss, self.occluders)

    def candidates(self, k: int, people_m: np.ndarray, current: np.ndarray) -> np.ndarray:
        """(A, 3): the current setting, then a look at each person and at their centroid per zoom."""
        cam = self.cameras[k]
        pts = np.concatenate([people_m, people_m.mean(axis=0, keepdims=True)])
        pan, tilt = cam.look_at(pts)
        zooms = np.unique(np.clip(self.zoom_levels, *cam.zoom_limits))
        P, T, Z = np.repeat(pan, zooms.size), np.repeat(tilt, zooms.size), np.tile(zooms, pan.size)
        return np.concatenate([current[None], np.stack(cam.clip_setting(P, T, Z), -1)])

    def decide(
        self, t_s: float, rois: Sequence[ROIEstimate], current: np.ndarray
    ) -> tuple[np.ndarray, float]:
        if not rois:
            return current.copy(), 0.0
        people = np.array([r.x[:3] + self.dt_s * r.x[3:6] for r in rois], float)
        st = current.copy()
        C = len(self.cameras)
        cands = [self.candidates(k, people, st[k]) for k in range(C)]
        # each camera's information share per candidate (candidate 0 = current setting), computed once
        shares = [self.metric.camera_information(k, cands[k], people) for k in range(C)]
        choice = [0] * C
        total_info = np.asarray(sum(shares[k][0][0] for k in range(C)))
        total_seen = np.asarray(sum(shares[k][1][0].astype(int) for k in range(C)))
        best = float(self.metric.from_information(total_info[None], total_seen[None]).score[0])
        for _ in range(self.sweeps):
            improved = False
            for k in range(C):
                info_k, seen_k = shares[k]
                rest_i = total_info - info_k[choice[k]]
                rest_s = total_seen - seen_k[choice[k]]
                score = self.metric.from_information(rest_i[None] + info_k, rest_s[None] + seen_k).score
                i = int(np.argmax(score))
                if score[i] > best + 1e-12:
                    best, choice[k] = float(score[i]), i
                    total_info, total_seen = rest_i + info_k[i], rest_s + seen_k[i]
                    improved = True
            if not improved:
                break
        return np.array([cands[k][choice[k]] for k in range(C)]), best
