"""Core level: transition time = slowest axis's distance / speed; plan step honoured."""

import numpy as np
import pytest

from ptz_core.camera import PtzCamera
from ptz_sim.driver.axes import (
    MODE_DWELLING,
    MODE_IDLE,
    MODE_TRANSITIONING,
    PlanGate,
    PtzAxes,
    StampedCommands,
)


@pytest.fixture
def cam():
    return PtzCamera(
        "c",
        position_m=[0, 0, 5],
        max_pan_speed_rad_s=1.0,
        max_tilt_speed_rad_s=0.5,
        zoom_speed_per_s=4.0,
        pan_limits_rad=[-3, 3],
        tilt_limits_rad=[-1.5, 0.5],
        zoom_limits=[1, 20],
    )


def test_transition_time_is_slowest_axis(cam):
    axes = PtzAxes(cam, [0.0, 0.0, 1.0], t_s=10.0)
    res = axes.command([1.0, -0.8, 5.0], t_now_s=10.0)
    # pan 1.0 rad @1 = 1 s, tilt 0.8 @0.5 = 1.6 s, zoom 4 @4 = 1 s -> 1.6 s
    assert res.transition_time_s == pytest.approx(1.6)
    assert res.transition_time_s == pytest.approx(cam.transition_time_s([0, 0, 1], [1.0, -0.8, 5.0]))
    assert axes.transitioning(10.0) and axes.transitioning(11.59) and not axes.transitioning(11.6)
    assert axes.mode_at(11.0) == MODE_TRANSITIONING and axes.mode_at(11.7) == MODE_IDLE
    np.testing.assert_allclose(axes.setting_at(10.5), [0.5, -0.25, 3.0])
    np.testing.assert_allclose(axes.setting_at(11.0), [1.0, -0.5, 5.0])  # pan and zoom done, tilt moving
    np.testing.assert_allclose(axes.setting_at(20.0), [1.0, -0.8, 5.0])
    assert axes.time_to_goal_s(11.0) == pytest.approx(0.6)


def test_plan_step_waits_then_moves_then_dwells(cam):
    axes = PtzAxes(cam, [0.0, 0.0, 1.0], t_s=0.0)
    res = axes.command([0.5, 0.0, 1.0], t_now_s=1.0, transition_start_s=3.0, dwell_end_s=8.0)
    assert res.start_t_s == 3.0 and res.end_t_s == pytest.approx(3.5)
    assert not axes.transitioning(2.9) and axes.mode_at(2.9) == MODE_IDLE
    np.testing.assert_allclose(axes.setting_at(2.9), [0, 0, 1])
    assert axes.transitioning(3.2)
    assert axes.mode_at(5.0) == MODE_DWELLING and axes.mode_at(8.1) == MODE_IDLE
    # a past transition start means "now"
    res = axes.command([0.0, 0.0, 1.0], t_now_s=9.0, transition_start_s=1.0)
    assert res.start_t_s == 9.0


def test_commanded_speeds_and_clipping(cam):
    axes = PtzAxes(cam, [0.0, 0.0, 1.0])
    res = axes.command([1.0, 0.0, 1.0], 0.0, speeds=[0.25, 0, 0])
    assert res.transition_time_s == pytest.approx(4.0)
    res = axes.command([1.0, 0.0, 1.0], 0.0, speeds=[99, -1, np.nan])  # clipped to max; invalid -> max
    np.testing.assert_allclose(res.speeds, cam.axis_speeds)
    res = axes.command([10.0, -5.0, 0.1], 0.0)
    assert res.clipped and np.allclose(res.goal_ptz, [3.0, -1.5, 1.0])
    with pytest.raises(ValueError):
        axes.command([np.nan, 0, 1], 0.0)


def test_new_command_mid_transition_starts_from_current_position(cam):
    axes = PtzAxes(cam, [0.0, 0.0, 1.0])
    axes.command([2.0, 0.0, 1.0], 0.0)
    res = axes.command([0.0, 0.0, 1.0], 1.0)  # at pan 1.0
    assert res.transition_time_s == pytest.approx(1.0)
    np.testing.assert_allclose(axes.setting_at(1.5), [0.5, 0, 1])


