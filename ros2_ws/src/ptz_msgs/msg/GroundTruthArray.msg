# Simulated ground truth of all targets at one instant (evaluation only).
# header.frame_id = "map".
std_msgs/Header header
TargetState[] targets
