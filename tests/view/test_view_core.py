"""The view's ROS-free conversion (ptz_view.scene, annotations, stats, view): shapes from the shared
geometry, one entity per thing with deletions of what went, bounded work per render, bad input counted,
and the shipped layout naming the view's channels."""

from __future__ import annotations

import base64
import json
import math
import subprocess
import sys
from types import SimpleNamespace
from typing import Any

import foxglove
import numpy as np
import pytest

from foxglove_client import protobuf_decoder
from ptz_core.geodesy import enu_to_wgs84
from ptz_core.parameters import load_schema
from ptz_core.view_geometry import covariance_ellipsoid, frustum_segments_m, view_reach_m
from ptz_view import layout as layout_mod
from ptz_view.annotations import detection_annotations
from ptz_view.network import network_view
from ptz_view.stats import plan_timeline, tracker_health
from ptz_view.view import SCENE_TOPICS, STATS_TOPICS, TF_TOPIC, View, camera_topic

NS = SimpleNamespace  # a message-like object with the ROS field names

def _stamp(t_s: float) -> NS:
    return NS(sec=int(t_s), nanosec=round((t_s % 1) * 1e9))


def _hdr(t_s: float) -> NS:
    return NS(stamp=_stamp(t_s), frame_id="map")


def _track(tid: str, x: float, status: int = 1) -> NS:
    cov = np.diag([0.5, 0.2, 0.1, 1.0, 1.0, 1.0]).ravel()
    return NS(
        id=tid, status=status, existence_probability=0.9, position=NS(x=x, y=1.0, z=0.9), covariance=cov
    )


def _state(pan: float, tilt: float, zoom: float, mode: int) -> NS:
    return NS(current=NS(pan_rad=pan, tilt_rad=tilt, zoom=zoom), mode=mode)


def _decode(msg: Any) -> Any:
    """A foxglove message as its protobuf (the schema the channel advertises)."""
    schema = type(msg).get_schema()
    return protobuf_decoder(schema.name, base64.b64encode(schema.data).decode())(msg.encode())


@pytest.fixture(scope="module")
def net():
    return network_view("exercise")


def test_tracks_are_two_sigma_ellipsoids_one_per_track_and_gone_ones_are_deleted(net):
    builder, _, _ = net
    first = _decode(builder.tracks(NS(header=_hdr(5.0), tracks=[_track("aaaa", 0.0), _track("bbbb", 2.0)])))
    assert [e.id for e in first.entities] == ["aaaa", "bbbb"] and not first.deletions
    _, size = covariance_ellipsoid(np.diag([0.5, 0.2, 0.1]), 2.0)
    sph = first.entities[0].spheres[0]
    assert sorted([sph.size.x, sph.size.y, sph.size.z]) == pytest.approx(sorted(4 * np.sqrt([0.5, 0.2, 0.1])))
    assert [sph.size.x, sph.size.y, sph.size.z] == pytest.approx(list(size))
    assert first.entities[0].texts[0].text == "aaaa confirmed"
    nan = _track("cccc", float("nan"))
    second = _decode(builder.tracks(NS(header=_hdr(5.1), tracks=[_track("bbbb", 2.5, status=0), nan])))
    assert [e.id for e in second.entities] == ["bbbb"]  # a NaN track is not drawn
    assert [d.id for d in second.deletions] == ["aaaa"]
    assert second.entities[0].texts[0].text == "bbbb tentative"
    assert second.entities[0].timestamp.seconds == 5 and second.entities[0].frame_id == "map"