def test_stamped_commands_take_effect_at_their_stamp_whatever_the_arrival_order(cam):
    """The same commands in different arrival orders give the same head state; a command stamped
    before a time a head already computed is reported late and reaches that head at its next step."""
    goals = [(0.3, -0.1, 2.0, 1.0), (-0.2, 0.0, 1.0, 2.0), (0.1, 0.05, 3.0, 3.0)]  # pan, tilt, zoom, t_s

    def run(order):
        q = StampedCommands({"a": PtzAxes(cam, (0.0, 0.0, 1.0), 0.0)})
        for i in order:
            p, t, z, eff = goals[i]
            assert not q.push(eff, [p, t, z], None, None, None)
        return q.advance("a", 5.0).setting_at(5.0)

    assert np.array_equal(run([0, 1, 2]), run([2, 0, 1]))
    q = StampedCommands({"a": PtzAxes(cam, (0.0, 0.0, 1.0), 0.0), "b": PtzAxes(cam, (0.0, 0.0, 1.0), 0.0)})
    q.advance("a", 2.0)
    assert q.push(1.0, [0.3, -0.1, 2.0], None, None, None)  # head "a" is past t = 1 s: late
    assert np.allclose(q.heads["b"].goal_ptz, [0.0, 0.0, 1.0])  # "b" gets it when it reaches 1 s
    q.advance("b", 1.5)
    assert np.allclose(q.heads["b"].goal_ptz, [0.3, -0.1, 2.0])
    q.advance("a", 2.1)
    assert np.allclose(q.heads["a"].goal_ptz, [0.3, -0.1, 2.0])


def test_plan_gate_holds_computation_at_a_cycle_until_its_plan():
    g = PlanGate(t0_s=100.0, cycle_s=1.0, wait_s=5.0)
    # the state stamped on the cycle itself is allowed before the cycle's /plan (the planner needs it)
    assert g.limit(100.0, wall_s=0.0) == (100.0, [])
    assert g.limit(100.4, wall_s=0.1) == (100.0, [])  # nothing after cycle 100 before its /plan
    g.on_plan(100.0)
    assert g.limit(100.4, wall_s=0.2) == (100.4, [])
    assert g.limit(101.3, wall_s=0.3) == (101.0, [])  # held at the next cycle
    g.on_plan(101.0)
    assert g.limit(101.3, wall_s=0.4) == (101.3, [])


def test_plan_gate_opens_after_the_wait_and_reports_the_cycle():
    g = PlanGate(t0_s=0.0, cycle_s=1.0, wait_s=2.0)
    g.on_plan(0.0)
    assert g.limit(1.5, wall_s=10.0) == (1.0, [])
    assert g.limit(1.5, wall_s=11.9) == (1.0, [])
    allowed, timed_out = g.limit(1.5, wall_s=12.1)
    assert timed_out == [1.0] and allowed == 1.5
    g.on_plan(5.0)  # a plan further on opens every cycle up to it
    assert g.limit(5.7, wall_s=13.0) == (5.7, [])
    with pytest.raises(ValueError):
        PlanGate(0.0, 0.0, 1.0)


def test_endless_pan_head_slews_the_shorter_way_through_180_deg():
    """A 360 deg head commanded from 170 to -170 deg pans 20 deg through 180 (not 340 deg back), its
    pan reported wrapped; the driver does not call the wrap a clipped goal."""
    cam = PtzCamera("c", position_m=[0, 0, 5], max_pan_speed_rad_s=np.radians(10.0), endless_pan=True)
    axes = PtzAxes(cam, [np.radians(170.0), 0.0, 1.0], t_s=0.0)
    res = axes.command([np.radians(-170.0), 0.0, 1.0], t_now_s=0.0)
    assert res.transition_time_s == pytest.approx(2.0) and not res.clipped
    assert abs(axes.setting_at(1.0)[0]) == pytest.approx(np.pi)  # passing 180 deg
    assert np.degrees(axes.setting_at(1.5)[0]) == pytest.approx(-175.0)
    assert np.degrees(axes.setting_at(5.0)[0]) == pytest.approx(-170.0) and not axes.transitioning(2.0)
    res = axes.command([np.radians(550.0), 0.0, 1.0], t_now_s=5.0)  # = 190 deg = -170 deg: no move
    assert res.transition_time_s == pytest.approx(0.0) and not res.clipped
    stop = PtzCamera("c", position_m=[0, 0, 5], max_pan_speed_rad_s=np.radians(10.0))
    res = PtzAxes(stop, [np.radians(170.0), 0.0, 1.0]).command([np.radians(-170.0), 0.0, 1.0], 0.0)
    assert res.transition_time_s == pytest.approx(34.0)  # an end-stopped head goes the long way
