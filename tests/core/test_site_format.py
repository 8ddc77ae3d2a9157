"""The scenario format for real sites (issue 16): two-file OpenCV calibrations with tvec units, image
size, calibrated pan/tilt, zoom models, endless pan, sites without a datum, absences and heights."""

import warnings

import cv2
import numpy as np
import pytest
import yaml

from ptz_core.calibration import CalibrationError, load_calibration
from ptz_core.camera import PtzCamera, rotation_from_rpy
from ptz_core.measurement import DetectionModel, simulate_frame
from ptz_core.scenario import ScenarioError, ScenarioWarning, load_scenario
from ptz_core.world import World

K_TRUE = np.array([[1743.4, 0.0, 934.5], [0.0, 1735.1, 444.4], [0.0, 0.0, 1.0]])
D_TRUE = np.array([-0.306, 0.103, 0.0011, -0.0008, 0.0])
SIZE = (1920, 1080)
TILT0_DEG = -13.6  # the calibrated view looks this far down from a level mount
PAN0_DEG = 30.0
PTS = np.array([[12.0, 9.0, 1.0], [20.0, 3.0, 0.0], [9.0, 14.0, 1.7], [15.0, -2.0, 0.5]])

BASE = {
    "name": "site",
    "duration_s": 30.0,
    "extent_m": [0, 30, -10, 20],
    "datum": [46.5, 6.6, 400.0],
    "targets": [{"id": "a", "height_m": 1.8, "waypoints": [[0, 5, 5], [30, 25, 5]]}],
}


def true_camera(**kw):
    """A camera on a level mount yawed 0.4 rad, at the size of the calibration."""
    return PtzCamera(
        "cam",
        position_m=[-2.0, 3.0, 6.0],
        R_map_mount=rotation_from_rpy(0.0, 0.0, 0.4),
        width_px=SIZE[0],
        height_px=SIZE[1],
        max_hfov_deg=float(np.degrees(2 * np.arctan(SIZE[0] / (2 * K_TRUE[0, 0])))),
        principal_point_px=K_TRUE[:2, 2],
        pixel_aspect=K_TRUE[1, 1] / K_TRUE[0, 0],
        distortion=D_TRUE,
        **kw,
    )


def write_intrinsics(path, size=SIZE):
    """intrinsics.yml as OpenCV's calibration sample writes it (FileStorage, %YAML header)."""
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    if size is not None:
        fs.write("image_width", size[0])
        fs.write("image_height", size[1])
    fs.write("camera_matrix", K_TRUE)
    fs.write("distortion_coefficients", D_TRUE.reshape(1, -1))
    fs.release()


def write_extrinsics_plain_sequences(path, rvec, tvec):
    """extrinsics.yml with rvec / tvec as plain sequences, written by cv2.FileStorage itself."""
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    for name, values in (("rvec", rvec), ("tvec", tvec)):
        fs.startWriteStruct(name, cv2.FileNode_SEQ)
        for v in np.asarray(values, dtype=float).reshape(-1):
            fs.write("", float(v))
        fs.endWriteStruct()
    fs.release()


def calibrated_view(cam):
    """(rvec, tvec in m) of the true camera at the calibrated pan/tilt."""
    return cam.opencv_extrinsics(np.radians(PAN0_DEG), np.radians(TILT0_DEG))


def write_site(tmp_path, camera, **top):
    doc = dict(BASE, cameras=[camera], **top)
    p = tmp_path / "site.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


def two_file_camera(tmp_path, tvec_scale=100.0, units="cm", **extra):
    true = true_camera()
    rvec, tvec = calibrated_view(true)
    write_intrinsics(tmp_path / "intrinsics.yml")
    write_extrinsics_plain_sequences(tmp_path / "extrinsics.yml", rvec, tvec * tvec_scale)
    cam = {
        "id": "cam",
        "calibration": {"intrinsics": "intrinsics.yml", "extrinsics": "extrinsics.yml", "tvec_units": units},
        "calibrated_pan_deg": PAN0_DEG,
        "calibrated_tilt_deg": TILT0_DEG,
    }
    cam.update(extra)
    return true, cam


def elevation_deg(cam, pan, tilt):
    return float(np.degrees(np.arcsin(cam.optical_axis_map(pan, tilt)[2])))


