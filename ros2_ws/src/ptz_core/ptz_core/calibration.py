"""Import real camera calibrations so a user can bring a calibrated network.

Files (every key below is read the same way from each):
- ROS camera_info YAML (camera_calibration / camera_info_manager): image_width, image_height,
  camera_name, camera_matrix {rows, cols, data}, distortion_model, distortion_coefficients;
  rectification_matrix / projection_matrix are ignored (monocular).
- OpenCV FileStorage XML, or YAML with a ``%YAML`` header (``cv2.FileStorage``): camera_matrix (or
  cameraMatrix), distortion_coefficients (or dist_coeffs / distCoeffs), optionally image_width and
  image_height (or image_size [w, h]), rvec / tvec (the map -> camera extrinsics of a cv2.solvePnP or
  calibrateCamera run, taken at a known pan/tilt) as opencv-matrix nodes or plain sequences.

The common layout of a calibrated network splits them: an intrinsics file and an extrinsics file (rvec,
tvec) per camera (``load_calibration(intrinsics, extrinsics=..., tvec_units="cm")``); tvec is in
``tvec_units`` (m, cm or mm). Every problem is a CalibrationError naming the file, the key and the
problem; FileStorage files are parsed by ptz_core.filestorage, not by OpenCV (whose parser raises raw
errors and can abort the process on malformed files).

A calibration is taken at one zoom (and pan/tilt); ``camera_from_calibration`` turns it into a
PtzCamera whose zoom model (ptz_core.camera.zoom) reproduces the measured fx at that zoom.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ptz_core.camera import R_HEAD_OPTICAL, FloatArray, PtzCamera, rotation_from_rodrigues
from ptz_core.filestorage import StorageError, is_storage_file, read_opencv_yaml, read_storage

#: Metres per unit of an extrinsics file's tvec.
TVEC_UNITS_M = {"m": 1.0, "cm": 0.01, "mm": 0.001}

# key -> the spellings accepted for it (the first is the one written and named in errors)
_ALIASES = {
    "camera_matrix": ("camera_matrix", "cameraMatrix"),
    "distortion_coefficients": ("distortion_coefficients", "dist_coeffs", "distCoeffs"),
    "image_size": ("image_size", "imageSize"),
}


class CalibrationError(ValueError):
    """A calibration file is missing, malformed or inconsistent (message names the file and key)."""


@dataclass
class Calibration:
    """Intrinsics (and optionally extrinsics) of one camera from calibration files."""

    K: FloatArray  # (3, 3)
    distortion: FloatArray  # (5,) plumb_bob k1 k2 p1 p2 k3
    width_px: int | None  # None: the file gives no image size
    height_px: int | None
    camera_name: str = ""
    R_cam_map: FloatArray | None = None  # (3, 3) map -> optical, from rvec
    t_cam_map: FloatArray | None = None  # (3,) from tvec, m
    source: str = ""

    @property
    def position_m(self) -> FloatArray | None:
        """Optical centre in the map frame, ``-R^T t`` (None without extrinsics)."""
        if self.R_cam_map is None or self.t_cam_map is None:
            return None
        return -self.R_cam_map.T @ self.t_cam_map

    @property
    def size_px(self) -> tuple[int, int] | None:
        """(width, height) px of the calibrated image, None when the file has none."""
        if self.width_px is None or self.height_px is None:
            return None
        return self.width_px, self.height_px

    def at_size(self, width_px: int, height_px: int) -> Calibration:
        """The calibration of the same camera delivering width x height px: fx, cx scale with the width
        and fy, cy with the height (the image resized; distortion, on normalised coordinates, stays).
        Without a calibrated size the intrinsics are taken as they are, at this size."""
        K = self.K.copy()
        if self.size_px is not None:
            K[0] *= width_px / self.size_px[0]
            K[1] *= height_px / self.size_px[1]
        return replace(self, K=K, width_px=int(width_px), height_px=int(height_px))

    def optical_elevation_rad(self) -> float:
        """Elevation of the optical axis above the map's horizontal plane (needs extrinsics)."""
        if self.R_cam_map is None:
            raise CalibrationError(f"{self.source}: no extrinsics (rvec/tvec) to take the view's tilt from")
        return float(math.asin(float(np.clip(self.R_cam_map[2, 2], -1.0, 1.0))))


