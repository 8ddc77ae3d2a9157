# Parameters of ptz_drivers detection_adapter_node (vision_msgs/Detection2DArray + the camera's
# ptz/state -> ptz_msgs/DetectionArray): each declared once, here (ptz_common.params.declare_params).
detection_adapter:
  scenario:
    type: string
    read_only: true
    default: "exercise"
    description: Scenario (network file) name or YAML path; the camera's image size comes from it.
  camera_id:
    type: string
    read_only: true
    default: ""
    description: Camera id in the scenario; empty = the node's namespace.
  input_topic:
    type: string
    read_only: true
    default: "detections_2d"
    description: The detector's vision_msgs/Detection2DArray topic (relative names are the camera's).
  person_class_ids:
    type: string_array
    read_only: true
    default: ["person", "0"]
    description: >-
      Class ids counted as a person (COCO-trained detectors: "person" or "0"); [""] = every class.
  min_score:
    type: double
    read_only: true
    default: 0.3
    min: 0.0
    max: 1.0
    description: Boxes scored below this are dropped (counted low_score).
  base_noise_px:
    type: double
    read_only: true
    default: 1.0
    min: 0.01
    max: 100.0
    description: Pixel standard deviation of a box centre at any size, px.
  box_noise_fraction:
    type: double
    read_only: true
    default: 0.05
    min: 0.0
    max: 1.0
    description: Pixel standard deviation per px of box size (divided by sqrt(score)).
  state_max_lead_s:
    type: double
    read_only: true
    default: 0.2
    min: 0.0
    max: 5.0
    description: >-
      An image stamped up to this much after the newest ptz/state takes that state; later, or
      before the oldest kept state, the frame is dropped (no_state).