# ---------------------------------------------------------------- calibration files


def test_two_file_opencv_calibration_with_tvec_in_cm_and_plain_sequences(tmp_path):
    """The common layout: intrinsics.yml + extrinsics.yml (rvec / tvec as plain sequences, tvec in cm);
    the camera equals cv2.projectPoints at the calibrated view and is the true one at every setting."""
    true, cam = two_file_camera(tmp_path)
    text = (tmp_path / "extrinsics.yml").read_text()
    assert "rvec:\n   - " in text and "opencv-matrix" not in text  # really plain sequences
    sc = load_scenario(write_site(tmp_path, cam))
    model = sc.camera("cam").model
    np.testing.assert_allclose(model.position_m, true.position_m, atol=1e-9)  # cm -> m
    np.testing.assert_allclose(model.R_map_mount, true.R_map_mount, atol=1e-9)
    rvec, tvec = calibrated_view(true)
    ref = cv2.projectPoints(PTS, rvec, tvec, K_TRUE, D_TRUE)[0].reshape(-1, 2)
    uv, _ = model.project(PTS, np.radians(PAN0_DEG), np.radians(TILT0_DEG), 1.0)
    np.testing.assert_allclose(uv, ref, atol=1e-6)
    for setting in [(0.1, -0.4, 1.0), (2.5, 0.1, 3.0), (-2.9, -0.8, 7.0)]:
        np.testing.assert_allclose(model.project(PTS, *setting)[0], true.project(PTS, *setting)[0], atol=1e-6)
    # the same extrinsics in metres (the default unit) or mm give the same camera
    for scale, units in ((1.0, "m"), (1000.0, "mm")):
        _, cam2 = two_file_camera(tmp_path, scale, units)
        pos = load_scenario(write_site(tmp_path, cam2)).camera("cam").model.position_m
        np.testing.assert_allclose(pos, true.position_m, atol=1e-9)


def test_plain_sequence_xml_extrinsics_like_public_datasets(tmp_path):
    """An XML extrinsics file with space-separated rvec / tvec text (a FileStorage sequence), tvec in
    cm, as multi-camera datasets ship them: accepted, not a raw cv2.error."""
    true = true_camera()
    rvec, tvec = calibrated_view(true)
    (tmp_path / "extr.xml").write_text(
        '<?xml version="1.0"?>\n<opencv_storage>\n'
        f"<rvec>{' '.join(repr(float(v)) for v in rvec)}</rvec>\n"
        f"<tvec>{' '.join(repr(float(v) * 100) for v in tvec)}</tvec>\n</opencv_storage>\n"
    )
    fs = cv2.FileStorage(str(tmp_path / "intr.xml"), cv2.FILE_STORAGE_WRITE)
    fs.write("camera_matrix", K_TRUE)
    fs.write("distortion_coefficients", D_TRUE.reshape(-1, 1))
    fs.release()
    cal = load_calibration(tmp_path / "intr.xml", tmp_path / "extr.xml", tvec_units="cm")
    np.testing.assert_allclose(cal.position_m, true.position_m, atol=1e-9)
    assert cal.size_px is None  # this intrinsics file gives no size: the scenario must
    cam = {
        "id": "cam",
        "calibration": {"intrinsics": "intr.xml", "extrinsics": "extr.xml", "tvec_units": "cm"},
        "image_size_px": list(SIZE),
        "calibrated_pan_deg": PAN0_DEG,
        "calibrated_tilt_deg": TILT0_DEG,
    }
    model = load_scenario(write_site(tmp_path, cam)).camera("cam").model
    np.testing.assert_allclose(model.K(1.0), K_TRUE, atol=1e-9)
    np.testing.assert_allclose(model.R_map_mount, true.R_map_mount, atol=1e-9)


def _fs_yaml(path, **nodes):
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    for k, v in nodes.items():
        fs.write(k, v)
    fs.release()


