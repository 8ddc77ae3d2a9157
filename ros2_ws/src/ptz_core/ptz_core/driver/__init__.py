"""The one driver core every PTZ driver (simulated: ptz_sim; real: ptz_drivers) shares, ROS-free: the
plan-step motion timeline of a head (axes) and what a PtzCommand means (commands)."""
