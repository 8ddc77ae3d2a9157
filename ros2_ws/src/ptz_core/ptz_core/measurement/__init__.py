"""Simulated image-plane measurements of people by a PTZ camera, and the measurement model they share
with the planner and PSS (ROS-free).

Per frame and target (Ilie & Welch 2012 sections 3.1.2 and 6.1.1; Ilie, Welch & Macenko 2008 section 4):
1. the reference point (the person's centre) is projected with the camera model (Eq. 9-13); it must
   lie in the frustum;
2. the surrogate's 14 sample points (two stacked 1 m cubes, 7 points each, weights 1/2 and 1/12) are
   clipped to the frustum and tested for static occlusion (rays against occluder boxes) and dynamic
   occlusion (rays against the other people's cubes); the weighted fraction visible is the visibility
   (``visibility``);
3. detection probability ``p = p_detect_max * s(height_px) * s(visibility)`` falls linearly to zero as the
   apparent height drops from full_height_px to min_height_px and as visibility drops to min_visibility
   (``detection``, the ramp the planner's success probability uses too);
4. the measurement is the projected centre plus Gaussian noise with covariance R = sum of the 2008
   paper's factors R0 (detector), R1 (distance / incidence, Eq. 11), R2 (sensor, Eq. 12-13) and R3
   (focus: circle of confusion, Eq. 14-15) (``noise``, the model the planner's metric and PSS use with
   their own constants and factors); R is reported with each detection;
5. false positives: a Poisson number per frame, uniform in the image, without ground-truth id.

Modules: ``noise`` and ``detection`` (the shared model), ``detector`` (the simulated detector's
constants, DetectionModel, and its R), ``visibility``, ``frames`` (one camera's frame) and ``batch``
(several cameras exposing at one instant).
"""

from ptz_core.measurement.batch import centre_in_view_and_visibility_many, simulate_frames
from ptz_core.measurement.detection import detection_probability, height_ramp, visibility_ramp
from ptz_core.measurement.detector import (
    DetectionModel,
    focus_blur_px,
    noise_covariance_px2,
    predicted_pixel_std,
)
from ptz_core.measurement.frames import PERSON_WIDTH_M, FrameDetections, frame_rng, simulate_frame
from ptz_core.measurement.noise import (
    ALL_FACTORS,
    DETECTOR_AND_DISTANCE,
    NoiseConstants,
    NoiseFactors,
    camera_distance_m,
    circle_of_confusion_px,
    noise_variance_px2,
    person_incidence_cos,
    sensor_variance_px2,
)
from ptz_core.measurement.visibility import centre_in_view_and_visibility, target_visibility

__all__ = [
    "ALL_FACTORS",
    "DETECTOR_AND_DISTANCE",
    "PERSON_WIDTH_M",
    "DetectionModel",
    "FrameDetections",
    "NoiseConstants",
    "NoiseFactors",
    "camera_distance_m",
    "centre_in_view_and_visibility",
    "centre_in_view_and_visibility_many",
    "circle_of_confusion_px",
    "detection_probability",
    "focus_blur_px",
    "frame_rng",
    "height_ramp",
    "noise_covariance_px2",
    "noise_variance_px2",
    "person_incidence_cos",
    "predicted_pixel_std",
    "sensor_variance_px2",
    "simulate_frame",
    "simulate_frames",
    "target_visibility",
    "visibility_ramp",
]