BAD_EXTRINSICS = {
    "two_values": ("%YAML:1.0\n---\nrvec: [0.1, 0.2]\ntvec: [1.0, 2.0, 3.0]\n", "rvec", "3x1 = 3 values"),
    "no_tvec": ("%YAML:1.0\n---\nrvec: [0.1, 0.2, 0.3]\n", "tvec", "missing"),
    "text_rvec": ("%YAML:1.0\n---\nrvec: [a, b, c]\ntvec: [1, 2, 3]\n", "rvec", "not numeric"),
    "nested_map": ("%YAML:1.0\n---\nrvec: {x: 1}\ntvec: [1, 2, 3]\n", "rvec", "'data'"),
    "not_storage": ('<?xml version="1.0"?>\n<opencv_storage><rvec>1 2 3</tvec>', "", "FileStorage"),
    "empty": ("", "rvec", "missing key"),
}


@pytest.mark.parametrize("case", sorted(BAD_EXTRINSICS))
def test_every_calibration_problem_is_a_scenario_error_naming_file_and_key(tmp_path, case):
    text, key, problem = BAD_EXTRINSICS[case]
    write_intrinsics(tmp_path / "intrinsics.yml")
    name = "extr.xml" if case == "not_storage" else "extr.yml"
    (tmp_path / name).write_text(text)
    cam = {"id": "cam", "calibration": {"intrinsics": "intrinsics.yml", "extrinsics": name}}
    with pytest.raises(ScenarioError) as err:
        load_scenario(write_site(tmp_path, cam))
    msg = str(err.value)
    assert type(err.value) is ScenarioError and not isinstance(err.value, cv2.error)
    assert "site.yaml: cameras[0].calibration:" in msg and name in msg and key in msg and problem in msg, msg


@pytest.mark.parametrize(
    ("calibration", "match"),
    [
        ({"intrinsics": "missing.yml"}, r"missing\.yml: file not found"),
        ({"intrinsics": "intrinsics.yml", "tvec_units": "inch"}, r"tvec_units: must be one of"),
        ({"intrinsics": "intrinsics.yml", "extrinsic": "e.yml"}, r"unknown key.*extrinsic"),
        ({"extrinsics": "intrinsics.yml"}, r"calibration: missing key 'intrinsics'"),
        (
            {"intrinsics": "both.yml", "extrinsics": "both.yml"},
            r"both\.yml: rvec: extrinsics given here and in",
        ),
        ({"intrinsics": "extr_only.yml"}, r"extr_only\.yml: camera_matrix: missing key"),
        ({"intrinsics": "badK.yml"}, r"badK\.yml: camera_matrix: expected 3x3"),
        ({"intrinsics": "badsize.yml"}, r"badsize\.yml: image_width: expected a whole number"),
    ],
)
def test_calibration_key_errors(tmp_path, calibration, match):
    write_intrinsics(tmp_path / "intrinsics.yml")
    _fs_yaml(
        tmp_path / "both.yml",
        camera_matrix=K_TRUE,
        image_width=10,
        image_height=10,
        rvec=np.zeros((3, 1)),
        tvec=np.ones((3, 1)),
    )
    _fs_yaml(tmp_path / "extr_only.yml", rvec=np.zeros((3, 1)), tvec=np.ones((3, 1)))
    _fs_yaml(tmp_path / "badK.yml", camera_matrix=np.eye(2))
    _fs_yaml(tmp_path / "badsize.yml", camera_matrix=K_TRUE, image_width=10.5, image_height=10)
    cam = {"id": "cam", "position_m": [0, 0, 5], "calibration": calibration}
    with pytest.raises(ScenarioError, match=match):
        load_scenario(write_site(tmp_path, cam))


def test_calibration_error_is_never_raw_for_a_direct_load(tmp_path):
    (tmp_path / "e.xml").write_text(
        '<?xml version="1.0"?>\n<opencv_storage>\n<rvec>1 2</rvec>\n<tvec>1 2 3</tvec>\n</opencv_storage>\n'
    )
    write_intrinsics(tmp_path / "i.yml")
    with pytest.raises(CalibrationError, match=r"e\.xml: rvec: expected 3x1"):
        load_calibration(tmp_path / "i.yml", tmp_path / "e.xml")


# ---------------------------------------------------------------- image size


