# Parameters of ptz_drivers detector_node (frames from a file or RTSP URL through a user-supplied ONNX
# person detector -> vision_msgs/Detection2DArray): each declared once, here.
detector:
  camera_id:
    type: string
    read_only: true
    default: ""
    description: Camera id (output topics are the camera's); empty = the node's namespace.
  source:
    type: string
    read_only: true
    default: ""
    description: >-
      Video file path or stream URL opened with cv2.VideoCapture; a stream's login as placeholders
      (rtsp://{user}:{password}@host/path), filled from the camera's credentials, never written here.
  credentials_file:
    type: string
    read_only: true
    default: ""
    description: >-
      Credentials file for the source's {user} / {password} (ptz_drivers.credentials: owner-only);
      empty = the environment (PTZ_<CAMERA_ID>_USER / _PASSWORD, then PTZ_CAMERA_USER / _PASSWORD).
  model:
    type: string
    read_only: true
    default: ""
    description: >-
      ONNX person detector (ptz_drivers.detector: input [1, 3, H, W] RGB in [0, 1]; output rows
      [N, 6] or YOLOv8 [1, 4 + C, N]); none ships: without it the node says what it needs and waits.
  output_topic:
    type: string
    read_only: true
    default: "detections_2d"
    description: The Detection2DArray topic (relative names are the camera's).
  rate_hz:
    type: double
    read_only: true
    default: 10.0
    min: 0.1
    max: 120.0
    description: Frames read and detected per second, Hz.
  loop:
    type: bool
    read_only: true
    default: false
    description: A file source starts again at its end (else the node stops reading, counted).
  score_threshold:
    type: double
    read_only: true
    default: 0.3
    min: 0.0
    max: 1.0
    description: Boxes scored below this are not published.
  iou_threshold:
    type: double
    read_only: true
    default: 0.5
    min: 0.0
    max: 1.0
    description: Non-maximum suppression overlap of raw (YOLOv8-style) outputs.
  input_size:
    type: int
    read_only: true
    default: 640
    min: 32
    max: 4096
    description: Model input size, px, when the model's is dynamic.
  class_ids:
    type: int_array
    read_only: true
    default: [0]
    description: Classes kept (COCO person = 0); [] keeps every class.
