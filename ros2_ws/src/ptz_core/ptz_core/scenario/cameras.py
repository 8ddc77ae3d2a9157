"""The ``cameras`` entries of a scenario file: geometric model (plain or from calibration files), zoom
model, limits, mounting pose, simulated sensor (frame rate, detection and noise model) and initial
(installed) setting."""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from ptz_core.calibration import (
    TVEC_UNITS_M,
    Calibration,
    CalibrationError,
    camera_from_calibration,
    load_calibration,
)
from ptz_core.camera import ZOOM_MODELS, FloatArray, PtzCamera, rotation_from_rpy
from ptz_core.measurement import DetectionModel
from ptz_core.scenario.model import CameraSpec, ScenarioError
from ptz_core.scenario.reader import YamlReader

CAMERA_KEYS = {
    "id", "position_m", "mount_rpy_deg", "mount_yaw_toward_m", "calibration", "calibrated_zoom",
    "calibrated_pan_deg", "calibrated_tilt_deg", "zoom_model", "zoom_table", "endless_pan",
    "image_size_px", "max_hfov_deg", "pan_limits_deg", "tilt_limits_deg", "zoom_limits",
    "max_pan_speed_deg_s", "max_tilt_speed_deg_s", "zoom_speed_per_s", "frame_rate_hz", "pixel_noise_px",
    "distortion", "initial_ptz", "detection",
}  # fmt: skip
_DETECTION_KEYS = {f.name for f in fields(DetectionModel)}
_CALIBRATION_KEYS = {"intrinsics", "extrinsics", "tvec_units"}
_ZOOM_ENTRY_KEYS = {"zoom", "fx_px", "hfov_deg", "calibration"}
#: A calibrated mount whose up axis leans more than this from the vertical gets a warning, deg.
MOUNT_LEAN_WARN_DEG = 5.0
_Base = tuple[float, Calibration] | None  # (calibrated_zoom, calibration) of a calibrated camera


def parse_camera(
    r: YamlReader, raw: Any, where: str, defaults: dict, base_dir: Path, site_center: FloatArray
) -> CameraSpec:
    """One camera entry (``defaults`` from camera_defaults under it); relative calibration paths are
    taken from ``base_dir``; without initial_ptz the camera looks at ``site_center`` at its widest zoom."""
    spec = dict(defaults)
    spec.update(r.mapping(raw, where, CAMERA_KEYS))
    r.mapping(spec, where, CAMERA_KEYS)
    if "calibration" in raw:
        for key in sorted({"max_hfov_deg", "distortion"} & set(raw)):
            r.warn(f"{where}.{key}", "ignored: the calibration gives the intrinsics")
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
    if r.boolean(spec, "endless_pan", where, False):
        if "pan_limits_deg" in spec:
            raise r.fail(f"{where}.endless_pan", "an endless pan head has no pan_limits_deg; remove them")
        kwargs["endless_pan"] = True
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
        size = _image_size(r, spec, where)
        if size is not None:
            kwargs["width_px"], kwargs["height_px"] = size
        width_px = kwargs.get("width_px", PtzCamera.width_px)
        kwargs.update(_zoom_kwargs(r, spec, where, base_dir, width_px, None))
        if "max_hfov_deg" in spec:
            kwargs["max_hfov_deg"] = r.num(spec, "max_hfov_deg", where, lo=0, hi=179, lo_open=True)
        if "distortion" in spec:
            kwargs["distortion"] = r.vec(spec, "distortion", where, (4, 5))
        return PtzCamera(cid, position_m=pos, R_map_mount=np.eye(3) if R is None else R, **kwargs)
    except ValueError as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise r.fail(where, str(exc)) from None


def _image_size(r: YamlReader, spec: dict, where: str) -> tuple[int, int] | None:
    """image_size_px as whole pixels (None when absent)."""
    if "image_size_px" not in spec:
        return None
    w, h = r.vec(spec, "image_size_px", where, 2)
    if w < 1 or h < 1 or w != int(w) or h != int(h):
        raise r.fail(f"{where}.image_size_px", f"expected [width, height] in whole pixels >= 1, got {[w, h]}")
    return int(w), int(h)


