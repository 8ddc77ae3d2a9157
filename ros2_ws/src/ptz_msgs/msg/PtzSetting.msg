# One pan/tilt/zoom setting of a PTZ camera (REP-103).
# pan: rotation about the mount's z (up) axis, positive counter-clockwise seen from above.
# tilt: rotation about the mount's y (left) axis after pan, positive up.
float64 pan_rad
float64 tilt_rad
# Zoom as an x-factor (1 = widest); hfov_rad = max_hfov_rad / zoom.
float64 zoom
# Horizontal field of view at this zoom, radians (given so consumers need no camera model).
float64 hfov_rad
