"""ptz_core.measurement.frame_rng: the counter-based noise stream shared by the driver and the runner."""

from __future__ import annotations

import numpy as np

from ptz_core.measurement import frame_rng, simulate_frame
from ptz_core.scenario import load_scenario


def test_a_frames_draws_depend_only_on_its_key():
    a = frame_rng(0, "cam1", 17).standard_normal(8)
    frame_rng(0, "cam1", 16).standard_normal(1000)  # other frames drawn in between change nothing
    np.testing.assert_array_equal(frame_rng(0, "cam1", 17).standard_normal(8), a)
    for other in (frame_rng(1, "cam1", 17), frame_rng(0, "cam2", 17), frame_rng(0, "cam1", 18)):
        assert not np.allclose(other.standard_normal(8), a)


def test_simulated_frames_repeat_for_the_same_exposure_slot_in_any_order():
    sc = load_scenario("exercise")
    spec = sc.cameras[0]
    ids, pos, _vel, heights = sc.target_states_with_heights(20.0)
    pan, tilt, zoom = spec.initial_ptz

    def frame(k):
        return simulate_frame(spec.model, spec.detection, pan, tilt, zoom, ids, pos, heights,
                              sc.static_occluders, frame_rng(3, spec.id, k))

    first = [frame(k) for k in (5, 6, 7)]
    again = [frame(k) for k in (7, 5, 6)]
    for f, g in zip(first, [again[1], again[2], again[0]], strict=True):
        np.testing.assert_array_equal(f.uv_px, g.uv_px)
        assert list(f.ground_truth_ids) == list(g.ground_truth_ids)
    assert any(len(f) for f in first), "the camera sees someone at t = 20 s"
    assert not all(np.array_equal(first[0].uv_px, f.uv_px) for f in first[1:])
