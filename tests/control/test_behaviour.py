"""Behaviours of the paper's Figures 6-8 on small scripted scenarios (closed loop, no ROS)."""

import numpy as np
from cases import camera
from loop import agency_of, run

from ptz_control import api
from ptz_control.model import PlannerConfig


def test_fig6_camera_reassigned_when_its_agency_walks_behind_a_building():
    cams = [camera("cam0", 0, -20, yaw_deg=90), camera("cam1", -32, 6, yaw_deg=-5)]
    building = [([5.0, -14.0, 0.0], [25.0, -9.0, 10.0])]  # hides the street x 5..25 from cam0

    def script(t):
        ax = -12 + 1.5 * t
        return [
            ("a1", [ax, 0, 0.9], [1.5, 0, 0], 2.0),
            ("a2", [ax - 1.5, 1, 0.9], [1.5, 0, 0], 2.0),
            ("b", [-14, 12, 0.9], [0, 0, 0], 1.0),
        ]

    planner = api.Planner(cams, building, PlannerConfig(cluster_diameter_m=6.0))
    results, _ = run(planner, script, 18)
    a_of = [agency_of(r, "a1") for r in results]
    b_of = [agency_of(r, "b") for r in results]
    cam0 = [next((a.id for a in r.agencies if "cam0" in a.camera_ids), None) for r in results]
    assert cam0[0] == a_of[0]  # cam0 first captures the walking pair
    behind = [k for k in range(18) if 5 < -12 + 1.5 * k < 22]
    later = [cam0[k] for k in behind[3:]]
    assert later and all(c == b_of[k] for c, k in zip(later, behind[3:], strict=True))


def test_fig7_zooms_out_when_the_target_speeds_up_and_back_in_when_it_stops():
    cams = [camera("cam0", 0, -60, yaw_deg=90), camera("cam1", -60, 0, yaw_deg=0)]

    def script(t):
        if t < 8:
            return [("m", [0.0, 0, 0.9], [0, 0, 0], 1.0)]
        if t < 16:
            return [("m", [3.0 * (t - 8), 0, 0.9], [3.0, 0, 0], 1.0)]
        return [("m", [24.0, 0, 0.9], [0, 0, 0], 1.0)]

    _, executed = run(api.Planner(cams, None, PlannerConfig()), script, 26)
    zoom = np.array([e["cam0"][0][2] for e in executed])
    at_rest, moving, stopped = zoom[3:8].mean(), zoom[11:16].mean(), zoom[21:26].mean()
    assert moving < 0.7 * at_rest
    assert stopped > 1.5 * moving


def test_fig8_cameras_sharing_an_agency_do_not_all_transition_at_once():
    d = 35.0
    cams = [
        camera("cam0", 0, -d, yaw_deg=90),
        camera("cam1", -d, 0, yaw_deg=0),
        camera("cam2", -0.7 * d, -0.7 * d, yaw_deg=45),
    ]

    def script(t):
        return [("s", [0.0, 0.0, 0.9], [0, 0, 0], 1.0), ("s2", [1.0, 1.5, 0.9], [0, 0, 0], 1.0)]

    planner = api.Planner(cams, None, PlannerConfig(), scene_center_m=[0, 0, 0.9])
    _results, executed = run(planner, script, 12)
    capturing = np.array([[e[c][1] for c in ("cam0", "cam1", "cam2")] for e in executed])
    zoom = np.array([[e[c][0][2] for c in ("cam0", "cam1", "cam2")] for e in executed])
    assert (zoom[-1] > 5).all()  # every camera did zoom in on the pair
    assert capturing.any(axis=1).all()  # at every tick some camera of the agency keeps capturing
    # and the plan that moves all three at once was available but worse: it is not what happened
    assert not (~capturing).all(axis=1).any()