def _path(r: YamlReader, d: dict, key: str, where: str, base_dir: Path) -> Path:
    """A file named by ``d[key]``, relative to the scenario's folder unless absolute."""
    path = Path(r.string(d, key, where))
    return path if path.is_absolute() else base_dir / path


def _load_calibration(r: YamlReader, spec: dict, where: str, base_dir: Path) -> Calibration:
    """``calibration``: one file, or {intrinsics, extrinsics, tvec_units} (the two-file OpenCV layout)."""
    raw = spec["calibration"]
    w = f"{where}.calibration"
    if isinstance(raw, dict):
        c = r.mapping(raw, w, _CALIBRATION_KEYS)
        intrinsics = _path(r, c, "intrinsics", w, base_dir)
        extrinsics = _path(r, c, "extrinsics", w, base_dir) if "extrinsics" in c else None
        units = r.string(c, "tvec_units", w, "m")
        if units not in TVEC_UNITS_M:
            raise r.fail(f"{w}.tvec_units", f"must be one of {sorted(TVEC_UNITS_M)}, got {units!r}")
    else:
        intrinsics, extrinsics, units = _path(r, spec, "calibration", where, base_dir), None, "m"
    try:
        return load_calibration(intrinsics, extrinsics, units)
    except CalibrationError as exc:
        raise r.fail(w, str(exc)) from None


def _calibrated_model(
    r: YamlReader, spec: dict, where: str, cid: str, camera_kwargs: dict[str, Any], base_dir: Path
) -> PtzCamera:
    """The camera of its calibration files taken at calibrated_zoom / _pan_deg / _tilt_deg, at the image
    size of image_size_px (else the calibration's); camera_kwargs: position_m and R_map_mount (None:
    the calibration's extrinsics), limits."""
    calib = _load_calibration(r, spec, where, base_dir)
    size = _image_size(r, spec, where)
    if size is not None:
        if calib.size_px is not None and calib.size_px != size:
            r.warn(
                f"{where}.image_size_px",
                f"{list(size)} differs from the calibration's {list(calib.size_px)} ({calib.source}): "
                "its intrinsics are scaled to image_size_px",
            )
        calib = calib.at_size(*size)
    elif calib.size_px is None:
        raise r.fail(
            f"{where}.image_size_px", f"missing key: the calibration {calib.source} gives no image size"
        )
    zoom = r.num(spec, "calibrated_zoom", where, 1.0, lo=1.0)
    pan, tilt = _calibrated_pan_tilt(r, spec, where, calib)
    assert calib.width_px is not None  # at_size or the file set it
    kwargs = dict(camera_kwargs, **_zoom_kwargs(r, spec, where, base_dir, calib.width_px, (zoom, calib)))
    try:
        cam = camera_from_calibration(
            calib, cid, calibrated_zoom=zoom, calibrated_pan_rad=pan, calibrated_tilt_rad=tilt, **kwargs
        )
    except CalibrationError as exc:
        raise r.fail(f"{where}.calibration", str(exc)) from None
    lean = float(np.degrees(np.arccos(np.clip(cam.R_map_mount[2, 2], -1.0, 1.0))))
    if (
        calib.R_cam_map is not None
        and camera_kwargs.get("R_map_mount") is None
        and "calibrated_tilt_deg" not in spec
        and lean > MOUNT_LEAN_WARN_DEG
    ):
        r.warn(
            where,
            f"the mount's up axis leans {lean:.1f} deg from the vertical (the head would pan about its "
            "calibrated view's axis): give calibrated_pan_deg / calibrated_tilt_deg, the head's pan/tilt "
            "at calibration, or calibrated_tilt_deg: level",
        )
    return cam


