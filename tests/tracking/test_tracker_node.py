"""Topic-level tests of tracker_node (acceptance 5, and acceptance 4 through the node)."""

from __future__ import annotations

import itertools
import math
import threading
import time

import numpy as np
import pytest
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.parameter import Parameter
from rclpy.qos import ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, NavSatFix, NavSatStatus
from tracker_inputs import SC, SETTINGS, TRUTH, detection_array, gps_fix

from ptz_core import kalman
from ptz_core.calibration import camera_info_fields
from ptz_msgs.msg import DetectionArray, TrackArray
from ptz_tracking.tracker import STATUS_CONFIRMED, STATUS_TENTATIVE
from ptz_tracking.tracker_node import TrackerNode

pytestmark = pytest.mark.ros

SIGMA_PX = 1.0


def _tracker(ros, **kw):
    over = dict(scenario="exercise", publish_rate_hz=20.0, discover=False)
    over.update(kw)
    node = TrackerNode(context=ros.context,
                       parameter_overrides=[Parameter(k, value=v) for k, v in over.items()])
    return ros.add_node(node)


def _detections(cam_id: str, t_s: float, rng, uv_override=None, camera_id=None) -> DetectionArray:
    return detection_array(cam_id, t_s, rng, SIGMA_PX, uv_override, camera_id)


def _fix(t_s: float, rng, status=NavSatStatus.STATUS_FIX) -> NavSatFix:
    return gps_fix(t_s, TRUTH["alpha"] + 1.0 * rng.standard_normal(3), status=status)


class _Feeder:
    """Publishes every camera's detections at 15 Hz and a GPS fix at 1 Hz, stamped with the clock."""

    def __init__(self, ros, probe, qos=50):
        self.rng = np.random.default_rng(0)
        self.probe = probe
        self.pubs = {c.id: probe.create_publisher(DetectionArray, f"/{c.id}/detections", qos)
                     for c in SC.cameras}
        self.gps = probe.create_publisher(NavSatFix, "/gps/gps_marine1/fix", 10)
        self.k = 0
        self.t_first = None
        self.timer = probe.create_timer(1.0 / 15.0, self.tick)

    def tick(self):
        t = self.probe.get_clock().now().nanoseconds * 1e-9
        self.t_first = self.t_first or t
        for cid, pub in self.pubs.items():
            pub.publish(_detections(cid, t, self.rng))
        if self.k % 15 == 0:
            self.gps.publish(_fix(t, self.rng))
        self.k += 1


def _good_tracks(msgs):
    """Confirmed tracks of the latest array that match the two truths within 3 sigma per axis."""
    if not msgs:
        return {}
    out = {}
    for tr in msgs[-1].tracks:
        if tr.status != STATUS_CONFIRMED:
            continue
        p = np.array([tr.position.x, tr.position.y, tr.position.z])
        sig = np.sqrt(np.diag(np.reshape(tr.covariance, (6, 6)))[:3])
        for gid, x in TRUTH.items():
            if np.all(np.abs(p - x) <= 3.0 * sig) and tr.ground_truth_id == gid:
                out[gid] = tr.id
    return out


def test_confirmed_tracks_within_2s_matching_truth(ros):
    """Detections + GPS into the node give confirmed tracks within 2 s, within 3 sigma."""
    _tracker(ros)
    probe = ros.make_node("probe")
    tracks = ros.collect(probe, TrackArray, "/tracks")
    ros.wait_for_publishers(probe, "/tracks")
    feeder = _Feeder(ros, probe)
    for pub in feeder.pubs.values():
        ros.wait_for_subscribers(pub)
    ros.wait_until(lambda: feeder.t_first is not None, 5.0, "first detections published")
    ros.wait_until(lambda: len(_good_tracks(tracks.messages)) == 2, 2.0,
                   "two confirmed tracks within 3 sigma of the truth, 2 s after the first detections")
    msg = tracks.messages[-1]
    assert msg.header.frame_id == "map"
    assert all(len(t.id) == 36 for t in msg.tracks)
    feeder.timer.cancel()


