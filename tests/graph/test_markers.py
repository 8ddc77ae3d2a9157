"""Markers keep their id (and colour) per track, camera and agency, delete what disappeared, carry the
plan's stamp and reach across the scene."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from std_msgs.msg import Header
from visualization_msgs.msg import Marker

from ptz_common.conversions import s_to_stamp
from ptz_common.markers import MarkerIds, PlanMarkers, TrackMarkers
from ptz_core.scenario import load_scenario

TENTATIVE = 0


def _track(tid: str, x: float, status: int = 1) -> SimpleNamespace:
    return SimpleNamespace(id=tid, status=status, position_m=np.array([x, 0.0, 0.9]),
                           covariance=np.diag([0.5, 0.2, 0.1, 1.0, 1.0, 1.0]))


def _by(markers: list[Marker], ns: str, action: int) -> dict[int, Marker]:
    return {m.id: m for m in markers if m.ns == ns and m.action == action}


def test_marker_ids_are_stable_per_key_and_reused_only_after_release():
    ids = MarkerIds()
    a, b = ids.id_of("a"), ids.id_of("b")
    assert (a, b) == (0, 1) and ids.id_of("a") == a
    assert ids.release_missing(["b"]) == [a]
    assert ids.id_of("b") == b and ids.id_of("c") == a


def test_track_markers_keep_id_and_colour_when_the_list_changes():
    tm = TrackMarkers(sigma=1.0)
    h = Header(stamp=s_to_stamp(5.0), frame_id="map")
    first = tm.array(h, [_track("aaaa", 0.0), _track("bbbb", 1.0)], TENTATIVE).markers
    # "aaaa" gone, "bbbb" now first in the list, a new track after it
    second = tm.array(h, [_track("bbbb", 1.5), _track("cccc", 3.0)], TENTATIVE).markers
    ell1, ell2 = _by(first, "track_covariance", Marker.ADD), _by(second, "track_covariance", Marker.ADD)
    b1 = next(m for m in ell1.values() if m.pose.position.x == 1.0)
    b2 = next(m for m in ell2.values() if m.pose.position.x == 1.5)
    assert b1.id == b2.id and b1.color == b2.color
    gone = next(m for m in ell1.values() if m.pose.position.x == 0.0)
    assert set(_by(second, "track_covariance", Marker.DELETE)) == {gone.id}
    assert set(_by(second, "track_id", Marker.DELETE)) == {gone.id}
    assert all(m.header.stamp == h.stamp for m in second)
    text = _by(second, "track_id", Marker.ADD)
    assert {m.text for m in text.values()} == {"bbbb", "cccc"}
    # a 2-sigma ellipsoid along the principal axes: sqrt(0.5), sqrt(0.2), sqrt(0.1) times 2
    assert sorted([b2.scale.x, b2.scale.y, b2.scale.z]) == sorted(2 * np.sqrt([0.5, 0.2, 0.1]))


def test_plan_markers_are_stamped_and_reach_the_far_corner_of_the_scene():
    sc = load_scenario("exercise")
    pm = PlanMarkers(sc.extent_m)
    cam = sc.cameras[0].model
    header = Header(stamp=s_to_stamp(12.0), frame_id="map")
    agency = SimpleNamespace(id="ag7", centroid_m=np.array([1.0, 2.0, 0.9]), diameter_m=4.0)
    out = pm.array(header, [(cam, 0.3, -0.2, 2.0, True)], [agency], lifetime_s=2.0).markers
    fov = _by(out, "fov", Marker.ADD)[0]
    assert fov.header.stamp.sec == 12 and fov.lifetime.sec == 2
    x0, x1, y0, y1 = sc.extent_m
    far = max(np.hypot(x - cam.position_m[0], y - cam.position_m[1]) for x in (x0, x1) for y in (y0, y1))
    tips = np.array([[p.x, p.y, p.z] for p in fov.points[1::4]])  # the four corner points
    depth = (tips - cam.position_m) @ cam.optical_axis_map(0.3, -0.2)
    assert np.allclose(depth, pm.depth_m(cam)) and pm.depth_m(cam) >= far
    # the corners project onto the image corners (the pyramid is the camera's field of view)
    uv, _ = cam.project(tips, 0.3, -0.2, 2.0)
    assert np.allclose(uv, [[0, 0], [cam.width_px, 0], [cam.width_px, cam.height_px], [0, cam.height_px]],
                       atol=1e-6) or cam.has_distortion
    # next cycle without the agency: its disc is deleted
    again = pm.array(header, [(cam, 0.3, -0.2, 2.0, False)], [], lifetime_s=2.0).markers
    assert set(_by(again, "agency", Marker.DELETE)) == {_by(out, "agency", Marker.ADD).popitem()[0]}
    assert _by(again, "fov", Marker.ADD)[0].id == fov.id