def _calibrated_pan_tilt(r: YamlReader, spec: dict, where: str, calib: Calibration) -> tuple[float, float]:
    """(pan_rad, tilt_rad) of the head when the calibration was taken; ``calibrated_tilt_deg: level``
    takes the tilt from the extrinsics' view, assuming a level mount."""
    pan = float(np.radians(r.num(spec, "calibrated_pan_deg", where, 0.0)))
    tilt = spec.get("calibrated_tilt_deg")
    if isinstance(tilt, str) and tilt != "level":
        raise r.fail(f"{where}.calibrated_tilt_deg", f"expected degrees or 'level', got {tilt!r}")
    if tilt == "level":
        if calib.R_cam_map is None:
            raise r.fail(f"{where}.calibrated_tilt_deg", "'level' needs extrinsics (rvec/tvec) to level")
        return pan, calib.optical_elevation_rad()
    return pan, float(np.radians(r.num(spec, "calibrated_tilt_deg", where, 0.0, lo=-90.0, hi=90.0)))


def _zoom_kwargs(
    r: YamlReader, spec: dict, where: str, base_dir: Path, width_px: int, base: _Base
) -> dict[str, Any]:
    """zoom_model (hfov, the default; focal; table) and, for a table, zoom_table rows [zoom, fx_px] at
    the camera's width (with ``base`` (zoom, calibration): that calibration's fx as a row) and the zoom
    limits it covers when zoom_limits is not given."""
    model = r.string(spec, "zoom_model", where, "table" if "zoom_table" in spec else "hfov")
    if model not in ZOOM_MODELS:
        raise r.fail(f"{where}.zoom_model", f"must be one of {list(ZOOM_MODELS)}, got {model!r}")
    if (model == "table") != ("zoom_table" in spec):
        raise r.fail(f"{where}.zoom_model", "zoom_model 'table' and a zoom_table go together")
    if model != "table":
        return {"zoom_model": model}
    tw = f"{where}.zoom_table"
    rows: dict[float, float] = {}
    for i, raw in enumerate(r.seq(spec["zoom_table"], tw)):
        ew = f"{tw}[{i}]"
        e = r.mapping(raw, ew, _ZOOM_ENTRY_KEYS)
        z = r.num(e, "zoom", ew, lo=1.0)
        given = [k for k in ("fx_px", "hfov_deg", "calibration") if k in e]
        if len(given) != 1:
            raise r.fail(ew, "give exactly one of fx_px, hfov_deg or calibration")
        if z in rows:
            raise r.fail(f"{ew}.zoom", f"zoom {z:g} appears twice")
        if given[0] == "fx_px":
            rows[z] = r.num(e, "fx_px", ew, lo=0.0, lo_open=True)
        elif given[0] == "hfov_deg":
            hfov_deg = r.num(e, "hfov_deg", ew, lo=0, hi=179, lo_open=True)
            rows[z] = width_px / 2.0 / float(np.tan(np.radians(hfov_deg) / 2))
        else:
            rows[z] = _table_calibration_fx(r, e, ew, base_dir, width_px, base)
    if base is not None and base[0] not in rows:
        rows[base[0]] = float(base[1].K[0, 0])
    table = np.array(sorted(rows.items()), dtype=float)
    kwargs: dict[str, Any] = {"zoom_model": "table", "zoom_table": table}
    if "zoom_limits" not in spec:
        kwargs["zoom_limits"] = np.array([1.0, table[-1, 0]])
    return kwargs


def _table_calibration_fx(
    r: YamlReader, e: dict, where: str, base_dir: Path, width_px: int, base: _Base
) -> float:
    """fx, px at the camera's width, of a zoom_table entry's calibration file (its principal point and
    distortion are not used: a warning when its principal point differs from the camera's)."""
    try:
        calib = load_calibration(_path(r, e, "calibration", where, base_dir))
    except CalibrationError as exc:
        raise r.fail(f"{where}.calibration", str(exc)) from None
    if calib.size_px is None:
        raise r.fail(f"{where}.calibration", f"{calib.source}: image_width: missing key")
    calib = calib.at_size(width_px, round(calib.size_px[1] * width_px / calib.size_px[0]))
    if base is not None and np.max(np.abs(calib.K[:2, 2] - base[1].K[:2, 2])) > 0.02 * width_px:
        r.warn(
            f"{where}.calibration",
            f"principal point {calib.K[:2, 2].round(1).tolist()} differs from the camera's "
            f"{base[1].K[:2, 2].round(1).tolist()}: the model keeps the camera's at every zoom",
        )
    return float(calib.K[0, 0])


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
