"""Build a RunLog from a rosbag2 bag recorded from the ROS graph (no ROS needed: ptz_bag).

Topics read (by message type, so names may vary): ptz_msgs/msg/GroundTruthArray (ground_truth),
TrackArray (tracks), NetworkPlan (plan), PtzState (<cam>/ptz/state) and DetectionArray
(<cam>/detections), those of one network: the topics inside the namespace given, else inside the one
the bag was recorded in (custom_data 'namespace', which ./scripts/ptz record --namespace stores),
else every topic.  The bag is streamed with ptz_bag's reader and each message deserialised with
ptz_bag.ptz_typestore (rosbags' Jazzy typestore extended with the ptz_msgs definitions).  Times are
the messages' header stamps (the sim clock).
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ptz_bag import Bag, open_bag, ptz_typestore
from ptz_bag.player import recorded_namespace
from ptz_core.names import normalize_namespace, strip_namespace
from ptz_eval.runlog import RunLog, RunLogBuilder

_LOG = logging.getLogger(__name__)  # unconfigured, its warnings go to stderr (logging's last resort)

WANTED_TYPES = frozenset({
    "ptz_msgs/msg/GroundTruthArray", "ptz_msgs/msg/TrackArray", "ptz_msgs/msg/NetworkPlan",
    "ptz_msgs/msg/PtzState", "ptz_msgs/msg/DetectionArray",
})


def network_namespace(bag: Bag, namespace: str | None = None) -> str:
    """The namespace whose topics are read: ``namespace``, else the bag's recorded one, else "/"."""
    return normalize_namespace(namespace) if namespace is not None else recorded_namespace(bag)


def _deserialized(bag: Bag, types: Iterable[str], namespace: str,
                  problems: list[str] | None = None) -> Iterator[tuple[str, Any]]:
    """(type name, message) of every message of the given types on a topic inside ``namespace``,
    streamed in the bag's log-time order; what the bag reader found wrong (truncated file, missing
    messages) goes to `problems`."""
    store = ptz_typestore()
    wanted = set(types)
    ids = [t.index for t in bag.topics if t.type in wanted and strip_namespace(t.name, namespace) is not None]
    for ti, _t_ns, raw in bag.messages(np.flatnonzero(np.isin(bag.topic_index, ids))):
        msgtype = bag.topics[ti].type
        yield msgtype, store.deserialize_cdr(raw, msgtype)
    if problems is not None:
        problems.extend(bag.problems)


def _t(stamp: Any) -> float:  # a deserialised builtin_interfaces/Time
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def _xyz(p: Any) -> list[float]:  # a deserialised geometry_msgs/Point or Vector3
    return [float(p.x), float(p.y), float(p.z)]


TIME_FIELDS = ("gt_t_s", "trk_t_s", "plan_t_s", "cs_t_s", "fr_t_s", "st_transition_start_s",
               "st_dwell_start_s", "st_dwell_end_s")


def shift_times(log: RunLog, offset_s: float) -> RunLog:
    """Subtract offset_s from every time of the log (e.g. the sim clock's reading at scenario t = 0)."""
    for k in TIME_FIELDS:
        log.arrays[k] = log.arrays[k] - offset_s
    log.meta["time_offset_s"] = float(log.meta.get("time_offset_s", 0.0)) + float(offset_s)
    return log


