# Parameters of ptz_sim camera_driver_node; one node per camera, namespaced by camera id:
#   ros2_ws/install/ptz_sim/lib/ptz_sim/camera_driver_node --ros-args -r __ns:=/cam1 \
#       --params-file ros2_ws/src/ptz_sim/config/camera_driver.yaml
# The key matches any node name, since scripts/ptz renames each driver (e.g. /cam1/driver) and this
# file is only given to driver processes.
/**:
  ros__parameters:
    scenario: exercise          # must match the world's scenario (camera model and occluders come from it)
    seed: 0                     # detection randomness (mixed with the camera id)
    camera_id: ""               # empty: the node's namespace (/cam1 -> cam1)
    state_rate_hz: 20.0         # ptz/state, joint_states, camera_info (>= 10)
    frame_rate_hz: 0.0          # detections; 0 = the scenario camera's frame_rate_hz
    ground_truth_timeout_s: 1.0 # older ground truth is not used
    autofocus: true             # focus on the person nearest the image centre (2008 Eq. 14 blur on others)
    false_positives_per_frame: -1.0  # negative = the scenario's detection model
    publish_image: false        # rendered view on image (sensor_msgs/Image, bgr8)
    image_rate_hz: 2.0
    image_scale: 0.5
    min_speed_fraction: 0.05    # refuse slew speeds (> 0) below this x the axis's max (0 = max speed)
    max_step_lead_s: 60.0       # refuse plan steps starting / ending further ahead of the clock, s
