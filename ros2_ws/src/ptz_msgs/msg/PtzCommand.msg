# Absolute PTZ command to one camera.
# header.stamp = when the command was issued; header.frame_id = the camera's mount frame.
std_msgs/Header header
string camera_id
PtzSetting goal
# Optional slew speeds; 0 means the axis's maximum speed.
float64 pan_speed_rad_s
float64 tilt_speed_rad_s
float64 zoom_speed_per_s
# The plan step this command belongs to (transition start, dwell start and end).
# A zero transition_start means "now".
PlanStep step
uint32 step_index
