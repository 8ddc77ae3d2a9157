# Simulated ground truth of one target (evaluation only).
string id
# Position of the target's reference point (its centre, at half its height), m, map frame.
geometry_msgs/Point position
geometry_msgs/Vector3 velocity
float64 height_m
# Ids of the cameras whose frustum holds the target unoccluded at this instant.
string[] visible_from
