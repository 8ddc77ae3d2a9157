"""The simulated detector of a camera: its constants (DetectionModel) and the measurement noise R and
detection probability it gives, through the shared noise model (noise.py) and detection ramp
(detection.py)."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ptz_core.camera import FloatArray, PtzCamera, rotation_cached
from ptz_core.measurement.detection import detection_probability, visibility_ramp
from ptz_core.measurement.noise import (
    NoiseConstants,
    camera_distance_m,
    circle_of_confusion_px,
    noise_variance_px2,
    person_incidence_cos,
)

#: the simulator's distance clamp, m (a point at the optical centre)
MIN_DISTANCE_M = 1e-9
#: the focus distance is held at least this many focal lengths away (a real lens cannot focus closer)
MIN_FOCUS_RATIO = 2.0


@dataclass
class DetectionModel:
    """Parameters of the simulated detector and of the measurement noise factors (noise.py)."""

    p_detect_max: float = 0.95
    min_height_px: float = 12.0
    full_height_px: float = 40.0
    min_visibility: float = 0.25
    false_positives_per_frame: float = 0.02
    base_noise_px: float = 1.0  # R0: detector localisation noise, px (std)
    distance_noise_px2_per_m2: float = 2.5e-3  # R1 = k_D * D^2 * cos(alpha), px^2 (Eq. 11)
    ccd_noise: float = 3e-4  # R2: sensor black-level noise as a fraction of the sensor size (Eq. 12-13)
    f_number: float = 2.0  # R3: aperture a = f / N (Eq. 14)
    focal_length_mm_wide: float = 4.7  # R3: physical focal length at zoom 1 (scales with zoom)
    dynamic_occlusion: bool = True
    # the view geometry (detection.apparent_size_px, visibility.visible_samples): the top-down extent of a
    # person's head and shoulders that a steep view sees instead of the height, m (0: height only), and
    # the width of a person as an occluder of others, m (1.0: the surrogate's 1 m cubes)
    top_width_m: float = 0.0
    occluder_width_m: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "dynamic_occlusion":
                continue
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"{f.name} must be a finite number >= 0, got {v}")
        if self.p_detect_max > 1:
            raise ValueError(f"p_detect_max must be in [0, 1], got {self.p_detect_max}")
        if self.min_visibility >= 1:
            raise ValueError(f"min_visibility must be < 1, got {self.min_visibility}")
        if self.full_height_px <= self.min_height_px:
            raise ValueError("full_height_px must be greater than min_height_px")
        if self.occluder_width_m <= 0:
            raise ValueError(f"occluder_width_m must be > 0, got {self.occluder_width_m}")
        if self.f_number <= 0 or self.focal_length_mm_wide <= 0:
            raise ValueError("f_number and focal_length_mm_wide must be > 0")

    def noise_constants(self) -> NoiseConstants:
        """This detector's constants of the shared noise model (no floor)."""
        return NoiseConstants(
            base_noise_px=self.base_noise_px,
            distance_coef_px2_per_m2=self.distance_noise_px2_per_m2,
            ccd_noise=self.ccd_noise,
        )

    def detection_probability(self, height_px: FloatArray, visibility: FloatArray) -> FloatArray:
        """p = p_max * ramp(height, min -> full) * ramp(visibility, min_visibility -> 1), shape (M,)."""
        return detection_probability(
            height_px,
            self.p_detect_max,
            self.min_height_px,
            self.full_height_px,
            visibility_ramp(visibility, self.min_visibility),
        )


def _scalar_setting(pan: object, tilt: object) -> bool:
    """True for one setting of Python or numpy scalars (the cached rotation applies)."""
    return isinstance(pan, float | int | np.floating) and isinstance(tilt, float | int | np.floating)


def noise_covariance_px2(
    cam: PtzCamera,
    model: DetectionModel,
    pan: float,
    tilt: float,
    zoom: float,
    points_m: FloatArray,
    focus_distance_m: float | None = None,
) -> FloatArray:
    """Measurement noise covariance R (N, 2, 2), px^2, of points (N, 3) at one setting: every factor of
    the 2008 model (noise.py), a person taken as a vertical surface facing the camera for the incidence.

    focus_distance_m: where the lens is focused (None: every point in focus, R3 = 0).
    """
    P = np.asarray(points_m, dtype=float).reshape(-1, 3)
    ray = P - cam.position_m
    D = camera_distance_m(ray, MIN_DISTANCE_M)
    scalar = _scalar_setting(pan, tilt)
    axis = rotation_cached(cam, pan, tilt)[2] if scalar else cam.optical_axis_map(pan, tilt)
    cos_theta = np.minimum(np.maximum(ray @ axis / D, 0.0), 1.0)  # off-axis angle, clipped to [0, 1]
    blur = None if focus_distance_m is None else focus_blur_px(cam, model, zoom, D, focus_distance_m)
    r = noise_variance_px2(
        D,
        person_incidence_cos(ray, D),
        model.noise_constants(),
        cos_theta=cos_theta,
        image_size_px=(cam.width_px, cam.height_px),
        blur_px=blur,
    )
    R = np.zeros((len(P), 2, 2))
    R[:, 0, 0] = r[:, 0]
    R[:, 1, 1] = r[:, 1]
    return R


def focus_blur_px(
    cam: PtzCamera, model: DetectionModel, zoom: float, distance_m: FloatArray, focus_distance_m: float
) -> FloatArray:
    """Blur diameter cc, px (2008 Eq. 14) of points at distance_m with the lens focused at
    focus_distance_m: physical focal length focal_length_mm_wide x zoom, pixel pitch from the camera's
    focal length in px."""
    f_m = model.focal_length_mm_wide * 1e-3 * float(zoom)
    return circle_of_confusion_px(
        np.maximum(np.asarray(distance_m, dtype=float), MIN_DISTANCE_M),
        float(focus_distance_m),
        f_m,
        model.f_number,
        MIN_FOCUS_RATIO,
        focal_px=float(cam.focal_px(zoom)),
    )


def predicted_pixel_std(cam: PtzCamera, model: DetectionModel, pan: float, tilt: float, zoom: float,
                        points_m: FloatArray, focus_distance_m: float | None = None) -> FloatArray:
    """The model's predicted per-axis pixel error std (N, 2), px (sqrt of R's diagonal)."""
    R = noise_covariance_px2(cam, model, pan, tilt, zoom, points_m, focus_distance_m)
    return np.sqrt(np.stack([R[:, 0, 0], R[:, 1, 1]], axis=-1))
