"""ROS-free measurement records of the tracker and their validation (reasons for rejection).

A camera frame is one DetectionArray (all detections of one exposure, with the camera's PTZ setting
at exposure); a GPS fix is one NavSatFix; a ClockTick is the tracker's clock passing a time with no
input (coasting and deletion go on without measurements).  ``validate_*`` return None when the input
is usable or a short rejection reason (the key counted in diagnostics).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ptz_core.gps import (  # NavSatFix's covariance types, re-exported (the core needs no ROS import)
    COVARIANCE_TYPE_APPROXIMATED,
    COVARIANCE_TYPE_DIAGONAL_KNOWN,
    COVARIANCE_TYPE_KNOWN,
    COVARIANCE_TYPE_UNKNOWN,
)

# sensor_msgs/NavSatStatus constant (kept here so the core needs no ROS import)
NAVSAT_STATUS_NO_FIX = -1


@dataclass
class CameraFrame:
    """Detections of one camera exposure.

    uv_px (M, 2) pixel reference points; cov_px2 (M, 2, 2) pixel covariances; pan/tilt (rad) and zoom
    (x-factor) at exposure; gt_ids: simulator ground truth per detection (evaluation only) or None.
    """

    camera_id: str
    t_s: float
    pan_rad: float
    tilt_rad: float
    zoom: float
    uv_px: np.ndarray
    cov_px2: np.ndarray
    gt_ids: list[str] | None = None
    frame_index: int = 0

    @property
    def n(self) -> int:
        return int(self.uv_px.shape[0])


@dataclass
class GpsFix:
    """One GPS fix of a unit (NavSatFix): geodetic position, ENU covariance (REP-145), fix status."""

    unit_id: str
    t_s: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    cov_enu_m2: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    covariance_type: int = COVARIANCE_TYPE_UNKNOWN
    status: int = 0
    gt_id: str = ""


@dataclass
class ClockTick:
    """The tracker's clock at t_s with no measurement: time update and housekeeping only."""

    t_s: float


def _is_spd(C: np.ndarray) -> np.ndarray:
    """Batched symmetric-positive-definite test of (..., k, k) matrices via Cholesky-free eigvalsh."""
    sym = np.all(np.abs(C - np.swapaxes(C, -1, -2)) <= 1e-9 * (1.0 + np.abs(C)), axis=(-1, -2))
    with np.errstate(invalid="ignore"):
        ev = np.linalg.eigvalsh(np.where(np.isfinite(C), C, 0.0))
    return sym & np.all(ev > 0.0, axis=-1) & np.all(np.isfinite(C), axis=(-1, -2))


def detection_validity(frame: CameraFrame, image_size_px: tuple[int, int] | None = None,
                       margin_px: float = 0.0) -> tuple[np.ndarray, dict[str, int]]:
    """Per-detection validity mask (M,) and counts of rejected detections by reason.

    Rejects non-finite pixels ("nan_pixel"), pixels farther than margin_px outside the image of
    image_size_px (width, height) ("off_image": a detector reports points inside its image, so one far
    outside is corrupt and would pull a track along a ray the camera cannot see) and covariances that
    are not symmetric positive definite ("bad_covariance").  The rest of the frame is still used: one
    bad detection does not spoil a frame.
    """
    uv = np.asarray(frame.uv_px, dtype=float).reshape(-1, 2)
    cov = np.asarray(frame.cov_px2, dtype=float).reshape(-1, 2, 2)
    finite = np.all(np.isfinite(uv), axis=1)
    inside = finite
    if image_size_px is not None:
        w, h = image_size_px
        with np.errstate(invalid="ignore"):
            inside = finite & (uv[:, 0] >= -margin_px) & (uv[:, 0] <= w + margin_px) & (
                uv[:, 1] >= -margin_px) & (uv[:, 1] <= h + margin_px)
    # 2x2 SPD in closed form: symmetric, a > 0, det > 0 (NaN compares False)
    a, b, c, d = cov[:, 0, 0], cov[:, 0, 1], cov[:, 1, 0], cov[:, 1, 1]
    with np.errstate(invalid="ignore"):
        spd = (np.abs(b - c) <= 1e-9 * (1.0 + np.abs(b))) & (a > 0) & (a * d - b * c > 0) & np.isfinite(d)
    valid = inside & spd
    if valid.all():
        return valid, {}
    reasons: dict[str, int] = {}
    if (~finite).any():
        reasons["nan_pixel"] = int((~finite).sum())
    if (finite & ~inside).any():
        reasons["off_image"] = int((finite & ~inside).sum())
    bad_cov = inside & ~spd
    if bad_cov.any():
        reasons["bad_covariance"] = int(bad_cov.sum())
    return valid, reasons


def validate_frame_header(frame: CameraFrame, max_detections: int | None = None) -> str | None:
    """Frame-level checks: finite time and PTZ setting, zoom >= 1, array shapes agree, at most
    max_detections detections ("too_many_detections": the whole frame is refused, since its work,
    association and births, grows with its size and no real frame comes near the cap)."""
    if not np.isfinite(frame.t_s):
        return "bad_stamp"
    finite = np.isfinite(frame.pan_rad) and np.isfinite(frame.tilt_rad) and np.isfinite(frame.zoom)
    if not finite or frame.zoom < 1.0:
        return "bad_ptz"
    uv = np.asarray(frame.uv_px)
    cov = np.asarray(frame.cov_px2)
    if uv.ndim != 2 or uv.shape[1] != 2 or cov.shape != (uv.shape[0], 2, 2):
        return "bad_shape"
    if max_detections is not None and uv.shape[0] > max_detections:
        return "too_many_detections"
    return None


def validate_gps(fix: GpsFix) -> str | None:
    """NavSatFix checks: a fix (status >= STATUS_FIX), finite lat/lon in range, usable covariance.

    NaN altitude is allowed (2D fix: the tracker then updates only east/north); an UNKNOWN covariance
    type is allowed (the tracker substitutes its configured GPS sigma); a stated covariance must be SPD.
    """
    if not np.isfinite(fix.t_s):
        return "bad_stamp"
    if fix.status <= NAVSAT_STATUS_NO_FIX:
        return "gps_no_fix"
    if not (np.isfinite(fix.lat_deg) and np.isfinite(fix.lon_deg)):
        return "gps_nan"
    if abs(fix.lat_deg) > 90.0 or abs(fix.lon_deg) > 180.0:
        return "gps_out_of_range"
    if fix.covariance_type not in (
        COVARIANCE_TYPE_UNKNOWN,
        COVARIANCE_TYPE_APPROXIMATED,
        COVARIANCE_TYPE_DIAGONAL_KNOWN,
        COVARIANCE_TYPE_KNOWN,
    ):
        return "gps_bad_covariance_type"
    if fix.covariance_type != COVARIANCE_TYPE_UNKNOWN:
        C = np.asarray(fix.cov_enu_m2, dtype=float).reshape(3, 3)
        if fix.covariance_type == COVARIANCE_TYPE_DIAGONAL_KNOWN:
            C = np.diag(np.diag(C))
        k = 3 if np.isfinite(fix.alt_m) else 2
        if not bool(_is_spd(C[:k, :k])):
            return "bad_covariance"
    return None