def test_camera_views_come_from_the_camera_model_and_are_coloured_by_mode(net):
    builder, cams, _ = net
    states = {
        cams[0]: _state(0.3, -0.2, 2.0, 2),
        cams[1]: _state(0.0, -0.1, 1.0, 1),
        cams[2]: _state(0.0, 0.0, 1.0, 3),
        cams[3]: _state(float("nan"), 0.0, 1.0, 2),
    }
    up = _decode(builder.cameras_view(7_000_000_000, states))
    by_id = {e.id: e for e in up.entities}
    assert set(by_id) == {f"fov/{c}" for c in cams[:3]}  # the NaN state is left out
    cam = builder.cameras[cams[0]]
    want = frustum_segments_m(cam, 0.3, -0.2, 2.0, view_reach_m(cam, builder.corners_m))
    got = np.array([[p.x, p.y, p.z] for p in by_id[f"fov/{cams[0]}"].lines[0].points])
    np.testing.assert_allclose(got, want, atol=1e-9)
    colours = {
        e.id: (round(e.lines[0].color.r, 2), round(e.lines[0].color.g, 2), round(e.lines[0].color.b, 2))
        for e in up.entities
    }
    assert colours[f"fov/{cams[0]}"] == (0.1, 0.9, 0.1)  # capturing
    assert colours[f"fov/{cams[1]}"] == (0.2, 0.4, 1.0)  # transitioning
    assert colours[f"fov/{cams[2]}"] == (1.0, 0.1, 0.1)  # fault
    assert {kv.key: kv.value for kv in by_id[f"fov/{cams[1]}"].metadata}["mode"] == "transitioning"


def test_agencies_gps_and_site(net):
    builder, cams, units = net
    plan = NS(
        header=_hdr(3.0),
        agencies=[
            NS(
                id="a1",
                member_track_ids=["t1", "t2"],
                camera_ids=cams[:2],
                centroid=NS(x=1.0, y=2.0, z=0.9),
                diameter_m=4.0,
            )
        ],
    )
    ag = _decode(builder.agencies(plan)).entities[0]
    assert ag.id == "agency/a1" and ag.cylinders[0].size.x == pytest.approx(5.0)
    assert {kv.key: kv.value for kv in ag.metadata}["members"] == "2"
    lat, lon, alt = enu_to_wgs84([10.0, -5.0, 1.0], builder.scenario.datum)
    good = NS(
        latitude=float(lat),
        longitude=float(lon),
        altitude=float(alt),
        status=NS(status=0),
        position_covariance=[4.0, 0, 0, 0, 4.0, 0, 0, 0, 9.0],
    )
    bad = NS(
        latitude=float("nan"), longitude=0.0, altitude=0.0, status=NS(status=0), position_covariance=[0.0] * 9
    )
    gps = _decode(builder.gps(1, {units[0]: good, units[1]: bad})).entities
    assert [e.id for e in gps] == [f"gps/{units[0]}"]
    p = gps[0].spheres[0].pose.position
    assert (p.x, p.y, p.z) == pytest.approx((10.0, -5.0, 1.0), abs=1e-6)
    site = _decode(builder.site(0)).entities
    ids = {e.id for e in site}
    assert {f"mount/{c}" for c in cams} <= ids and "extent" in ids
    assert sum(i.startswith("occluder/") for i in ids) == len(builder.scenario.occluders) > 0


def test_buildings_are_drawn_as_their_walls_and_roof():
    """campus: a polygon building is one entity with its walls and roof as triangles (two per wall, a fan
    per convex roof piece) and its outline at base and roof; a box stays one cube."""
    builder, _, _ = network_view("campus")
    by_id = {e.id: e for e in _decode(builder.site(0)).entities}
    hall = next(o for o in builder.scenario.occluders if o.id == "lecture_hall")  # a U: 8 walls, 3 pieces
    ent = by_id["occluder/lecture_hall"]
    pts = ent.triangles[0].points
    assert len(pts) == 3 * (2 * 8 + (2 + 2 + 2))
    assert {round(p.z, 6) for p in pts} == {0.0, round(hall.z_max_m, 6)}
    assert len(ent.lines) == 2 and len(ent.lines[1].points) == 8
    assert len(by_id["occluder/kiosk"].cubes) == 1
    assert sum(i.startswith("occluder/") for i in by_id) == len(builder.scenario.occluders) == 10