def test_image_size_from_the_yaml_when_the_calibration_has_none(tmp_path):
    write_intrinsics(tmp_path / "nosize.yml", size=None)
    cam = {"id": "cam", "position_m": [0, 0, 5], "calibration": "nosize.yml"}
    with pytest.raises(ScenarioError, match=r"cameras\[0\]\.image_size_px: missing key.*gives no image size"):
        load_scenario(write_site(tmp_path, cam))
    model = load_scenario(write_site(tmp_path, dict(cam, image_size_px=list(SIZE)))).camera("cam").model
    assert (model.width_px, model.height_px) == SIZE
    np.testing.assert_allclose(model.K(1.0), K_TRUE)  # not 2 x the principal point, not rescaled


def test_image_size_that_disagrees_with_the_calibration_warns_and_scales(tmp_path):
    write_intrinsics(tmp_path / "intrinsics.yml")
    cam = {"id": "cam", "position_m": [0, 0, 5], "calibration": "intrinsics.yml", "image_size_px": [960, 540]}
    with pytest.warns(ScenarioWarning, match=r"cameras\[0\]\.image_size_px: \[960, 540\] differs from"):
        model = load_scenario(write_site(tmp_path, cam)).camera("cam").model
    assert (model.width_px, model.height_px) == (960, 540)
    np.testing.assert_allclose(model.K(1.0), np.diag([0.5, 0.5, 1.0]) @ K_TRUE)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the same size: no warning
        load_scenario(write_site(tmp_path, dict(cam, image_size_px=list(SIZE))))


# ---------------------------------------------------------------- calibrated pan / tilt


def test_calibrated_pan_tilt_make_the_head_pan_about_the_vertical(tmp_path):
    """Panning 180 deg from the calibrated view keeps its tilt (and a level view stays level) with the
    calibrated pan/tilt keys; without them the head pans about the tilted view axis (the issue's bug:
    the view ends 13.6 deg up) and the loader warns."""
    true, cam = two_file_camera(tmp_path)
    p0, t0 = np.radians(PAN0_DEG), np.radians(TILT0_DEG)
    fixed = load_scenario(write_site(tmp_path, cam)).camera("cam").model
    assert elevation_deg(fixed, p0, t0) == pytest.approx(TILT0_DEG, abs=1e-9)
    assert elevation_deg(fixed, p0 + np.pi, t0) == pytest.approx(TILT0_DEG, abs=1e-9)
    for pan in np.linspace(-np.pi, np.pi, 9):
        assert elevation_deg(fixed, pan, 0.0) == pytest.approx(0.0, abs=1e-9)  # level at every pan
        x_axis = fixed.R_cam_map(pan, 0.0)[0]  # image x in the map: horizontal (no roll)
        assert abs(x_axis[2]) < 1e-9
    # the view directions equal the true head's at every pan
    for pan in (p0 + np.pi, p0 - 1.0):
        np.testing.assert_allclose(fixed.optical_axis_map(pan, t0), true.optical_axis_map(pan, t0), atol=1e-9)

    legacy = {k: v for k, v in cam.items() if k not in ("calibrated_pan_deg", "calibrated_tilt_deg")}
    with pytest.warns(ScenarioWarning, match=r"leans 13\.6 deg from the vertical"):
        old = load_scenario(write_site(tmp_path, legacy)).camera("cam").model
    assert elevation_deg(old, 0.0, 0.0) == pytest.approx(TILT0_DEG, abs=1e-9)  # the calibrated view
    assert elevation_deg(old, np.pi, 0.0) == pytest.approx(-TILT0_DEG, abs=1e-9)  # 13.6 deg up

    # calibrated_tilt_deg: level takes the tilt from the extrinsics (a level mount): the same head
    level = dict(cam, calibrated_tilt_deg="level")
    lev = load_scenario(write_site(tmp_path, level)).camera("cam").model
    np.testing.assert_allclose(lev.R_map_mount, true.R_map_mount, atol=1e-9)
    with pytest.raises(ScenarioError, match=r"calibrated_tilt_deg: expected degrees or 'level'"):
        load_scenario(write_site(tmp_path, dict(cam, calibrated_tilt_deg="flat")))


# ---------------------------------------------------------------- zoom model


