"""The pixel noise model of Ilie, Welch & Macenko 2008, section 4 (Eq. 11-15): the one implementation
used by the simulator (ptz_core.measurement.detector), the planner's metric (ptz_control's planning
context and its filterpy oracle) and PSS, each with its own constants and choice of factors.

The measurement noise R of a camera at a point is diagonal, px^2:
  R0 = base^2 I                                 detector localisation noise
  R1 = k_D D^2 cos(alpha) I                     distance D and incidence angle alpha (Eq. 11)
  R2 = diag((n w cos th)^2, (n h cos th)^2)     sensor noise n of a w x h px image, off-axis angle th
                                                (Eq. 12-13)
  R3 = cc^2 I                                   circle of confusion cc, px (Eq. 14-15)
plus a floor that keeps R positive definite when the factors vanish. Eq. 11 and 12-13 are used as
printed (cos in the numerator). The terms are added in one order, ((R2 + (R0 + R1)) + floor) + R3, so
that a factor left out (an exact 0.0) changes no other value.

The geometry comes from the callers: distance and incidence (``camera_distance_m``,
``person_incidence_cos`` for a person taken as a vertical surface facing the camera, or a surface
normal's), and the off-axis angle from the camera's optical axis.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ptz_core.camera import FloatArray


@dataclass(frozen=True)
class NoiseFactors:
    """Which factors enter R (each True: the factor applies)."""

    detector: bool = True  # R0
    distance: bool = True  # R1 (Eq. 11)
    sensor: bool = True  # R2 (Eq. 12-13)
    focus: bool = True  # R3 (Eq. 14-15), when a blur is given


#: every factor (the simulator)
ALL_FACTORS = NoiseFactors()
#: detector and distance only (the planner's metric, Ilie & Welch 2012)
DETECTOR_AND_DISTANCE = NoiseFactors(sensor=False, focus=False)


class NoiseConstants(NamedTuple):
    """The constants of the factors (each user keeps its own, under its own field names); a tuple
    because the simulator builds one per frame."""

    base_noise_px: float = 0.0  # R0: detector noise std, px
    distance_coef_px2_per_m2: float = 0.0  # R1: k_D, px^2 / m^2
    ccd_noise: float = 0.0  # R2: sensor noise as a fraction of the image size
    floor_px2: float = 0.0  # added to every diagonal element, px^2


def camera_distance_m(ray_m: FloatArray, min_distance_m: float) -> FloatArray:
    """D of Eq. 11: length of camera-to-point rays (..., 3), m, at least ``min_distance_m``
    (np.linalg.norm's own formula)."""
    return np.maximum(np.sqrt(np.add.reduce(ray_m * ray_m, axis=-1)), min_distance_m)


def person_incidence_cos(ray_m: FloatArray, distance_m: FloatArray | float) -> FloatArray:
    """cos(alpha) of Eq. 11 for a person taken as a vertical surface facing the camera: the ray's
    horizontal length over its length, shape (...)."""
    return np.hypot(ray_m[..., 0], ray_m[..., 1]) / distance_m


def circle_of_confusion_px(
    distance_m: ArrayLike,
    focus_m: ArrayLike,
    focal_m: ArrayLike,
    f_number: float,
    min_focus_ratio: float,
    *,
    focal_px: ArrayLike | None = None,
    pixel_size_m: float | None = None,
) -> FloatArray:
    """Blur diameter cc, px (Eq. 14): cc = (a / ps) (f / (d - f)) |D - d| / D, aperture a = f / N.

    The focus distance d is held at ``min_focus_ratio`` f or beyond. The lens is described either by
    its physical focal length with the pixel pitch implied by the focal length in px (``focal_px``:
    ps = f / f_px, so a / ps = f_px / N; the simulator) or by the pixel pitch (``pixel_size_m``; PSS).
    All arguments broadcast together.
    """
    distance_m, focal_m = np.asarray(distance_m, dtype=float), np.asarray(focal_m, dtype=float)
    d = np.maximum(focus_m, min_focus_ratio * focal_m)
    if pixel_size_m is None:
        if focal_px is None:
            raise ValueError("circle_of_confusion_px needs focal_px or pixel_size_m")
        gain = (np.asarray(focal_px, dtype=float) / f_number) * (focal_m / (d - focal_m))
    else:
        gain = focal_m / f_number / pixel_size_m * focal_m / (d - focal_m)
    return gain * np.abs(distance_m - d) / distance_m


def sensor_variance_px2(
    cos_theta: FloatArray, image_size_px: tuple[int, int], ccd_noise: float
) -> FloatArray:
    """R2 of Eq. 12-13: [(n w cos th)^2, (n h cos th)^2], shape cos_theta.shape + (2,)."""
    w, h = image_size_px
    return (np.asarray(cos_theta)[..., None] * np.array([ccd_noise * w, ccd_noise * h])) ** 2


def noise_variance_px2(
    distance_m: ArrayLike,
    cos_alpha: ArrayLike,
    constants: NoiseConstants,
    factors: NoiseFactors = ALL_FACTORS,
    *,
    cos_theta: FloatArray | None = None,
    image_size_px: tuple[int, int] | None = None,
    blur_px: FloatArray | None = None,
) -> FloatArray:
    """The diagonal [R_uu, R_vv] of R (module doc), px^2, shape (...) + (2,) over the broadcast shape of
    the inputs.

    distance_m, cos_alpha: D and cos(alpha) of Eq. 11; cos_theta and image_size_px (w, h): the sensor
    factor's inputs (needed when it applies); blur_px: cc of Eq. 14 (None: every point in focus).
    """
    r0 = constants.base_noise_px**2 if factors.detector else 0.0
    if factors.distance:
        D, cos_a = np.asarray(distance_m, dtype=float), np.asarray(cos_alpha, dtype=float)
        iso = r0 + constants.distance_coef_px2_per_m2 * D**2 * cos_a
    else:
        iso = np.full(np.broadcast_shapes(np.shape(distance_m), np.shape(cos_alpha)), r0)
    iso = np.asarray(iso)[..., None]
    if factors.sensor:
        if cos_theta is None or image_size_px is None:
            raise ValueError("the sensor factor needs cos_theta and image_size_px")
        r = sensor_variance_px2(cos_theta, image_size_px, constants.ccd_noise) + iso
    else:
        r = np.zeros((*iso.shape[:-1], 2)) + iso
    if constants.floor_px2:
        r = r + constants.floor_px2
    if factors.focus and blur_px is not None:
        r = r + (blur_px**2)[..., None]
    return r
