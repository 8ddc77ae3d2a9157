"""Optional person detector, one per camera, namespaced by camera id: frames from a file or RTSP URL
(cv2.VideoCapture) through a user-supplied ONNX model (ptz_drivers.detector, onnxruntime) ->
``detections_2d`` (vision_msgs/Detection2DArray, stamp = when the frame was read: a stream gives no
exposure time), which the detection adapter turns into the project's detections.

No weights ship: without a model (or with one that cannot be used) the node logs what it needs, reports
it in diagnostics (``fault``) and stays up; a source that cannot be opened or ends is said and counted.
"""

from __future__ import annotations

from typing import Any

import cv2
from rclpy.node import Node
from vision_msgs.msg import Detection2DArray

from ptz_common.driver_messages import camera_node_setup, camera_topic
from ptz_common.node_main import run_node
from ptz_drivers.detection_adapter_node import box_array
from ptz_drivers.detector import DetectorConfig, DetectorError, OnnxDetector


class DetectorNode(Node):
    """Thin adapter: parameters, a VideoCapture and an OnnxDetector on a timer, diagnostics."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("detector", **kwargs)
        self.names, self.health, p = camera_node_setup(self, "ptz_drivers", "detector")
        self.p = p
        self.detector: OnnxDetector | None = None
        self.capture: cv2.VideoCapture | None = None
        self.frame_id = f"{self.names.camera_id}_optical"
        topic = camera_topic(self.names, p["output_topic"])
        self.pub = self.create_publisher(Detection2DArray, topic, 10)
        try:
            cfg = DetectorConfig(p["score_threshold"], p["iou_threshold"], p["input_size"],
                                 tuple(p["class_ids"]))
            self.detector = OnnxDetector(p["model"], cfg)
        except DetectorError as exc:
            self._fault(str(exc))
            return
        if not self._open():
            return
        self.create_timer(1.0 / p["rate_hz"], self._tick)
        self.get_logger().info(f"detector: {p['source']} through {p['model']} -> {topic}")

    def _fault(self, why: str) -> None:
        self.get_logger().error(f"detector idle: {why}")
        self.health.reject("bad_configuration", why)
        self.health.set_value("fault", why)

    def _open(self) -> bool:
        src = self.p["source"]
        if not src:
            self._fault("no source: set `source` to a video file or an rtsp:// URL")
            return False
        cap = cv2.VideoCapture(src)
        if not cap.isOpened():
            self._fault(f"cannot open the source {src.split('@')[-1]}")  # never a URL's user:password
            return False
        self.capture = cap
        return True

    def _tick(self) -> None:
        assert self.capture is not None and self.detector is not None
        ok, frame = self.capture.read()
        if not ok and self.p["loop"]:
            self.capture.set(cv2.CAP_PROP_POS_FRAMES, 0)
            ok, frame = self.capture.read()
        stamp = self.get_clock().now().to_msg()
        if not ok:
            self.health.reject("source_ended", "no frame from the source (ended or disconnected)")
            return
        try:
            boxes = self.detector.detect(frame)
        except Exception as exc:  # noqa: BLE001  (a model failing on one frame must not end the node)
            self.health.reject("inference_failed", str(exc)[:200])
            return
        msg = box_array(boxes, stamp)
        msg.header.frame_id = self.frame_id
        self.pub.publish(msg)
        self.health.count("frames_detected")
        self.health.count("boxes_published", len(boxes))


def main(args: list[str] | None = None) -> int:
    return run_node(DetectorNode, args)
