"""Optional person detector, one per camera, namespaced by camera id: frames from a file or RTSP URL
(cv2.VideoCapture) through a user-supplied ONNX model (ptz_drivers.detector, onnxruntime) ->
``detections_2d`` (vision_msgs/Detection2DArray, stamp = when the frame was read: a stream gives no
exposure time), which the detection adapter turns into the project's detections.

No weights ship: without a model (or with one that cannot be used) the node logs what it needs, reports
it in diagnostics (``fault``) and stays up; a source that cannot be opened or ends is said and counted.
"""

from __future__ import annotations

from typing import Any
from urllib.parse import quote

import cv2
from rclpy.node import Node
from vision_msgs.msg import Detection2DArray

from ptz_common.driver_messages import camera_node_setup, camera_topic
from ptz_common.node_main import run_node
from ptz_drivers.credentials import CredentialsError, env_prefix, load_credentials
from ptz_drivers.detection_adapter_node import box_array
from ptz_drivers.detector import DetectorConfig, DetectorError, OnnxDetector


def stream_url(source: str, camera_id: str, credentials_file: str) -> str:
    """The source with ``{user}`` / ``{password}`` filled from the camera's credentials
    (ptz_drivers.credentials), so a stream's password is never a parameter or on the command line."""
    if "{user}" not in source and "{password}" not in source:
        return source
    creds = load_credentials(camera_id, credentials_file)
    if creds is None:
        raise CredentialsError(f"source needs credentials: set {env_prefix(camera_id)}_USER / _PASSWORD "
                               "or credentials_file")
    return source.replace("{user}", quote(creds.user, safe="")).replace("{password}",
                                                                         quote(creds.password, safe=""))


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
        try:
            url = stream_url(src, self.names.camera_id, self.p["credentials_file"])
        except CredentialsError as exc:
            self._fault(str(exc))
            return False
        cap = cv2.VideoCapture(url)
        if not cap.isOpened():
            self._fault(f"cannot open the source {src}")  # the template: never the credentials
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
