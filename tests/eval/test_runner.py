"""The in-process run: deterministic for a seed, and its log is consistent with the scenario."""

from __future__ import annotations

import numpy as np
import pytest

from ptz_control.registry import policy_names
from ptz_core.scenario import load_scenario
from ptz_eval import metrics
from ptz_eval.runner import RunConfig, run_inprocess

WALL_CLOCK_FIELDS = {"plan_compute_s"}


@pytest.fixture(scope="module")
def two_static_runs():
    cfg = RunConfig(duration_s=6.0)
    return run_inprocess("exercise", "static", 0, cfg), run_inprocess("exercise", "static", 0, cfg)


def test_same_seed_gives_the_same_log_and_numbers(two_static_runs):
    a, b = two_static_runs
    for k, v in a.arrays.items():
        if k in WALL_CLOCK_FIELDS:
            continue
        np.testing.assert_array_equal(v, b.arrays[k], err_msg=k)
    assert a.meta["track_ids"] == b.meta["track_ids"]
    sc = load_scenario("exercise")
    ra, _ = metrics.summarize(a, sc)
    rb, _ = metrics.summarize(b, sc)
    for key in ("plan_compute_mean_s", "cycle_time_median_s", "cycle_time_p90_s", "cycle_time_max_s"):
        ra.pop(key)  # wall-clock figures
        rb.pop(key)
    assert ra == rb


def test_other_seed_changes_the_noise():
    a = run_inprocess("exercise", "static", 0, RunConfig(duration_s=2.0))
    b = run_inprocess("exercise", "static", 1, RunConfig(duration_s=2.0))
    assert a.det_uv_px.size and b.det_uv_px.size
    assert not (a.det_uv_px.shape == b.det_uv_px.shape and np.allclose(a.det_uv_px, b.det_uv_px))


def test_log_follows_the_scenario_rates_and_ground_truth(two_static_runs):
    log, _ = two_static_runs
    sc = load_scenario("exercise")
    assert log.camera_ids == sc.camera_ids
    # ground truth at 10 Hz over [0, 6] s, positions as the scenario gives them
    np.testing.assert_allclose(log.gt_t_s, np.arange(61) / 10.0)
    k = 30
    tgt, pos, _ = log.gt_at(k)
    ids, p_sc, _ = sc.target_states(log.gt_t_s[k])
    assert [log.target_ids[i] for i in tgt] == ids
    np.testing.assert_allclose(pos, p_sc)
    # one plan per 1 s cycle; a frame per camera at its rate while the head is not moving
    np.testing.assert_allclose(log.plan_t_s, np.arange(7.0))
    for c, spec in enumerate(sc.cameras):
        n = np.count_nonzero(log.fr_cam == c)
        assert 0 < n <= int(6.0 * spec.frame_rate_hz) + 1
    # every detection with a ground-truth id is of a target present at its frame's time
    real = log.det_gt >= 0
    present, _ = metrics.gt_on_grid(log, log.fr_t_s[log.det_frame[real]])
    assert present[np.arange(real.sum()), log.det_gt[real]].all()


def test_static_cameras_never_move(two_static_runs):
    log, _ = two_static_runs
    for c in range(log.n_cameras):
        sel = (log.cs_cam == c) & (log.cs_t_s >= 3.0)  # after the first move to the static setting
        assert np.ptp(log.cs_pan_rad[sel]) < 1e-9
        assert np.ptp(log.cs_zoom[sel]) < 1e-9


def test_every_registered_policy_runs_in_process():
    """The runner builds any registry name (the comparison's and the others) the same way; the hold
    policy leaves the cameras where they start."""
    for name in policy_names():
        log = run_inprocess("hallway", name, 0, RunConfig(duration_s=2.0))
        assert log.plan_t_s.size == 3, name
        if name == "hold":
            assert np.ptp(log.cs_pan_rad[log.cs_cam == 0]) == 0.0
    with pytest.raises(ValueError, match="unknown policy"):
        run_inprocess("hallway", "selectve", 0, RunConfig(duration_s=1.0))


def test_planner_commands_move_the_heads_and_no_frame_is_taken_while_moving():
    log = run_inprocess("exercise", "selective", 0, RunConfig(duration_s=5.0))
    from ptz_eval.runlog import MODE_TRANSITIONING

    moving = log.cs_mode == MODE_TRANSITIONING
    assert moving.any(), "the selective planner never moved a camera"
    assert np.max(log.cs_zoom) > 1.5  # it zooms in on agencies
    # between two state samples that both say "transitioning", the camera takes no frame
    for c in range(log.n_cameras):
        idx = np.flatnonzero(log.cs_cam == c)
        t, m = log.cs_t_s[idx], moving[idx]
        ft = log.fr_t_s[log.fr_cam == c]
        for k in np.flatnonzero(m[:-1] & m[1:]):
            assert not np.any((ft > t[k]) & (ft < t[k + 1])), (c, t[k])
    # the frames carry the setting the head had (zero-order hold of the 20 Hz state log, so within
    # the distance one axis moves in 50 ms at full speed)
    st, _ = log.camera_setting_at(log.fr_t_s)
    pan = st[np.arange(log.fr_t_s.size), log.fr_cam, 0]
    assert np.max(np.abs(pan - log.fr_pan_rad)) <= np.radians(90.0) * 0.05 + 1e-9


