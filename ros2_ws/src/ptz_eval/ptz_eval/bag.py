"""Build a RunLog from a rosbag2 bag recorded from the ROS graph (no ROS needed: rosbags).

Topics read (by message type, so namespaces may vary): ptz_msgs/msg/GroundTruthArray (/ground_truth),
TrackArray (/tracks), NetworkPlan (/plan), PtzState (/<cam>/ptz/state) and DetectionArray
(/<cam>/detections).  Messages are deserialised with rosbags' Jazzy typestore extended with the
ptz_msgs definitions parsed from the package's .msg files.  Times are the messages' header stamps
(the sim clock).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ptz_eval.runlog import RunLog, RunLogBuilder


def _msg_dir() -> Path:
    """The ptz_msgs/msg directory: the source tree next to this package, else the installed share."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "ptz_msgs" / "msg"
        if cand.is_dir():
            return cand
        cand = parent / "src" / "ptz_msgs" / "msg"
        if cand.is_dir():
            return cand
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("ptz_msgs")) / "msg"


def ptz_typestore(msg_dir: Path | None = None):
    """rosbags' Jazzy typestore with every ptz_msgs message type registered."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    msg_dir = msg_dir or _msg_dir()
    types: dict[str, Any] = {}
    for f in sorted(Path(msg_dir).glob("*.msg")):
        types.update(get_types_from_msg(f.read_text(), f"ptz_msgs/msg/{f.stem}"))
    store.register(types)
    return store


def _t(stamp) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def _xyz(p) -> list[float]:
    return [float(p.x), float(p.y), float(p.z)]


TIME_FIELDS = ("gt_t_s", "trk_t_s", "plan_t_s", "cs_t_s", "fr_t_s")


def shift_times(log: RunLog, offset_s: float) -> RunLog:
    """Subtract offset_s from every time of the log (e.g. the sim clock's reading at scenario t = 0)."""
    for k in TIME_FIELDS:
        log.arrays[k] = log.arrays[k] - offset_s
    log.meta["time_offset_s"] = float(log.meta.get("time_offset_s", 0.0)) + float(offset_s)
    return log


def read_bag(path: str | Path, camera_ids: list[str] | None = None, meta: dict | None = None) -> RunLog:
    """Read a bag directory (or single .mcap / .db3) into a RunLog.

    camera_ids: the network's cameras in order (default: from the PtzState / DetectionArray messages,
    sorted).  meta: extra entries (scenario, seed, policy, max_hfov_rad...).
    """
    from rosbags.highlevel import AnyReader

    store = ptz_typestore()
    wanted = {
        "ptz_msgs/msg/GroundTruthArray", "ptz_msgs/msg/TrackArray", "ptz_msgs/msg/NetworkPlan",
        "ptz_msgs/msg/PtzState", "ptz_msgs/msg/DetectionArray",
    }
    msgs: list[tuple[str, Any]] = []
    with AnyReader([Path(path)], default_typestore=store) as reader:
        conns = [c for c in reader.connections if c.msgtype in wanted]
        for conn, _ts, raw in reader.messages(connections=conns):
            msgs.append((conn.msgtype, store.deserialize_cdr(raw, conn.msgtype)))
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
            b.add_plan(t, float(m.metric), int(m.search_mode_used), bool(m.budget_fallback),
                       float(m.compute_time_s), agencies)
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
    if policy and "reported_policy" not in b.meta:
        b.meta["reported_policy"] = policy
    return b.finish()


def read_diagnostics(path: str | Path) -> dict[str, dict[str, str]]:
    """The last value of every /diagnostics key per status name (node) in a bag.

    Every node of the graph reports its counters (``count.*``, ``rejected.*`` and its own values)
    there, so a recorded run can be checked afterwards for late inputs, timeouts or drops.
    """
    from rosbags.highlevel import AnyReader

    store = ptz_typestore()
    out: dict[str, dict[str, str]] = {}
    with AnyReader([Path(path)], default_typestore=store) as reader:
        conns = [c for c in reader.connections if c.msgtype == "diagnostic_msgs/msg/DiagnosticArray"]
        for conn, _ts, raw in reader.messages(connections=conns):
            for status in store.deserialize_cdr(raw, conn.msgtype).status:
                vals = out.setdefault(status.name, {})
                for kv in status.values:
                    vals[kv.key] = kv.value
    return out
