"""The ``cameras`` entries of a scenario file: geometric model (plain or from a calibration file), limits,
mounting pose, simulated sensor (frame rate, detection and noise model) and initial setting."""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from ptz_core.calibration import CalibrationError, camera_from_calibration, load_calibration
from ptz_core.camera import FloatArray, PtzCamera, rotation_from_rpy
from ptz_core.measurement import DetectionModel
from ptz_core.scenario.model import CameraSpec, ScenarioError
from ptz_core.scenario.reader import YamlReader

CAMERA_KEYS = {
    "id", "position_m", "mount_rpy_deg", "mount_yaw_toward_m", "calibration", "calibrated_zoom",
    "image_size_px", "max_hfov_deg", "pan_limits_deg", "tilt_limits_deg", "zoom_limits",
    "max_pan_speed_deg_s", "max_tilt_speed_deg_s", "zoom_speed_per_s", "frame_rate_hz", "pixel_noise_px",
    "distortion", "initial_ptz", "detection",
}  # fmt: skip
_DETECTION_KEYS = {f.name for f in fields(DetectionModel)}


def parse_camera(
    r: YamlReader, raw: Any, where: str, defaults: dict, base_dir: Path, site_center: FloatArray
) -> CameraSpec:
    """One camera entry (``defaults`` from camera_defaults under it); relative calibration paths are
    taken from ``base_dir``; without initial_ptz the camera looks at ``site_center`` at its widest zoom."""
    spec = dict(defaults)
    spec.update(r.mapping(raw, where, CAMERA_KEYS))
    r.mapping(spec, where, CAMERA_KEYS)
    cid = r.string(spec, "id", where)
    pos = r.vec(spec, "position_m", where, 3, default=None)
    R = _mount_rotation(r, spec, where, pos)
    model = _camera_model(r, spec, where, cid, pos, R, _limit_kwargs(r, spec, where), base_dir)
    rate = r.num(spec, "frame_rate_hz", where, 15.0, lo=0.1, hi=240.0)
    noise = r.num(spec, "pixel_noise_px", where, 1.0, lo=0.0)
    detection = _detection_model(r, spec, where, noise)
    p, t, z = model.clip_setting(*_initial_ptz(r, spec, where, model, site_center))
    return CameraSpec(
        model=model,
        frame_rate_hz=rate,
        pixel_noise_px=noise,
        detection=detection,
        initial_ptz=np.array([float(p), float(t), float(z)]),
    )


def _mount_rotation(r: YamlReader, spec: dict, where: str, pos: FloatArray | None) -> FloatArray | None:
    """R_map_mount from mount_rpy_deg or mount_yaw_toward_m (a level mount yawed toward a point); None
    when neither is given (identity, or the calibration's extrinsics)."""
    if "mount_rpy_deg" in spec and "mount_yaw_toward_m" in spec:
        raise r.fail(where, "give mount_rpy_deg or mount_yaw_toward_m, not both")
    if "mount_rpy_deg" in spec:
        return rotation_from_rpy(*np.radians(r.vec(spec, "mount_rpy_deg", where, 3)))
    if "mount_yaw_toward_m" in spec:
        if pos is None:
            raise r.fail(where, "mount_yaw_toward_m needs position_m")
        toward = r.vec(spec, "mount_yaw_toward_m", where, (2, 3))
        d = toward[:2] - pos[:2]
        if np.hypot(*d) < 1e-9:
            raise r.fail(f"{where}.mount_yaw_toward_m", "must differ from the camera position")
        return rotation_from_rpy(0.0, 0.0, float(np.arctan2(d[1], d[0])))
    return None


def _limit_kwargs(r: YamlReader, spec: dict, where: str) -> dict[str, Any]:
    """PtzCamera keyword arguments of the limits and slew speeds given (degrees in the file, radians out)."""
    kwargs: dict[str, Any] = {}
    if "pan_limits_deg" in spec:
        kwargs["pan_limits_rad"] = np.radians(r.vec(spec, "pan_limits_deg", where, 2))
    if "tilt_limits_deg" in spec:
        kwargs["tilt_limits_rad"] = np.radians(r.vec(spec, "tilt_limits_deg", where, 2))
    if "zoom_limits" in spec:
        kwargs["zoom_limits"] = r.vec(spec, "zoom_limits", where, 2)
    for key, arg in (
        ("max_pan_speed_deg_s", "max_pan_speed_rad_s"),
        ("max_tilt_speed_deg_s", "max_tilt_speed_rad_s"),
    ):
        if key in spec:
            kwargs[arg] = np.radians(r.num(spec, key, where, lo=0, lo_open=True))
    if "zoom_speed_per_s" in spec:
        kwargs["zoom_speed_per_s"] = r.num(spec, "zoom_speed_per_s", where, lo=0, lo_open=True)
    return kwargs


