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