def test_zoom_models_focal_linear_is_physical_and_hfov_stays_the_default():
    hfov = PtzCamera("c", [0, 0, 5], max_hfov_deg=90.0)
    focal = PtzCamera("c", [0, 0, 5], max_hfov_deg=90.0, zoom_model="focal")
    f1 = 640.0  # (1280 / 2) / tan(45 deg)
    assert hfov.focal_px(1.0) == pytest.approx(f1) == focal.focal_px(1.0)
    # focal: fx scales with zoom, as an optical zoom x-factor means; hfov: the angle scales
    assert focal.focal_px(2.0) == pytest.approx(2 * f1) and focal.focal_px_scalar(3.5) == pytest.approx(
        3.5 * f1
    )
    assert np.degrees(focal.hfov_rad(2.0)) == pytest.approx(53.1301, abs=1e-4)
    assert np.degrees(hfov.hfov_rad(2.0)) == pytest.approx(45.0)
    assert hfov.focal_px(2.0) == pytest.approx(640.0 / np.tan(np.radians(22.5)))
    for cam in (hfov, focal):
        z = np.array([1.0, 1.7, 4.0, 19.0])
        np.testing.assert_allclose(cam.zoom_for_hfov(cam.hfov_rad(z)), z)
        np.testing.assert_allclose(cam.K(z)[:, 0, 0], [cam.focal_px_scalar(v) for v in z])


def test_zoom_table_interpolates_focal_lengths():
    t = np.array([[1.0, 600.0], [4.0, 2600.0], [10.0, 6000.0]])
    cam = PtzCamera("c", [0, 0, 5], zoom_model="table", zoom_table=t, zoom_limits=[1, 10])
    assert cam.max_hfov_deg == pytest.approx(np.degrees(2 * np.arctan(640 / 600)))
    assert cam.focal_px(2.5) == pytest.approx(1600.0) and cam.focal_px_scalar(7.0) == pytest.approx(4300.0)
    z = np.array([1.0, 2.5, 4.0, 9.9])
    np.testing.assert_allclose(cam.zoom_for_hfov(cam.hfov_rad(z)), z)
    two_rows = PtzCamera("c", [0, 0, 5], zoom_model="table", zoom_table=[[1, 640], [20, 12800]])
    focal = PtzCamera("c", [0, 0, 5], max_hfov_deg=90.0, zoom_model="focal")
    np.testing.assert_allclose(two_rows.focal_px(z), focal.focal_px(z))  # a focal-linear lens
    for bad, match in [
        ([[2, 600], [4, 900]], "start at zoom 1"),
        ([[1, 600], [4, 500]], "grow with zoom"),
        ([[1, 600]], "at least two"),
    ]:
        with pytest.raises(ValueError, match=match):
            PtzCamera("c", [0, 0, 5], zoom_model="table", zoom_table=bad, zoom_limits=[1, 2])
    with pytest.raises(ValueError, match="reach beyond"):
        PtzCamera("c", [0, 0, 5], zoom_model="table", zoom_table=t)  # zoom_limits [1, 20]


