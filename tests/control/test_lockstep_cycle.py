"""Lockstep cycle input assembly of the planner node (ptz_control.lockstep, ROS-free)."""

from ptz_control.lockstep import LockstepCycle
from ptz_control.model import CameraState

S = 1_000_000_000


def _state(cid: str, pan: float) -> CameraState:
    return CameraState(cid, pan, 0.0, 1.0)


def test_cycle_waits_for_every_cameras_state_of_its_stamp():
    lc = LockstepCycle(cycle_ns=S, wait_s=10.0)
    lc.offer_tracks(S // 2, "off-grid", wall_s=0.0)  # not on the cycle grid: no cycle
    assert lc.take(["a", "b"], 0.0, 5 * S) is None
    lc.offer_tracks(S, "tracks@1", wall_s=0.0)
    lc.add_state("a", S, _state("a", 0.1))
    assert lc.take(["a", "b"], 1.0, 5 * S) is None  # b's state of T = 1 s is not in yet
    lc.add_state("b", S - S // 10, _state("b", 0.2))
    lc.add_state("b", S, _state("b", 0.3))
    t_ns, tracks, states, counts = lc.take(["a", "b"], 1.0, 5 * S)
    assert (t_ns, tracks, counts) == (S, "tracks@1", [])
    assert states["a"].pan_rad == 0.1 and states["b"].pan_rad == 0.3  # the states stamped T
    lc.offer_tracks(S, "again", wall_s=2.0)  # the same cycle is never planned twice
    assert lc.take(["a", "b"], 2.0, 5 * S) is None


def test_after_the_wait_it_plans_with_older_states_and_drops_silent_cameras():
    lc = LockstepCycle(cycle_ns=S, wait_s=10.0)
    lc.add_state("a", 2 * S - S // 5, _state("a", 0.1))  # 0.2 s before T
    lc.add_state("b", S // 10, _state("b", 0.2))  # silent for 1.9 s
    lc.offer_tracks(2 * S, "tracks@2", wall_s=0.0)
    assert lc.take(["a", "b"], 9.0, S) is None
    t_ns, _, states, counts = lc.take(["a", "b"], 10.5, S)
    assert t_ns == 2 * S and list(states) == ["a"] and states["a"].pan_rad == 0.1
    assert sorted(counts) == ["cycle_states_missing", "state_not_on_cycle"]
