"""Acceptance 1 (issue 18): the real driver node drives a fake ONVIF device (a SOAP server on localhost
with slew speeds): a plan step moves it at its transition start, PtzState follows within one poll period,
dwell and transition times match the plan; the device going silent sets fault mode and reconnecting
recovers.  Acceptance 5: the password never appears in the log, the diagnostics or the process list."""

from __future__ import annotations

import os
import subprocess
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter

from ptz_common.conversions import s_to_stamp, stamp_to_s
from ptz_core.scenario import load_scenario
from ptz_drivers.calibration import PtzCalibration
from ptz_drivers.driver_node import PtzDriverNode
from ptz_drivers.fake_onvif import FakeOnvifCamera
from ptz_msgs.msg import PtzCommand, PtzState

pytestmark = pytest.mark.ros

PASSWORD = "pw-7c1e9b2d"  # distinctive: searched for in every output
POLL_HZ = 10.0


@pytest.fixture
def cam():
    return load_scenario("hallway").camera("cam1").model


@pytest.fixture
def fake(cam):
    f = FakeOnvifCamera.like(cam, "operator", PASSWORD).start()
    yield f
    f.stop()


def plan_step_command(pan, tilt, zoom, start_s, dwell_end_s):
    """A PtzCommand as the planner sends it: the step's setting, its transition start and dwell end."""
    msg = PtzCommand(camera_id="cam1")
    msg.goal.pan_rad, msg.goal.tilt_rad, msg.goal.zoom = pan, tilt, zoom
    msg.step.setting.pan_rad, msg.step.setting.tilt_rad, msg.step.setting.zoom = pan, tilt, zoom
    msg.step.transition_start = s_to_stamp(start_s)
    msg.step.dwell_start = s_to_stamp(start_s)
    msg.step.dwell_end = s_to_stamp(dwell_end_s)
    msg.header.stamp = s_to_stamp(time.time())
    return msg


