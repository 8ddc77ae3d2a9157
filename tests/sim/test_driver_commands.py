"""The driver's command semantics without ROS (ptz_sim.driver.commands): what a PtzCommand's values mean
for the head, which ones are rejected and why, and the lockstep stamping."""

import numpy as np
import pytest

from ptz_core.camera import PtzCamera
from ptz_sim.driver.commands import MAX_FUTURE_STEP_S, CommandRequest, DriverHead, interpret_command


@pytest.fixture
def cam():
    return PtzCamera("c", position_m=[0, 0, 5], max_pan_speed_rad_s=1.0, max_tilt_speed_rad_s=0.5,
                     zoom_speed_per_s=4.0, pan_limits_rad=[-3, 3], tilt_limits_rad=[-1.5, 0.5],
                     zoom_limits=[1, 20])


def _reasons(rejections):
    return [r.reason for r in rejections]


def test_command_for_another_camera_is_rejected(cam):
    cmd, rej = interpret_command(CommandRequest("other", (0.1, 0.0, 2.0, 0.0)), "c", cam, now_s=5.0)
    assert cmd is None and _reasons(rej) == ["camera_id_mismatch"] and "'other'" in rej[0].text
    cmd, rej = interpret_command(CommandRequest("", (0.1, 0.0, 2.0, 0.0)), "c", cam, now_s=5.0)
    assert cmd is not None and not rej  # no camera id: for this driver


def test_empty_goal_is_the_plan_steps_setting_and_fov_goals_become_zoom(cam):
    req = CommandRequest("c", (0.0, 0.0, 0.0, 0.0), step_setting=(0.4, -0.2, 3.0, 0.0))
    cmd, rej = interpret_command(req, "c", cam, now_s=1.0)
    assert cmd.goal_ptz == (0.4, -0.2, 3.0) and not rej
    hfov = float(cam.hfov_rad(4.0))
    cmd, _ = interpret_command(CommandRequest("c", (0.1, 0.0, 0.0, hfov)), "c", cam, now_s=1.0)
    assert cmd.goal_ptz[2] == pytest.approx(4.0)


@pytest.mark.parametrize("goal", [(np.nan, 0.0, 2.0, 0.0), (0.0, np.inf, 2.0, 0.0), (0.0, 0.0, np.nan, 0.0)])
def test_non_finite_goal_is_rejected(cam, goal):
    cmd, rej = interpret_command(CommandRequest("c", goal), "c", cam, now_s=1.0)
    assert cmd is None and _reasons(rej) == ["non_finite_goal"]


def test_bad_speed_is_counted_but_the_command_goes_ahead_at_max_speed(cam):
    head = DriverHead(cam, [0.0, 0.0, 1.0], t_s=0.0, lockstep=False)
    out = head.command(CommandRequest("c", (1.0, 0.0, 1.0, 0.0), speeds=(-1.0, np.nan, 0.0)), "c", 0.0)
    assert _reasons(out.rejections) == ["bad_speed"] and out.goal_ptz is not None
    assert head.axes.transition_end_s == pytest.approx(1.0)  # 1 rad at the max 1 rad/s


def test_plan_step_too_far_in_the_future_is_rejected(cam):
    now = 100.0
    ok = CommandRequest("c", (0.1, 0.0, 1.0, 0.0), transition_start_s=now + MAX_FUTURE_STEP_S - 1.0)
    bad = CommandRequest("c", (0.1, 0.0, 1.0, 0.0), transition_start_s=now + MAX_FUTURE_STEP_S + 1.0)
    assert interpret_command(ok, "c", cam, now)[0] is not None
    cmd, rej = interpret_command(bad, "c", cam, now)
    assert cmd is None and _reasons(rej) == ["bad_step"]


@pytest.mark.parametrize("lockstep", [False, True])
def test_goal_beyond_the_limits_is_clipped_and_reported(cam, lockstep):
    head = DriverHead(cam, [0.0, 0.0, 1.0], t_s=1.0, lockstep=lockstep)
    out = head.command(CommandRequest("c", (5.0, -2.0, 1.0, 0.0), stamp_s=2.0), "c", 2.0)
    assert _reasons(out.rejections) == ["out_of_limit"]
    np.testing.assert_allclose(out.goal_ptz, [3.0, -1.5, 1.0])
    assert not out.late


def test_timer_driven_head_is_commanded_on_arrival_with_the_plan_steps_times(cam):
    head = DriverHead(cam, [0.0, 0.0, 1.0], t_s=0.0, lockstep=False)
    req = CommandRequest("c", (0.5, 0.0, 1.0, 0.0), transition_start_s=3.0, dwell_end_s=8.0, stamp_s=99.0)
    head.command(req, "c", now_s=1.0)  # the stamp does not matter without lockstep
    axes = head.state_axes(2.0)
    assert axes is head.frame_axes(2.0) is head.axes
    assert not axes.transitioning(2.9) and axes.transitioning(3.2) and axes.dwell_end_s == 8.0


def test_lockstep_command_acts_at_its_stamp_on_both_timelines(cam):
    head = DriverHead(cam, [0.0, 0.0, 1.0], t_s=0.0, lockstep=True)
    out = head.command(CommandRequest("c", (1.0, 0.0, 1.0, 0.0), stamp_s=2.0), "c", now_s=0.5)
    assert not out.late
    frame = head.frame_axes(1.9)
    np.testing.assert_allclose(frame.setting_at(1.9), [0.0, 0.0, 1.0])  # not yet stamped
    frame = head.frame_axes(2.5)
    np.testing.assert_allclose(frame.setting_at(2.5), [0.5, 0.0, 1.0])  # moving since its stamp
    state = head.state_axes(2.5)
    assert state is head.axes and state is not frame
    np.testing.assert_allclose(state.setting_at(2.5), [0.5, 0.0, 1.0])
    # a command stamped before what a timeline computed already is applied late, and said so
    out = head.command(CommandRequest("c", (0.0, 0.0, 1.0, 0.0), stamp_s=2.2), "c", now_s=2.6)
    assert out.late
