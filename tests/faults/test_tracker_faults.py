"""Issue 15, the tracker's faults through its topics: a 10,000-detection frame, implausible input,
all input cut, and a tracker that falls behind its clock."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import NavSatFix
from tracker_inputs import SC, TRUTH, detection_array, gps_fix

from ptz_common.conversions import s_to_stamp
from ptz_msgs.msg import DetectionArray, TrackArray
from ptz_tracking.tracker import STATUS_COASTING, STATUS_CONFIRMED, TrackerConfig
from ptz_tracking.tracker_node import TrackerNode

pytestmark = pytest.mark.ros

CAMS = [c.id for c in SC.cameras]
CFG = TrackerConfig()
RATE_HZ = 20.0
DELAY_S = 0.3
ROOT = Path(__file__).resolve().parents[2]


def _detections(cam_id: str, t_s: float, rng: np.random.Generator, extra: int = 0,
                off_image: bool = False) -> DetectionArray:
    """The two people as cam_id sees them, plus `extra` valid detections spread over the image, or
    one far outside it."""
    w, h = SC.camera(cam_id).model.width_px, SC.camera(cam_id).model.height_px
    uv = [tuple(p) for p in rng.uniform([0.0, 0.0], [w, h], (extra, 2))]
    if off_image:
        uv.append((w + 10.0 * CFG.off_image_margin_px, h / 2.0))
    return detection_array(cam_id, t_s, rng, extra_uv=uv)


def _fix(t_s: float, east_offset_m: float = 0.0) -> NavSatFix:
    return gps_fix(t_s, TRUTH["alpha"] + np.array([east_offset_m, 0.0, 0.0]))


def _confirmed_people(msg: TrackArray | None) -> set[str]:
    """The people of the two truths a confirmed track of msg follows (within 1 m)."""
    out = set()
    for tr in msg.tracks if msg is not None else ():
        p = np.array([tr.position.x, tr.position.y, tr.position.z])
        for gid, x in TRUTH.items():
            if tr.status == STATUS_CONFIRMED and np.linalg.norm(p - x) < 1.0:
                out.add(gid)
    return out


def _diag_value(diags, key: str) -> int:
    """The latest value of key in the tracker's /diagnostics (0 until reported)."""
    for m in reversed(diags.messages):
        for st in m.status:
            if st.name.endswith("tracker"):
                vals = {kv.key: kv.value for kv in st.values}
                return int(vals.get(key, 0))
    return 0


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise AssertionError(f"no VmRSS for {pid}")


class _WallFeeder:
    """Every camera's detections at 15 Hz and a GPS fix at 1 Hz, stamped with the wall clock."""

    def __init__(self, probe):
        self.rng = np.random.default_rng(0)
        self.probe = probe
        self.pubs = {c: probe.create_publisher(DetectionArray, f"/{c}/detections", 50) for c in CAMS}
        self.gps = probe.create_publisher(NavSatFix, "/gps/gps_marine1/fix", 10)
        self.k = 0
        self.timer = probe.create_timer(1.0 / 15.0, self.tick)

    def tick(self):
        t = self.probe.get_clock().now().nanoseconds * 1e-9
        for cid, pub in self.pubs.items():
            pub.publish(_detections(cid, t, self.rng))
        if self.k % 15 == 0:
            self.gps.publish(_fix(t))
        self.k += 1


@pytest.mark.slow
def test_a_10000_detection_frame_is_rejected_and_tracking_of_the_real_people_goes_on(ros):
    """The issue's critical fault: the frame is refused whole (counted), /tracks and /diagnostics go
    on with both people confirmed, and the node's memory stays where it was (it grew to 2.84 GB)."""
    probe = ros.make_node("probe")
    tracks = ros.collect(probe, TrackArray, "/tracks")
    diags = ros.collect(probe, DiagnosticArray, "/diagnostics")
    cfg = ROOT / "ros2_ws/src/ptz_tracking/config/tracker.yaml"
    proc = ros.launch("ptz_tracking", "tracker_node", param_files=[cfg],
                      params={"discover": False, "publish_rate_hz": 10.0,
                              "sensor_qos_reliability": "reliable"})  # a 1 MB frame must arrive
    feeder = _WallFeeder(probe)
    ros.wait_until(lambda: _confirmed_people(tracks.messages[-1] if tracks.messages else None) == set(TRUTH),
                   60.0, "both people confirmed before the flood")
    rss_before = _rss_mb(proc.popen.pid)
    huge = _detections("cam1", probe.get_clock().now().nanoseconds * 1e-9, np.random.default_rng(1),
                       extra=10_000)
    assert len(huge.detections) > 10_000
    feeder.pubs["cam1"].publish(huge)
    ros.wait_until(lambda: _diag_value(diags, "rejected.too_many_detections") >= 1, 30.0,
                   "the 10,000-detection frame rejected in /diagnostics")
    n_tracks, n_diags = len(tracks.messages), len(diags.messages)
    tracks.wait_for(n_tracks + 20, timeout_s=30.0)
    ros.wait_until(lambda: len(diags.messages) >= n_diags + 3, 30.0, "/diagnostics still published")
    assert _confirmed_people(tracks.messages[-1]) == set(TRUTH)
    rss_after = _rss_mb(proc.popen.pid)
    assert rss_after < rss_before + 100.0, (rss_before, rss_after)
    assert proc.alive()
    feeder.timer.cancel()


