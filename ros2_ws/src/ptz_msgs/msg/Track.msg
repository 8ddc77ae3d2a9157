# One target track in the local ENU `map` frame (frame given by the TrackArray header).
# Stable unique id (RFC 4122 UUID in canonical text form); never reused.
string id
uint8 STATUS_TENTATIVE=0
uint8 STATUS_CONFIRMED=1
uint8 STATUS_COASTING=2
uint8 status
float64 existence_probability
# Position, m, and velocity, m/s, of the reference point in the map frame.
geometry_msgs/Point position
geometry_msgs/Vector3 velocity
# Full 6x6 covariance of [x, y, z, vx, vy, vz], row-major, m^2, m^2/s, m^2/s^2.
float64[36] covariance
# Time of the last measurement update.
builtin_interfaces/Time last_update
# Ids of the sensors (camera ids, GPS unit ids) that updated this track in its last update cycle.
string[] updated_by
# Evaluation only: majority ground-truth id of the associated detections; empty on a real network.
string ground_truth_id
