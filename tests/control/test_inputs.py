"""What the planner node and the in-process runner share: ptz_control.inputs.roi_estimate (the one
track -> ROIEstimate conversion) and ptz_control.model.timed_step (a plan step's command times)."""

import numpy as np

from ptz_common.conversions import stamp_to_s
from ptz_control.inputs import roi_estimate
from ptz_control.model import Step, timed_step
from ptz_control.planner_node import step_msg


def test_a_good_track_becomes_a_symmetric_roi_estimate():
    P = np.diag([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    P[0, 1] = 0.2  # asymmetric as a message may carry it
    r = roi_estimate("t1", [1, 2, 3], [0.5, 0, 0], P.reshape(-1), 2, 1.5)
    assert r is not None and r.id == "t1"
    assert np.allclose(r.x, [1, 2, 3, 0.5, 0, 0])
    assert np.allclose(r.P, r.P.T) and r.P[0, 1] == r.P[1, 0] == 0.1
    assert r.gps_period_steps == 2 and r.gps_sigma_m == 1.5


def test_malformed_tracks_are_refused():
    P = np.eye(6)
    assert roi_estimate("", [0, 0, 0], [0, 0, 0], P, 0, 0.0) is None  # no id
    assert roi_estimate("t", [np.nan, 0, 0], [0, 0, 0], P, 0, 0.0) is None
    bad = P.copy()
    bad[2, 2] = 0.0
    assert roi_estimate("t", [0, 0, 0], [0, 0, 0], bad, 0, 0.0) is None  # a non-positive variance
    inf = P.copy()
    inf[0, 3] = np.inf
    assert roi_estimate("t", [0, 0, 0], [0, 0, 0], inf, 0, 0.0) is None


def test_timed_step_places_a_plan_step_on_the_clock_for_node_and_runner():
    st = Step(0, 2, 5, 0.1, -0.2, 3.0)
    t = timed_step(st, 10.0, 0.5)
    assert (t.transition_start_s, t.dwell_start_s, t.dwell_end_s) == (10.0, 11.0, 12.5)
    np.testing.assert_array_equal(t.goal_ptz, [0.1, -0.2, 3.0])
    # a step that began before the cycle starts at the cycle's time
    assert timed_step(st.shifted(3), 10.0, 0.5).transition_start_s == 10.0
    m = step_msg(st, 10.0, 0.5, 0.3)  # the planner node's PtzCommand carries the same times
    assert (stamp_to_s(m.transition_start), stamp_to_s(m.dwell_end)) == (10.0, 12.5)
