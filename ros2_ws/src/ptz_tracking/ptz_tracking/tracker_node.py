"""Tracker node: thin ROS adapter around the ROS-free tracker feed (ptz_tracking.feed.TrackerFeed).

Topic names are relative to the node's namespace (the network's, e.g. /a with ``-r __ns:=/a``).
In:  <camera_id>/detections (ptz_msgs/DetectionArray, one per frame, PTZ setting at exposure),
     <camera_id>/camera_info (sensor_msgs/CameraInfo: image size, principal point, distortion),
     <camera_id>/ptz/state (ptz_msgs/PtzState: fallback pose when a frame carries no valid setting),
     gps/<unit_id>/fix (sensor_msgs/NavSatFix, frame_id = unit id, ENU covariance per REP-145);
     all with the ``sensor_qos_reliability`` subscription (best_effort by default: matches best-effort
     sensor-data publishers and reliable ones).
Out: tracks (ptz_msgs/TrackArray, latched) at the grid stamps t_k = k / publish_rate_hz of the node
     clock; tracks/markers (visualization_msgs/MarkerArray: 2-sigma position covariance ellipsoids +
     ids); diagnostics (rejected input by reason, counts).
Cameras: the scenario's (parameter ``scenario``) or the listed ``camera_ids``; with ``discover`` the
node also subscribes to any <id>/detections and gps/<unit>/fix topic of its namespace that appears (a
detection from a camera without a model is rejected as unknown_camera).

Deterministic input order (ptz_tracking.feed.TrackerFeed, which the in-process runner drives too):
detections and GPS fixes are buffered and applied to the core (ptz_tracking.tracker.Tracker) in
(stamp, kind, source, sequence) order, never in arrival order. The TrackArray stamped
t_k (published once the clock reaches t_k) holds the tracks predicted to t_k from every input
stamped <= t_k - input_delay_s. A live run and the replay of its bag on the sim clock therefore give
the same /tracks, provided each input arrives within input_delay_s of its stamp (clock time); a later
one is applied at once through the core's out-of-order replay (within max_lag_s) and counted as
``late_input`` in /diagnostics. With seed >= 0 the track UUIDs come from a generator seeded by the
seed and the stamp of the first input, so they repeat between such runs but not after a restart.

Bounded and honest under faults: an input is judged against the freshest clock (rclpy's executor runs
timers before subscriptions, so the grid timer's drain would otherwise judge fresh input by a /clock
reading as old as the node's last stall, and call it future_stamp); a grid stamp drains at most a
subscription's depth; a frame above max_detections_per_frame is refused before it is converted; input
the middleware lost on the way (message-lost events, sequence gaps of a single publisher) is counted
``lost_in_transport``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.subscription import Subscription
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import CameraInfo, NavSatFix
from visualization_msgs.msg import MarkerArray

from ptz_common.conversions import matrix_to_row_major, ns_to_stamp, s_to_stamp, stamp_to_ns, stamp_to_s
from ptz_common.diagnostics import NodeHealth
from ptz_common.drain import take_queued
from ptz_common.markers import TrackMarkers
from ptz_common.node_main import run_node
from ptz_common.params import declare_params, refuses_unbuildable
from ptz_common.qos import LATCHED_QOS, sensor_qos
from ptz_core.names import strip_namespace
from ptz_core.scenario import load_scenario
from ptz_msgs.msg import DetectionArray, PtzState, Track, TrackArray
from ptz_tracking.feed import KIND_FRAME, KIND_GPS, SequenceGaps, TrackerFeed
from ptz_tracking.measurements import CameraFrame, GpsFix
from ptz_tracking.tracker import STATUS_TENTATIVE, TrackerConfig, TrackEstimate
from ptz_tracking.tracker_config import PARAMS

DEPTH = 50  # detections and fixes queued per subscription; also the most a grid stamp drains of one
# discovered topics, relative to the node's namespace
_DET_TOPIC = re.compile(r"^([A-Za-z0-9_]+)/detections$")
_GPS_TOPIC = re.compile(r"^gps/([A-Za-z0-9_]+)/fix$")


def frame_from_msg(msg: DetectionArray, camera_id: str, fallback_ptz: tuple[float, float, float] | None
                   ) -> CameraFrame:
    """DetectionArray -> CameraFrame (no validation here; the core validates and counts)."""
    n = len(msg.detections)
    uv = np.empty((n, 2))
    cov = np.empty((n, 2, 2))
    gts = []
    for k, d in enumerate(msg.detections):
        uv[k, 0], uv[k, 1] = d.u_px, d.v_px
        cov[k] = np.reshape(np.asarray(d.covariance_px2, dtype=float), (2, 2))
        gts.append(d.ground_truth_id)
    pan, tilt, zoom = msg.ptz.pan_rad, msg.ptz.tilt_rad, msg.ptz.zoom
    if not zoom >= 1.0 and fallback_ptz is not None:  # no setting in the frame: latest ptz/state
        pan, tilt, zoom = fallback_ptz
    return CameraFrame(camera_id, stamp_to_s(msg.header.stamp), float(pan), float(tilt), float(zoom),
                       uv, cov, gts if any(gts) else None, int(msg.frame_index))


def fix_from_msg(msg: NavSatFix, unit_id: str) -> GpsFix:
    """NavSatFix -> GpsFix (position_covariance is ENU, row-major, m^2)."""
    return GpsFix(unit_id, stamp_to_s(msg.header.stamp), float(msg.latitude), float(msg.longitude),
                  float(msg.altitude), np.asarray(msg.position_covariance, dtype=float).reshape(3, 3),
                  int(msg.position_covariance_type), int(msg.status.status))


# why parameter values make no TrackerConfig (e.g. a birth height range upside down), or None
config_problem = refuses_unbuildable(TrackerConfig.from_params)


class TrackerNode(Node):
    """Parameters -> TrackerConfig; messages -> TrackerFeed; timer -> TrackArray + markers.

    A parameter set at run time (every one not read-only in params/tracker.yaml: gates, confirmation,
    deletion, births, publish rate, input delay, ...) takes effect at the next grid stamp.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("tracker", **kwargs)
        self.health = h = NodeHealth(self)
        self.params = p = declare_params(self, PARAMS, h, validate=config_problem, on_change=self._on_params)
        self._params_changed = False
        why = config_problem(p)
        if why is not None:  # values that pass one by one but not together: the configuration's defaults
            h.reject("bad_parameter", f"{why}; tracking with the default configuration")
        cfg = TrackerConfig.from_params(p) if why is None else TrackerConfig()
        scenario, datum = p["scenario"], p["datum"]
        self.sc = None
        if scenario:
            try:
                self.sc = load_scenario(scenario)
            except Exception as exc:  # noqa: BLE001 - a bad scenario must not kill the node
                h.reject("bad_parameter", f"scenario {scenario!r}: {exc}")
        cams = [c.model for c in self.sc.cameras] if self.sc is not None else []
        dat = None
        if len(datum) == 3 and all(math.isfinite(v) for v in datum):
            dat = _datum(datum)
        elif self.sc is not None and self.sc.datum is not None:
            dat = _datum(self.sc.datum)
        rank = {c.camera_id: i for i, c in enumerate(cams)}
        if self.sc is not None:
            rank.update({u.id: i for i, u in enumerate(self.sc.gps_units)})
        self.rate_hz, self.input_delay_s = p["publish_rate_hz"], p["input_delay_s"]
        self.feed = TrackerFeed(cams, cfg, dat, self.rate_hz, self.input_delay_s,
                                seed=p["seed"] if p["seed"] >= 0 else None, source_rank=rank,
                                include_tentative=p["publish_tentative"], health=h)
        self.qos = sensor_qos(p["sensor_qos_reliability"], depth=DEPTH)  # detections and fixes
        self.state_qos = sensor_qos(p["sensor_qos_reliability"], depth=10)  # camera_info and ptz/state
        self._ptz: dict[str, tuple[float, float, float]] = {}
        self._subs: dict[str, Subscription | tuple[Subscription, ...]] = {}
        self.gaps = SequenceGaps()  # lost_in_transport: sequence gaps of single-publisher inputs
        ids = [c for c in p["camera_ids"] if c] or [c.camera_id for c in cams]
        for cid in ids:
            self._subscribe_camera(cid)
        units = [u for u in p["gps_units"] if u] or ([u.id for u in self.sc.gps_units] if self.sc else [])
        for uid in units:
            self._subscribe_gps(uid)
        # transient_local: a subscriber that asks for it (the lockstep planner and world) gets the latest
        # arrays even when it matched after they were sent (t = 0 comes once, while the clock is held)
        self.pub = self.create_publisher(TrackArray, "tracks", LATCHED_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, "tracks/markers", 10)
        self.track_markers = TrackMarkers(self.params["marker_sigma"])
        # a steady (wall) timer reading the node clock: a sim clock that stands still (the world's hold
        # or planning barrier) must still see the grid stamp it stands on published
        self._steady = steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._tick_timer = self.create_timer(min(0.5 / self.rate_hz, 0.02), self._tick, clock=steady)
        # steady clock: topics are found before the first /clock too
        self.create_timer(p["discovery_period_s"], self._graph_changes, clock=steady)
        h.add_provider(self.feed.diagnostics)
        self.get_logger().info(f"tracker: {len(ids)} cameras, {len(units)} GPS units, "
                               f"datum {dat}, publishing at {self.rate_hz} Hz, input delay "
                               f"{self.input_delay_s} s")

    # ------------------------------------------------------------------ parameters
    def _on_params(self, changed: dict[str, Any]) -> None:
        """A successful set: applied before the next grid stamp."""
        self._params_changed = True

    def _apply_params(self) -> None:
        """The current values into the feed (configuration, rate, delay) and the grid timer."""
        self._params_changed = False
        p = self.params
        rate_hz = p["publish_rate_hz"]
        self.feed.reconfigure(TrackerConfig.from_params(p), rate_hz, p["input_delay_s"],
                              p["publish_tentative"])
        self.input_delay_s = p["input_delay_s"]
        if rate_hz != self.rate_hz:
            self.rate_hz = rate_hz
            self.destroy_timer(self._tick_timer)
            self._tick_timer = self.create_timer(min(0.5 / rate_hz, 0.02), self._tick, clock=self._steady)
        self.health.count("reconfigured")

    # ------------------------------------------------------------------ subscriptions
    def _subscribe_camera(self, cid: str) -> None:
        key = "cam:" + cid
        if key in self._subs:
            return
        self._subs[key] = (
            self.create_subscription(DetectionArray, f"{cid}/detections",
                                     functools.partial(self._on_detections, topic_cid=cid), self.qos,
                                     event_callbacks=self._lost_events(key)),
            self.create_subscription(CameraInfo, f"{cid}/camera_info",
                                     functools.partial(self._on_camera_info, cid=cid), self.state_qos),
            self.create_subscription(PtzState, f"{cid}/ptz/state",
                                     functools.partial(self._on_ptz, cid=cid), self.state_qos),
        )

    def _subscribe_gps(self, uid: str) -> None:
        key = "gps:" + uid
        if key not in self._subs:
            on_fix = functools.partial(self._on_fix, topic_uid=uid)
            self._subs[key] = self.create_subscription(NavSatFix, f"gps/{uid}/fix", on_fix, self.qos,
                                                       event_callbacks=self._lost_events(key))

    def _lost_events(self, key: str) -> SubscriptionEventCallbacks:
        return SubscriptionEventCallbacks(message_lost=functools.partial(self._on_lost, key=key))

    def _on_lost(self, info: Any, key: str) -> None:
        """The middleware says messages to this subscription were lost (best effort, or overrun)."""
        for _ in range(max(int(getattr(info, "total_count_change", 1) or 1), 1)):
            self.health.reject("lost_in_transport", f"{key}: lost by the middleware")

    def _graph_changes(self) -> None:
        """Which inputs have a single publisher (their sequence gaps are losses); new topics."""
        for key, subs in self._subs.items():
            sub = subs[0] if isinstance(subs, tuple) else subs
            self.gaps.set_single(key, self.count_publishers(sub.topic_name) == 1)
        if self.params["discover"]:
            self._discover()

    def _discover(self) -> None:
        ns = self.get_namespace()
        for full, types in self.get_topic_names_and_types():
            name = strip_namespace(full, ns)
            if name is None:
                continue
            m = _DET_TOPIC.match(name)
            if m and "ptz_msgs/msg/DetectionArray" in types:
                self._subscribe_camera(m.group(1))
            m = _GPS_TOPIC.match(name)
            if m and "sensor_msgs/msg/NavSatFix" in types:
                self._subscribe_gps(m.group(1))

    # ------------------------------------------------------------------ input
    def _fresh_clock(self) -> None:
        """Apply the newest /clock already queued for rclpy's time source (its own callback) before the
        clock is read: the executor runs timers before subscriptions, so after any stall the grid
        timer's drain would otherwise judge fresh inputs against the clock of before the stall."""
        for sub in self.subscriptions:
            if sub.msg_type is ClockMsg:  # the time source's (use_sim_time)
                for msg, _ in take_queued(sub, 10, self.health, "clock"):
                    sub.callback(msg)

    def _now_s(self) -> float | None:
        self._fresh_clock()
        t = self.get_clock().now().nanoseconds * 1e-9
        return t if t > 0.0 else None  # sim time before the first /clock: no clock check

    def _on_detections(self, msg: DetectionArray, info: Any, topic_cid: str) -> None:
        self.health.count("detection_arrays")
        self._sequence("cam:" + topic_cid, info)
        cid = msg.camera_id or topic_cid
        if cid != topic_cid:
            self.health.reject("camera_id_mismatch", f"{msg.camera_id!r} on {topic_cid}/detections")
            return
        what = f"detections of {cid}"
        if self.feed.refuses_frame_size(len(msg.detections), what):
            return  # before converting it: its work is what the cap bounds
        self._receive(msg, KIND_FRAME, cid, lambda: frame_from_msg(msg, cid, self._ptz.get(cid)),
                      "malformed_detections", what)

    def _sequence(self, key: str, info: Any) -> None:
        """Count the messages a single publisher sent that never reached this subscription."""
        seq = info.get("publication_sequence_number", 0) if isinstance(info, dict) else 0
        for _ in range(self.gaps.missed(key, seq)):
            self.health.reject("lost_in_transport", f"{key}: sequence gap")

    def _on_fix(self, msg: NavSatFix, info: Any, topic_uid: str) -> None:
        self.health.count("gps_fixes")
        self._sequence("gps:" + topic_uid, info)
        uid = msg.header.frame_id or topic_uid
        self._receive(msg, KIND_GPS, uid, lambda: fix_from_msg(msg, uid), "malformed_fix",
                      f"GPS fix of {uid}")

    def _receive(self, msg: DetectionArray | NavSatFix, kind: int, source: str,
                 convert: Callable[[], CameraFrame | GpsFix], malformed: str, what: str) -> None:
        """Convert an input message and hand it to the feed at its stamp; a malformed one is rejected."""
        try:
            item = convert()
        except (ValueError, TypeError) as exc:
            self.health.reject(malformed, f"{source}: {exc}")
            return
        self.feed.receive(stamp_to_ns(msg.header.stamp), kind, source, item, self._now_s(), what)

    def _on_ptz(self, msg: PtzState, cid: str) -> None:
        c = msg.current
        if all(math.isfinite(v) for v in (c.pan_rad, c.tilt_rad, c.zoom)) and c.zoom >= 1.0:
            self._ptz[cid] = (c.pan_rad, c.tilt_rad, c.zoom)

    def _on_camera_info(self, msg: CameraInfo, cid: str) -> None:
        """Take the image size, principal point and plumb_bob distortion of a known camera."""
        cam = self.feed.camera(cid)
        if cam is None:
            return
        try:
            K = np.asarray(msg.k, dtype=float).reshape(3, 3)
            D = np.asarray(msg.d, dtype=float)
            if msg.width <= 0 or msg.height <= 0 or not np.all(np.isfinite(K)) or K[0, 0] <= 0:
                raise ValueError("bad image size or K")
            same = (cam.width_px == msg.width and cam.height_px == msg.height
                    and np.allclose([cam.cx, cam.cy], K[:2, 2])
                    and (D.size == 0 or np.allclose(cam.distortion[: D.size], D[:5])))
            if same:
                return
            base = {f.name: getattr(cam, f.name) for f in dataclasses.fields(cam)}
            base.update(width_px=int(msg.width), height_px=int(msg.height),
                        principal_point_px=K[:2, 2].copy())
            if msg.distortion_model in ("plumb_bob", "rational_polynomial") and D.size >= 5:
                base["distortion"] = D[:5].copy()
            model = type(cam)(**base)
            self.feed.add_camera(model)
            self.health.count("camera_info_updates")
        except (ValueError, TypeError) as exc:
            self.health.reject("bad_camera_info", f"{cid}: {exc}")

    # ------------------------------------------------------------------ output
    def _tick(self) -> None:
        """Publish every grid stamp the clock has reached, each after applying its inputs in order."""
        if self._params_changed:
            self._apply_params()
        self._fresh_clock()
        now_ns = self.get_clock().now().nanoseconds
        if now_ns <= 0:
            return  # sim time before the first /clock
        due = self.feed.stamps_due(now_ns)
        if due:
            self._drain()
        for t_k_ns in due:
            self._publish(t_k_ns, self.feed.output_at(t_k_ns))

    def _drain(self) -> None:
        """Take the detections / fixes already queued in the middleware before a grid stamp is computed
        (the executor may run this timer before the subscriptions that are ready with it): at most a
        queue's depth per subscription, so a flooding source cannot keep the grid from being computed."""
        for key, subs in list(self._subs.items()):
            sub = subs[0] if isinstance(subs, tuple) else subs
            cb = sub.callback
            for msg, info in take_queued(sub, DEPTH, self.health, key):
                self.health.count("drained_before_grid")
                cb(msg, info)

    def _publish(self, t_k_ns: int, tracks: list[TrackEstimate]) -> None:
        out = TrackArray()
        out.header.stamp = ns_to_stamp(t_k_ns)
        out.header.frame_id = "map"
        for t in tracks:
            m = Track()
            m.id = t.id
            m.status = int(t.status)
            m.existence_probability = float(t.existence_probability)
            m.position.x, m.position.y, m.position.z = (float(v) for v in t.position_m)
            m.velocity.x, m.velocity.y, m.velocity.z = (float(v) for v in t.velocity_m_s)
            m.covariance = matrix_to_row_major(t.covariance)
            m.last_update = s_to_stamp(max(t.last_update_s, 0.0))
            m.updated_by = list(t.updated_by)
            m.ground_truth_id = t.ground_truth_id
            out.tracks.append(m)
        self.pub.publish(out)
        self.marker_pub.publish(self.track_markers.array(out.header, tracks, STATUS_TENTATIVE))
        self.health.count("track_arrays")
        self.health.set_value("tracks", len(tracks))


def _datum(values: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    lat, lon, alt = (float(v) for v in values)
    return lat, lon, alt


def main(args: list[str] | None = None) -> int:
    return run_node(TrackerNode, args)


if __name__ == "__main__":
    main()