def read_bag(path: str | Path, camera_ids: list[str] | None = None, meta: dict | None = None,
             namespace: str | None = None) -> RunLog:
    """Read a bag directory (or single .mcap / .db3) into a RunLog.

    camera_ids: the network's cameras in order (default: from the PtzState / DetectionArray messages,
    sorted).  meta: extra entries (scenario, seed, policy, max_hfov_rad...).  namespace: the network
    to read (default: the bag's recorded namespace, else every topic).  A damaged bag gives what is
    readable, its problems listed in meta["bag_problems"]; an unfinished one (a killed recorder's) is
    read as recovered, with a warning (meta["bag_warnings"]).
    """
    problems: list[str] = []
    with open_bag(path) as bag:
        warnings = list(bag.warnings)
        for w in warnings:
            _LOG.warning("bag %s: %s", path, w)
        msgs = list(_deserialized(bag, WANTED_TYPES, network_namespace(bag, namespace), problems))
    if camera_ids is None:
        camera_ids = sorted({m.camera_id for k, m in msgs
                             if k in ("ptz_msgs/msg/PtzState", "ptz_msgs/msg/DetectionArray")})
    b = RunLogBuilder(list(camera_ids), meta={"source": "bag", "bag": str(path), **(meta or {})})
    # order by stamp so the log's rows are in time order whatever the recording order
    keyed = []
    for kind, m in msgs:
        keyed.append((_t(m.header.stamp), kind, m))
    keyed.sort(key=lambda x: x[0])
    policy = None
    for t, kind, m in keyed:
        if kind == "ptz_msgs/msg/GroundTruthArray":
            ids = [s.id for s in m.targets]
            pos = np.array([_xyz(s.position) for s in m.targets]).reshape(-1, 3)
            vel = np.array([_xyz(s.velocity) for s in m.targets]).reshape(-1, 3)
            b.add_ground_truth(t, ids, pos, vel, [list(s.visible_from) for s in m.targets])
        elif kind == "ptz_msgs/msg/TrackArray":
            tr = m.tracks
            b.add_tracks(t, [x.id for x in tr], np.array([_xyz(x.position) for x in tr]).reshape(-1, 3),
                         np.array([_xyz(x.velocity) for x in tr]).reshape(-1, 3),
                         np.array([np.asarray(x.covariance, float) for x in tr]).reshape(-1, 6, 6),
                         [int(x.status) for x in tr], [float(x.existence_probability) for x in tr],
                         [x.ground_truth_id for x in tr])
        elif kind == "ptz_msgs/msg/NetworkPlan":
            policy = policy or m.policy
            agencies = [(np.array(_xyz(a.centroid)), float(a.diameter_m), list(a.camera_ids),
                         len(a.member_track_ids)) for a in m.agencies]
            steps = [(cp.camera_id, _t(st.transition_start), _t(st.dwell_start), _t(st.dwell_end),
                      float(st.setting.pan_rad), float(st.setting.tilt_rad), float(st.setting.zoom),
                      int(st.purpose)) for cp in m.plans for st in cp.steps]
            b.add_plan(t, float(m.metric), int(m.search_mode_used), bool(m.budget_fallback),
                       float(m.compute_time_s), agencies, steps)
        elif kind == "ptz_msgs/msg/PtzState":
            c = m.current
            b.add_camera_state(t, m.camera_id, float(c.pan_rad), float(c.tilt_rad), float(c.zoom),
                               float(c.hfov_rad), int(m.mode))
        else:  # DetectionArray
            d = m.detections
            b.add_frame(t, m.camera_id, float(m.ptz.pan_rad), float(m.ptz.tilt_rad), float(m.ptz.zoom),
                        float(m.ptz.hfov_rad), [x.ground_truth_id for x in d],
                        np.array([[x.u_px, x.v_px] for x in d]).reshape(-1, 2),
                        np.array([x.height_px for x in d]), np.array([x.width_px for x in d]))
    if problems:
        b.meta["bag_problems"] = problems
    if warnings:
        b.meta["bag_warnings"] = warnings
    if policy and "reported_policy" not in b.meta:
        b.meta["reported_policy"] = policy
    return b.finish()


def read_diagnostics(path: str | Path, namespace: str | None = None) -> dict[str, dict[str, str]]:
    """The last value of every diagnostics key per status name (node) in a bag.

    Every node of the graph reports its counters (``count.*``, ``rejected.*`` and its own values)
    there, so a recorded run can be checked afterwards for late inputs, timeouts or drops. As
    read_bag, one network's (``namespace``, else the recorded one), its node names relative to that
    namespace ("/a/tracker" recorded in /a -> "/tracker").
    """
    out: dict[str, dict[str, str]] = {}
    with open_bag(path) as bag:
        ns = network_namespace(bag, namespace)
        for _, msg in _deserialized(bag, {"diagnostic_msgs/msg/DiagnosticArray"}, ns):
            for status in msg.status:
                rel = strip_namespace(status.name, ns)
                vals = out.setdefault(status.name if rel is None else "/" + rel, {})
                for kv in status.values:
                    vals[kv.key] = kv.value
    return out