def test_detections_are_drawn_at_the_preview_scale():
    det = NS(
        header=_hdr(1.0),
        width_px=1920,
        detections=[
            NS(u_px=960.0, v_px=540.0, width_px=40.0, height_px=100.0, confidence=0.8, ground_truth_id="p1")
        ],
    )
    full = detection_annotations(det, None)
    half = detection_annotations(det, 960)
    f, h = _decode(full), _decode(half)
    assert (f.circles[0].position.x, f.circles[0].position.y) == (960.0, 540.0)
    assert (h.circles[0].position.x, h.circles[0].position.y) == (480.0, 270.0)
    xs = [pt.x for pt in h.points[0].points]
    assert max(xs) - min(xs) == pytest.approx(20.0)
    assert h.texts[0].text == "0.80 p1"


def test_timeline_rows_and_tracker_rejections():
    st = NS(
        setting=NS(pan_rad=math.radians(10), tilt_rad=math.radians(-5), zoom=2.0),
        transition_start=_stamp(10.0),
        dwell_start=_stamp(11.0),
        dwell_end=_stamp(14.0),
        agency_id="a1",
        purpose=0,
    )
    plan = NS(header=_hdr(10.0), horizon_s=20.0, plans=[NS(camera_id="cam2", agency_id="a1", steps=[st])])
    rows = plan_timeline(plan)["rows"]
    assert rows == [
        {
            "camera": "cam2",
            "step": 0,
            "agency": "a1",
            "purpose": "capture",
            "transition_in_s": 0.0,
            "dwell_from_s": 1.0,
            "dwell_to_s": 4.0,
            "pan_deg": 10.0,
            "tilt_deg": -5.0,
            "zoom": 2.0,
        }
    ]
    diag = NS(
        header=_hdr(2.0),
        status=[
            NS(name="/planner", values=[NS(key="rejected.x", value="5")]),
            NS(
                name="/tracker",
                values=[
                    NS(key="rejected.too_old", value="3"),
                    NS(key="rejected.nan_pixel", value="1"),
                    NS(key="count.gps_fixes", value="7"),
                    NS(key="tracks", value="4"),
                    NS(key="mode", value="text"),
                ],
            ),
        ],
    )
    (row,) = tracker_health(diag)
    assert row["rejected"] == {"too_old": 3.0, "nan_pixel": 1.0} and row["rejected_total"] == 4
    assert row["tracks"] == 4 and row["counts"] == {"gps_fixes": 7.0}


def test_render_converts_each_input_once_however_many_arrived(net):
    builder, cams, _ = net
    rejected: list[str] = []
    view = View(builder, foxglove.Context(), on_reject=lambda kind, detail: rejected.append(kind))
    det = NS(header=_hdr(1.0), width_px=1920, detections=[])
    for k in range(500):  # a burst: the next render converts only the latest of each camera
        view.offer("detections", cams[0], NS(header=_hdr(1.0 + k / 15), width_px=1920, detections=[]))
        view.offer("state", cams[k % len(cams)], _state(0.0, 0.0, 1.0, 2))
        view.offer("tracks", "", NS(header=_hdr(1.0 + k / 10), tracks=[_track("aaaa", 0.0)]))
    view.offer("detections", cams[1], det)
    view.render(50_000_000_000)
    assert view.logged[camera_topic(cams[0], "annotations")] == 1
    assert view.logged[SCENE_TOPICS["tracks"]] == 1 and view.logged[SCENE_TOPICS["cameras"]] == 1
    assert view.logged[SCENE_TOPICS["site"]] == 1 and view.logged[STATS_TOPICS["frame_rates"]] == 1
    assert view.render(50_100_000_000) == 0  # nothing new, static and stats periods not over
    # bad input is counted by kind, never raised
    view.offer("tracks", "", NS(header=_hdr(2.0), tracks=[NS(id="x")]))
    view.offer("tf", "", NS())
    view.render(50_200_000_000)
    assert view.rejected == {"tracks": 1, "tf": 1} and sorted(rejected) == ["bad_tf", "bad_tracks"]


