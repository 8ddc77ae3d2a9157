"""The lockstep world's clock barrier (ptz_sim.world_clock, ROS-free)."""

from ptz_sim.world_clock import CycleBarrier


def test_clock_waits_at_each_cycle_for_its_plan_then_goes_on():
    b = CycleBarrier(n_cameras=0, cycle_s=1.0, barrier_lead_s=0.02, barrier_timeout_s=5.0, pace_lead_s=0.3)
    assert b.limit(0.5, wall_s=0.0) == (0.02, [])  # no /plan for cycle 0 yet
    b.on_plan(0.0)
    assert b.limit(0.5, wall_s=0.1) == (0.5, [])
    assert b.limit(1.5, wall_s=0.2) == (1.02, [])  # cycle 1's plan not in
    assert b.limit(1.5, wall_s=5.0) == (1.02, [])  # still within the timeout
    t, timed_out = b.limit(1.5, wall_s=5.3)  # 5.1 s of waiting: cycle 1 is given up
    assert timed_out == [1.0] and t == 1.5


def test_clock_stays_within_pace_lead_of_the_tracker_and_every_camera():
    b = CycleBarrier(n_cameras=2, cycle_s=1.0, barrier_lead_s=0.02, barrier_timeout_s=5.0, pace_lead_s=0.3)
    b.on_plan(0.0)
    b.on_tracks(0.4)
    b.on_state("cam1", 0.5)
    assert b.limit(0.9, 0.0) == (0.9, [])  # cam2 has not reported: no pacing yet
    b.on_state("cam2", 0.2)
    assert b.limit(0.9, 0.0) == (0.5, [])  # 0.3 s past the slowest output (cam2 at 0.2 s)