def test_best_effort_detections_and_camera_info_are_tracked(ros):
    """Issue 14, acceptance 3: publishers with the sensor-data profile (best effort, as camera drivers
    usually offer) are tracked by the default node; a reliable-only subscription (the node's former
    QoS, now sensor_qos_reliability: reliable) matches none of them."""
    strict = TrackerNode(context=ros.context, cli_args=["--ros-args", "-r", "__ns:=/strict"],
                         parameter_overrides=[Parameter("discover", value=False),
                                              Parameter("sensor_qos_reliability", value="reliable")])
    ros.add_node(strict)
    node = _tracker(ros)  # the default: best_effort
    probe = ros.make_node("probe")
    refused = threading.Event()
    events = PublisherEventCallbacks(incompatible_qos=lambda _info: refused.set())
    probe.create_publisher(DetectionArray, "/strict/cam1/detections", qos_profile_sensor_data,
                           event_callbacks=events)
    ros.wait_until(refused.is_set, 10.0, "the reliable subscription refusing a best-effort publisher")
    tracks = ros.collect(probe, TrackArray, "/tracks")
    info_pub = probe.create_publisher(CameraInfo, "/cam1/camera_info", qos_profile_sensor_data)
    f = camera_info_fields(SC.camera("cam1").model, SETTINGS["cam1"][2])
    f["k"][2] += 0.25  # a principal point 0.25 px off the model's: the node takes it (and counts it)
    info = CameraInfo(**f)
    feeder = _Feeder(ros, probe, qos=qos_profile_sensor_data)
    pubs = [info_pub, *feeder.pubs.values()]
    assert all(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for p in pubs)
    for pub in pubs:
        ros.wait_for_subscribers(pub)

    def info_taken():
        info_pub.publish(info)
        return node.health.counters.get("camera_info_updates", 0) >= 1

    ros.wait_until(info_taken, 10.0, "the best-effort camera_info taken by the tracker")
    ros.wait_until(lambda: len(_good_tracks(tracks.messages)) == 2, 10.0,
                   "two confirmed tracks from best-effort detections")
    feeder.timer.cancel()
    assert strict.health.counters.get("detection_arrays", 0) == 0


