# An agency (Ilie & Welch 2012, section 4.2): a cluster of ROIs captured together.
string id
string[] member_track_ids
string[] camera_ids
# Centroid of the members' predicted positions, m, map frame; and the cluster diameter, m.
geometry_msgs/Point centroid
float64 diameter_m
