"""How a PTZ camera's focal length follows its zoom x-factor (``PtzCamera.zoom_model``).

- ``hfov``: the horizontal field of view falls as 1 / zoom (``hfov = max_hfov / zoom``), the model of
  the project so far and the default: every existing scenario keeps its results.
- ``focal``: the focal length grows linearly with zoom (``fx = zoom * fx(1)``). This is what an optical
  zoom x-factor means (the ratio of the lens's focal length to its shortest one), so it is the
  physical model; the two agree for narrow views and part at wide ones (at max_hfov 90 deg and zoom 2,
  ``hfov`` gives 45 deg, ``focal`` 53.1 deg).
- ``table``: measured focal lengths at some zooms (a calibration per zoom step), interpolated
  piecewise linearly in zoom (a two-row table of a focal-linear lens is exactly ``focal``), extended
  linearly beyond its ends.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from numpy.typing import ArrayLike

from ptz_core.camera.rotation import FloatArray

ZOOM_MODELS = ("hfov", "focal", "table")


def check_zoom_table(table: ArrayLike) -> FloatArray:
    """``table`` as (n, 2) rows [zoom, fx_px]: n >= 2, zooms strictly increasing from 1, focal lengths
    positive and strictly increasing (so a field of view maps back to one zoom); ValueError otherwise."""
    t = np.asarray(table, dtype=float)
    if t.ndim != 2 or t.shape[1] != 2 or t.shape[0] < 2:
        raise ValueError(f"zoom_table must be rows [zoom, fx_px], at least two, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("zoom_table values must be finite")
    if abs(t[0, 0] - 1.0) > 1e-9:
        raise ValueError(f"zoom_table must start at zoom 1 (the widest view), got {t[0, 0]}")
    if np.any(np.diff(t[:, 0]) <= 0):
        raise ValueError(f"zoom_table zooms must increase strictly, got {t[:, 0].tolist()}")
    if t[0, 1] <= 0 or np.any(np.diff(t[:, 1]) <= 0):
        raise ValueError(f"zoom_table focal lengths must be > 0 and grow with zoom, got {t[:, 1].tolist()}")
    return t


def interp_linear(x: ArrayLike, xp: FloatArray, fp: FloatArray) -> FloatArray:
    """Piecewise-linear interpolation through (xp, fp), xp strictly increasing, extended linearly beyond
    both ends (np.interp would hold the end values), shape of x."""
    xa = np.asarray(x, dtype=float)
    k = np.clip(np.searchsorted(xp, xa, side="right") - 1, 0, len(xp) - 2)
    slope = (fp[k + 1] - fp[k]) / (xp[k + 1] - xp[k])
    return fp[k] + slope * (xa - xp[k])


def interp_linear_scalar(x: float, xp: list[float], fp: list[float]) -> float:
    """interp_linear of one value over Python lists (the per-frame hot paths)."""
    k = min(max(bisect.bisect_right(xp, x) - 1, 0), len(xp) - 2)
    return fp[k] + (fp[k + 1] - fp[k]) / (xp[k + 1] - xp[k]) * (x - xp[k])


class FocalZoom:
    """fx(zoom) of the ``focal`` (``table`` None: fx = zoom * focal1_px) and ``table`` models, and back."""

    def __init__(self, focal1_px: float, table: FloatArray | None = None) -> None:
        self.focal1_px = float(focal1_px)
        self._zooms = [] if table is None else table[:, 0].tolist()
        self._fx = [] if table is None else table[:, 1].tolist()

    def focal_px(self, zoom: ArrayLike) -> FloatArray:
        """fx, px, shape of zoom."""
        if not self._zooms:
            return self.focal1_px * np.asarray(zoom, dtype=float)
        return interp_linear(zoom, np.asarray(self._zooms), np.asarray(self._fx))

    def focal_px_scalar(self, zoom: float) -> float:
        """fx, px, of one zoom (the per-frame hot paths)."""
        if not self._zooms:
            return self.focal1_px * zoom
        return interp_linear_scalar(zoom, self._zooms, self._fx)

    def zoom_for_focal(self, fx_px: ArrayLike) -> FloatArray:
        """The zoom of a focal length (unclipped), shape of fx_px."""
        if not self._zooms:
            return np.asarray(fx_px, dtype=float) / self.focal1_px
        return interp_linear(fx_px, np.asarray(self._fx), np.asarray(self._zooms))


def focal_zoom(
    model: str, table: ArrayLike | None, width_px: int, max_hfov_deg: float, zoom_limits: FloatArray
) -> tuple[FocalZoom | None, FloatArray | None, float]:
    """(FocalZoom or None for ``hfov``, the checked table, max_hfov_deg) of a camera's zoom model: a
    table sets max_hfov_deg (its zoom-1 view) and must cover the zoom limits; ValueError otherwise."""
    if model not in ZOOM_MODELS:
        raise ValueError(f"zoom_model must be one of {list(ZOOM_MODELS)}, got {model!r}")
    if (table is not None) != (model == "table"):
        raise ValueError("zoom_model 'table' and a zoom_table go together")
    if model == "hfov":
        return None, None, max_hfov_deg
    if table is None:
        return FocalZoom((width_px / 2.0) / math.tan(math.radians(max_hfov_deg) / 2.0)), None, max_hfov_deg
    t = check_zoom_table(table)
    if zoom_limits[1] > t[-1, 0] + 1e-9:
        limits = zoom_limits.tolist()
        raise ValueError(f"zoom_limits {limits} reach beyond the zoom_table's last zoom {t[-1, 0]}")
    return FocalZoom(t[0, 1], t), t, math.degrees(2.0 * math.atan(width_px / (2.0 * t[0, 1])))
