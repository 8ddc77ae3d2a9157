"""The driver's command semantics without ROS (ptz_sim.driver.commands): what a PtzCommand's values mean
for the head, which ones are rejected and why, and the lockstep stamping."""

import numpy as np
import pytest

from ptz_core.camera import PtzCamera
from ptz_sim.driver.commands import CommandBounds, CommandRequest, DriverHead, interpret_command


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


@pytest.mark.parametrize("speeds", [(-1.0, 0.0, 0.0), (0.0, np.nan, 0.0), (0.0, 0.0, np.inf)])
def test_non_finite_or_negative_speed_is_refused(cam, speeds):
    cmd, rej = interpret_command(CommandRequest("c", (1.0, 0.0, 1.0, 0.0), speeds=speeds), "c", cam, 1.0)
    assert cmd is None and _reasons(rej) == ["bad_speed"]


def test_speed_below_the_floor_is_refused_and_zero_means_the_max(cam):
    bounds = CommandBounds(min_speed_fraction=0.05, max_step_lead_s=60.0)
    # the floor is per axis: 0.05 x (1.0 rad/s, 0.5 rad/s, 4.0 /s)
    for speeds in [(1e-6, 0.0, 0.0), (0.0, 0.02, 0.0), (0.0, 0.0, 0.19)]:
        cmd, rej = interpret_command(CommandRequest("c", (1.0, 0.0, 1.0, 0.0), speeds=speeds), "c", cam,
                                     1.0, bounds)
        assert cmd is None and _reasons(rej) == ["slow_speed"], speeds
    cmd, rej = interpret_command(CommandRequest("c", (1.0, 0.0, 1.0, 0.0), speeds=(0.05, 0.025, 0.2)),
                                 "c", cam, 1.0, bounds)
    assert cmd is not None and not rej  # at the floor
    head = DriverHead(cam, [0.0, 0.0, 1.0], t_s=0.0, lockstep=False, bounds=bounds)
    out = head.command(CommandRequest("c", (1.0, 0.0, 1.0, 0.0), speeds=(0.0, 0.0, 0.0)), "c", 0.0)
    assert out.goal_ptz is not None and not out.rejections
    assert head.axes.transition_end_s == pytest.approx(1.0)  # 0 = the max: 1 rad at 1 rad/s


@pytest.mark.parametrize("lockstep", [False, True])
def test_a_refused_command_leaves_the_head_on_its_last_valid_goal(cam, lockstep):
    head = DriverHead(cam, [0.0, 0.0, 1.0], t_s=0.0, lockstep=lockstep)
    assert head.command(CommandRequest("c", (0.5, 0.0, 2.0, 0.0), stamp_s=1.0), "c", 1.0).goal_ptz is not None
    for req in (CommandRequest("c", (-1.0, 0.2, 1.0, 0.0), speeds=(1e-6, 1e-6, 1e-6), stamp_s=2.0),
                CommandRequest("c", (-1.0, 0.2, 1.0, 0.0), dwell_end_s=2.0 + 1e6, stamp_s=2.0)):
        out = head.command(req, "c", 2.0)
        assert out.goal_ptz is None and len(out.rejections) == 1
    axes = head.state_axes(5.0)
    np.testing.assert_allclose(axes.goal_ptz, [0.5, 0.0, 2.0])
    assert not axes.transitioning(5.0)  # arrived: the refused commands never started a move
    np.testing.assert_allclose(head.frame_axes(5.0).setting_at(5.0), [0.5, 0.0, 2.0])


@pytest.mark.parametrize("field, kind", [("transition_start_s", "far_transition_start"),
                                         ("dwell_end_s", "far_dwell_end")])
def test_plan_step_too_far_ahead_is_refused(cam, field, kind):
    now, bounds = 100.0, CommandBounds(max_step_lead_s=60.0)
    ok = CommandRequest("c", (0.1, 0.0, 1.0, 0.0), **{field: now + 59.0})
    bad = CommandRequest("c", (0.1, 0.0, 1.0, 0.0), **{field: now + 61.0})
    cmd, rej = interpret_command(ok, "c", cam, now, bounds)
    assert cmd is not None and not rej
    cmd, rej = interpret_command(bad, "c", cam, now, bounds)
    assert cmd is None and _reasons(rej) == [kind] and "61 s ahead" in rej[0].text
    # before the clock has started (sim time 0) the lead cannot be judged: not checked
    assert interpret_command(bad, "c", cam, 0.0, bounds)[0] is not None


def test_the_bounds_default_to_the_driver_parameters():
    from ptz_core.parameters import load_schema

    schema = load_schema("ptz_sim", "camera_driver")
    assert CommandBounds() == CommandBounds(schema.default("min_speed_fraction"),
                                            schema.default("max_step_lead_s"))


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