def test_zoom_model_keys_in_a_scenario(tmp_path):
    write_intrinsics(tmp_path / "intrinsics.yml")
    K5 = K_TRUE.copy()
    K5[0, 0], K5[1, 1] = 5 * K_TRUE[0, 0] * 1.02, 5 * K_TRUE[1, 1] * 1.02
    _fs_yaml(tmp_path / "z5.yml", camera_matrix=K5, image_width=SIZE[0], image_height=SIZE[1])
    base = {"id": "cam", "position_m": [0, 0, 5], "calibration": "intrinsics.yml", "calibrated_zoom": 2.0}
    m_hfov = load_scenario(write_site(tmp_path, base)).camera("cam").model
    m_focal = load_scenario(write_site(tmp_path, dict(base, zoom_model="focal"))).camera("cam").model
    for m in (m_hfov, m_focal):  # both reproduce the calibration at its zoom
        np.testing.assert_allclose(m.K(2.0), K_TRUE, atol=1e-9)
    assert m_focal.focal_px(1.0) == pytest.approx(K_TRUE[0, 0] / 2) and m_hfov.zoom_model == "hfov"
    table = dict(
        base,
        zoom_table=[
            {"zoom": 1, "hfov_deg": 100.0},
            {"zoom": 5, "calibration": "z5.yml"},
            {"zoom": 10, "fx_px": 20000.0},
        ],
    )
    m = load_scenario(write_site(tmp_path, table)).camera("cam").model
    assert m.zoom_model == "table" and m.zoom_limits.tolist() == [1.0, 10.0]
    assert m.zoom_table[:, 0].tolist() == [1.0, 2.0, 5.0, 10.0]  # the base calibration is the zoom-2 row
    np.testing.assert_allclose(m.K(2.0), K_TRUE, atol=1e-9)
    assert m.focal_px(5.0) == pytest.approx(K5[0, 0]) and m.focal_px(10.0) == pytest.approx(20000.0)
    assert m.focal_px(1.0) == pytest.approx(960.0 / np.tan(np.radians(50.0)))
    for patch, match in [
        ({"zoom_model": "optical"}, r"zoom_model: must be one of"),
        ({"zoom_model": "table"}, r"zoom_model 'table' and a zoom_table go together"),
        ({"zoom_table": [{"zoom": 3, "fx_px": 5000, "hfov_deg": 20}]}, r"zoom_table\[0\]: give exactly one"),
        ({"zoom_table": [{"zoom": 1, "hfov_deg": 100}, {"zoom": 5, "fx_px": 100.0}]}, r"grow with zoom"),
        (
            {"zoom_table": [{"zoom": 4, "fx_px": 9000}], "zoom_limits": [1, 8]},
            r"start at zoom 1|reach beyond",
        ),
    ]:
        with pytest.raises(ScenarioError, match=match):
            load_scenario(write_site(tmp_path, dict(base, **patch)))


# ---------------------------------------------------------------- endless pan


def test_endless_pan_wraps_and_takes_the_shorter_way():
    cam = PtzCamera("c", [0, 0, 5], endless_pan=True, max_pan_speed_rad_s=np.radians(10.0))
    stop = PtzCamera("c", [0, 0, 5], max_pan_speed_rad_s=np.radians(10.0))
    a, b = np.radians([170.0, -170.0])
    assert cam.transition_time_s([a, 0, 1], [b, 0, 1]) == pytest.approx(2.0)  # 20 deg through 180
    assert stop.transition_time_s([a, 0, 1], [b, 0, 1]) == pytest.approx(34.0)  # 340 deg the long way
    p, _, _ = cam.clip_setting(np.radians(190.0), 0.0, 1.0)
    assert float(p) == pytest.approx(np.radians(-170.0))
    assert cam.within_limits(np.radians(400.0), 0.0, 1.0) and not stop.within_limits(np.radians(400.0), 0, 1)
    goal, clipped = cam.clip_goal([np.radians(190.0), 0.0, 1.0])
    assert not clipped and goal[0] == pytest.approx(np.radians(-170.0))
    with pytest.raises(ValueError, match="no pan limits"):
        PtzCamera("c", [0, 0, 5], endless_pan=True, pan_limits_rad=np.radians([-170, 170]))


def test_endless_pan_in_a_scenario(tmp_path):
    cam = {
        "id": "cam",
        "position_m": [0, 0, 5],
        "endless_pan": True,
        "initial_ptz": {"pan_deg": 200.0, "tilt_deg": -10, "zoom": 1},
    }
    sc = load_scenario(write_site(tmp_path, cam))
    assert sc.camera("cam").model.endless_pan
    assert sc.camera("cam").initial_ptz[0] == pytest.approx(np.radians(-160.0))  # wrapped, not clipped
    with pytest.raises(ScenarioError, match=r"endless_pan: an endless pan head has no pan_limits_deg"):
        load_scenario(write_site(tmp_path, dict(cam, pan_limits_deg=[-170, 170])))
    with pytest.raises(ScenarioError, match=r"endless_pan: expected true or false"):
        load_scenario(write_site(tmp_path, dict(cam, endless_pan="yes")))


# ---------------------------------------------------------------- datum, absences, heights

PLAIN_CAM = {"id": "cam", "position_m": [0, 0, 5], "mount_yaw_toward_m": [15, 5]}