def test_batched_frames_give_the_per_camera_log():
    """RunConfig.batch_frames (measurement.simulate_frames for the cameras exposing together) changes no
    result: the log equals the one of one simulate_frame call per camera, the driver node's path."""
    from dataclasses import replace

    cfg = RunConfig(duration_s=4.0)
    a = run_inprocess("exercise", "selective", 0, replace(cfg, batch_frames=False))
    b = run_inprocess("exercise", "selective", 0, replace(cfg, batch_frames=True))
    assert a.det_uv_px.size
    for k, v in a.arrays.items():
        if k in WALL_CLOCK_FIELDS:
            continue
        np.testing.assert_array_equal(v, b.arrays[k], err_msg=k)
    assert a.meta["track_ids"] == b.meta["track_ids"]


def test_a_real_site_format_runs_in_process(tmp_path):
    """A site without a datum, an endless-pan focal-zoom camera, a person who leaves and comes back:
    the in-process run takes it, ``fixed`` holds the installed views, and nobody is seen while away."""
    import yaml

    doc = {
        "name": "realsite",
        "duration_s": 4.0,
        "extent_m": [0, 20, 0, 20],
        "cameras": [
            {
                "id": "c1",
                "position_m": [0, 0, 4],
                "endless_pan": True,
                "zoom_model": "focal",
                "initial_ptz": {"pan_deg": 45, "tilt_deg": -12, "zoom": 1.5},
            },
            {
                "id": "c2",
                "position_m": [20, 0, 4],
                "initial_ptz": {"pan_deg": 135, "tilt_deg": -12, "zoom": 1},
            },
        ],
        "targets": [
            {"id": "a", "height_m": 1.6, "waypoints": [[0, 8, 8], [4, 12, 10]], "absent_s": [[1.0, 2.5]]}
        ],
    }
    path = tmp_path / "realsite.yaml"
    path.write_text(yaml.safe_dump(doc))
    sc = load_scenario(path)
    assert sc.datum is None
    log = run_inprocess(str(path), "fixed", 0, RunConfig(duration_s=4.0))
    for c, spec in enumerate(sc.cameras):
        sel = log.cs_cam == c
        np.testing.assert_allclose(log.cs_pan_rad[sel], spec.initial_ptz[0], atol=1e-12)
        np.testing.assert_allclose(log.cs_zoom[sel], spec.initial_ptz[2], atol=1e-12)
    away = (log.gt_t_s >= 1.0) & (log.gt_t_s < 2.5)
    assert all(len(log.gt_at(k)[0]) == (0 if away[k] else 1) for k in range(log.gt_t_s.size))
    seen_t = log.fr_t_s[log.det_frame[log.det_gt >= 0]]
    assert seen_t.size and not np.any((seen_t >= 1.0) & (seen_t < 2.5))


def test_campus_loads_and_a_short_in_process_run_works():
    """The large built-in (14 cameras, 100 people, polygon buildings and boxes) loads and runs in
    process: every person in the ground truth, frames from every camera (detections from those not
    slewing to the planner's first settings), plans every cycle, and some people seen by no camera."""
    sc = load_scenario("campus")
    assert len(sc.cameras) >= 14 and len(sc.targets) == 100
    assert sum(hasattr(o, "z_min_m") for o in sc.occluders) >= 5 and sc.static_occluders.n_boxes >= 1
    log = run_inprocess("campus", "ilie_welch", 0, RunConfig(duration_s=4.0))
    tgt, _, _ = log.gt_at(len(log.gt_t_s) - 1)
    assert len(tgt) == 100
    assert set(log.fr_cam.tolist()) == set(range(len(sc.cameras)))  # every camera exposes
    with_det = {int(log.fr_cam[f]) for f in np.unique(log.det_frame)}
    assert len(with_det) >= 2 and np.count_nonzero(log.det_gt >= 0) > 50
    np.testing.assert_allclose(log.plan_t_s, np.arange(5.0))
    assert (~log.gt_visible.any(axis=1)).any() and log.gt_visible.any(axis=1).sum() > 100