def _tracker(ros, **kw) -> TrackerNode:
    over = dict(scenario="exercise", publish_rate_hz=RATE_HZ, input_delay_s=DELAY_S, discover=False,
                sensor_qos_reliability="reliable")
    over.update(kw)
    params = [Parameter(k, value=v) for k, v in over.items()]
    node = TrackerNode(context=ros.context, parameter_overrides=params)
    return ros.add_node(node)


def test_off_image_pixels_and_far_gps_fixes_are_rejected_and_counted_in_diagnostics(ros):
    node = _tracker(ros)
    probe = ros.make_node("probe")
    diags = ros.collect(probe, DiagnosticArray, "/diagnostics")
    det = probe.create_publisher(DetectionArray, "/cam1/detections", 10)
    gps = probe.create_publisher(NavSatFix, "/gps/gps_marine1/fix", 10)
    ros.wait_for_subscribers(det)
    ros.wait_for_subscribers(gps)
    now = probe.get_clock().now().nanoseconds * 1e-9
    det.publish(_detections("cam1", now, np.random.default_rng(2), off_image=True))
    gps.publish(_fix(now, east_offset_m=1e7))  # 10,000 km from the datum
    ros.wait_until(lambda: _diag_value(diags, "rejected.off_image") == 1
                   and _diag_value(diags, "rejected.gps_too_far") == 1, 20.0,
                   "off_image and gps_too_far counted in /diagnostics")
    ros.wait_until(lambda: node.feed.tracker.stats["frames"] == 1, 10.0, "the frame's other detections used")
    assert node.feed.tracker.stats["gps_fixes"] == 0


class _SimClock:
    """The test's sim clock: publishes /clock and waits until the tracker's clock reads it."""

    def __init__(self, ros, probe, node: TrackerNode, t0_s: float):
        self.ros, self.node, self.t = ros, node, t0_s
        self.pub = probe.create_publisher(ClockMsg, "/clock", 10)
        ros.wait_for_subscribers(self.pub)

    def publish(self, t_s: float) -> None:
        self.t = t_s
        self.pub.publish(ClockMsg(clock=s_to_stamp(t_s)))

    def step_to(self, t_s: float) -> None:
        self.publish(t_s)
        target = round(t_s * 1e9)
        self.ros.wait_until(lambda: self.node.get_clock().now().nanoseconds >= target, 20.0,
                            f"the tracker's clock at {t_s:.2f} s")


def _people_frames(ros, pubs, node: TrackerNode, t_s: float, rng) -> None:
    """Every camera's frame stamped t_s, waited for until the tracker has taken them all."""
    n0 = node.health.counters.get("detection_arrays", 0)
    for cid, pub in pubs.items():
        pub.publish(_detections(cid, t_s, rng))
    ros.wait_until(lambda: node.health.counters.get("detection_arrays", 0) >= n0 + len(pubs), 20.0,
                   f"the frames stamped {t_s:.2f} s taken")


