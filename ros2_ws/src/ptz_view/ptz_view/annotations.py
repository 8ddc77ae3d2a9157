"""Per-camera image channels as Foxglove messages, without ROS: detections as ImageAnnotations, camera
calibration from camera_info, the rendered preview as a RawImage, and TF as FrameTransforms.

Inputs are message-like objects with the ROS field names (rclpy or rosbags messages). Detections are
in the camera's full image; drawn over the preview (image_scale x that size) they are scaled by the
preview's width over the detection array's, so the boxes sit on the people in the Image panel.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from foxglove.messages import (
    CameraCalibration,
    CircleAnnotation,
    FrameTransform,
    FrameTransforms,
    ImageAnnotations,
    Point2,
    PointsAnnotation,
    PointsAnnotationType,
    Quaternion,
    RawImage,
    TextAnnotation,
    Vector3,
)

from ptz_core.view_geometry import id_rgb
from ptz_view.scene import color, stamp_ns, timestamp

BOX_RGB = (0.1, 0.9, 0.1)
CLUTTER_RGB = (1.0, 0.6, 0.1)  # a detection with no ground-truth id (false positive, or a real camera)


def _floats(values: Iterable[Any]) -> list[float]:
    return [float(v) for v in values]


def calibration(info: Any) -> CameraCalibration:
    """sensor_msgs/CameraInfo -> CameraCalibration (same frame, size, distortion, K, R, P)."""
    return CameraCalibration(
        timestamp=timestamp(stamp_ns(info.header.stamp)),
        frame_id=str(info.header.frame_id),
        width=int(info.width),
        height=int(info.height),
        distortion_model=str(info.distortion_model),
        D=_floats(info.d),
        K=_floats(info.k),
        R=_floats(info.r),
        P=_floats(info.p),
    )


def raw_image(img: Any) -> RawImage:
    """sensor_msgs/Image -> RawImage (the encodings are ROS's: bgr8, rgb8, mono8 ...)."""
    data = img.data
    payload = data.tobytes() if hasattr(data, "tobytes") else bytes(data)
    return RawImage(
        timestamp=timestamp(stamp_ns(img.header.stamp)),
        frame_id=str(img.header.frame_id),
        width=int(img.width),
        height=int(img.height),
        encoding=str(img.encoding),
        step=int(img.step),
        data=payload,
    )


def detection_annotations(msg: Any, image_width_px: int | None = None) -> ImageAnnotations:
    """A DetectionArray -> ImageAnnotations: per detection its box
    (apparent width x height about the reference point), the point, and 'confidence [truth id]'.

    image_width_px: the width of the image the annotations go over (the preview), None for the
    camera's full image.
    """
    ts = timestamp(stamp_ns(msg.header.stamp))
    full_w = int(msg.width_px)
    s = float(image_width_px) / full_w if image_width_px and full_w > 0 else 1.0
    boxes, circles, texts = [], [], []
    for d in msg.detections:
        u, v = float(d.u_px) * s, float(d.v_px) * s
        w, h = max(float(d.width_px) * s, 2.0), max(float(d.height_px) * s, 2.0)
        gt = str(d.ground_truth_id)
        rgb = id_rgb(gt) if gt else CLUTTER_RGB
        boxes.append(
            PointsAnnotation(
                timestamp=ts,
                type=PointsAnnotationType.LineLoop,
                thickness=2.0,
                outline_color=color(rgb),
                points=[
                    Point2(x=u - w / 2, y=v - h / 2),
                    Point2(x=u + w / 2, y=v - h / 2),
                    Point2(x=u + w / 2, y=v + h / 2),
                    Point2(x=u - w / 2, y=v + h / 2),
                ],
            )
        )
        circles.append(
            CircleAnnotation(
                timestamp=ts,
                position=Point2(x=u, y=v),
                diameter=4.0,
                thickness=1.0,
                fill_color=color(rgb),
                outline_color=color(rgb),
            )
        )
        label = f"{float(d.confidence):.2f}" + (f" {gt}" if gt else "")
        texts.append(
            TextAnnotation(
                timestamp=ts,
                position=Point2(x=u - w / 2, y=v - h / 2 - 2),
                text=label,
                font_size=12.0,
                text_color=color(rgb),
                background_color=color((0, 0, 0), 0.5),
            )
        )
    return ImageAnnotations(circles=circles, points=boxes, texts=texts)


def frame_transforms(msg: Any) -> FrameTransforms:
    """tf2_msgs/TFMessage -> FrameTransforms (the same parent, child, translation, rotation, stamp)."""
    out = []
    for tf in msg.transforms:
        t, q = tf.transform.translation, tf.transform.rotation
        out.append(
            FrameTransform(
                timestamp=timestamp(stamp_ns(tf.header.stamp)),
                parent_frame_id=str(tf.header.frame_id),
                child_frame_id=str(tf.child_frame_id),
                translation=Vector3(x=float(t.x), y=float(t.y), z=float(t.z)),
                rotation=Quaternion(x=float(q.x), y=float(q.y), z=float(q.z), w=float(q.w)),
            )
        )
    return FrameTransforms(transforms=out)
