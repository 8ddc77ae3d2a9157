"""Algorithm 2: ROI clustering into agencies with minimal change and hysteresis."""

import numpy as np

from ptz_control.ilie_welch.agencies import AgencyClustering, trajectory_distances


def _traj(starts, vels, T=11):
    t = np.arange(T)[None, :, None]
    return np.asarray(starts, float)[:, None, :] + t * np.asarray(vels, float)[:, None, :]


def test_trajectory_distance_is_max_over_horizon():
    tr = _traj([[0, 0, 0], [1, 0, 0]], [[0, 0, 0], [1, 0, 0]], T=5)
    assert np.isclose(trajectory_distances(tr)[0, 1], 5.0)  # 1 m now, 5 m at the horizon


def test_groups_close_rois_and_separates_far_ones():
    cl = AgencyClustering(diameter_m=5.0)
    ag = cl.update(["a", "b", "c"], _traj([[0, 0, 0], [2, 0, 0], [30, 0, 0]], np.zeros((3, 3))))
    groups = sorted(sorted(m) for m in ag.values())
    assert groups == [["a", "b"], ["c"]]


def test_split_when_rois_move_apart_and_merge_when_they_meet():
    cl = AgencyClustering(diameter_m=5.0, hysteresis=0.2)
    ids = ["a", "b"]
    ag = cl.update(ids, _traj([[0, 0, 0], [2, 0, 0]], np.zeros((2, 3))))
    assert len(ag) == 1
    # predicted to separate: 2 m now, 2 + 10 * 1.0 = 12 m at the horizon > D (1 + h)
    ag = cl.update(ids, _traj([[0, 0, 0], [2, 0, 0]], [[0, 0, 0], [1.0, 0, 0]]))
    assert len(ag) == 2
    # coming together again: merged into one agency
    ag = cl.update(ids, _traj([[0, 0, 0], [3, 0, 0]], np.zeros((2, 3))))
    assert len(ag) == 1


def test_memberships_and_ids_stable_under_small_motions():
    rng = np.random.default_rng(0)
    cl = AgencyClustering(diameter_m=6.0, hysteresis=0.25)
    ids = ["a", "b", "c", "d"]
    base = np.array([[0, 0, 0], [5.5, 0, 0], [30, 0, 0], [33, 2, 0]], float)
    first = cl.update(ids, _traj(base, np.zeros((4, 3))))
    assert sorted(sorted(m) for m in first.values()) == [["a", "b"], ["c", "d"]]
    for _ in range(30):
        jitter = base + rng.normal(0, 0.3, size=base.shape) * [1, 1, 0]
        vel = rng.normal(0, 0.03, size=(4, 3)) * [1, 1, 0]
        ag = cl.update(ids, _traj(jitter, vel))
        assert ag == first  # same ids, same members: a-b at ~5.5-6.5 m stay together (hysteresis)


def test_rois_that_leave_are_dropped_and_new_ones_join():
    cl = AgencyClustering(diameter_m=5.0)
    cl.update(["a", "b"], _traj([[0, 0, 0], [1, 0, 0]], np.zeros((2, 3))))
    ag = cl.update(["b", "n"], _traj([[1, 0, 0], [2, 0, 0]], np.zeros((2, 3))))
    assert list(ag.values()) == [["b", "n"]]
