"""Rule-based baselines of Sommerlade & Reid 2010 (section VII, Fig. 5): per camera, no coordination.

- ``scan``: cycle through pan/tilt set points covering the ground at a fixed zoom, a fixed dwell each;
- ``fcfs``: scan at zoom 2 and, when targets are known, zoom onto the first-come (longest-waiting)
  target for a fixed dwell, then serve the next in arrival order;
- ``random_target``: the same, choosing a random target.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ptz_control.model import ROIEstimate
from ptz_control.settings_policy import SettingsPolicy
from ptz_control.views import reachable, scan_setpoints, zoom_onto_person


class ScanPolicy(SettingsPolicy):
    """Independent scanning at a fixed zoom (the paper's scan@z): each camera steps through its scan
    pattern, ``scan_dwell_steps`` cycles per set point."""

    name = "scan"

    def setup(self, *, zoom: float = 2.0, scan_dwell_steps: int = 1, max_range_m: float = 80.0) -> None:
        """The scan's zoom, cycles per set point and the farthest ground it scans, m."""
        self.zoom = float(zoom)
        self.scan_dwell_steps = max(int(scan_dwell_steps), 1)
        self.max_range_m = float(max_range_m)

    def reset(self) -> None:
        super().reset()
        self.cycle = 0
        self.patterns = [
            scan_setpoints(
                c, self.extent_m, float(np.clip(self.zoom, *c.zoom_limits)), self.ground_z_m, self.max_range_m
            )
            for c in self.cameras
        ]

    def scan_setting(self, k: int, step: int) -> np.ndarray:
        pat = self.patterns[k]
        # cameras start at different phases so they do not scan in lock step
        return pat[
            (step // self.scan_dwell_steps + k * max(len(pat) // max(len(self.cameras), 1), 1)) % len(pat)
        ]

    def decide(
        self, t_s: float, rois: Sequence[ROIEstimate], current: np.ndarray
    ) -> tuple[np.ndarray, float]:
        out = np.array([self.scan_setting(k, self.cycle) for k in range(len(self.cameras))])
        self.cycle += 1
        return out, 0.0


class TargetSelectionPolicy(ScanPolicy):
    """Scan at zoom 2; when targets are known, zoom onto one for a fixed dwell (fcfs@2 / random@2).

    rule "fcfs": the reachable target waiting longest since it was first seen or last served;
    rule "random": a uniformly random reachable target.  Each camera decides alone.
    """

    name = "fcfs"

    def setup(self, *, rule: str = "fcfs", target_dwell_steps: int = 3, **scan: Any) -> None:
        """``rule``: fcfs or random; ``target_dwell_steps``: cycles on a target; ``scan``: ScanPolicy's."""
        if rule not in ("fcfs", "random"):
            raise ValueError("rule must be 'fcfs' or 'random'")
        self.rule = rule
        self.target_dwell_steps = max(int(target_dwell_steps), 1)
        super().setup(**scan)

    def reset(self) -> None:
        super().reset()
        self.first_seen: dict[str, float] = {}
        self.last_served: dict[str, float] = {}
        self.busy: list[tuple[str, int] | None] = [None] * len(self.cameras)  # (target id, cycles left)
        self.scan_step = [0] * len(self.cameras)

    def decide(
        self, t_s: float, rois: Sequence[ROIEstimate], current: np.ndarray
    ) -> tuple[np.ndarray, float]:
        for r in rois:
            self.first_seen.setdefault(r.id, t_s)
        by_id = {r.id: r for r in rois}
        out = np.empty((len(self.cameras), 3))
        taken: set[str] = set()
        for k, cam in enumerate(self.cameras):
            job = self.busy[k]
            if job is not None and (job[0] not in by_id or job[1] <= 0):
                job = None
            if job is None and rois:
                ids = [r.id for r in rois if r.id not in taken]
                pos = np.array([by_id[i].x[:3] for i in ids]).reshape(-1, 3)
                ok = reachable(cam, pos, self.max_range_m)
                cands = [i for i, o in zip(ids, ok, strict=True) if o]
                if cands:
                    if self.rule == "fcfs":
                        tid = min(cands, key=lambda i: (self.last_served.get(i, self.first_seen[i]), i))
                    else:
                        tid = cands[int(self.rng.integers(len(cands)))]
                    job = (tid, self.target_dwell_steps)
                    self.last_served[tid] = t_s
            if job is None:
                out[k] = self.scan_setting(k, self.scan_step[k])
                self.scan_step[k] += 1
                self.busy[k] = None
            else:
                out[k] = zoom_onto_person(cam, by_id[job[0]].x[:3])
                taken.add(job[0])
                self.busy[k] = (job[0], job[1] - 1)
                if job[1] - 1 <= 0:
                    self.last_served[job[0]] = t_s
        return out, 0.0
