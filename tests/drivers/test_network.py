"""The network file's devices: block (ptz_drivers.network): what `ptz live` starts per real camera."""

from __future__ import annotations

import pytest
import yaml

from ptz_drivers.network import NetworkError, load_devices, parse_devices

CAMS = ["cam1", "cam2"]


def test_devices_in_camera_order_with_paths_relative_to_the_file(tmp_path):
    doc = {"devices": {"cam2": {"address": "10.0.0.2:80", "calibration": "cal2.yaml"},
                       "cam1": {"protocol": "onvif", "address": "10.0.0.1:8080", "profile_token": "p1",
                                "detector_topic": "/yolo/cam1", "credentials_file": "creds.yaml"}}}
    got = parse_devices(doc, CAMS, tmp_path)
    assert [d.camera_id for d in got] == CAMS
    assert got[0].address == "10.0.0.1:8080" and got[0].profile_token == "p1"
    assert got[0].credentials_file == str(tmp_path / "creds.yaml") and got[0].detector_topic == "/yolo/cam1"
    assert got[1].calibration == str(tmp_path / "cal2.yaml") and got[1].detector_topic == "detections_2d"


@pytest.mark.parametrize("device,why", [
    ({"address": "h:1", "password": "x"}, "does not belong in the network file"),
    ({"address": "h:1", "user": "x"}, "does not belong in the network file"),
    ({"address": "h:1", "protocol": "vapix"}, "is not one of"),
    ({"protocol": "onvif"}, "expected host:port"),
    ({"address": "h:1", "speed": 2}, "unknown key"),
])
def test_bad_devices_are_refused_saying_why(tmp_path, device, why):
    with pytest.raises(NetworkError, match=why):
        parse_devices({"devices": {"cam1": device}}, CAMS, tmp_path)


def test_a_device_for_no_camera_is_refused(tmp_path):
    with pytest.raises(NetworkError, match="no such camera"):
        parse_devices({"devices": {"cam9": {"address": "h:1"}}}, CAMS, tmp_path)


def test_a_built_in_scenario_or_a_file_without_devices_has_none(tmp_path):
    assert load_devices("hallway", CAMS) == []
    f = tmp_path / "net.yaml"
    f.write_text(yaml.safe_dump({"name": "x"}))
    assert load_devices(f, CAMS) == []
