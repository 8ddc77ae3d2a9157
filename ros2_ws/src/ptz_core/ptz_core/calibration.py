"""Import real camera calibrations so a user can bring a calibrated network.

Two formats:
- ROS camera_info YAML (camera_calibration / camera_info_manager): image_width, image_height,
  camera_name, camera_matrix {rows, cols, data}, distortion_model, distortion_coefficients, and
  optionally rectification_matrix / projection_matrix (ignored: monocular).
- OpenCV FileStorage XML or YAML (``cv2.FileStorage``): camera_matrix, distortion_coefficients, and
  optionally image_width / image_height, rvec / tvec (the map -> camera extrinsics of a cv2.solvePnP or
  calibrateCamera run, taken at a known pan/tilt).

A calibration is taken at one zoom; ``camera_from_calibration`` turns it into a PtzCamera whose max
hfov reproduces the measured fx at that zoom (hfov = max_hfov / zoom).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ptz_core.camera import R_HEAD_OPTICAL, FloatArray, PtzCamera


class CalibrationError(ValueError):
    """A calibration file is missing, malformed or inconsistent (message names the file and key)."""


@dataclass
class Calibration:
    """Intrinsics (and optionally extrinsics) of one camera from a calibration file."""

    K: FloatArray  # (3, 3)
    distortion: FloatArray  # (5,) plumb_bob k1 k2 p1 p2 k3
    width_px: int
    height_px: int
    camera_name: str = ""
    R_cam_map: FloatArray | None = None  # (3, 3) map -> optical, from rvec
    t_cam_map: FloatArray | None = None  # (3,) from tvec
    source: str = ""

    @property
    def position_m(self) -> FloatArray | None:
        """Optical centre in the map frame, ``-R^T t`` (None without extrinsics)."""
        if self.R_cam_map is None or self.t_cam_map is None:
            return None
        return -self.R_cam_map.T @ self.t_cam_map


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


def _distortion(values: FloatArray, where: str) -> FloatArray:
    d = np.asarray(values, dtype=float).reshape(-1)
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


def load_camera_info_yaml(path: str | Path) -> Calibration:
    """Read a ROS camera_info YAML (the camera_calibration package's output)."""
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise CalibrationError(f"{path}: cannot read camera_info YAML ({exc})") from None
    if not isinstance(doc, dict):
        raise CalibrationError(f"{path}: top level must be a mapping")
    for key in ("image_width", "image_height", "camera_matrix"):
        if key not in doc:
            raise CalibrationError(f"{path}: missing key '{key}'")
    model = str(doc.get("distortion_model", "plumb_bob"))
    if model not in ("plumb_bob", "rational_polynomial"):
        raise CalibrationError(f"{path}: distortion_model '{model}' is not supported (use plumb_bob)")
    K = _matrix(doc["camera_matrix"], 3, 3, f"{path}: camera_matrix")
    _check_K(K, f"{path}: camera_matrix")
    dist_doc = doc.get("distortion_coefficients", {"data": []})
    dist_data = dist_doc.get("data", []) if isinstance(dist_doc, dict) else dist_doc
    D = _distortion(np.asarray(dist_data, dtype=float), f"{path}: distortion_coefficients")
    return Calibration(
        K=K,
        distortion=D,
        width_px=int(doc["image_width"]),
        height_px=int(doc["image_height"]),
        camera_name=str(doc.get("camera_name", "")),
        source=str(path),
    )


def load_opencv_storage(path: str | Path) -> Calibration:
    """Read an OpenCV FileStorage calibration (XML or YAML written by cv2.FileStorage)."""
    import cv2  # local: keeps ptz_core importable without OpenCV for the geometry-only users

    path = Path(path)
    if not path.is_file():
        raise CalibrationError(f"{path}: file not found")
    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except cv2.error as exc:
        raise CalibrationError(f"{path}: not an OpenCV FileStorage file ({exc})") from None
    try:
        if not fs.isOpened():
            raise CalibrationError(f"{path}: not an OpenCV FileStorage file")

        def mat(name: str) -> FloatArray | None:
            node = fs.getNode(name)
            if node.empty():
                return None
            m = node.mat()
            if m is None:
                vals = [node.at(i).real() for i in range(node.size())] if node.isSeq() else [node.real()]
                return np.asarray(vals, dtype=float)
            return np.asarray(m, dtype=float)

        def scalar(name: str) -> float | None:
            node = fs.getNode(name)
            return None if node.empty() else float(node.real())

        K_raw = mat("camera_matrix")
        if K_raw is None:
            raise CalibrationError(f"{path}: missing key 'camera_matrix'")
        K = _matrix(K_raw, 3, 3, f"{path}: camera_matrix")
        _check_K(K, f"{path}: camera_matrix")
        D_raw = mat("distortion_coefficients")
        D = _distortion(np.zeros(0) if D_raw is None else D_raw, f"{path}: distortion_coefficients")
        width, height = scalar("image_width"), scalar("image_height")
        if width is None or height is None:
            # the common calibrateCamera sample writes no size: assume the principal point is central
            width, height = round(2 * K[0, 2]), round(2 * K[1, 2])
        rvec, tvec = mat("rvec"), mat("tvec")
        R: FloatArray | None = None
        t: FloatArray | None = None
        if (rvec is None) != (tvec is None):
            raise CalibrationError(f"{path}: rvec and tvec must be given together")
        if rvec is not None and tvec is not None:
            rvec = _matrix(rvec, 3, 1, f"{path}: rvec")
            t = _matrix(tvec, 3, 1, f"{path}: tvec").reshape(3)
            R = np.asarray(cv2.Rodrigues(rvec)[0], dtype=float)
        return Calibration(
            K=K,
            distortion=D,
            width_px=int(width),
            height_px=int(height),
            camera_name=str(fs.getNode("camera_name").string() or ""),
            R_cam_map=R,
            t_cam_map=t,
            source=str(path),
        )
    finally:
        fs.release()


def load_calibration(path: str | Path) -> Calibration:
    """Read a calibration in either format (OpenCV FileStorage if XML or starts with %YAML)."""
    path = Path(path)
    try:
        head = path.read_text(errors="replace")[:64].lstrip()
    except OSError as exc:
        raise CalibrationError(f"{path}: cannot read ({exc})") from None
    if path.suffix.lower() == ".xml" or head.startswith("<?xml") or head.startswith("%YAML"):
        return load_opencv_storage(path)
    return load_camera_info_yaml(path)


def camera_from_calibration(
    calib: Calibration,
    camera_id: str,
    *,
    calibrated_zoom: float = 1.0,
    calibrated_pan_rad: float = 0.0,
    calibrated_tilt_rad: float = 0.0,
    position_m: FloatArray | None = None,
    R_map_mount: FloatArray | None = None,
    **kwargs: Any,
) -> PtzCamera:
    """Build a PtzCamera from a calibration taken at ``calibrated_zoom`` (and pan/tilt, for extrinsics).

    max_hfov = zoom * 2 atan(width / (2 fx)); pixel_aspect = fy / fx; skew must be ~0. When the
    calibration has extrinsics they define the mount pose (``R_map_mount`` undoes the pan/tilt at which
    the calibration was taken); explicit ``position_m`` / ``R_map_mount`` override them. Other keyword
    arguments (limits, speeds) go to PtzCamera.
    """
    K = calib.K
    if abs(K[0, 1]) > 1e-6 * K[0, 0]:
        raise CalibrationError(f"{calib.source}: skewed camera_matrix (s = {K[0, 1]}) is not supported")
    fx, fy = K[0, 0], K[1, 1]
    hfov_rad = 2.0 * np.arctan(calib.width_px / (2.0 * fx))
    max_hfov_deg = float(np.degrees(hfov_rad * calibrated_zoom))
    if position_m is None:
        position_m = calib.position_m
    if R_map_mount is None and calib.R_cam_map is not None:
        probe = PtzCamera(camera_id, position_m=np.zeros(3))
        R_mount_opt = probe.R_mount_head(calibrated_pan_rad, calibrated_tilt_rad) @ R_HEAD_OPTICAL
        R_map_opt = calib.R_cam_map.T
        R_map_mount = R_map_opt @ R_mount_opt.T
    if position_m is None:
        raise CalibrationError(f"{calib.source}: no extrinsics (rvec/tvec); give the camera position_m")
    return PtzCamera(
        camera_id=camera_id,
        position_m=position_m,
        R_map_mount=np.eye(3) if R_map_mount is None else R_map_mount,
        width_px=calib.width_px,
        height_px=calib.height_px,
        max_hfov_deg=max_hfov_deg,
        distortion=calib.distortion,
        principal_point_px=K[:2, 2],
        pixel_aspect=fy / fx,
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
