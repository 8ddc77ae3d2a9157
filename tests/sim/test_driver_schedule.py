"""The lockstep driver's time grids without ROS (ptz_sim.driver.schedule): which exposures and states
are due at each clock reading, and the grids the in-process runner uses."""

import numpy as np
import pytest

from ptz_sim.driver.axes import PlanGate
from ptz_sim.driver.schedule import MAX_BURST, LockstepSchedule, TimeGrid

T0 = 1000.0


def test_grid_times_slots_and_the_runners_times():
    g = TimeGrid(0.0, 4.0)
    assert g.time_s(3) == 0.75 and g.slot(0.75) == 3 and g.index_at(0.7499999999) == 3
    assert g.index_at(0.74) == 2
    # the runner's grid from scenario t = 0 is exactly k / rate (no offset added)
    np.testing.assert_array_equal(g.times_until(2.0), np.arange(9) / 4.0)
    np.testing.assert_array_equal(TimeGrid(0.0, 3.0).times_until(1.0, first=1), np.arange(1, 4) / 3.0)
    assert TimeGrid(T0, 2.0).times_until(T0 + 1.0).tolist() == [T0, T0 + 0.5, T0 + 1.0]


def test_frames_from_slot_one_after_the_delay_and_before_states():
    s = LockstepSchedule(T0, frame_rate_hz=2.0, state_rate_hz=4.0, frame_delay_s=0.1)
    assert s.due(0.0, 0.0).states == []  # no clock yet
    d = s.due(T0, 0.0)
    assert d.frames == [] and d.states == [T0]  # the state at t = 0, no frame at t = 0
    d = s.due(T0 + 0.55, 0.0)
    assert d.frames == []  # the exposure at 0.5 is due 0.1 s later
    assert d.states == [T0 + 0.25, T0 + 0.5]
    d = s.due(T0 + 0.6, 0.0)
    assert d.frames == [(1, T0 + 0.5)] and d.states == []
    d = s.due(T0 + 1.6, 0.0)
    assert d.frames == [(2, T0 + 1.0), (3, T0 + 1.5)]
    assert d.states == [T0 + 0.75, T0 + 1.0, T0 + 1.25, T0 + 1.5]
    assert s.due(T0 + 1.6, 0.0).frames == []  # each slot once


def test_a_restarted_driver_starts_at_the_current_slots():
    s = LockstepSchedule(T0, frame_rate_hz=2.0, state_rate_hz=4.0, frame_delay_s=0.0)
    d = s.due(T0 + 10.0, 0.0)
    assert d.frames == [(20, T0 + 10.0)] and d.states == [T0 + 10.0]


def test_clock_jump_skips_old_slots_and_reports_them():
    s = LockstepSchedule(T0, frame_rate_hz=10.0, state_rate_hz=10.0, frame_delay_s=0.0)
    assert s.due(T0 + 0.1, 0.0).frames == [(1, T0 + 0.1)]
    d = s.due(T0 + (MAX_BURST + 51) / 10.0, 0.0)  # slot 151: slots 2 .. 150 are skipped, 151 is computed
    assert d.frames_skipped == MAX_BURST + 49 and d.frames == [(151, pytest.approx(T0 + 15.1))]
    assert len(d.states) == 1


def test_nothing_past_a_cycle_whose_plan_is_missing():
    gate = PlanGate(T0, 1.0, wait_s=5.0)
    s = LockstepSchedule(T0, frame_rate_hz=2.0, state_rate_hz=2.0, frame_delay_s=0.0, gate=gate)
    d = s.due(T0 + 1.6, wall_s=0.0)
    assert d.frames == [] and d.states == [T0]  # held at cycle 0: its state, nothing stamped after
    gate.on_plan(T0)
    d = s.due(T0 + 1.6, wall_s=0.1)
    assert d.frames == [(1, T0 + 0.5), (2, T0 + 1.0)] and d.states == [T0 + 0.5, T0 + 1.0]
    d = s.due(T0 + 1.6, wall_s=6.0)  # cycle 1's plan never came: given up after the wait
    assert d.plan_timeouts == [pytest.approx(T0 + 1.0)] and d.frames == [(3, T0 + 1.5)]
