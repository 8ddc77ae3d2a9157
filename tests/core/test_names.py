"""ptz_core.names: a network's topic names, relative so that a namespace moves the whole network."""

from __future__ import annotations

import pytest

from ptz_core.names import (
    camera_namespace,
    in_namespace,
    move_namespace,
    normalize_namespace,
    strip_namespace,
)


@pytest.mark.parametrize(("namespace", "param", "camera_id", "state", "truth"), [
    ("/cam1", "", "cam1", "ptz/state", "/ground_truth"),           # the orchestrator's driver, root network
    ("/a/cam1", "", "cam1", "ptz/state", "/a/ground_truth"),       # ... in network /a
    ("/a/cam1", "cam1", "cam1", "ptz/state", "/a/ground_truth"),   # parameter and namespace agree
    ("/", "cam2", "cam2", "cam2/ptz/state", "ground_truth"),       # root namespace, camera_id parameter
    ("/a", "cam2", "cam2", "cam2/ptz/state", "ground_truth"),      # network namespace, parameter
    ("/a/x", "cam2", "cam2", "cam2/ptz/state", "ground_truth"),    # a namespace that is not the camera's
    ("/", "", "", "unknown_camera/ptz/state", "ground_truth"),     # nothing names the camera
])
def test_camera_topics_follow_the_namespace(namespace, param, camera_id, state, truth):
    names = camera_namespace(namespace, param)
    assert (names.camera_id, names.camera("ptz/state"), names.network("ground_truth")) == (camera_id, state,
                                                                                         truth)


def test_namespaces_are_normalised_and_bad_ones_refused():
    assert normalize_namespace("a") == normalize_namespace("/a/") == "/a"
    assert normalize_namespace("/a//b/") == "/a/b"
    assert normalize_namespace("") == normalize_namespace("/") == "/"
    for bad in ("1a", "a-b", "a/b c", "a/~"):
        with pytest.raises(ValueError, match="not a ROS name token"):
            normalize_namespace(bad)


def test_names_move_between_namespaces():
    assert in_namespace("/a", "tracks") == "/a/tracks" and in_namespace("/", "tracks") == "/tracks"
    assert strip_namespace("/a/cam1/detections", "/a") == "cam1/detections"
    assert strip_namespace("/ab/tracks", "/a") is None and strip_namespace("/tracks", "/") == "tracks"
    assert move_namespace("/a/cam1/detections", "/a", "/b") == "/b/cam1/detections"
    assert move_namespace("/cam1/detections", "/", "/b") == "/b/cam1/detections"
    assert move_namespace("/b/tracks", "/b", "/") == "/tracks"
    assert move_namespace("/other/tracks", "/a", "/b") == "/other/tracks"  # outside the old one: unchanged
