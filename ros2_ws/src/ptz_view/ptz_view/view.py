"""The view of one network as Foxglove channels, without ROS: what comes in, what goes out, and when.

`View` is the one implementation behind the live node (ptz_view.view_node, the channels served by a
Foxglove WebSocket server) and the bag exporter (ptz_view.export, the channels written to an MCAP):
both hand it the network's messages with `offer` and call `render` at the view's rate; the sink is
whatever the foxglove Context it logs to is bound to.

Bounded work per input: `offer` only keeps the latest message per input (a few queues of bounded
length for plans and diagnostics) and counts frames; every conversion happens in `render`, which
converts each input that changed since the previous render once, so the view's cost follows its
rates, not the graph's. Channels are created when their first message is logged, so every advertised
channel carries messages.
"""

from __future__ import annotations

import json
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any

import foxglove
from foxglove import channels as fox_channels

from ptz_view.annotations import calibration, detection_annotations, frame_transforms, raw_image
from ptz_view.scene import SceneBuilder, stamp_ns
from ptz_view.stats import (
    FRAME_RATE_SCHEMA,
    PLANNER_SCHEMA,
    TIMELINE_SCHEMA,
    TRACKER_SCHEMA,
    FrameRates,
    plan_timeline,
    planner_cycle,
    tracker_health,
)


@dataclass(frozen=True)
class Input:
    """One input of the view: its topic relative to the network (``{cam}``/``{unit}`` filled per camera
    or GPS unit), its ROS type, whether it is a sensor stream (subscribed best effort) and the depth of
    its subscription (1: only the latest matters; more where every message is counted)."""

    kind: str
    topic: str
    msgtype: str
    sensor: bool = True
    depth: int = 1


INPUTS = (
    Input("tracks", "tracks", "ptz_msgs/msg/TrackArray", sensor=False),
    Input("plan", "plan", "ptz_msgs/msg/NetworkPlan", sensor=False),
    Input("ground_truth", "ground_truth", "ptz_msgs/msg/GroundTruthArray", sensor=False),
    Input("state", "{cam}/ptz/state", "ptz_msgs/msg/PtzState"),
    Input("camera_info", "{cam}/camera_info", "sensor_msgs/msg/CameraInfo"),
    Input("detections", "{cam}/detections", "ptz_msgs/msg/DetectionArray", depth=10),  # frame rates
    Input("image", "{cam}/preview/image", "sensor_msgs/msg/Image", sensor=False),  # see view_node.input_qos
    Input("preview_info", "{cam}/preview/camera_info", "sensor_msgs/msg/CameraInfo"),
    Input("gps", "gps/{unit}/fix", "sensor_msgs/msg/NavSatFix"),
    Input("tf", "tf", "tf2_msgs/msg/TFMessage", depth=10),  # one camera per message
    Input("tf_static", "tf_static", "tf2_msgs/msg/TFMessage", sensor=False),
    Input("diagnostics", "diagnostics", "diagnostic_msgs/msg/DiagnosticArray", depth=20),  # every node's
)


def input_topics(camera_ids: Sequence[str], gps_units: Sequence[str]) -> list[tuple[Input, str, str]]:
    """(input, key, relative topic) of every input of a network: per camera, per GPS unit, or once
    (key "")."""
    out = []
    for inp in INPUTS:
        if "{cam}" in inp.topic:
            out += [(inp, c, inp.topic.format(cam=c)) for c in camera_ids]
        elif "{unit}" in inp.topic:
            out += [(inp, u, inp.topic.format(unit=u)) for u in gps_units]
        else:
            out.append((inp, "", inp.topic))
    return out


# Foxglove topics of the view (the layout ptz_view/layouts/ptz.json names them)
SCENE_TOPICS = {
    "site": "/scene/site",
    "tracks": "/scene/tracks",
    "cameras": "/scene/cameras",
    "agencies": "/scene/agencies",
    "gps": "/scene/gps",
    "ground_truth": "/scene/ground_truth",
}
TF_TOPIC = "/tf"
STATS_TOPICS = {
    "planner": "/stats/planner",
    "tracker": "/stats/tracker",
    "frame_rates": "/stats/frame_rates",
    "timeline": "/plan/timeline",
}
JSON_SCHEMAS = {
    "planner": PLANNER_SCHEMA,
    "tracker": TRACKER_SCHEMA,
    "frame_rates": FRAME_RATE_SCHEMA,
    "timeline": TIMELINE_SCHEMA,
}


