# All detections of one camera frame (batched: one message per frame).
# header.stamp = exposure time; header.frame_id = the camera's optical frame (e.g. "cam1_optical").
std_msgs/Header header
string camera_id
# The camera's pan/tilt/zoom at exposure.
PtzSetting ptz
# Image size, px (the intrinsics at this zoom are on the camera's camera_info topic).
uint32 width_px
uint32 height_px
# Sequence number of the frame from this camera (gaps reveal dropped frames).
uint64 frame_index
Detection[] detections
