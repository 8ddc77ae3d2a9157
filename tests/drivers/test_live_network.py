"""Acceptance 4 (issue 18): `ptz live` on a network file with two fake ONVIF cameras brings the full loop
up: a driver and a detection adapter per camera, the tracker and the planner; the planner's commands
move the fake cameras, and tracks follow simulated people.  The people are simulated with ptz_core's
scenario and measurement model: the boxes each fake camera would see at its actual pose
(ptz_drivers.sim_boxes) are published as vision_msgs/Detection2DArray, as a ROS detector would.
It also reports a camera whose device stops answering, and why."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pytest
import yaml
from vision_msgs.msg import Detection2DArray

from ptz_common.conversions import s_to_stamp, stamp_to_s
from ptz_core.scenario import load_scenario
from ptz_drivers.calibration import PtzCalibration
from ptz_drivers.detection_adapter_node import box_array
from ptz_drivers.fake_onvif import FakeOnvifCamera
from ptz_drivers.sim_boxes import boxes_seen
from ptz_msgs.msg import PtzState, TrackArray
from ptz_testing import REPO_ROOT, wait_until

pytestmark = [pytest.mark.ros, pytest.mark.slow]

SCRIPT = REPO_ROOT / "scripts" / "ptz_network.py"
CAMS = ("cam1", "cam2")
PASSWORD = "pw-live-5e2a"


def network_file(tmp_path, ports):
    """A two-camera hallway whose people walk to and fro, with a devices: block naming the fakes."""
    doc = yaml.safe_load((REPO_ROOT / "ros2_ws/src/ptz_core/ptz_core/scenarios/hallway.yaml").read_text())
    doc["name"] = "live_hallway"
    doc["duration_s"] = 600.0
    doc["cameras"] = [c for c in doc["cameras"] if c["id"] in CAMS]
    doc["targets"] = [
        {"id": "H1", "role": "walker", "height_m": 1.8, "speed_m_s": 0.6, "start_t_s": 0.0,
         "path": [[1.5, 2.4], [8.5, 2.4], [1.5, 2.4], [8.5, 2.4], [1.5, 2.4]]},
        {"id": "H2", "role": "walker", "height_m": 1.7, "speed_m_s": 0.5, "start_t_s": 0.0,
         "path": [[8.0, 3.8], [2.0, 3.8], [8.0, 3.8], [2.0, 3.8], [8.0, 3.8]]},
    ]
    doc["devices"] = {c: {"protocol": "onvif", "address": f"127.0.0.1:{p}"}
                      for c, p in zip(CAMS, ports, strict=True)}
    path = tmp_path / "live_hallway.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def test_live_brings_two_fake_onvif_cameras_into_the_loop(ros, tmp_path):
    base = load_scenario("hallway")
    fakes = {c: FakeOnvifCamera.like(base.camera(c).model, "operator", PASSWORD).start()
             for c in CAMS}
    path = network_file(tmp_path, [fakes[c].port for c in CAMS])
    sc = load_scenario(str(path))
    cams = {c: sc.camera(c).model for c in CAMS}
    cal = {c: PtzCalibration.linear(cams[c]) for c in CAMS}
    model = {c: replace(sc.camera(c).detection, false_positives_per_frame=0.0) for c in CAMS}
    log_path = tmp_path / "live.log"
    env = {**ros.env, "PTZ_CAMERA_USER": "operator", "PTZ_CAMERA_PASSWORD": PASSWORD}
    proc = subprocess.Popen([sys.executable, str(SCRIPT), "live", "--scenario", str(path),
                             "--duration", "600", "--run-dir", str(tmp_path / "run"),
                             "--record", str(tmp_path / "bag")],
                            env=env, stdout=open(log_path, "w"), stderr=subprocess.STDOUT,  # noqa: SIM115
                            start_new_session=True)
    probe = ros.make_node("probe")
    tracks = ros.collect(probe, TrackArray, "/tracks")
    states = {c: ros.collect(probe, PtzState, f"/{c}/ptz/state") for c in CAMS}
    pubs = {c: probe.create_publisher(Detection2DArray, f"/{c}/detections_2d", 10) for c in CAMS}
    rng = np.random.default_rng(3)
    try:
        for c in CAMS:
            wait_until(lambda c=c: (states[c].messages and states[c].messages[-1].mode != PtzState.MODE_FAULT)
                       or proc.poll() is not None, 240.0, f"{c}'s driver connected")
            assert proc.poll() is None, log_path.read_text()
            ros.wait_for_subscribers(pubs[c])
        wait_until(lambda: "live: cam1 heard" in log_path.read_text(), 30.0, "live to say it hears cam1")
        t0 = time.time()  # scenario t = 0 of the simulated people
        moves0 = {c: len(fakes[c].moves) for c in CAMS}
        near: list[float] = []  # distance of each track to the nearest person, from the late arrays

        def people_at(t):
            ids, pos, _vel, heights = sc.target_states_with_heights(t - t0)
            return ids, pos, heights

        t_end = t0 + 150.0
        seen_both = False
        while time.time() < t_end and proc.poll() is None:
            now = time.time()
            ids, pos, heights = people_at(now)
            for c in CAMS:
                native, _moving = fakes[c].state()
                boxes = boxes_seen(cams[c], model[c], cal[c].to_ptz(native), ids, pos, heights,
                                   sc.static_occluders, rng)
                pubs[c].publish(box_array(boxes, s_to_stamp(now - 0.03)))
            if tracks.messages and now - t0 > 20.0:
                arr = tracks.messages[-1]
                _ids, p_true, _h = people_at(stamp_to_s(arr.header.stamp))
                xy = np.array([[t.position.x, t.position.y] for t in arr.tracks]).reshape(-1, 2)
                if len(xy):
                    d = np.linalg.norm(xy[:, None] - p_true[None, :, :2], axis=2)
                    near += d.min(axis=1).tolist()
                    seen_both = seen_both or bool(np.all(d.min(axis=0) < 1.0))
                moved = all(len(fakes[c].moves) > moves0[c] for c in CAMS)
                if moved and seen_both and len(near) >= 100:
                    break
            time.sleep(0.1)
        assert proc.poll() is None, log_path.read_text()[-3000:]
        # the planner's commands moved both fake cameras
        assert all(len(fakes[c].moves) > moves0[c] for c in CAMS), {c: fakes[c].moves for c in CAMS}
        # tracks follow the simulated people: both people tracked at once, and most tracks near a person
        assert seen_both, f"tracks never on both people; nearest distances {near[-20:]}"
        print(f"live: {len(near)} track distances, median {np.median(near):.2f} m, "
              f"{np.mean(np.array(near) < 1.0):.0%} within 1 m; moves {[len(fakes[c].moves) for c in CAMS]}")
        assert len(near) >= 100 and np.median(near) < 0.5 and np.mean(np.array(near) < 1.0) > 0.8
        # a device that stops answering: live says which and why
        fakes["cam2"].silent = True
        wait_until(lambda: "cam2: its device does not answer" in log_path.read_text(), 60.0,
                   "live to report cam2's device silent")
        fakes["cam2"].silent = False
        wait_until(lambda: "cam2: its device answers" in log_path.read_text(), 90.0, "cam2 back")
        # acceptance 5: the password is in no log, parameter file, bag (diagnostics, states, every topic
        # recorded) or command line of the run
        ps = subprocess.run(["ps", "-eww", "-o", "args"], capture_output=True, text=True, check=True).stdout
        assert "device_driver_node" in ps and PASSWORD not in ps
        assert PASSWORD not in log_path.read_text()
        files = [f for d in ("run", "bag") for f in (tmp_path / d).rglob("*") if f.is_file()]
        assert any(f.suffix == ".mcap" for f in files)
        assert all(PASSWORD.encode() not in f.read_bytes() for f in files)
    except BaseException:
        print(log_path.read_text()[-6000:])
        raise
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(10)
        for f in fakes.values():
            f.stop()
