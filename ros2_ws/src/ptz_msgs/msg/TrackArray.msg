# All tracks at one filter time (one message per tracker cycle).
# header.stamp = the time all tracks are predicted to; header.frame_id = "map".
std_msgs/Header header
Track[] tracks