MAX_FRAMES = 1024  # TF frames kept (a publisher inventing frames cannot grow the view without bound)


def camera_topic(camera_id: str, what: str) -> str:
    """A camera's Foxglove topic: image, calibration, preview/calibration or annotations."""
    return f"/{camera_id}/{what}"


class View:
    """The network's messages in, Foxglove messages out on `context`, at most once per input per render."""

    def __init__(
        self,
        builder: SceneBuilder,
        context: foxglove.Context,
        *,
        static_period_s: float = 1.0,
        stats_period_s: float = 1.0,
        frame_window_s: float = 2.0,
        on_reject: Callable[[str, str], None] | None = None,
    ) -> None:
        self.builder = builder
        self.on_reject = on_reject  # (kind, detail) of an input that could not be converted
        self.context = context
        self.camera_ids = list(builder.cameras)
        self.static_period_ns = int(static_period_s * 1e9)
        self.stats_period_ns = int(stats_period_s * 1e9)
        self._latest: dict[str, dict[str, Any]] = {}
        self._dirty: set[tuple[str, str]] = set()
        self._plans: deque[Any] = deque(maxlen=20)
        self._diagnostics: deque[Any] = deque(maxlen=50)
        self._tf: dict[str, Any] = {}  # child frame -> its latest transform (a TransformStamped)
        self._tf_static: dict[str, Any] = {}
        self._tf_dirty = False
        self.frame_rates = FrameRates(self.camera_ids, frame_window_s)
        self._channels: dict[str, Any] = {}
        self._last_static_ns: int | None = None
        self._last_stats_ns: int | None = None
        self.logged: dict[str, int] = {}  # Foxglove topic -> messages logged
        self.rejected: dict[str, int] = {}  # input kind -> messages that did not convert

    # ------------------------------------------------------------------ in
    def offer(self, kind: str, key: str, msg: Any) -> None:
        """A message of input `kind` (key: its camera or GPS unit, "" otherwise). Constant work; a
        message that is not of its kind's shape is rejected (counted, `on_reject`)."""
        try:
            self._offer(kind, key, msg)
        except (AttributeError, TypeError, ValueError) as exc:
            self.rejected[kind] = self.rejected.get(kind, 0) + 1
            if self.on_reject is not None:
                self.on_reject(f"bad_{kind}", repr(exc))

    def _offer(self, kind: str, key: str, msg: Any) -> None:
        if kind == "plan":
            self._plans.append(msg)
        elif kind == "diagnostics":
            self._diagnostics.append(msg)
        elif kind in ("tf", "tf_static"):
            table = self._tf if kind == "tf" else self._tf_static
            for tf in msg.transforms[:64]:
                child = str(tf.child_frame_id)
                if child in table or len(table) < MAX_FRAMES:
                    table[child] = tf
            self._tf_dirty = self._tf_dirty or kind == "tf"
        else:
            if kind == "detections":
                self.frame_rates.add(key, stamp_ns(msg.header.stamp))
            self._latest.setdefault(kind, {})[key] = msg
            self._dirty.add((kind, key))

    # ------------------------------------------------------------------ out
    def _channel(self, topic: str, msg: Any) -> Any:
        ch = self._channels.get(topic)
        if ch is None:
            if isinstance(msg, dict):
                name = next(k for k, t in STATS_TOPICS.items() if t == topic)
                schema = JSON_SCHEMAS[name]
                ch = foxglove.Channel(
                    topic,
                    message_encoding="json",
                    context=self.context,
                    schema=foxglove.Schema(
                        name=str(schema["title"]), encoding="jsonschema", data=json.dumps(schema).encode()
                    ),
                )
            else:
                ch = getattr(fox_channels, f"{type(msg).__name__}Channel")(topic, context=self.context)
            self._channels[topic] = ch
        return ch

    def _log(self, topic: str, make: Callable[[], Any], t_ns: int, kind: str) -> None:
        """Convert (`make`) and log one message; an input that does not convert is rejected by kind."""
        try:
            msg = make()
        except (AttributeError, TypeError, ValueError, IndexError, KeyError, OverflowError) as exc:
            self.rejected[kind] = self.rejected.get(kind, 0) + 1
            if self.on_reject is not None:
                self.on_reject(f"bad_{kind}", repr(exc))
            return
        self._channel(topic, msg).log(msg, log_time=max(int(t_ns), 0))
        self.logged[topic] = self.logged.get(topic, 0) + 1

    def _take(self, kind: str) -> dict[str, Any]:
        """The latest message of each key of `kind` that changed since the last render."""
        latest = self._latest.get(kind, {})
        keys = [k for (kd, k) in self._dirty if kd == kind]
        return {k: latest[k] for k in keys}

    def render(self, t_ns: int, period_ns: int | None = None) -> int:
        """Log everything that changed since the last call (and the static scene every static period),
        stamped `t_ns` (the view's clock: node time live, log time in a bag); the number logged.

        period_ns: the time the static and stats periods are measured on (default `t_ns`); the node
        passes its steady clock, so a late client gets the site while a sim clock is held at 0.
        """
        p_ns = t_ns if period_ns is None else period_ns
        n0 = sum(self.logged.values())
        b = self.builder
        if self._last_static_ns is None or p_ns - self._last_static_ns >= self.static_period_ns:
            self._last_static_ns = p_ns
            self._log(SCENE_TOPICS["site"], lambda: b.site(t_ns), t_ns, "site")
            if self._tf_static:
                static = _Transforms(list(self._tf_static.values()))
                self._log(TF_TOPIC, lambda: frame_transforms(static), t_ns, "tf_static")
        latest = self._latest
        if self._take("tracks"):
            self._log(SCENE_TOPICS["tracks"], lambda: b.tracks(latest["tracks"][""]), t_ns, "tracks")
        if self._take("state"):
            self._log(SCENE_TOPICS["cameras"], lambda: b.cameras_view(t_ns, latest["state"]), t_ns, "state")
        if self._take("gps"):
            self._log(SCENE_TOPICS["gps"], lambda: b.gps(t_ns, latest["gps"]), t_ns, "gps")
        if self._take("ground_truth"):
            self._log(
                SCENE_TOPICS["ground_truth"],
                lambda: b.ground_truth(latest["ground_truth"][""]),
                t_ns,
                "ground_truth",
            )
        self._render_plans(t_ns)
        if self._tf_dirty:
            self._tf_dirty = False
            moving = _Transforms(list(self._tf.values()))
            self._log(TF_TOPIC, lambda: frame_transforms(moving), t_ns, "tf")
        self._render_cameras(t_ns)
        self._render_diagnostics(t_ns)
        if self._last_stats_ns is None or p_ns - self._last_stats_ns >= self.stats_period_ns:
            self._last_stats_ns = p_ns
            self._log(STATS_TOPICS["frame_rates"], lambda: self.frame_rates.message(t_ns), t_ns, "detections")
        self._dirty.clear()
        return sum(self.logged.values()) - n0

    def _render_plans(self, t_ns: int) -> None:
        plans = list(self._plans)
        self._plans.clear()
        for plan in plans:
            self._log(STATS_TOPICS["planner"], partial(planner_cycle, plan), t_ns, "plan")
        if plans:
            last = plans[-1]
            self._log(SCENE_TOPICS["agencies"], lambda: self.builder.agencies(last), t_ns, "plan")
            self._log(STATS_TOPICS["timeline"], lambda: plan_timeline(last), t_ns, "plan")

    def _render_cameras(self, t_ns: int) -> None:
        previews = self._latest.get("preview_info", {})
        for cid, info in self._take("camera_info").items():
            self._log(camera_topic(cid, "calibration"), partial(calibration, info), t_ns, "camera_info")
        for cid, info in self._take("preview_info").items():
            self._log(
                camera_topic(cid, "preview/calibration"), partial(calibration, info), t_ns, "preview_info"
            )
        for cid, img in self._take("image").items():
            self._log(camera_topic(cid, "image"), partial(raw_image, img), t_ns, "image")
        for cid, det in self._take("detections").items():
            width = int(previews[cid].width) if cid in previews else None
            self._log(
                camera_topic(cid, "annotations"),
                partial(detection_annotations, det, width),
                t_ns,
                "detections",
            )

    def _render_diagnostics(self, t_ns: int) -> None:
        rows: dict[str, dict[str, Any]] = {}
        for msg in self._diagnostics:
            try:
                rows.update((r["node"], r) for r in tracker_health(msg))
            except (AttributeError, TypeError, ValueError) as exc:
                self.rejected["diagnostics"] = self.rejected.get("diagnostics", 0) + 1
                if self.on_reject is not None:
                    self.on_reject("bad_diagnostics", repr(exc))
        self._diagnostics.clear()
        for row in rows.values():
            self._log(STATS_TOPICS["tracker"], partial(dict, row), t_ns, "diagnostics")


@dataclass
class _Transforms:
    """A TFMessage-like list of transforms (the latest per child frame)."""

    transforms: list[Any]