def test_a_plan_step_drives_the_device_and_silence_is_a_fault(ros, cam, fake, monkeypatch, capfd):
    monkeypatch.setenv("PTZ_CAM1_USER", "operator")
    monkeypatch.setenv("PTZ_CAM1_PASSWORD", PASSWORD)
    drv = ros.add_node(PtzDriverNode(context=ros.context, parameter_overrides=[
        Parameter("scenario", value="hallway"), Parameter("camera_id", value="cam1"),
        Parameter("address", value=f"127.0.0.1:{fake.port}"), Parameter("poll_rate_hz", value=POLL_HZ),
        Parameter("fault_after_s", value=1.5), Parameter("request_timeout_s", value=0.5),
        Parameter("reconnect_min_s", value=0.2), Parameter("reconnect_max_s", value=1.0)]))
    probe = ros.make_node("probe")
    states = ros.collect(probe, PtzState, "/cam1/ptz/state")
    diags = ros.collect(probe, DiagnosticArray, "/diagnostics")
    pub = probe.create_publisher(PtzCommand, "/cam1/ptz/command", 10)
    ros.wait_for_subscribers(pub)
    ros.wait_until(lambda: states.messages and states.messages[-1].mode == PtzState.MODE_IDLE, 30,
                   "the driver connected (idle)")
    cal = PtzCalibration.linear(cam)
    goal = np.array([3.0, -0.3, 3.0])  # pan is the slowest axis: about 1.4 s
    here = cal.to_ptz([0.0, 0.0, 0.0])
    expected_s = cam.transition_time_s(here, goal)
    t_start = time.time() + 1.0
    dwell_end = t_start + expected_s + 1.5
    pub.publish(plan_step_command(*goal, t_start, dwell_end))
    ros.wait_until(lambda: any(stamp_to_s(m.header.stamp) > dwell_end + 0.5 for m in list(states.messages)),
                   30, "states past the dwell end")
    # the device was moved once, at the step's transition start, to the goal in its native units
    assert len(fake.moves) == 1
    t_move_mono, native_goal, _speed = fake.moves[0]
    t_move = t_move_mono - time.monotonic() + time.time()
    assert t_start - 0.02 <= t_move <= t_start + 1.0  # never early; late only by the machine's load
    assert native_goal == pytest.approx(cal.to_native(goal), abs=1e-6)
    msgs = [m for m in states.messages if stamp_to_s(m.header.stamp) >= t_start - 0.5]
    stamps = np.array([stamp_to_s(m.header.stamp) for m in msgs])
    modes = np.array([m.mode for m in msgs])
    pans = np.array([m.current.pan_rad for m in msgs])
    # transition: from the move to the arrival the fake's own motion lasts the planned time
    moving = stamps[modes == PtzState.MODE_TRANSITIONING]
    assert len(moving) > 0 and moving[0] >= t_start - 0.02
    arrival = t_move + expected_s
    # PtzState follows the device within one poll period (a state lags by at most the poll period plus
    # the request's round trip; the median of them is what the poll rate sets)
    true_pan = here[0] + np.clip(stamps - t_move, 0.0, expected_s) / expected_s * (goal[0] - here[0])
    pan_speed = abs(goal[0] - here[0]) / expected_s
    lag_s = (true_pan - pans) / pan_speed * np.sign(goal[0] - here[0])
    during = (stamps > t_move + 0.3) & (stamps < arrival - 0.3)
    assert during.sum() >= 3
    assert np.median(lag_s[during]) <= 1.0 / POLL_HZ + 0.05
    assert np.all(lag_s[during] >= -0.05)  # never ahead of the device
    # dwell: from the arrival (seen at the next poll) to the step's dwell end, then idle
    dwelling = stamps[modes == PtzState.MODE_DWELLING]
    assert len(dwelling) > 0
    assert dwelling[0] >= arrival - 0.05 and dwelling[-1] < dwell_end
    assert moving[-1] <= dwelling[0]
    after = modes[stamps >= dwell_end]
    assert len(after) > 0 and np.all(after == PtzState.MODE_IDLE)
    assert next(m for m in msgs if m.mode == PtzState.MODE_DWELLING).dwell_end == s_to_stamp(dwell_end)
    last = msgs[-1]
    assert [last.current.pan_rad, last.current.tilt_rad, last.current.zoom] == pytest.approx(goal, abs=0.01)

    # the device goes silent: fault mode with the reason; it answers again: the driver reconnects
    connects = drv.loop.stats.connects
    fake.silent = True
    t_silent = time.time()
    ros.wait_until(lambda: states.messages[-1].mode == PtzState.MODE_FAULT, 20, "fault mode")
    fault = states.messages[-1]
    # fault_after_s (1.5) after the last answer, which came at most a poll period before the silence
    assert "not answering" in fault.fault_reason
    assert stamp_to_s(fault.header.stamp) >= t_silent + 1.5 - 1.0 / POLL_HZ - 0.05
    time.sleep(1.0)
    fake.silent = False
    ros.wait_until(lambda: states.messages[-1].mode == PtzState.MODE_IDLE, 30, "recovered (idle)")
    assert drv.loop.stats.connects == connects + 1
    assert drv.loop.stats.failures.get("timeout", 0) >= 1
    ros.wait_until(lambda: any(s.values for s in _statuses(diags, "device_driver")), 10, "driver diagnostics")

    # acceptance 5: the password is nowhere: not in the node's log or diagnostics, not in the process list
    diag_text = " ".join(f"{kv.key}={kv.value}" for s in _statuses(diags, "") for kv in s.values)
    assert "connects" in diag_text and PASSWORD not in diag_text
    out, err = capfd.readouterr()
    assert PASSWORD not in out + err
    ps = subprocess.run(["ps", "-eww", "-o", "args"], capture_output=True, text=True, check=True).stdout
    assert PASSWORD not in ps
    assert fake.auth_failures == 0  # and the device saw it, as a digest


def _statuses(diags, name_part):
    return [s for arr in list(diags.messages) for s in arr.status if name_part in s.name]


@pytest.mark.parametrize("case", ["readable_file", "wrong_password"])
def test_refused_credentials_are_a_fault_that_says_why(ros, fake, tmp_path, monkeypatch, case):
    creds = tmp_path / "creds.yaml"
    creds.write_text(f"cam1: {{user: operator, password: {PASSWORD}}}\n")
    os.chmod(creds, 0o644)
    params = [Parameter("scenario", value="hallway"), Parameter("camera_id", value="cam1"),
              Parameter("address", value=f"127.0.0.1:{fake.port}")]
    if case == "readable_file":
        params.append(Parameter("credentials_file", value=str(creds)))
        why = "chmod 600"
    else:
        monkeypatch.setenv("PTZ_CAM1_USER", "operator")
        monkeypatch.setenv("PTZ_CAM1_PASSWORD", "not-" + PASSWORD)
        why = "refused the credentials"
    ros.add_node(PtzDriverNode(context=ros.context, parameter_overrides=params))
    probe = ros.make_node("probe")
    states = ros.collect(probe, PtzState, "/cam1/ptz/state")
    ros.wait_until(lambda: states.messages and why in states.messages[-1].fault_reason, 30, f"fault: {why}")
    st = states.messages[-1]
    assert st.mode == PtzState.MODE_FAULT and PASSWORD not in st.fault_reason
