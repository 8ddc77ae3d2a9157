"""ROS-free history of a camera's PTZ states: the setting at an image's exposure stamp, interpolated
between the states around it, and whether the head moved then (frames exposed while moving are
dropped: the detection adapter, ptz_drivers.detection_adapter)."""

from __future__ import annotations

import bisect
from collections import deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ptz_core.camera import FloatArray


@dataclass(frozen=True)
class StateAt:
    """The head at one instant: setting (pan_rad, tilt_rad, zoom) and whether it was moving."""

    ptz: FloatArray
    moving: bool


class StateHistory:
    """States (t_s, ptz, moving) in stamp order, the last ``max_age_s`` of them.

    ``at(t_s)`` interpolates linearly between the two states around t_s (pan along the shorter way is
    not needed: states are dense, >= 10 Hz) and says it moved when either of them was moving or the
    setting changed by more than ``still_tolerance`` between them; None outside the history (an
    exposure newer than the last state by more than ``max_lead_s`` or older than the first).
    """

    def __init__(self, max_age_s: float = 10.0, max_lead_s: float = 0.2,
                 still_tolerance: float = 1e-3) -> None:
        self.max_age_s, self.max_lead_s, self.still_tolerance = max_age_s, max_lead_s, still_tolerance
        self._t: deque[float] = deque()
        self._ptz: deque[FloatArray] = deque()
        self._moving: deque[bool] = deque()

    def __len__(self) -> int:
        return len(self._t)

    def add(self, t_s: float, ptz: ArrayLike, moving: bool) -> bool:
        """Add a state; False (ignored) when stamped before the newest."""
        if self._t and t_s < self._t[-1]:
            return False
        self._t.append(float(t_s))
        self._ptz.append(np.asarray(ptz, dtype=float).reshape(3).copy())
        self._moving.append(bool(moving))
        while self._t and self._t[0] < t_s - self.max_age_s:
            self._t.popleft()
            self._ptz.popleft()
            self._moving.popleft()
        return True

    def at(self, t_s: float) -> StateAt | None:
        if not self._t or t_s < self._t[0] or t_s > self._t[-1] + self.max_lead_s:
            return None
        k = bisect.bisect_right(self._t, t_s)
        if k >= len(self._t):
            return StateAt(self._ptz[-1].copy(), self._moving[-1])
        if k == 0:
            return StateAt(self._ptz[0].copy(), self._moving[0])
        t0, t1 = self._t[k - 1], self._t[k]
        p0, p1 = self._ptz[k - 1], self._ptz[k]
        w = 0.0 if t1 <= t0 else (t_s - t0) / (t1 - t0)
        moved = bool(np.max(np.abs(p1 - p0)) > self.still_tolerance)
        return StateAt(p0 + w * (p1 - p0), self._moving[k - 1] or self._moving[k] or moved)
