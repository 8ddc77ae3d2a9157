"""Sim -> record -> replay into a fresh tracker gives the live run's tracks.

Both runs go through the orchestrator on the sim clock: `sim --record` (world, drivers, tracker,
a static planner, recorder), then `replay BAG --record` (the bag's detections, GPS, camera states and
infos with the bag's /clock into a fresh tracker, its /tracks recorded). The tracker's deterministic
input order (ptz_tracking.feed) makes the two /tracks streams equal per stamp: same ids in the same
order, positions, velocities and covariances within 1e-6. camera_tf re-creates /tf from the replayed
camera states: the replay plays no recorded /tf, so each transform arrives once and equals the live one.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from bagdata import payloads
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message
from tf2_msgs.msg import TFMessage

from ptz_bag import open_bag
from ptz_msgs.msg import TrackArray
from ptz_testing import REPO_ROOT

SCRIPT = REPO_ROOT / "scripts" / "ptz_network.py"
DURATION_S = 10.0
RATE = 0.5  # sim seconds per wall second: headroom on a loaded 2-core machine


def _messages(bag_dir, topic: str, msg_type) -> list:
    b = open_bag(bag_dir)
    assert not b.problems, b.problems
    ti = [t.index for t in b.topics if t.name == topic]
    assert ti, f"{topic} not in {bag_dir}: {[t.name for t in b.topics]}"
    return [deserialize_message(d, msg_type) for d in payloads(b, topic)]


def _by_stamp(arrays: list[TrackArray]) -> dict[int, TrackArray]:
    out = {}
    for m in arrays:
        ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
        assert ns not in out, f"two TrackArrays stamped {ns}"
        out[ns] = m
    return out


def _late_inputs(bag_dir) -> int:
    """The largest late_input count the tracker reported on /diagnostics during the run."""
    n = 0
    for m in _messages(bag_dir, "/diagnostics", DiagnosticArray):
        for st in m.status:
            if st.name.endswith("tracker"):
                n = max([n, *(int(kv.value) for kv in st.values if kv.key.endswith("late_input"))])
    return n


def _run(ros, args: list[str], timeout_s: float) -> str:
    proc = subprocess.run([sys.executable, str(SCRIPT), *args], env=ros.env, capture_output=True, text=True,
                          timeout=timeout_s)
    out = proc.stdout[-4000:] + proc.stderr[-2000:]
    assert proc.returncode == 0, out
    return out


@pytest.mark.ros
@pytest.mark.slow
def test_replayed_bag_gives_the_live_runs_tracks(ros, tmp_path):
    live_bag, replay_bag = tmp_path / "live", tmp_path / "replayed"
    # the tracker's inputs, its output and its diagnostics (the live run's /tracks are the reference)
    topics = [r"/cam[0-9]+/(detections|camera_info|ptz/state)", r"/gps/.*", "/tracks", "/diagnostics", "/tf",
              "/tf_static"]
    _run(ros, ["sim", "--scenario", "exercise", "--policy", "static", "--rate", str(RATE), "--duration",
               str(DURATION_S), "--record", str(live_bag), "--topics", *topics, "--quiet",
               "--run-dir", str(tmp_path / "run1")], timeout_s=DURATION_S / RATE + 90)
    _run(ros, ["replay", str(live_bag), "--scenario", "exercise", "--rate", str(RATE), "--record",
               str(replay_bag), "--topics", "/tracks", "/diagnostics", "/tf", "/tf_static", "--quiet",
               "--run-dir", str(tmp_path / "run2")], timeout_s=DURATION_S / RATE + 90)
    live = _by_stamp(_messages(live_bag, "/tracks", TrackArray))
    again = _by_stamp(_messages(replay_bag, "/tracks", TrackArray))
    common = sorted(set(live) & set(again))
    # the replay's tracker starts at the bag's first message and stops when the bag ends
    assert len(common) >= 0.9 * len(live) >= 0.9 * DURATION_S * 10, (len(live), len(again), len(common))
    assert sum(len(live[t].tracks) >= 3 for t in common) >= 30, "too few stamps with tracks to compare"
    compared = 0
    for t in common:
        a, b = live[t].tracks, again[t].tracks
        assert [x.id for x in a] == [x.id for x in b], f"track ids differ at stamp {t}"
        for x, y in zip(a, b, strict=True):
            assert x.status == y.status
            pa = [x.position.x, x.position.y, x.position.z, x.velocity.x, x.velocity.y, x.velocity.z]
            pb = [y.position.x, y.position.y, y.position.z, y.velocity.x, y.velocity.y, y.velocity.z]
            np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-6, err_msg=f"{x.id} at {t}")
            np.testing.assert_allclose(x.covariance, y.covariance, rtol=0, atol=1e-6,
                                       err_msg=f"{x.id} at {t}")
            compared += 1
    assert compared >= 100
    # the premise of the equality: no input reached either tracker later than its input delay
    assert _late_inputs(live_bag) == 0 and _late_inputs(replay_bag) == 0
    print(f"{len(common)} common stamps, {compared} track states equal within 1e-6")
    _check_tf(live_bag, replay_bag)


def _check_tf(live_bag, replay_bag) -> None:
    """The replay's /tf is camera_tf's from the replayed states alone: once per state, the live values."""
    def key(m: TFMessage) -> tuple:
        return tuple((t.header.frame_id, t.child_frame_id, t.header.stamp.sec, t.header.stamp.nanosec,
                      t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
                      t.transform.rotation.w) for t in m.transforms)

    live = [key(m) for m in _messages(live_bag, "/tf", TFMessage)]
    again = [key(m) for m in _messages(replay_bag, "/tf", TFMessage)]
    assert len(set(again)) == len(again), "a transform came twice: the replay also played the recorded /tf"
    assert set(again) <= set(live) and len(again) >= 0.9 * len(live), (len(live), len(again))
    assert len(_messages(replay_bag, "/tf_static", TFMessage)) == 1