def test_bad_input_through_the_node_is_rejected_and_harmless(ros):
    """Each bad input is refused with its reason and changes no track: the confirmed tracks afterwards
    are the ones before, predicted to the filter's new time (its clock moves on without input; long
    deletion times keep them)."""
    node = _tracker(ros, discover=True, discovery_period_s=0.2, delete_after_s=600.0,
                    max_position_sigma_m=10000.0, coast_after_s=60.0)
    probe = ros.make_node("probe")
    feeder = _Feeder(ros, probe)
    ros.wait_until(lambda: sum(t.status == STATUS_CONFIRMED for t in node.feed.tracker.tracks()) == 2, 10.0,
                   "two confirmed tracks")
    feeder.timer.cancel()
    # let frames still queued in the subscriptions drain (they would be replayed, changing the state)
    seen = {"n": -1, "t": time.monotonic()}

    def quiet():
        n = node.feed.tracker.stats["frames"] + node.feed.tracker.stats["gps_fixes"]
        if n != seen["n"]:
            seen.update(n=n, t=time.monotonic())
        return time.monotonic() - seen["t"] > 0.5

    ros.wait_until(quiet, 5.0, "no more good input arriving")

    def confirmed() -> tuple[dict[str, int], np.ndarray, np.ndarray, float]:
        tr = node.feed.tracker
        _, x, P, t = tr.state_arrays()
        rows = {m.id: i for i, m in enumerate(tr.state.meta) if m.status != STATUS_TENTATIVE}
        return rows, x, P, t

    rows0, x0, P0, t0 = confirmed()
    rng = np.random.default_rng(5)
    bad_pub = probe.create_publisher(DetectionArray, "/cam9/detections", 10)
    ros.wait_until(lambda: bad_pub.get_subscription_count() >= 1, 5.0, "tracker discovered /cam9/detections")

    def now() -> float:
        return probe.get_clock().now().nanoseconds * 1e-9

    def indefinite(t_s: float) -> DetectionArray:
        msg = _detections("cam4", t_s, rng)
        for d in msg.detections:
            d.covariance_px2 = [1.0, 2.0, 2.0, 1.0]
        return msg

    cases = {
        "nan_pixel": (feeder.pubs["cam1"],
                      lambda: _detections("cam1", now(), rng, uv_override=(math.nan, 10.0))),
        "unknown_camera": (bad_pub, lambda: _detections("cam1", now(), rng, camera_id="cam9")),
        "too_old": (feeder.pubs["cam2"], lambda: _detections("cam2", now() - 10.0, rng)),
        "future_stamp": (feeder.pubs["cam3"], lambda: _detections("cam3", now() + 10.0, rng)),
        "bad_covariance": (feeder.pubs["cam4"], lambda: indefinite(now())),
        "gps_no_fix": (feeder.gps, lambda: _fix(now(), rng, status=NavSatStatus.STATUS_NO_FIX)),
    }
    for kind, (pub, make) in cases.items():
        pub.publish(make())
        ros.wait_until(lambda k=kind: node.health.rejections.get(k, 0) >= 1, 5.0,
                       f"rejection counted: {kind}")
    rows1, x1, P1, t1 = confirmed()
    assert rows1.keys() == rows0.keys() and t1 >= t0
    model = node.feed.tracker.model
    i0, i1 = [rows0[k] for k in rows0], [rows1[k] for k in rows0]
    xp, Pp = kalman.predict(x0[i0], P0[i0], model.F(t1 - t0), model.Q(t1 - t0))
    np.testing.assert_allclose(x1[i1], xp, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(P1[i1], Pp, rtol=1e-9, atol=1e-9)


def test_node_executable_with_config_file_publishes(ros):
    """The installed entry point starts with config/tracker.yaml and publishes /tracks and /diagnostics."""
    from pathlib import Path

    from diagnostic_msgs.msg import DiagnosticArray

    cfg = Path(__file__).resolve().parents[2] / "ros2_ws/src/ptz_tracking/config/tracker.yaml"
    probe = ros.make_node("probe")
    tracks = ros.collect(probe, TrackArray, "/tracks")
    diags = ros.collect(probe, DiagnosticArray, "/diagnostics")
    proc = ros.launch("ptz_tracking", "tracker_node", param_files=[cfg])
    try:
        tracks.wait_for(3, timeout_s=20.0)
        ros.wait_until(lambda: any(s.name.endswith("tracker") for m in diags.messages for s in m.status),
                       10.0, "tracker diagnostics")
        assert proc.alive()
    except BaseException:
        print(proc.output())
        raise


def test_publish_rate_and_gates_set_at_run_time_take_effect_and_the_motion_model_is_read_only(ros):
    """publish_rate_hz set (as an integer, for the double) through the node's set_parameters service:
    /tracks comes on the new grid; a gate set reaches the associator; a read-only parameter and a value
    out of range are refused with the reason and counted."""
    from rcl_interfaces.srv import SetParameters

    from ptz_tracking.tracker_config import chi2_quantile

    node = _tracker(ros, publish_rate_hz=10.0)
    probe = ros.make_node("probe")
    tracks = ros.collect(probe, TrackArray, "/tracks")
    client = probe.create_client(SetParameters, "/tracker/set_parameters")

    def set_params(**values):
        ros.wait_until(client.service_is_ready, 10.0, "the tracker's set_parameters service")
        req = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg()
                                                for k, v in values.items()])
        future = client.call_async(req)
        ros.wait_until(future.done, 10.0, "set_parameters to answer")
        return future.result().results

    def grid_ns(after: int) -> int:
        """The grid period of the /tracks stamps received since message `after` (one lost is no matter:
        every gap is a multiple of it)."""
        stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in tracks.messages[after:]]
        gaps = [b - a for a, b in itertools.pairwise(stamps)]
        assert gaps and all(g % min(gaps) == 0 for g in gaps), gaps
        return min(gaps)

    tracks.wait_for(4, timeout_s=20.0)
    assert grid_ns(0) == 100_000_000
    results = set_params(publish_rate_hz=20, gate_probability=0.99)
    assert all(r.successful for r in results), [r.reason for r in results]
    n = len(tracks.messages)
    tracks.wait_for(n + 6, timeout_s=20.0)
    assert grid_ns(n + 1) == 50_000_000  # the grid goes on at 20 Hz
    assert node.get_parameter("publish_rate_hz").value == 20.0 and node.feed.rate_hz == 20.0
    assert node.feed.tracker.associator.gate2 == pytest.approx(chi2_quantile(2, 0.99))
    (read_only,) = set_params(motion_model="PVA")
    assert not read_only.successful and "read-only" in read_only.reason
    (too_big,) = set_params(gate_probability=1.5)
    assert not too_big.successful and "out of range" in too_big.reason
    assert node.feed.tracker.config.motion_order == "PV" and node.params["gate_probability"] == 0.99
    assert node.health.rejections["refused_parameter"] == 2
