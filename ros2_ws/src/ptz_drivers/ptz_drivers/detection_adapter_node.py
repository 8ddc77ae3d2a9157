"""Detection adapter, one per camera, namespaced by camera id: a ROS detector's boxes -> the project's
detections (ptz_drivers.detection_adapter).

In: ``input_topic`` (vision_msgs/Detection2DArray; header.stamp = the image's exposure stamp) and
``ptz/state`` (ptz_msgs/PtzState, the camera's driver).  Out: ``detections`` (ptz_msgs/DetectionArray,
stamp = the image's, PTZ at that stamp interpolated from the state history); frames exposed while the
head moved, or without a state around their stamp, are dropped and counted (frames_dropped_moving,
frames_dropped_no_state in diagnostics); boxes left out are counted by reason.
"""

from __future__ import annotations

from typing import Any

from builtin_interfaces.msg import Time
from rclpy.node import Node
from vision_msgs.msg import Detection2D, Detection2DArray, ObjectHypothesisWithPose

from ptz_common.conversions import ptz_setting_msg, stamp_to_s
from ptz_common.driver_messages import camera_node_setup, camera_topic
from ptz_common.node_main import run_node
from ptz_core.scenario import ScenarioError, load_scenario
from ptz_drivers.core.history import StateHistory
from ptz_drivers.detection_adapter import AdapterConfig, Box, adapt_frame
from ptz_msgs.msg import Detection, DetectionArray, PtzState


def boxes_of(msg: Detection2DArray) -> list[Box]:
    """Each Detection2D's box with its best hypothesis (score, class id)."""
    out = []
    for d in msg.detections:
        best = max(d.results, key=lambda r: r.hypothesis.score, default=None)
        score = float(best.hypothesis.score) if best is not None else 1.0
        cls = str(best.hypothesis.class_id) if best is not None else ""
        c = d.bbox.center.position
        out.append(Box(float(c.x), float(c.y), float(d.bbox.size_x), float(d.bbox.size_y), score, cls))
    return out


def box_array(boxes: list[Box], stamp: Time) -> Detection2DArray:
    """Boxes -> the Detection2DArray a detector publishes (one hypothesis each); the inverse of boxes_of."""
    msg = Detection2DArray()
    msg.header.stamp = stamp
    for b in boxes:
        d = Detection2D()
        d.bbox.center.position.x, d.bbox.center.position.y = b.cx_px, b.cy_px
        d.bbox.size_x, d.bbox.size_y = b.w_px, b.h_px
        hyp = ObjectHypothesisWithPose()
        hyp.hypothesis.class_id, hyp.hypothesis.score = b.class_id, b.score
        d.results = [hyp]
        msg.detections.append(d)
    return msg


class DetectionAdapterNode(Node):
    """Thin adapter: parameters, messages <-> adapt_frame, diagnostics."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("detection_adapter", **kwargs)
        self.names, self.health, p = camera_node_setup(self, "ptz_drivers", "detection_adapter")
        h = self.health
        self.camera_id = self.names.camera_id
        self.cfg = AdapterConfig(tuple(c for c in p["person_class_ids"] if c), p["min_score"],
                                 p["base_noise_px"], p["box_noise_fraction"])
        self.history = StateHistory(max_lead_s=p["state_max_lead_s"])
        self.frame_index = 0
        self.size = (0, 0)
        self.optical_frame = f"{self.camera_id}_optical"
        try:
            self.cam = cam = load_scenario(p["scenario"]).camera(self.camera_id).model
            self.size, self.optical_frame = (cam.width_px, cam.height_px), cam.optical_frame
        except (ScenarioError, KeyError, ValueError) as exc:
            self.get_logger().error(f"detection adapter without a camera model: {exc}")
            h.reject("bad_configuration", str(exc))
            h.set_value("fault", str(exc))
            return
        topic = camera_topic(self.names, p["input_topic"])
        self.pub = self.create_publisher(DetectionArray, self.names.camera("detections"), 10)
        self.create_subscription(PtzState, self.names.camera("ptz/state"), self._on_state, 50)
        self.create_subscription(Detection2DArray, topic, self._on_boxes, 10)
        self.get_logger().info(f"camera '{self.camera_id}': {topic} -> {self.names.camera('detections')}")

    def _on_state(self, msg: PtzState) -> None:
        if msg.mode == PtzState.MODE_FAULT:
            return  # no position to trust: frames then find no state and are dropped
        c = msg.current
        if not self.history.add(stamp_to_s(msg.header.stamp), [c.pan_rad, c.tilt_rad, c.zoom],
                                msg.mode == PtzState.MODE_TRANSITIONING):
            self.health.reject("stale_state", "ptz/state stamped before the newest")

    def _on_boxes(self, msg: Detection2DArray) -> None:
        t = stamp_to_s(msg.header.stamp)
        frame = adapt_frame(boxes_of(msg), t, self.history, self.cfg, *self.size)
        for kind, n in frame.counts.items():
            self.health.count(f"boxes_{kind}", n)
        if frame.ptz is None:
            self.health.count(f"frames_dropped_{frame.dropped}")
            return
        out = DetectionArray(camera_id=self.camera_id, width_px=self.size[0], height_px=self.size[1],
                             frame_index=self.frame_index)
        out.header.stamp = msg.header.stamp
        out.header.frame_id = self.optical_frame
        pan, tilt, zoom = (float(v) for v in frame.ptz)
        out.ptz = ptz_setting_msg(pan, tilt, zoom, float(self.cam.hfov_rad(zoom)))
        out.detections = [Detection(u_px=d.u_px, v_px=d.v_px, covariance_px2=list(d.covariance_px2),
                                    height_px=d.height_px, width_px=d.width_px, confidence=d.confidence)
                          for d in frame.detections]
        self.pub.publish(out)
        self.frame_index += 1
        self.health.count("frames_published")
        self.health.count("detections_published", len(out.detections))


def main(args: list[str] | None = None) -> int:
    return run_node(DetectionAdapterNode, args)
