# State of one PTZ camera driver, published at >= 10 Hz.
std_msgs/Header header
string camera_id
PtzSetting current
PtzSetting goal
uint8 MODE_IDLE=0
uint8 MODE_TRANSITIONING=1
uint8 MODE_DWELLING=2
uint8 MODE_FAULT=3
uint8 mode
# Seconds until the goal setting is reached (0 when there).
float64 time_to_goal_s
# End of the current dwell, when dwelling under a plan step (zero otherwise).
builtin_interfaces/Time dwell_end
# Human-readable reason when mode == MODE_FAULT.
string fault_reason