def _camera_model(
    r: YamlReader,
    spec: dict,
    where: str,
    cid: str,
    pos: FloatArray | None,
    R: FloatArray | None,
    kwargs: dict[str, Any],
    base_dir: Path,
) -> PtzCamera:
    """The PtzCamera of the entry; the model's own ValueErrors become ScenarioErrors naming the entry."""
    try:
        if "calibration" in spec:
            extrinsics_and_limits = dict(position_m=pos, R_map_mount=R, **kwargs)
            return _calibrated_model(r, spec, where, cid, extrinsics_and_limits, base_dir)
        if pos is None:
            raise r.fail(where, "missing key 'position_m' (or a calibration with rvec/tvec)")
        if "image_size_px" in spec:
            w, h = r.vec(spec, "image_size_px", where, 2)
            kwargs["width_px"], kwargs["height_px"] = int(w), int(h)
        if "max_hfov_deg" in spec:
            kwargs["max_hfov_deg"] = r.num(spec, "max_hfov_deg", where, lo=0, hi=179, lo_open=True)
        if "distortion" in spec:
            kwargs["distortion"] = r.vec(spec, "distortion", where, (4, 5))
        return PtzCamera(cid, position_m=pos, R_map_mount=np.eye(3) if R is None else R, **kwargs)
    except ValueError as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise r.fail(where, str(exc)) from None


def _calibrated_model(
    r: YamlReader, spec: dict, where: str, cid: str, camera_kwargs: dict[str, Any], base_dir: Path
) -> PtzCamera:
    """The camera of a calibration file (camera_info YAML or OpenCV storage) taken at calibrated_zoom;
    camera_kwargs: position_m and R_map_mount (None: the calibration's extrinsics), limits."""
    path = Path(r.string(spec, "calibration", where))
    path = path if path.is_absolute() else base_dir / path
    try:
        calib = load_calibration(path)
        return camera_from_calibration(
            calib,
            cid,
            calibrated_zoom=r.num(spec, "calibrated_zoom", where, 1.0, lo=1.0),
            **camera_kwargs,
        )
    except CalibrationError as exc:
        raise r.fail(f"{where}.calibration", str(exc)) from None


def _detection_model(r: YamlReader, spec: dict, where: str, noise_px: float) -> DetectionModel:
    """The simulated detector of the entry's ``detection`` mapping (base_noise_px: pixel_noise_px)."""
    det_raw = r.mapping(spec.get("detection", {}), f"{where}.detection", _DETECTION_KEYS)
    det_kwargs: dict[str, Any] = {}  # DetectionModel fields by name (_DETECTION_KEYS)
    for k in det_raw:
        if k == "dynamic_occlusion":
            det_kwargs[k] = r.boolean(det_raw, k, f"{where}.detection", True)
        else:
            det_kwargs[k] = r.num(det_raw, k, f"{where}.detection", lo=0.0)
    det_kwargs.setdefault("base_noise_px", noise_px)
    try:
        return DetectionModel(**det_kwargs)
    except ValueError as exc:
        raise r.fail(f"{where}.detection", str(exc)) from None


def _initial_ptz(
    r: YamlReader, spec: dict, where: str, model: PtzCamera, site_center: FloatArray
) -> FloatArray:
    """[pan_rad, tilt_rad, zoom] of initial_ptz (degrees in the file), else looking at the site centre."""
    if "initial_ptz" in spec:
        ip = r.mapping(spec["initial_ptz"], f"{where}.initial_ptz", {"pan_deg", "tilt_deg", "zoom"})
        return np.array(
            [
                np.radians(r.num(ip, "pan_deg", f"{where}.initial_ptz", 0.0)),
                np.radians(r.num(ip, "tilt_deg", f"{where}.initial_ptz", 0.0)),
                r.num(ip, "zoom", f"{where}.initial_ptz", 1.0, lo=1.0),
            ]
        )
    pan, tilt = model.look_at(site_center)
    return np.array([float(pan), float(tilt), float(model.zoom_limits[0])])