def test_with_all_input_cut_tracks_coast_and_are_deleted_on_schedule(ros):
    """On the sim clock (published here): two people tracked for 3 s, then no input at all while the
    clock runs: the published tracks turn coasting and then vanish at the grid stamps their silence,
    measured at the input horizon (t_k - input_delay_s), passes coast_after_s and delete_after_s."""
    node = _tracker(ros, use_sim_time=True)
    probe = ros.make_node("probe")
    tracks = ros.collect(probe, TrackArray, "/tracks")
    pubs = {c: probe.create_publisher(DetectionArray, f"/{c}/detections", 50) for c in CAMS}
    for pub in pubs.values():
        ros.wait_for_subscribers(pub)
    clock = _SimClock(ros, probe, node, 100.0)
    rng = np.random.default_rng(3)
    step = 1.0 / RATE_HZ
    t = 100.0
    for k in range(61):  # 3 s of frames at 20 Hz
        t = 100.0 + k * step
        clock.step_to(t)
        _people_frames(ros, pubs, node, t, rng)
    t_last = t
    ros.wait_until(lambda: _confirmed_people(tracks.messages[-1] if tracks.messages else None) == set(TRUTH),
                   20.0, "both people confirmed")
    k = 0
    while not (tracks.messages and tracks.messages[-1].header.stamp.sec > t_last + CFG.delete_after_s + 1.0):
        k += 1
        assert k < 400, "the clock ran 20 s without the tracks going"
        clock.step_to(t_last + k * step)
    coast_at: dict[str, float] = {}
    gone_at = None
    for m in tracks.messages:
        t_k = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        if t_k <= t_last:
            continue
        for tr in m.tracks:
            if tr.status == STATUS_COASTING:
                coast_at.setdefault(tr.id, t_k)
        if not m.tracks and gone_at is None:
            gone_at = t_k
    slack = step + CFG.housekeeping_period_s + 1e-6
    expect_coast = t_last + CFG.coast_after_s + DELAY_S
    expect_gone = t_last + CFG.delete_after_s + DELAY_S
    assert len(coast_at) >= 2 and all(expect_coast <= v <= expect_coast + slack for v in coast_at.values()), \
        (coast_at, expect_coast)
    assert gone_at is not None and expect_gone <= gone_at <= expect_gone + slack, (gone_at, expect_gone)
    assert not node.health.rejections


def test_input_after_a_stall_is_judged_by_a_fresh_clock_never_future_and_late_input_counted_late(ros):
    """The tracker stalls (here: its grid timer held right after it read the clock) while the sim
    clock runs 2 s on and fresh frames arrive. Judged against the clock it read before the stall they
    looked 2 s ahead (future_stamp); against the freshest /clock they are on time. Input that is late
    for the computed grid is then counted late_input, or too_old beyond the window."""
    node = _tracker(ros, use_sim_time=True)
    probe = ros.make_node("probe")
    pubs = {c: probe.create_publisher(DetectionArray, f"/{c}/detections", 50) for c in CAMS}
    for pub in pubs.values():
        ros.wait_for_subscribers(pub)
    clock = _SimClock(ros, probe, node, 100.0)
    rng = np.random.default_rng(4)
    for k in range(11):
        t = 100.0 + k * 0.05
        clock.step_to(t)
        _people_frames(ros, pubs, node, t, rng)
    held, release = threading.Event(), threading.Event()
    stamps_due = node.feed.stamps_due
    arm = {"on": True}

    def stalled(now_ns: int) -> list[int]:
        due = stamps_due(now_ns)
        if due and arm["on"]:
            arm["on"] = False
            held.set()
            release.wait(30.0)
        return due

    node.feed.stamps_due = stalled  # type: ignore[method-assign]
    try:
        clock.publish(100.55)  # the next grid stamp: the timer reads it and stalls
        ros.wait_until(held.is_set, 20.0, "the tracker's grid timer stalled")
        for _ in range(3):
            clock.publish(102.55)
        n0 = node.health.counters.get("detection_arrays", 0)
        for cid, pub in pubs.items():
            pub.publish(_detections(cid, 102.5, rng))
        for pub in pubs.values():
            assert pub.wait_for_all_acked()  # queued at the tracker while it stalls
    finally:
        release.set()
    ros.wait_until(lambda: node.health.counters.get("detection_arrays", 0) >= n0 + len(pubs), 20.0,
                   "the frames sent during the stall taken")
    assert node.health.rejections.get("future_stamp", 0) == 0, node.health.rejections
    clock.step_to(102.65)
    ros.wait_until(lambda: node.feed.horizon_ns is not None and node.feed.horizon_ns >= round(102.35e9), 20.0,
                   "the grid caught up to 102.65 s")
    late0 = node.health.counters.get("late_input", 0)
    pubs["cam1"].publish(_detections("cam1", 102.25, rng))  # before the horizon, within max_lag_s
    pubs["cam2"].publish(_detections("cam2", 100.0, rng))  # 2.65 s behind: beyond the window
    ros.wait_until(lambda: node.health.counters.get("late_input", 0) >= late0 + 1
                   and node.health.rejections.get("too_old", 0) >= 1, 20.0, "late input counted late")
    assert node.health.rejections.get("future_stamp", 0) == 0
    assert node.health.rejections.get("too_old", 0) == 1
