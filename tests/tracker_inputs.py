"""Tracker inputs for topic-level tests (tests/tracking/test_tracker_node.py, tests/faults): two people
of `exercise` as its cameras see them at the wide static settings, and GPS fixes."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from sensor_msgs.msg import NavSatFix, NavSatStatus

from ptz_common.conversions import s_to_stamp
from ptz_core import geodesy
from ptz_core.scenario import load_scenario
from ptz_eval.tracker_eval import wide_static_settings
from ptz_msgs.msg import Detection, DetectionArray

SC = load_scenario("exercise")
SETTINGS = wide_static_settings(SC)
TRUTH = {"alpha": np.array([40.0, 25.0, 0.9]), "bravo": np.array([52.0, 30.0, 0.9])}


def detection_array(cam_id: str, t_s: float, rng: np.random.Generator, sigma_px: float = 1.0,
                    uv_override: tuple[float, float] | None = None, camera_id: str | None = None,
                    extra_uv: Iterable[tuple[float, float]] = ()) -> DetectionArray:
    """cam_id's frame stamped t_s: each person it sees with N(0, sigma_px^2) pixel noise (every
    pixel replaced by uv_override if given), then detections at extra_uv (no ground truth)."""
    spec = SC.camera(cam_id)
    pan, tilt, zoom = SETTINGS[cam_id]
    msg = DetectionArray(camera_id=camera_id or cam_id)
    msg.header.stamp = s_to_stamp(t_s)
    msg.header.frame_id = f"{cam_id}_optical"
    msg.ptz.pan_rad, msg.ptz.tilt_rad, msg.ptz.zoom = pan, tilt, zoom
    msg.width_px, msg.height_px = spec.model.width_px, spec.model.height_px
    people = np.array(list(TRUTH.values()))
    uv, _ = spec.model.project(people, pan, tilt, zoom)
    seen = spec.model.in_frustum(people, pan, tilt, zoom)
    points = []
    for gid, (u, v), ok in zip(TRUTH, uv, seen, strict=True):
        if ok:
            nu, nv = sigma_px * rng.standard_normal(2)
            points.append((u + nu, v + nv, gid) if uv_override is None else (*uv_override, gid))
    points += [(u, v, "") for u, v in extra_uv]
    cov = [sigma_px**2, 0.0, 0.0, sigma_px**2]
    msg.detections = [Detection(u_px=float(u), v_px=float(v), covariance_px2=cov, confidence=0.9,
                                ground_truth_id=g) for u, v, g in points]
    return msg


def gps_fix(t_s: float, enu_m: np.ndarray, unit: str = "gps_marine1",
            status: int = NavSatStatus.STATUS_FIX) -> NavSatFix:
    """A fix of unit at enu_m (map frame of `exercise`'s datum), 1 m sigma per axis."""
    lat, lon, alt = geodesy.enu_to_wgs84(np.asarray(enu_m, dtype=float), SC.datum)
    msg = NavSatFix()
    msg.header.stamp = s_to_stamp(t_s)
    msg.header.frame_id = unit
    msg.status.status = status
    msg.latitude, msg.longitude, msg.altitude = float(lat), float(lon), float(alt)
    msg.position_covariance = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]
    msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    return msg
