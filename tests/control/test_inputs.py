"""ptz_control.inputs.roi_estimate: the one track -> ROIEstimate conversion of the node and the runner."""

import numpy as np

from ptz_control.inputs import roi_estimate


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
