"""The run diagnosis: its miss causes account for every CLEAR-MOT miss, and its camera statistics
re-evaluate the simulator's own frames (the detections it logged)."""

from __future__ import annotations

import numpy as np
import pytest

from ptz_core.measurement import frame_rng, simulate_frame
from ptz_core.measurement.batch import frame_geometry
from ptz_core.scenario import load_scenario
from ptz_eval import metrics
from ptz_eval.diagnosis import CAUSES, diagnose, markdown
from ptz_eval.runner import RunConfig, run_inprocess


@pytest.fixture(scope="module")
def lab_run():
    sc = load_scenario("lab", seed=0)
    return sc, run_inprocess("lab", "static", 0, RunConfig(duration_s=12.0))


def test_causes_account_for_every_miss(lab_run):
    sc, lg = lab_run
    d = diagnose(lg, sc)
    mot = metrics.mot_metrics(lg, metrics.EvalParams(), sc.target_ids)
    tot = d.totals()
    assert tot["present"] == mot["num_objects"]
    assert sum(tot[c] for c in CAUSES) == mot["fn"]
    assert tot["matched"] == mot["num_matches"]
    assert d.mota == pytest.approx(mot["mota"])
    text = markdown([d], "lab")
    assert "| all |" in text and "cam1" in text


def test_camera_counts_are_consistent(lab_run):
    sc, lg = lab_run
    d = diagnose(lg, sc)
    n_det = int(np.sum(lg.det_gt >= 0))
    assert sum(s.detected for s in d.per_camera.values()) == n_det
    for s in d.per_camera.values():
        assert s.frames >= s.in_frustum >= s.visible >= s.detectable
        assert s.detected <= s.in_frustum and s.detected_tracked <= s.detected
        assert 0.0 <= s.expected <= s.in_frustum


def test_frame_geometry_is_the_simulators():
    sc = load_scenario("lab", seed=0)
    spec = sc.cameras[0]
    ids, pos, _, heights = sc.target_states_with_heights(20.0)
    pan, tilt, zoom = (float(v) for v in spec.initial_ptz)
    inside, vis, p = frame_geometry(spec.model, spec.detection, pan, tilt, zoom, pos, heights,
                                    sc.static_occluders)
    fd = simulate_frame(spec.model, spec.detection, pan, tilt, zoom, ids, pos, heights, sc.static_occluders,
                        frame_rng(0, spec.model.camera_id, 1))
    np.testing.assert_allclose(p, fd.p_detect)
    np.testing.assert_allclose(vis, fd.visibility)
    assert np.all(p[~inside] == 0.0)
