"""What the planner's search minimises: the Ilie-Welch metric (Eq. 32) by default, or any other
``Objective`` given to IlieWelchPolicy (Stone Soup's sensor manager / reward function split: the
search and the score are separate components).

An objective scores K candidate plans of cameras ``cam_idx`` for ROIs ``roi_idx`` (settings
(K, C', H, 3), capture (K, C', H)); smaller is better.  The search reads it from the planning
context (``ctx.objective``; None means Eq. 32 itself).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ptz_control.ilie_welch import metric
from ptz_control.ilie_welch.context import PlanningContext


class Objective(ABC):
    """Scores K plans per call: (K,) or, with per_roi, (K, R') per-ROI terms; smaller is better."""

    name = "objective"

    @abstractmethod
    def evaluate_many(
        self, ctx: PlanningContext, calls: list[tuple], per_roi: bool = False
    ) -> list[np.ndarray]:
        """The scores of several (roi_idx, cam_idx, settings, capture) calls, one array each."""


class IlieWelchMetric(Objective):
    """Eq. 32 (Algorithm 1) through the vectorised sequential Kalman filter, all calls in one filter run."""

    name = "ilie_welch"

    def evaluate_many(
        self, ctx: PlanningContext, calls: list[tuple], per_roi: bool = False
    ) -> list[np.ndarray]:
        return metric.evaluate_many(ctx, calls, per_roi=per_roi)


def evaluate_with(
    ctx: PlanningContext, roi_idx: np.ndarray, cam_idx: np.ndarray, settings: np.ndarray, capture: np.ndarray,
    per_roi: bool = False,
) -> np.ndarray:
    """Score with the context's objective, or Eq. 32 when it has none."""
    return evaluate_with_many(ctx, [(roi_idx, cam_idx, settings, capture)], per_roi=per_roi)[0]


def evaluate_with_many(ctx: PlanningContext, calls: list[tuple], per_roi: bool = False) -> list[np.ndarray]:
    """``evaluate_with`` for several calls: one filter run for Eq. 32, else the objective's batch."""
    if ctx.objective is None:
        return metric.evaluate_many(ctx, calls, per_roi=per_roi)
    return ctx.objective.evaluate_many(ctx, calls, per_roi=per_roi)
