# Parameters of ptz_drivers detection_adapter_node; one per real camera, namespaced by camera id
# (`ptz live` starts them beside the drivers).
/**:
  ros__parameters:
    input_topic: detections_2d    # the detector's vision_msgs/Detection2DArray (relative: the camera's)
    person_class_ids: ["person", "0"]
    min_score: 0.3
    base_noise_px: 1.0
    box_noise_fraction: 0.05
    state_max_lead_s: 0.2
