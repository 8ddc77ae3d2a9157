"""Tests of ptz_core.scenario: built-ins, trajectory forms, validation messages, generator."""

import numpy as np
import pytest
import yaml

from ptz_core.scenario import (
    BUILTIN_SCENARIOS,
    BoxOccluder,
    PolygonOccluder,
    ScenarioError,
    generate_scenario,
    list_scenarios,
    load_scenario,
)

MINIMAL = {
    "name": "mini",
    "duration_s": 20.0,
    "extent_m": [0, 20, 0, 10],
    "datum": [40.0, -75.0, 10.0],
    "cameras": [{"id": "c1", "position_m": [0, 0, 5], "mount_yaw_toward_m": [10, 5]}],
    "targets": [{"id": "a", "height_m": 1.8, "waypoints": [[0, 0, 0], [10, 10, 0]]}],
}


def write(tmp_path, doc, name="s.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(doc))
    return p


def test_builtins_load_with_the_papers_numbers():
    assert set(BUILTIN_SCENARIOS) <= set(list_scenarios())
    ex = load_scenario("exercise")
    assert len(ex.cameras) == 6 and len(ex.targets) == 6 and 160 <= ex.duration_s <= 180
    assert sum(o.id.startswith("container") for o in ex.occluders) == 2
    assert {g.target_id for g in ex.gps_units} == {t.id for t in ex.targets}
    assert all(g.rate_hz == 1.0 for g in ex.gps_units)
    assert {t.role for t in ex.targets} == {"marine", "civilian", "sniper"}
    lab = load_scenario("lab")
    assert len(lab.cameras) == 8 and all(c.model.position_m[2] == 7.0 for c in lab.cameras)
    assert np.allclose(lab.extent_m, [0, 7.5, 0, 9])
    hw = load_scenario("hallway")
    assert len(hw.cameras) == 4 and len(hw.targets) == 2
    # the two people pass each other in opposite directions
    _, p0, v0 = hw.target_states(2.0)
    assert np.sign(v0[0, 0]) == -np.sign(v0[1, 0]) != 0
    assert (p0[0, 0] - p0[1, 0]) * (hw.target_states(11.0)[1][0, 0] - hw.target_states(11.0)[1][1, 0]) < 0


def test_initial_settings_within_limits_and_look_at_site():
    for name in BUILTIN_SCENARIOS:
        s = load_scenario(name)
        for c in s.cameras:
            assert c.model.within_limits(*c.initial_ptz), (name, c.id)


def test_target_states_interpolate_and_presence(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL))
    ids, pos, vel = s.target_states(5.0)
    assert ids == ["a"]
    np.testing.assert_allclose(pos[0], [5, 0, 0.9])  # centre at half height
    np.testing.assert_allclose(vel[0], [1, 0, 0])
    assert s.target_states(10.5)[0] == []  # left at the end
    doc = dict(MINIMAL, targets=[dict(MINIMAL["targets"][0], leaves_at_end=False)])
    s2 = load_scenario(write(tmp_path, doc, "s2.yaml"))
    ids, pos, vel = s2.target_states(15.0)
    assert ids == ["a"] and np.allclose(vel, 0) and pos[0, 0] == 10


def test_path_with_speeds_and_pauses_and_segments(tmp_path):
    doc = dict(MINIMAL)
    doc["targets"] = [
        {"id": "p", "path": [[0, 0], [4, 0, 3.0], [4, 3]], "speeds_m_s": [2.0, 1.0], "start_t_s": 1.0},
        {
            "id": "s",
            "start_m": [0, 5],
            "segments": [
                {"duration_s": 2, "velocity_m_s": [1, 0]},
                {"duration_s": 3, "velocity_m_s": [0, -1]},
            ],
        },
    ]
    s = load_scenario(write(tmp_path, doc))
    p = s.target("p").waypoints
    np.testing.assert_allclose(p, [[1, 0, 0], [3, 4, 0], [6, 4, 0], [9, 4, 3]])
    np.testing.assert_allclose(s.target("s").waypoints, [[0, 0, 5], [2, 2, 5], [5, 2, 2]])
    ids, pos, _ = s.target_states(4.0)
    assert pos[ids.index("p"), 0] == pytest.approx(4.0)  # pausing


@pytest.mark.parametrize(
    ("patch", "match"),
    [
        ({"duration_s": -1}, r"duration_s: must be > 0"),
        ({"cameras": [{"id": "c1", "position_m": [0, 0]}]}, r"cameras\[0\]\.position_m: expected 3"),
        (
            {"cameras": [{"id": "c1", "position_m": [0, 0, 5], "max_pan_speed_deg_s": 0}]},
            r"cameras\[0\]\.max_pan_speed_deg_s: must be > 0",
        ),
        ({"cameras": [{"id": "c1", "position_m": [0, 0, 5], "zoom_lim": [1, 2]}]}, r"unknown key.*zoom_lim"),
        ({"targets": [{"id": "a", "waypoints": [[0, 0, 0], [-1, 1, 1]]}]}, r"times must not decrease"),
        ({"targets": [{"id": "a"}]}, r"targets\[0\]: give exactly one trajectory"),
        ({"gps_units": [{"id": "g", "target_id": "nobody"}]}, r"gps_units\[0\]\.target_id: unknown target"),
        ({"occluders": [{"min_m": [-1, -1, 0], "max_m": [1, 1, 9]}]}, r"inside occluder"),
        ({"occluders": [{"footprint_m": [[-1, -1], [2, -1], [-1, 2]], "height_m": 9}]}, r"c1' is inside"),
        ({"occluders": [{"footprint_m": [[5, 5], [8, 8], [8, 5], [5, 8]], "height_m": 3}]},
         r"occluders\[0\]\.footprint_m: footprint edges 0 and 2 cross"),
        ({"occluders": [{"footprint_m": [[5, 5], [8, 5]], "height_m": 3}]}, r"footprint_m: a footprint"),
        ({"occluders": [{"footprint_m": [[5, 5], [8, 5], [8, 8]]}]}, r"occluders\[0\]: missing key"),
        ({"occluders": [{"footprint_m": [[5, 5], [8, 5], [8, 8]], "height_m": 3, "min_m": [0, 0, 0]}]},
         r"footprint_m takes height_m, not \['min_m'\]"),
        ({"occluders": [{"footprint_m": [[5, 5], [8, 5], [8]], "height_m": 3}]}, r"footprint_m\[2\]: expec"),
        ({"cameras": []}, r"cameras: needs at least one"),
        ({"extent_m": [5, 0, 0, 1]}, r"extent_m"),
    ],
)
def test_validation_errors_name_file_key_and_problem(tmp_path, patch, match):
    doc = dict(MINIMAL)
    doc.update(patch)
    p = write(tmp_path, doc, "broken.yaml")
    with pytest.raises(ScenarioError, match=match) as err:
        load_scenario(p)
    assert "broken.yaml" in str(err.value)


