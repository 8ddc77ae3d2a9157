"""Tests of ptz_core.calibration: camera_info YAML and OpenCV FileStorage import."""

import cv2
import numpy as np
import pytest

from ptz_core.calibration import (
    CalibrationError,
    camera_from_calibration,
    camera_info_fields,
    load_calibration,
    load_camera_info_yaml,
    load_opencv_storage,
    scaled_size_px,
    write_camera_info_yaml,
)
from ptz_core.camera import PtzCamera, rotation_from_rpy
from ptz_core.camera.distortion import distort

K_TRUE = np.array([[812.5, 0.0, 640.7], [0.0, 815.25, 359.1], [0.0, 0.0, 1.0]])
D_TRUE = np.array([-0.21, 0.043, 0.0012, -0.0007, 0.0051])

CAMERA_INFO_YAML = """\
image_width: 1280
image_height: 720
camera_name: axis_233d_cam3
camera_matrix:
  rows: 3
  cols: 3
  data: [812.5, 0.0, 640.7, 0.0, 815.25, 359.1, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.21, 0.043, 0.0012, -0.0007, 0.0051]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [812.5, 0.0, 640.7, 0.0, 0.0, 815.25, 359.1, 0.0, 0.0, 0.0, 1.0, 0.0]
"""


def write_opencv(path, K, D, rvec=None, tvec=None, size=(1280, 720)):
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", size[0])
    fs.write("image_height", size[1])
    fs.write("camera_matrix", K)
    fs.write("distortion_coefficients", D.reshape(1, -1))
    if rvec is not None:
        fs.write("rvec", np.asarray(rvec, dtype=float).reshape(3, 1))
        fs.write("tvec", np.asarray(tvec, dtype=float).reshape(3, 1))
    fs.release()


def test_camera_info_yaml_and_opencv_xml_and_yaml_load_to_same_K(tmp_path):
    info = tmp_path / "cam3.yaml"
    info.write_text(CAMERA_INFO_YAML)
    xml = tmp_path / "cam3.xml"
    write_opencv(xml, K_TRUE, D_TRUE)
    ocv_yaml = tmp_path / "cam3_opencv.yml"
    write_opencv(ocv_yaml, K_TRUE, D_TRUE)
    a = load_camera_info_yaml(info)
    b = load_opencv_storage(xml)
    c = load_calibration(ocv_yaml)  # format detected from the %YAML header
    assert load_calibration(info).camera_name == "axis_233d_cam3"
    for cal in (a, b, c):
        np.testing.assert_array_equal(cal.K, K_TRUE)
        np.testing.assert_allclose(cal.distortion, D_TRUE)
        assert (cal.width_px, cal.height_px) == (1280, 720)
    # and the PtzCamera built from them reproduces K at the calibrated zoom
    cam = camera_from_calibration(a, "cam3", calibrated_zoom=2.0, position_m=[0, 0, 5])
    np.testing.assert_allclose(cam.K(2.0), K_TRUE, atol=1e-9)
    assert cam.K(1.0)[0, 0] < K_TRUE[0, 0]  # wider at zoom 1


def test_opencv_extrinsics_define_the_mount_pose(tmp_path):
    true = PtzCamera(
        "c",
        position_m=[3.0, -4.0, 6.5],
        R_map_mount=rotation_from_rpy(0.05, -0.02, 1.1),
        width_px=1280,
        height_px=720,
        max_hfov_deg=70,
        distortion=D_TRUE,
    )
    pan0, tilt0, zoom0 = 0.4, -0.6, 1.0
    rvec, tvec = true.opencv_extrinsics(pan0, tilt0)
    path = tmp_path / "c.xml"
    write_opencv(path, true.K(zoom0), true.distortion, rvec, tvec)
    cal = load_opencv_storage(path)
    np.testing.assert_allclose(cal.position_m, true.position_m, atol=1e-9)
    cam = camera_from_calibration(cal, "c", calibrated_pan_rad=pan0, calibrated_tilt_rad=tilt0)
    np.testing.assert_allclose(cam.R_map_mount, true.R_map_mount, atol=1e-9)
    pts = np.array([[10.0, 8.0, 1.0], [5.0, 2.0, 0.0], [0.0, 9.0, 2.0]])
    for pan, tilt, zoom in [(0.4, -0.6, 1.0), (1.2, -0.3, 3.0)]:
        np.testing.assert_allclose(
            cam.project(pts, pan, tilt, zoom)[0], true.project(pts, pan, tilt, zoom)[0], atol=1e-6
        )


def test_round_trip_camera_info_writer(tmp_path):
    cam = PtzCamera("c", position_m=[0, 0, 0], distortion=D_TRUE, width_px=640, height_px=480)
    write_camera_info_yaml(tmp_path / "c.yaml", cam, zoom=4.0)
    cal = load_camera_info_yaml(tmp_path / "c.yaml")
    np.testing.assert_allclose(cal.K, cam.K(4.0))


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("image_width: 10\nimage_height: 10\n", "camera_matrix"),
        ("image_width: 10\nimage_height: 10\ncamera_matrix: {rows: 3, cols: 3, data: [1, 2]}\n", "9 values"),
        ("- 1\n- 2\n", "mapping"),
        (CAMERA_INFO_YAML.replace("plumb_bob", "equidistant"), "equidistant"),
    ],
)
def test_bad_camera_info_names_file_and_key(tmp_path, text, match):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(CalibrationError, match=match) as err:
        load_camera_info_yaml(p)
    assert "bad.yaml" in str(err.value)


def test_opencv_missing_camera_matrix(tmp_path):
    p = tmp_path / "bad.xml"
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", 10)
    fs.release()
    with pytest.raises(CalibrationError, match="camera_matrix"):
        load_opencv_storage(p)
    with pytest.raises(CalibrationError, match="not found"):
        load_opencv_storage(tmp_path / "missing.xml")


def test_camera_info_of_a_resized_image_scales_the_intrinsics_with_its_size():
    cam = PtzCamera("c", [0.0, 0.0, 3.0], width_px=1280, height_px=721, distortion=[0.1, -0.02, 0, 0, 0])
    full, small = camera_info_fields(cam, 2.0), camera_info_fields(cam, 2.0, scale=0.5)
    assert (small["width"], small["height"]) == scaled_size_px(cam, 0.5) == (640, 360)
    k, k_full = np.reshape(small["k"], (3, 3)), np.reshape(full["k"], (3, 3))
    assert np.allclose(k[0], k_full[0] * 640 / 1280) and np.allclose(k[1], k_full[1] * 360 / 721)
    assert small["d"] == full["d"] and np.allclose(np.reshape(small["p"], (3, 4))[:, :3], k)
    # a point projected at full size lands, scaled to the small image, where the small intrinsics put it
    pt = np.array([[8.0, 1.5, 1.0]])
    uv_full, _ = cam.project(pt, 0.1, -0.2, 2.0)
    Xc = cam.to_camera(pt, 0.1, -0.2)[0]
    x, y = Xc[:2] / Xc[2]
    xd, yd = distort(cam.distortion, np.array([x]), np.array([y]))
    uv_small = (k @ [xd[0], yd[0], 1.0])[:2]
    assert np.allclose(uv_small, uv_full[0] * [640 / 1280, 360 / 721], atol=1e-9)
