"""The view's JSON channels for Plot and Table panels, without ROS: the planner's figures per cycle,
its per-camera steps over the horizon (a timeline table), the tracker's rejections by reason and the
cameras' frame rates. Each has a JSON schema, so Foxglove offers its fields in the Plot panel's paths.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

from ptz_view.scene import stamp_ns

SEARCH_MODES = {0: "heuristic", 1: "selective", 2: "exhaustive", 255: "none"}
PURPOSES = {0: "capture", 1: "survey", 2: "park"}


def _obj(props: dict[str, Any], title: str) -> dict[str, Any]:
    return {"title": title, "type": "object", "properties": props}


NUM, STR, INT = {"type": "number"}, {"type": "string"}, {"type": "integer"}
COUNTS = {"type": "object", "additionalProperties": {"type": "number"}}
PLANNER_SCHEMA = _obj(
    {
        "t_s": NUM,
        "metric_m": NUM,
        "compute_time_s": NUM,
        "plans_evaluated": INT,
        "search_mode_used": STR,
        "budget_fallback": {"type": "boolean"},
        "agencies": INT,
        "cameras_planned": INT,
        "policy": STR,
    },
    "ptz.PlannerCycle",
)
TIMELINE_SCHEMA = _obj(
    {
        "t_s": NUM,
        "horizon_s": NUM,
        "rows": {
            "type": "array",
            "items": _obj(
                {
                    "camera": STR,
                    "step": INT,
                    "agency": STR,
                    "purpose": STR,
                    "transition_in_s": NUM,
                    "dwell_from_s": NUM,
                    "dwell_to_s": NUM,
                    "pan_deg": NUM,
                    "tilt_deg": NUM,
                    "zoom": NUM,
                },
                "ptz.PlanStepRow",
            ),
        },
    },
    "ptz.PlanTimeline",
)
TRACKER_SCHEMA = _obj(
    {"t_s": NUM, "node": STR, "rejected": COUNTS, "rejected_total": INT, "tracks": INT, "counts": COUNTS},
    "ptz.TrackerHealth",
)
FRAME_RATE_SCHEMA = _obj({"t_s": NUM, "window_s": NUM, "fps": COUNTS}, "ptz.FrameRates")


def planner_cycle(msg: Any) -> dict[str, Any]:
    """A NetworkPlan's figures: metric, cycle compute time, plans evaluated, mode, agencies."""
    return {
        "t_s": stamp_ns(msg.header.stamp) * 1e-9,
        "metric_m": _finite(msg.metric),
        "compute_time_s": _finite(msg.compute_time_s),
        "plans_evaluated": int(msg.plans_evaluated),
        "search_mode_used": SEARCH_MODES.get(int(msg.search_mode_used), str(int(msg.search_mode_used))),
        "budget_fallback": bool(msg.budget_fallback),
        "agencies": len(msg.agencies),
        "cameras_planned": len(msg.plans),
        "policy": str(msg.policy),
    }


def _finite(v: Any) -> float | None:
    f = float(v)
    return f if math.isfinite(f) else None  # JSON has no NaN


def plan_timeline(msg: Any) -> dict[str, Any]:
    """A NetworkPlan's per-camera steps over the horizon as table rows, times in seconds from the plan's
    stamp (transition start, dwell start and end), settings in degrees."""
    t0 = stamp_ns(msg.header.stamp)
    rows = []
    for cp in sorted(msg.plans, key=lambda p: str(p.camera_id)):
        for k, st in enumerate(cp.steps):
            rows.append(
                {
                    "camera": str(cp.camera_id),
                    "step": k,
                    "agency": str(st.agency_id or cp.agency_id),
                    "purpose": PURPOSES.get(int(st.purpose), str(int(st.purpose))),
                    "transition_in_s": round((stamp_ns(st.transition_start) - t0) * 1e-9, 3),
                    "dwell_from_s": round((stamp_ns(st.dwell_start) - t0) * 1e-9, 3),
                    "dwell_to_s": round((stamp_ns(st.dwell_end) - t0) * 1e-9, 3),
                    "pan_deg": round(math.degrees(float(st.setting.pan_rad)), 2),
                    "tilt_deg": round(math.degrees(float(st.setting.tilt_rad)), 2),
                    "zoom": round(float(st.setting.zoom), 3),
                }
            )
    return {"t_s": t0 * 1e-9, "horizon_s": _finite(msg.horizon_s), "rows": rows}


def tracker_health(msg: Any, node_suffix: str = "/tracker") -> list[dict[str, Any]]:
    """The tracker's statuses of a DiagnosticArray: rejections by reason (``rejected.<reason>``, running
    counts), its other counters, and the number of tracks."""
    out = []
    for st in msg.status:
        if not str(st.name).endswith(node_suffix):
            continue
        rejected: dict[str, float] = {}
        counts: dict[str, float] = {}
        tracks = 0
        for kv in st.values:
            key, val = str(kv.key), str(kv.value)
            try:
                num = float(val)
            except ValueError:
                continue
            if key.startswith("rejected."):
                rejected[key[len("rejected.") :]] = num
            elif key.startswith("count."):
                counts[key[len("count.") :]] = num
            elif key == "tracks":
                tracks = int(num)
        out.append(
            {
                "t_s": stamp_ns(msg.header.stamp) * 1e-9,
                "node": str(st.name),
                "rejected": rejected,
                "rejected_total": int(sum(rejected.values())),
                "tracks": tracks,
                "counts": counts,
            }
        )
    return out


class FrameRates:
    """Per camera, detection frames per second over a sliding window of their stamps."""

    def __init__(self, camera_ids: list[str], window_s: float = 2.0) -> None:
        self.window_ns = int(window_s * 1e9)
        self._stamps: dict[str, deque[int]] = {c: deque(maxlen=1000) for c in camera_ids}

    def add(self, camera_id: str, t_ns: int) -> None:
        q = self._stamps.get(camera_id)
        if q is not None:
            q.append(int(t_ns))

    def message(self, t_ns: int) -> dict[str, Any]:
        """{"fps": {camera: frames per second over the window ending at t_ns}}; a camera that sends
        nothing shows 0."""
        lo = int(t_ns) - self.window_ns
        fps = {}
        for cid, q in self._stamps.items():
            while q and q[0] < lo:
                q.popleft()
            fps[cid] = sum(1 for s in q if s <= t_ns) / (self.window_ns * 1e-9)
        return {"t_s": t_ns * 1e-9, "window_s": self.window_ns * 1e-9, "fps": fps}
