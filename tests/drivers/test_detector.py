"""Acceptance 3 (issue 18): the detector node runs a tiny ONNX model built here (onnx, onnxruntime) on a
short generated video file and publishes the model's boxes; without a model it says what it needs.

The model's one box has a fixed place (in its 64 x 48 input) and the frame's mean brightness as its
score, so the published score shows the model really ran on the video's frames."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter
from vision_msgs.msg import Detection2DArray

from ptz_drivers.credentials import CredentialsError
from ptz_drivers.detector import NO_MODEL, DetectorConfig, DetectorError, OnnxDetector, decode
from ptz_drivers.detector_node import DetectorNode, stream_url

W_IN, H_IN = 64, 48
BOX_IN = (8.0, 6.0, 24.0, 30.0)  # x1, y1, x2, y2 in model input pixels
GRAY = 0.6  # the video's brightness: the model's score


def tiny_model(path):
    """input [1, 3, 48, 64] -> rows [1, 1, 6]: the fixed box, score = mean(input), class 0."""
    import onnx
    from onnx import TensorProto, helper

    box = helper.make_tensor("box", TensorProto.FLOAT, [1, 1, 4], list(BOX_IN))
    cls = helper.make_tensor("cls", TensorProto.FLOAT, [1, 1, 1], [0.0])
    shape = helper.make_tensor("shape", TensorProto.INT64, [3], [1, 1, 1])
    nodes = [
        helper.make_node("ReduceMean", ["images"], ["mean"], keepdims=0),
        helper.make_node("Reshape", ["mean", "shape"], ["score"]),
        helper.make_node("Concat", ["box", "score", "cls"], ["rows"], axis=2),
    ]
    graph = helper.make_graph(nodes, "tiny", [helper.make_tensor_value_info("images", TensorProto.FLOAT,
                                                                            [1, 3, H_IN, W_IN])],
                              [helper.make_tensor_value_info("rows", TensorProto.FLOAT, [1, 1, 6])],
                              initializer=[box, cls, shape])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, str(path))
    return path


def video(path, n=30, size=(320, 240)):
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, size)
    assert out.isOpened()
    for _ in range(n):
        out.write(np.full((size[1], size[0], 3), int(GRAY * 255), dtype=np.uint8))
    out.release()
    return path


def test_the_model_runs_and_its_boxes_come_back_in_image_pixels(tmp_path):
    det = OnnxDetector(str(tiny_model(tmp_path / "m.onnx")), DetectorConfig())
    boxes = det.detect(np.full((240, 320, 3), int(GRAY * 255), dtype=np.uint8))
    assert len(boxes) == 1
    b = boxes[0]
    sx, sy = 320 / W_IN, 240 / H_IN
    assert (b.cx_px, b.cy_px) == pytest.approx(((8 + 24) / 2 * sx, (6 + 30) / 2 * sy))
    assert (b.w_px, b.h_px) == pytest.approx((16 * sx, 24 * sy))
    assert b.score == pytest.approx(GRAY, abs=0.01) and b.class_id == "0"


def test_yolov8_raw_outputs_are_decoded_with_nms():
    raw = np.zeros((1, 4 + 2, 3))
    raw[0, :4, 0] = [50, 50, 20, 40]
    raw[0, 4, 0] = 0.9
    raw[0, :4, 1] = [51, 50, 20, 40]  # the same person again, less sure: suppressed
    raw[0, 4, 1] = 0.8
    raw[0, :4, 2] = [200, 100, 10, 10]
    raw[0, 5, 2] = 0.95  # class 1: not a person
    rows = decode(raw, DetectorConfig())
    assert rows.shape == (1, 6) and rows[0] == pytest.approx([40, 30, 60, 70, 0.9, 0])


def test_without_a_model_it_says_what_it_needs(tmp_path):
    with pytest.raises(DetectorError, match="no ONNX model"):
        OnnxDetector("", DetectorConfig())
    with pytest.raises(DetectorError, match="not found"):
        OnnxDetector(str(tmp_path / "missing.onnx"), DetectorConfig())
    assert "no weights ship" in NO_MODEL


@pytest.mark.ros
def test_the_node_publishes_the_models_boxes_for_the_video(ros, tmp_path):
    model, clip = tiny_model(tmp_path / "m.onnx"), video(tmp_path / "clip.avi")
    ros.add_node(DetectorNode(context=ros.context, parameter_overrides=[
        Parameter("camera_id", value="cam1"), Parameter("source", value=str(clip)),
        Parameter("model", value=str(model)), Parameter("rate_hz", value=20.0)]))
    probe = ros.make_node("probe")
    got = ros.collect(probe, Detection2DArray, "/cam1/detections_2d")
    got.wait_for(5, timeout_s=30)
    msg = got.messages[-1]
    assert len(msg.detections) == 1
    d = msg.detections[0]
    assert (d.bbox.center.position.x, d.bbox.size_x) == pytest.approx((16 * 5.0, 16 * 5.0))
    assert d.results[0].hypothesis.score == pytest.approx(GRAY, abs=0.02)  # the frames' brightness
    assert d.results[0].hypothesis.class_id == "0"


@pytest.mark.ros
def test_the_node_without_a_model_stays_up_and_reports_it(ros):
    ros.add_node(DetectorNode(context=ros.context,
                              parameter_overrides=[Parameter("camera_id", value="cam1")]))
    probe = ros.make_node("probe")
    diags = ros.collect(probe, DiagnosticArray, "/diagnostics")
    ros.wait_until(lambda: any(kv.key == "fault" and "no ONNX model" in kv.value
                               for arr in list(diags.messages) for s in arr.status for kv in s.values),
                   20, "the detector's fault")


def test_a_streams_login_comes_from_the_credentials_never_the_parameter(monkeypatch):
    src = "rtsp://{user}:{password}@10.0.0.1/stream1"
    monkeypatch.setenv("PTZ_CAM1_USER", "op")
    monkeypatch.setenv("PTZ_CAM1_PASSWORD", "p@ss:w")
    assert stream_url(src, "cam1", "") == "rtsp://op:p%40ss%3Aw@10.0.0.1/stream1"
    assert stream_url("clip.avi", "cam1", "") == "clip.avi"
    monkeypatch.delenv("PTZ_CAM1_USER")
    monkeypatch.delenv("PTZ_CAM1_PASSWORD")
    with pytest.raises(CredentialsError, match="PTZ_CAM1_USER"):
        stream_url(src, "cam1", "")
