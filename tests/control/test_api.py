"""The documented one-call API, determinism, tasks (importance, entry zones)."""

import numpy as np
from cases import ring_cameras

from ptz_control import api
from ptz_control.ilie_welch.tasks import EntryZoneSpec
from ptz_control.model import PURPOSE_SURVEY, PlannerConfig
from ptz_core.camera import PtzCamera


def _rois(t):
    return [
        api.make_roi("p1", [0.0 + t, 1.0, 0.9], [1.0, 0.0, 0.0], gps_period_steps=1),
        api.make_roi("p2", [3.0, -2.0, 0.9], gps_period_steps=1),
        api.make_roi("p3", [-15.0, 10.0 - 0.5 * t, 0.9], [0.0, -0.5, 0.0], gps_period_steps=1),
    ]


def test_docstring_example_one_call():
    cams = [
        PtzCamera("cam0", np.array([-20.0, 0.0, 6.0])),
        PtzCamera("cam1", np.array([20.0, 0.0, 6.0]), R_map_mount=np.diag([-1.0, -1.0, 1.0])),
    ]
    rois = [
        api.make_roi("p1", [0.0, 1.0, 0.9], [1.0, 0.0, 0.0], sigma_m=0.5, gps_period_steps=1),
        api.make_roi("p2", [3.0, -2.0, 0.9], gps_period_steps=1),
    ]
    result = api.plan_network(cams, rois, occluders=[([5.0, -1.0, 0.0], [7.0, 1.0, 3.0])])
    assert set(result.plans) == {"cam0", "cam1"}
    assert np.isfinite(result.metric) and result.metric > 0
    assert result.plans["cam0"].steps and result.agencies
    step = result.plans["cam0"].steps[0]
    assert step.transition_start == 0 and step.dwell_start <= step.dwell_end


def test_same_inputs_same_plans():
    def run_once():
        pl = api.Planner(ring_cameras(4), [([4.0, 4.0, 0.0], [6.0, 6.0, 3.0])], PlannerConfig(budget_s=1e9))
        out = []
        for k in range(4):
            r = pl.step(float(k), _rois(k))
            out.append(
                (
                    r.metric,
                    {c: p.steps for c, p in r.plans.items()},
                    [(a.id, a.members) for a in r.agencies],
                    sorted(r.commands),
                )
            )
        return out

    a, b = run_once(), run_once()
    assert a == b
    assert any(len(x[3]) for x in a)  # commands were issued


def test_importance_following_and_entry_zones():
    cams = ring_cameras(4)
    plain = api.plan_network(cams, _rois(0))
    follow = api.plan_network(cams, _rois(0), follow_id="p3", follow_importance=10.0)
    # the followed ROI's share of the metric is weighted 10x, and the followed ROI gets cameras
    assert follow.metric > plain.metric
    p3_agency = next(a for a in follow.agencies if "p3" in a.members)
    assert len(p3_agency.camera_ids) >= len(next(a for a in plain.agencies if "p3" in a.members).camera_ids)
    zones = [EntryZoneSpec("gate", np.array([0.0, -22.0, 0.0]), 3.0)]
    # agencies of at most 10 m, so the empty zone is an agency of its own (at the default 60 m it
    # joins the people's agency, whose cameras then enclose it with them)
    small = PlannerConfig(cluster_diameter_m=10.0)
    r = api.plan_network(cams, _rois(0), entry_zones=zones, entry_zone_importance=1.0, config=small)
    gate = next(a for a in r.agencies if "entry:gate" in a.members)
    assert gate.camera_ids  # some camera surveys the empty entry zone
    cam = gate.camera_ids[0]
    assert r.plans[cam].steps[0].purpose == PURPOSE_SURVEY
    # a track inside the zone removes the static ROI
    inside = [*_rois(0), api.make_roi("new", [0.5, -21.0, 0.9])]
    r2 = api.plan_network(cams, inside, entry_zones=zones)
    assert all("entry:gate" not in a.members for a in r2.agencies)


def test_cameras_that_stop_reporting_are_dropped_and_come_back():
    cams = ring_cameras(3)
    pl = api.Planner(cams, None, PlannerConfig())
    r0 = pl.step(0.0, _rois(0))
    r1 = pl.step(1.0, _rois(1), cameras=cams[:2])
    assert set(r1.plans) == {"cam0", "cam1"}
    r2 = pl.step(2.0, _rois(2))
    assert set(r2.plans) == set(r0.plans) == {"cam0", "cam1", "cam2"}
