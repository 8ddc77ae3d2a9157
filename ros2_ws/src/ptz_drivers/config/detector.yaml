# Parameters of ptz_drivers detector_node (optional: for users without a ROS detector), one per camera:
#   ./scripts/ptz run ptz_drivers detector_node --ros-args -r __ns:=/cam1 \
#       -p source:=rtsp://192.168.1.20/stream1 -p model:=/path/person.onnx
/**:
  ros__parameters:
    output_topic: detections_2d
    rate_hz: 10.0
    score_threshold: 0.3
    iou_threshold: 0.5
    input_size: 640
    class_ids: [0]