def test_static_scene_and_tf_are_sent_again_every_static_period(net):
    builder, _, _ = net
    view = View(builder, foxglove.Context(), static_period_s=1.0)
    tf = NS(
        header=NS(stamp=_stamp(0.0), frame_id="map"),
        child_frame_id="cam1_mount",
        transform=NS(translation=NS(x=1.0, y=2.0, z=3.0), rotation=NS(x=0.0, y=0.0, z=0.0, w=1.0)),
    )
    view.offer("tf_static", "", NS(transforms=[tf]))
    for k in range(31):
        view.render(k * 100_000_000)  # 3 s at 10 Hz
    assert view.logged[SCENE_TOPICS["site"]] == 4 and view.logged[TF_TOPIC] == 4


def test_the_shipped_layout_is_current_and_names_only_the_views_channels(net):
    _, cams, _ = net
    assert layout_mod.SHIPPED.read_text() == layout_mod.layout_text(cams), "run python -m ptz_view.layout"
    doc = json.loads(layout_mod.SHIPPED.read_text())
    kinds = {k.split("!")[0] for k in doc["configById"]}
    assert {"3D", "Image", "Plot", "Table", "Tab"} <= kinds
    known = (
        set(SCENE_TOPICS.values())
        | set(STATS_TOPICS.values())
        | {TF_TOPIC}
        | {
            camera_topic(c, w)
            for c in cams
            for w in ("image", "calibration", "preview/calibration", "annotations")
        }
    )
    text = json.dumps(doc)
    named = {t for t in known if f'"{t}' in text}
    for cfg in doc["configById"].values():
        for path in [p["value"] for p in cfg.get("paths", [])] + [cfg.get("topicPath", "")]:
            if path:
                assert path.split(".")[0] in known, path
    assert named >= set(SCENE_TOPICS.values()) and {camera_topic(c, "image") for c in cams} <= named


def test_the_server_binds_to_localhost_unless_told_otherwise():
    specs = {s.name: s for s in load_schema("ptz_view", "view")}
    assert specs["host"].default == "127.0.0.1" and specs["port"].default == 8765


def test_a_held_clock_does_not_hold_the_static_scene(net):
    """The node measures the static period on its steady clock: with the sim clock held at 0 a client
    that connects late still gets the site."""
    builder, _, _ = net
    view = View(builder, foxglove.Context(), static_period_s=1.0)
    for k in range(31):
        view.render(0, period_ns=k * 100_000_000)
    assert view.logged[SCENE_TOPICS["site"]] == 4


def test_renice_raises_every_thread_of_the_process_and_never_lowers_one():
    """Niceness is per thread on Linux: the view's middleware and server threads must all yield."""
    code = """
import os, threading, time
from pathlib import Path
from ptz_view.view_node import renice_threads
stop = threading.Event()
t = threading.Thread(target=stop.wait); t.start()
os.setpriority(os.PRIO_PROCESS, t.native_id, 15)  # already nicer than asked: left alone
changed = renice_threads(10)
nice = {int(p.name): os.getpriority(os.PRIO_PROCESS, int(p.name)) for p in Path('/proc/self/task').glob('*')}
stop.set(); t.join()
group = Path('/proc/self/autogroup')
print(changed, nice[t.native_id], sorted(set(nice.values())), group.read_text().split()[-1])
"""
    # a session of its own, as the orchestrator starts a node (its scheduler group is then its own)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         start_new_session=True)
    assert out.returncode == 0, out.stderr
    changed, worker, values = out.stdout.rsplit(" ", 1)[0].split(" ", 2)
    group_nice = out.stdout.split()[-1]
    assert int(changed) >= 1 and int(worker) == 15 and values.strip() == "[10, 15]", out.stdout
    assert group_nice == "10", out.stdout  # the session's scheduler group too (Linux autogroups)