def test_unknown_name_and_bad_yaml(tmp_path):
    with pytest.raises(ScenarioError, match="built-ins are"):
        load_scenario("no_such_scenario")
    p = tmp_path / "bad.yaml"
    p.write_text("name: [unclosed\n")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(p)


def test_calibrated_camera_in_scenario(tmp_path):
    (tmp_path / "c1.yaml").write_text(
        "image_width: 640\nimage_height: 480\n"
        "camera_matrix: {rows: 3, cols: 3, data: [500, 0, 320, 0, 500, 240, 0, 0, 1]}\n"
        "distortion_model: plumb_bob\n"
        "distortion_coefficients: {rows: 1, cols: 5, data: [-0.1, 0.01, 0, 0, 0]}\n"
    )
    doc = dict(MINIMAL, cameras=[{"id": "c1", "position_m": [0, 0, 5], "calibration": "c1.yaml"}])
    s = load_scenario(write(tmp_path, doc))
    cam = s.camera("c1").model
    assert cam.K(1.0)[0, 0] == pytest.approx(500) and cam.distortion[0] == pytest.approx(-0.1)


def test_generator_is_deterministic_for_a_seed_and_scales():
    a = generate_scenario(8, 30, 4, "ring", seed=5)
    b = generate_scenario(8, 30, 4, "ring", seed=5)
    c = generate_scenario(8, 30, 4, "ring", seed=6)
    assert len(a.cameras) == 8 and len(a.targets) == 30 and len(a.occluders) == 4
    np.testing.assert_array_equal(a.target_states(50.0)[1], b.target_states(50.0)[1])
    assert not np.allclose(a.target_states(50.0)[1], c.target_states(50.0)[1])
    g = load_scenario("generated:cameras=9,targets=3,occluders=0,layout=grid", seed=1)
    assert len(g.cameras) == 9 and g.occluders == [] and len(g.target_states(10.0)[0]) == 3
    _, pos, _ = a.target_states(100.0)
    assert np.all(np.abs(pos[:, :2]) <= 30)
    with pytest.raises(ScenarioError):
        generate_scenario(layout="spiral")


@pytest.mark.parametrize("name", BUILTIN_SCENARIOS)
def test_builtin_targets_never_walk_through_an_occluder(name):
    """People walk round containers and walls: no target's foot point enters a standing occluder's
    footprint (sampled every 0.1 s; a person inside a box is invisible and untrackable)."""
    sc = load_scenario(name)
    inside = []
    for t in np.arange(0.0, sc.duration_s, 0.1):
        ids, pos, _ = sc.target_states(float(t))
        if not len(ids):
            continue
        feet = np.column_stack([pos[:, :2], np.full(len(ids), sc.ground_z_m + 0.1)])
        hit = sc.static_occluders.contains(feet)
        inside += [(round(float(t), 1), ids[i]) for i in np.flatnonzero(hit)]
    assert not inside, f"{name}: targets inside an occluder (t_s, id): {inside[:10]} ({len(inside)} samples)"


def test_polygon_footprint_occluders_load_beside_boxes(tmp_path):
    """A building as a polygon footprint extruded to height_m from the ground (an L, given clockwise and
    closed), beside the box forms; the site's static solids hold both and hide what is behind them."""
    doc = dict(MINIMAL, ground_z_m=1.0, occluders=[
        {"id": "hall", "height_m": 6.0,
         "footprint_m": [[4, 2], [4, 8], [6, 8], [6, 4], [9, 4], [9, 2], [4, 2]]},
        {"id": "crate", "center_m": [15, 5], "size_m": [1, 1], "height_m": 1.0},
    ])
    sc = load_scenario(write(tmp_path, doc))
    hall, crate = sc.occluders
    assert isinstance(hall, PolygonOccluder) and isinstance(crate, BoxOccluder)
    assert len(hall.footprint_m) == 6 and hall.z_min_m == 1.0 and hall.z_max_m == 7.0
    np.testing.assert_allclose(hall.min_m, [4, 2, 1]) and np.testing.assert_allclose(hall.max_m, [9, 8, 7])
    occ = sc.static_occluders
    assert occ.n_boxes == 1 and occ.n_solids == 3  # the L is two convex pieces
    cam = np.array([12.0, 12.0, 5.0])
    # behind the L's long arm, in the notch of the L (free), over the roof (free), behind the crate
    pts = np.array([[2.0, 5.0, 2.0], [8.0, 7.0, 2.0], [0.0, 0.0, 20.0], [16.0, 2.0, 0.5]])
    assert occ.segments_blocked(cam, pts).tolist() == [True, False, False, True]