def test_a_site_without_a_datum_loads_and_gps_then_needs_one(tmp_path):
    doc = {k: v for k, v in BASE.items() if k != "datum"}
    p = tmp_path / "nodatum.yaml"
    p.write_text(yaml.safe_dump(dict(doc, cameras=[PLAIN_CAM])))
    assert load_scenario(p).datum is None
    p.write_text(yaml.safe_dump(dict(doc, cameras=[PLAIN_CAM], gps_units=[{"id": "g", "target_id": "a"}])))
    with pytest.raises(
        ScenarioError, match=r"nodatum\.yaml: datum: missing key: GPS units .* need the site's datum"
    ):
        load_scenario(p)


def test_targets_leave_and_come_back(tmp_path):
    tg = {
        "id": "a",
        "height_m": 1.8,
        "waypoints": [[0, 5, 5], [30, 25, 5]],
        "absent_s": [[10, 15], [20, 22.5]],
    }
    sc = load_scenario(
        write_site(tmp_path, PLAIN_CAM, targets=[tg], gps_units=[{"id": "g", "target_id": "a"}])
    )
    present = {t: bool(sc.target_states(t)[0]) for t in (5.0, 10.0, 14.99, 15.0, 21.0, 22.5, 29.0)}
    assert present == {5.0: True, 10.0: False, 14.99: False, 15.0: True, 21.0: False, 22.5: True, 29.0: True}
    pos = sc.target_state("a", 16.0)[0]
    assert pos[0] == pytest.approx(5 + 20 * 16 / 30)  # back where its trajectory is at that time
    fixes = World(sc, seed=1).gps.fixes_until(30.0)
    times = [f.t_s for f in fixes]
    assert times and not any(10 <= t < 15 or 20 <= t < 22.5 for t in times) and 16.0 in times
    for absent, match in [
        ([[5, 5]], r"from_s < to_s"),
        ([[10, 20], [15, 25]], r"not overlapping"),
        ([[1, 2, 3]], r"absent_s\[0\]: expected 2"),
    ]:
        bad = dict(tg, absent_s=absent)
        with pytest.raises(ScenarioError, match=match):
            load_scenario(write_site(tmp_path, PLAIN_CAM, targets=[bad]))


def test_each_target_has_its_own_height_in_the_simulated_frames(tmp_path):
    """height_m per target (0.3-2.5 m) reaches the ground truth and the detections' apparent heights."""
    targets = [
        {"id": "child", "height_m": 1.1, "waypoints": [[0, 10, 4]]},
        {"id": "adult", "height_m": 1.9, "waypoints": [[0, 10, 6]]},
    ]
    sc = load_scenario(write_site(tmp_path, PLAIN_CAM, targets=targets))
    ids, pos, _, heights = sc.target_states_with_heights(0.0)
    assert ids == ["child", "adult"] and heights.tolist() == [1.1, 1.9]
    assert pos[:, 2].tolist() == [0.55, 0.95]  # centres at half height
    cam = sc.camera("cam").model
    pan, tilt = cam.look_at(np.array([10.0, 5.0, 0.9]))
    model = DetectionModel(p_detect_max=1.0, false_positives_per_frame=0.0)
    fd = simulate_frame(
        cam, model, float(pan), float(tilt), 1.0, ids, pos, heights, None, np.random.default_rng(0)
    )
    h = dict(zip(fd.ground_truth_ids, fd.height_px, strict=True))
    assert h["adult"] / h["child"] == pytest.approx(1.9 / 1.1, rel=0.05)
    with pytest.raises(ScenarioError, match=r"targets\[0\]\.height_m: must be <= 2\.5"):
        load_scenario(write_site(tmp_path, PLAIN_CAM, targets=[dict(targets[0], height_m=3.0)]))


def test_opencv_yaml_without_its_header_is_still_read(tmp_path):
    write_intrinsics(tmp_path / "with_header.yml")
    text = (tmp_path / "with_header.yml").read_text()
    (tmp_path / "no_header.yml").write_text(text.split("---\n", 1)[1])  # hand-edited: header lost
    np.testing.assert_allclose(load_calibration(tmp_path / "no_header.yml").K, K_TRUE)
    (tmp_path / "broken.yml").write_text("camera_matrix: [1, 2\n")
    with pytest.raises(CalibrationError, match=r"broken\.yml: cannot read as YAML"):
        load_calibration(tmp_path / "broken.yml")


