"""ROS-free person detector over a user-supplied ONNX model (onnxruntime): an image -> detector boxes
(ptz_drivers.detection_adapter.Box, image pixels).  No weights ship with the project.

The model takes one float32 tensor [1, 3, H, W] (RGB, values in [0, 1]; H, W from the model, or
``input_size`` when dynamic); the frame is resized to it (no letterbox) and boxes are scaled back.
Two output layouts are read, by shape:
- rows [1, N, 6] (or [N, 6]): x1, y1, x2, y2, score, class, in input pixels (detectors exported with
  their NMS, e.g. YOLO ``export(nms=True)``);
- YOLOv8-style raw [1, 4 + C, N]: cx, cy, w, h, then C class scores; the best class per column, then
  non-maximum suppression (cv2.dnn.NMSBoxes, ``iou_threshold``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ptz_drivers.detection_adapter import Box


class DetectorError(RuntimeError):
    """The model cannot be used (missing file, unreadable, unknown layout): says what is needed."""


NO_MODEL = ("no ONNX model: set the detector's `model` parameter to a person detector exported to ONNX "
            "(input float32 [1, 3, H, W] RGB in [0, 1]; output rows [N, 6] x1 y1 x2 y2 score class, or "
            "YOLOv8 [1, 4 + C, N]); no weights ship with ptz-network")


@dataclass(frozen=True)
class DetectorConfig:
    score_threshold: float = 0.3
    iou_threshold: float = 0.5
    input_size: int = 640  # when the model's input size is dynamic
    class_ids: tuple[int, ...] = (0,)  # kept classes (COCO: 0 = person); empty = all


class OnnxDetector:
    """One ONNX model in an onnxruntime session (CPU)."""

    def __init__(self, model_path: str, cfg: DetectorConfig) -> None:
        if not model_path:
            raise DetectorError(NO_MODEL)
        if not Path(model_path).is_file():
            raise DetectorError(f"ONNX model {model_path} not found ({NO_MODEL.split(': ', 1)[1]})")
        import onnxruntime as ort  # the runtime loads only for a configured detector

        try:
            self.session = ort.InferenceSession(model_path, providers=["CPUExecutionProvider"])
        except Exception as exc:  # noqa: BLE001  (onnxruntime raises its own several kinds)
            raise DetectorError(f"ONNX model {model_path} cannot be loaded: {exc}") from None
        inp = self.session.get_inputs()[0]
        self.input_name = inp.name
        shape = list(inp.shape)
        if len(shape) != 4:
            raise DetectorError(f"ONNX model input must be [1, 3, H, W], got {shape}")
        self.h = shape[2] if isinstance(shape[2], int) else cfg.input_size
        self.w = shape[3] if isinstance(shape[3], int) else cfg.input_size
        self.cfg = cfg

    def detect(self, bgr: np.ndarray) -> list[Box]:
        """Boxes (image pixels) of one BGR frame."""
        ih, iw = bgr.shape[:2]
        rgb = cv2.cvtColor(cv2.resize(bgr, (self.w, self.h)), cv2.COLOR_BGR2RGB)
        x = (rgb.astype(np.float32) / 255.0).transpose(2, 0, 1)[None]
        out: Any = self.session.run(None, {self.input_name: x})[0]
        rows = decode(np.asarray(out, dtype=float), self.cfg)
        sx, sy = iw / self.w, ih / self.h
        boxes = []
        for x1, y1, x2, y2, score, cls in rows:
            w, h = (x2 - x1) * sx, (y2 - y1) * sy
            if w > 0 and h > 0:
                boxes.append(Box((x1 + x2) / 2 * sx, (y1 + y2) / 2 * sy, w, h, float(score), str(int(cls))))
        return boxes


def decode(out: np.ndarray, cfg: DetectorConfig) -> np.ndarray:
    """The model's output -> rows (K, 6) x1, y1, x2, y2, score, class kept (module doc); DetectorError."""
    a = np.squeeze(out, axis=0) if out.ndim == 3 and out.shape[0] == 1 else out
    if a.ndim == 2 and a.shape[1] == 6:
        rows = a
    elif a.ndim == 2 and a.shape[0] >= 5:  # YOLOv8 raw [4 + C, N]
        scores = a[4:]
        cls = np.argmax(scores, axis=0)
        best = scores[cls, np.arange(a.shape[1])]
        cx, cy, w, h = a[:4]
        rows = np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2, best, cls], axis=1)
        keep = rows[:, 4] >= cfg.score_threshold
        rows = rows[keep]
        if len(rows):
            xywh = np.column_stack([rows[:, 0], rows[:, 1], rows[:, 2] - rows[:, 0], rows[:, 3] - rows[:, 1]])
            idx = cv2.dnn.NMSBoxes(xywh.tolist(), rows[:, 4].tolist(), cfg.score_threshold, cfg.iou_threshold)
            rows = rows[np.asarray(idx, dtype=int).reshape(-1)]
    else:
        raise DetectorError(f"unknown ONNX output layout {list(out.shape)} (module ptz_drivers.detector)")
    rows = rows[rows[:, 4] >= cfg.score_threshold]
    if cfg.class_ids:
        rows = rows[np.isin(rows[:, 5].astype(int), cfg.class_ids)]
    return rows