def _matrix(value: Any, rows: int, cols: int, where: str) -> FloatArray:
    if isinstance(value, dict):
        if "data" not in value:
            raise CalibrationError(f"{where}: expected a matrix with 'data'")
        data = value["data"]
    else:
        data = value
    try:
        arr = np.asarray(data, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise CalibrationError(f"{where}: not numeric ({exc})") from None
    if arr.size != rows * cols:
        raise CalibrationError(f"{where}: expected {rows}x{cols} = {rows * cols} values, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise CalibrationError(f"{where}: values must be finite")
    return arr.reshape(rows, cols)


def _distortion(value: Any, where: str) -> FloatArray:
    if isinstance(value, dict):
        value = value.get("data", [])
    try:
        d = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise CalibrationError(f"{where}: not numeric ({exc})") from None
    if not np.all(np.isfinite(d)):
        raise CalibrationError(f"{where}: values must be finite")
    if d.size in (4, 5):
        return np.concatenate([d, np.zeros(5 - d.size)])
    if d.size == 0:
        return np.zeros(5)
    if d.size > 5 and np.all(d[5:] == 0.0):  # rational model with zero extra terms
        return d[:5].copy()
    raise CalibrationError(f"{where}: plumb_bob needs 4 or 5 coefficients (k1 k2 p1 p2 [k3]), got {d.size}")


def _check_K(K: FloatArray, where: str) -> None:
    if K[0, 0] <= 0 or K[1, 1] <= 0 or K[2, 2] != 1.0 or K[1, 0] != 0 or K[2, 0] != 0 or K[2, 1] != 0:
        raise CalibrationError(
            f"{where}: camera_matrix must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0"
        )


def read_calibration_file(path: str | Path) -> dict[str, Any]:
    """The top-level keys of a calibration file as plain data: OpenCV FileStorage (XML, or YAML with
    its %YAML header; read by ptz_core.filestorage, not by OpenCV) or plain YAML."""
    path = Path(path)
    if not path.is_file():
        raise CalibrationError(f"{path}: file not found")
    try:
        text = path.read_text(errors="replace")
        if is_storage_file(path, text[:64]):
            return read_storage(path)
        try:
            doc = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            if "opencv-matrix" not in text:
                why = " ".join(str(exc).split())
                raise CalibrationError(f"{path}: cannot read as YAML ({why})") from None
            return read_opencv_yaml(path, text)  # OpenCV YAML whose %YAML header was lost
    except OSError as exc:
        raise CalibrationError(f"{path}: cannot read ({exc.strerror or exc})") from None
    except StorageError as exc:
        raise CalibrationError(str(exc)) from None
    if doc is None:
        return {}  # an empty file has no keys (each missing one is named where it is needed)
    if not isinstance(doc, dict):
        raise CalibrationError(f"{path}: top level must be a mapping")
    return doc


def _get(doc: dict[str, Any], key: str) -> tuple[str, Any]:
    """(the spelling found, its value) of a key and its aliases; (key, None) when absent."""
    for name in _ALIASES.get(key, (key,)):
        if doc.get(name) is not None:
            return name, doc[name]
    return key, None


def _int_px(value: Any, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise CalibrationError(f"{where}: expected a whole number of pixels, got {value!r}")
    if value <= 0 or value != int(value):
        raise CalibrationError(f"{where}: expected a whole number of pixels > 0, got {value!r}")
    return int(value)


def _image_size(doc: dict[str, Any], path: Path) -> tuple[int | None, int | None]:
    w, h = doc.get("image_width"), doc.get("image_height")
    if w is not None or h is not None:
        if w is None or h is None:
            raise CalibrationError(f"{path}: image_width and image_height must be given together")
        return _int_px(w, f"{path}: image_width"), _int_px(h, f"{path}: image_height")
    name, size = _get(doc, "image_size")
    if size is None:
        return None, None
    try:
        wh = np.asarray(size, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        wh = np.zeros(0)
    if wh.size != 2:
        raise CalibrationError(f"{path}: {name}: expected [width, height], got {size!r}")
    return _int_px(float(wh[0]), f"{path}: {name}"), _int_px(float(wh[1]), f"{path}: {name}")


def _extrinsics(
    doc: dict[str, Any], path: Path, tvec_units: str
) -> tuple[FloatArray | None, FloatArray | None]:
    """(R_cam_map, t_cam_map in m) from rvec / tvec, (None, None) when the file has neither."""
    rvec, tvec = doc.get("rvec"), doc.get("tvec")
    if rvec is None and tvec is None:
        return None, None
    if rvec is None or tvec is None:
        missing = "rvec" if rvec is None else "tvec"
        raise CalibrationError(f"{path}: {missing}: missing (rvec and tvec go together)")
    if tvec_units not in TVEC_UNITS_M:
        units = sorted(TVEC_UNITS_M)
        raise CalibrationError(f"{path}: tvec: units must be one of {units}, got {tvec_units!r}")
    r = _matrix(rvec, 3, 1, f"{path}: rvec")
    t = _matrix(tvec, 3, 1, f"{path}: tvec").reshape(3) * TVEC_UNITS_M[tvec_units]
    return rotation_from_rodrigues(r), t


def _intrinsics(doc: dict[str, Any], path: Path, require_size: bool) -> Calibration:
    model = str(doc.get("distortion_model", "plumb_bob"))
    if model not in ("plumb_bob", "rational_polynomial"):
        raise CalibrationError(
            f"{path}: distortion_model: '{model}' is not supported (use plumb_bob)"
        )
    name, K_raw = _get(doc, "camera_matrix")
    if K_raw is None:
        raise CalibrationError(f"{path}: camera_matrix: missing key")
    K = _matrix(K_raw, 3, 3, f"{path}: {name}")
    _check_K(K, f"{path}: {name}")
    dname, D_raw = _get(doc, "distortion_coefficients")
    D = _distortion([] if D_raw is None else D_raw, f"{path}: {dname}")
    width, height = _image_size(doc, path)
    if require_size and width is None:
        raise CalibrationError(f"{path}: image_width: missing key")
    cam_name = doc.get("camera_name", "")
    return Calibration(K, D, width, height, str(cam_name or ""), source=str(path))


def load_calibration(
    path: str | Path, extrinsics: str | Path | None = None, tvec_units: str = "m"
) -> Calibration:
    """Read a camera's intrinsics file (either format) and its extrinsics (rvec / tvec, in
    ``tvec_units``) from the same file or from ``extrinsics``; CalibrationError on any problem."""
    path = Path(path)
    doc = read_calibration_file(path)
    calib = _intrinsics(doc, path, require_size=False)
    R, t = _extrinsics(doc, path, tvec_units)
    if extrinsics is not None:
        ext = Path(extrinsics)
        if R is not None:
            raise CalibrationError(f"{path}: rvec: extrinsics given here and in {ext}; give them once")
        R, t = _extrinsics(read_calibration_file(ext), ext, tvec_units)
        if R is None:
            raise CalibrationError(f"{ext}: rvec: missing key (an extrinsics file holds rvec and tvec)")
        calib.source = f"{path} + {ext}"
    calib.R_cam_map, calib.t_cam_map = R, t
    return calib


def load_camera_info_yaml(path: str | Path) -> Calibration:
    """Read a ROS camera_info YAML (the camera_calibration package's output; image size required)."""
    path = Path(path)
    return _intrinsics(read_calibration_file(path), path, require_size=True)


def load_opencv_storage(path: str | Path) -> Calibration:
    """Read an OpenCV FileStorage calibration (XML or YAML written by cv2.FileStorage), with rvec/tvec
    in metres when present."""
    path = Path(path)
    if path.is_file() and not is_storage_file(path, path.read_text(errors="replace")[:64]):
        raise CalibrationError(f"{path}: not an OpenCV FileStorage file (no XML or %YAML header)")
    return load_calibration(path)


def camera_from_calibration(
    calib: Calibration,
    camera_id: str,
    *,
    calibrated_zoom: float = 1.0,
    calibrated_pan_rad: float = 0.0,
    calibrated_tilt_rad: float = 0.0,
    position_m: FloatArray | None = None,
    R_map_mount: FloatArray | None = None,
    zoom_model: str = "hfov",
    **kwargs: Any,
) -> PtzCamera:
    """Build a PtzCamera from a calibration taken at ``calibrated_zoom`` (and pan/tilt, for extrinsics).

    Zoom model ``hfov``: max_hfov = zoom * 2 atan(width / (2 fx)); ``focal``: fx(1) = fx / zoom
    (``table``: give zoom_table in kwargs). pixel_aspect = fy / fx; skew must be ~0. When the
    calibration has extrinsics they define the mount pose (``R_map_mount`` undoes the pan/tilt at which
    the calibration was taken, so the head pans about the mount's axis, not the view's); explicit
    ``position_m`` / ``R_map_mount`` override them. Other keyword arguments (limits, speeds) go to
    PtzCamera. The calibration needs an image size (``Calibration.at_size``).
    """
    K = calib.K
    if calib.size_px is None:
        raise CalibrationError(f"{calib.source}: image_width: missing key (give the camera's image_size_px)")
    width, height = calib.size_px
    if abs(K[0, 1]) > 1e-6 * K[0, 0]:
        raise CalibrationError(f"{calib.source}: camera_matrix: skew s = {K[0, 1]} is not supported")
    fx, fy = K[0, 0], K[1, 1]
    hfov_rad = 2.0 * np.arctan(width / (2.0 * fx))
    if zoom_model == "focal":
        max_hfov_deg = float(np.degrees(2.0 * np.arctan(width * calibrated_zoom / (2.0 * fx))))
    else:
        max_hfov_deg = float(np.degrees(hfov_rad * calibrated_zoom))
    if position_m is None:
        position_m = calib.position_m
    if R_map_mount is None and calib.R_cam_map is not None:
        probe = PtzCamera(camera_id, position_m=np.zeros(3))
        R_mount_opt = probe.R_mount_head(calibrated_pan_rad, calibrated_tilt_rad) @ R_HEAD_OPTICAL
        R_map_opt = calib.R_cam_map.T
        R_map_mount = R_map_opt @ R_mount_opt.T
    if position_m is None:
        raise CalibrationError(f"{calib.source}: rvec: no extrinsics (rvec/tvec); give the camera position_m")
    if zoom_model == "table":
        kwargs.pop("max_hfov_deg", None)
    else:
        kwargs["max_hfov_deg"] = max_hfov_deg
    return PtzCamera(
        camera_id=camera_id,
        position_m=position_m,
        R_map_mount=np.eye(3) if R_map_mount is None else R_map_mount,
        width_px=width,
        height_px=height,
        distortion=calib.distortion,
        principal_point_px=K[:2, 2],
        pixel_aspect=fy / fx,
        zoom_model=zoom_model,
        **kwargs,
    )


def scaled_size_px(cam: PtzCamera, scale: float) -> tuple[int, int]:
    """(width, height) px of the camera's image resized by ``scale`` (at least 1 px each)."""
    return max(1, round(cam.width_px * scale)), max(1, round(cam.height_px * scale))


def camera_info_fields(cam: PtzCamera, zoom: float, scale: float = 1.0) -> dict[str, Any]:
    """sensor_msgs/CameraInfo contents at one zoom (K, D, R, P row-major), for drivers and YAML export.

    ``scale`` != 1 describes the image resized to scaled_size_px: fx, cx scale with the width and
    fy, cy with the height (as image_proc's resize does); the distortion, on normalised
    coordinates, is unchanged.
    """
    width, height = scaled_size_px(cam, scale) if scale != 1.0 else (cam.width_px, cam.height_px)
    K = cam.K(zoom)
    K[0] *= width / cam.width_px
    K[1] *= height / cam.height_px
    P = np.zeros((3, 4))
    P[:, :3] = K
    return {
        "width": width,
        "height": height,
        "distortion_model": "plumb_bob",
        "d": cam.distortion.tolist(),
        "k": K.reshape(-1).tolist(),
        "r": np.eye(3).reshape(-1).tolist(),
        "p": P.reshape(-1).tolist(),
    }


def write_camera_info_yaml(path: str | Path, cam: PtzCamera, zoom: float = 1.0) -> None:
    """Write a ROS camera_info YAML of ``cam`` at ``zoom`` (round-trips with load_camera_info_yaml)."""
    f = camera_info_fields(cam, zoom)
    doc = {
        "image_width": f["width"],
        "image_height": f["height"],
        "camera_name": cam.camera_id,
        "camera_matrix": {"rows": 3, "cols": 3, "data": f["k"]},
        "distortion_model": "plumb_bob",
        "distortion_coefficients": {"rows": 1, "cols": 5, "data": f["d"]},
        "rectification_matrix": {"rows": 3, "cols": 3, "data": f["r"]},
        "projection_matrix": {"rows": 3, "cols": 4, "data": f["p"]},
    }
    Path(path).write_text(yaml.safe_dump(doc, sort_keys=False))