def test_filestorage_reader_reads_what_cv2_writes(tmp_path):
    """ptz_core.filestorage (no OpenCV) reads cv2.FileStorage's XML and YAML: matrices of any dt,
    plain sequences, maps, sequences of maps, strings, numbers; and equals cv2.Rodrigues."""
    from ptz_core.camera import rotation_from_rodrigues
    from ptz_core.filestorage import read_storage

    for suffix in (".xml", ".yml"):
        path = tmp_path / f"all{suffix}"
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
        fs.write("image_width", 1920)
        fs.write("camera_name", "cam 1")
        fs.write("f", 1.5e-7)
        fs.write("camera_matrix", K_TRUE)
        fs.write("dist", D_TRUE.astype(np.float32).reshape(1, -1))
        fs.startWriteStruct("rvec", cv2.FileNode_SEQ)
        for v in (0.1, -0.2, 0.3):
            fs.write("", v)
        fs.endWriteStruct()
        fs.startWriteStruct("m", cv2.FileNode_MAP)
        fs.write("a", 2)
        fs.endWriteStruct()
        fs.startWriteStruct("sm", cv2.FileNode_SEQ)
        fs.startWriteStruct("", cv2.FileNode_MAP)
        fs.write("b", 3)
        fs.endWriteStruct()
        fs.endWriteStruct()
        fs.release()
        d = read_storage(path)
        assert d["image_width"] == 1920 and d["camera_name"] == "cam 1" and d["f"] == 1.5e-7
        np.testing.assert_array_equal(d["camera_matrix"], K_TRUE)
        np.testing.assert_allclose(d["dist"], D_TRUE.astype(np.float32).reshape(1, -1))
        assert d["rvec"] == [0.1, -0.2, 0.3] and d["m"] == {"a": 2} and d["sm"] == [{"b": 3}]
    for rvec in ([0.1, -0.2, 0.3], [1.2, 2.9, -0.4], [0.0, 0.0, 0.0], [1e-14, 0, 0], [np.pi, 0, 0]):
        np.testing.assert_allclose(
            rotation_from_rodrigues(rvec), cv2.Rodrigues(np.array(rvec))[0], atol=1e-14
        )


def test_mangled_calibration_files_only_ever_raise_scenario_errors(tmp_path):
    """Random deletions, insertions and truncations of a two-file calibration (OpenCV YAML intrinsics,
    XML extrinsics): the loader either loads or raises ScenarioError, nothing else (cv2's own parser,
    fed such a run, aborted the process)."""
    import random

    true = true_camera()
    rvec, tvec = calibrated_view(true)
    write_intrinsics(tmp_path / "i.yml")
    fs = cv2.FileStorage(str(tmp_path / "e.xml"), cv2.FILE_STORAGE_WRITE)
    fs.write("rvec", rvec.reshape(3, 1))
    fs.write("tvec", 100 * tvec.reshape(3, 1))
    fs.release()
    originals = {name: (tmp_path / name).read_text() for name in ("i.yml", "e.xml")}
    cam = {"id": "cam", "calibration": {"intrinsics": "m_i.yml", "extrinsics": "m_e.xml", "tvec_units": "cm"}}
    site = write_site(tmp_path, cam)
    rng = random.Random(16)
    chars = '0123456789-.e []{}:,<>/\n abcxyz!%"'
    loaded = refused = 0
    for _ in range(400):
        texts = dict(originals)
        for _ in range(rng.randint(1, 4)):
            name = rng.choice(sorted(texts))
            t = texts[name]
            pos = rng.randrange(max(len(t), 1))
            op = rng.random()
            if op < 0.4:
                t = t[:pos] + t[pos + rng.randint(1, 8) :]
            elif op < 0.8:
                t = t[:pos] + "".join(rng.choice(chars) for _ in range(rng.randint(1, 4))) + t[pos:]
            else:
                t = t[:pos]
            texts[name] = t
        (tmp_path / "m_i.yml").write_text(texts["i.yml"])
        (tmp_path / "m_e.xml").write_text(texts["e.xml"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ScenarioWarning)
            try:
                load_scenario(site)
                loaded += 1
            except ScenarioError as exc:
                assert "site.yaml: cameras[0]" in str(exc)
                refused += 1
    assert loaded > 10 and refused > 300
