"""PTZ calibration tables (native <-> rad / zoom factor) and the tool that builds them from measurements."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from ptz_core.scenario import load_scenario
from ptz_drivers.calibration import AxisTable, CalibrationError, PtzCalibration, dump, load_calibration
from ptz_drivers.calibration_tool import build, main


def test_axis_table_interpolates_and_inverts():
    t = AxisTable.from_rows("pan", [[1.0, 3.0], [-1.0, -3.0], [0.0, 0.5]])  # unsorted rows are sorted
    assert float(t.to_value(0.5)) == pytest.approx(1.75)
    assert float(t.to_native(1.75)) == pytest.approx(0.5)
    assert float(t.to_value(5.0)) == pytest.approx(3.0)  # clipped to the table's ends


def test_a_decreasing_axis_inverts():
    t = AxisTable.from_rows("tilt", [[-1.0, 0.2], [1.0, -1.4]])  # native up = tilt down
    assert float(t.to_native(t.to_value(0.3))) == pytest.approx(0.3)


@pytest.mark.parametrize("rows", [[[0.0, 1.0]], [[0.0, 1.0], [0.0, 2.0]], [[0, 1], [1, 2], [2, 1.5]],
                                  [[0, 1], [1, float("nan")]]])
def test_bad_tables_are_refused(rows):
    with pytest.raises(CalibrationError):
        AxisTable.from_rows("zoom", rows)


def test_linear_maps_the_device_ranges_onto_the_camera_limits():
    cam = load_scenario("hallway").camera("cam1").model
    cal = PtzCalibration.linear(cam)
    assert cal.to_ptz([1.0, -1.0, 0.0]) == pytest.approx(
        [cam.pan_limits_rad[1], cam.tilt_limits_rad[0], cam.zoom_limits[0]])
    mid = cal.to_native([0.3, -0.2, 3.0])
    assert cal.to_ptz(mid) == pytest.approx([0.3, -0.2, 3.0])
    half = cam.axis_speeds / 2
    assert cal.native_speeds(half) == pytest.approx([0.5, 0.5, 0.5])
    assert cal.native_speeds([0.0, 0.0, 0.0]) == pytest.approx([1.0, 1.0, 1.0])  # 0 = the max


def test_the_tool_builds_a_calibration_from_measured_settings(tmp_path, capsys):
    meas = {"pan": [[-1.0, 170.0], [0.0, -90.0], [1.0, 10.0]],  # passes +-180: unwrapped
            "tilt": [[-1.0, 0.0], [1.0, -90.0]],
            "zoom": [[0.0, 60.0], [0.5, 20.0], [1.0, 3.0]],
            "max_speed_deg_s": [90.0, 45.0], "max_zoom_per_s": 4.0, "width_px": 1920}
    cal, table = build(meas)
    # the sweep 170 -> 270 (= -90) -> 370 (= 10) deg stays one increasing table; radians come back wrapped
    assert float(cal.pan.to_value(1.0)) - float(cal.pan.to_value(-1.0)) == pytest.approx(math.radians(200.0))
    assert cal.to_ptz([1.0, 0.0, 0.0])[0] == pytest.approx(math.radians(10.0))
    assert cal.to_ptz([0.0, 0.0, 0.0])[0] == pytest.approx(math.radians(-90.0))
    assert cal.to_native([math.radians(-90.0), 0.0, 1.0])[0] == pytest.approx(0.0)
    factor = math.tan(math.radians(30.0)) / math.tan(math.radians(10.0))
    assert float(cal.zoom.to_value(0.5)) == pytest.approx(factor)
    assert cal.max_speed == pytest.approx([math.pi / 2, math.pi / 4, 4.0])
    assert table is not None and table[0][0] == 1.0
    assert table[1][1] == pytest.approx(960.0 / math.tan(math.radians(10.0)), rel=1e-6)
    src, out = tmp_path / "m.yaml", tmp_path / "cal.yaml"
    src.write_text(yaml.safe_dump(meas))
    assert main([str(src), "-o", str(out)]) == 0
    again = load_calibration(out)
    assert again.to_ptz([0.2, 0.1, 0.7]) == pytest.approx(cal.to_ptz([0.2, 0.1, 0.7]))
    assert "zoom_table" in capsys.readouterr().err
    # the zoom table is what the camera model's `table` zoom model takes: one implementation
    from ptz_core.camera.zoom import check_zoom_table
    check_zoom_table(np.array(table))


def test_the_tool_reports_bad_measurements(tmp_path, capsys):
    src = tmp_path / "m.yaml"
    src.write_text(yaml.safe_dump({"pan": [[0, 1]]}))
    assert main([str(src)]) == 2
    assert "missing" in capsys.readouterr().err


def test_dump_round_trips():
    cam = load_scenario("hallway").camera("cam1").model
    cal = PtzCalibration.linear(cam)
    again = PtzCalibration.from_dict(yaml.safe_load(dump(cal, "x")))
    assert again.to_dict() == cal.to_dict()
