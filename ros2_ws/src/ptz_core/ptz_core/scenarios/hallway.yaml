# The dynamic scene of Ilie, Welch & Macenko 2008, section 4.2: four PTZ cameras on the ceiling at the
# corners of a 10 x 6 x 3 m hallway, two people (H1, H2) passing each other in opposite directions.
# The cameras' zoom is limited (the paper's example of a physical limitation). No GPS.
name: hallway
description: "Ilie, Welch & Macenko 2008 section 4.2: 4 corner cameras, two people passing in a hallway"
duration_s: 14.0
extent_m: [0.0, 10.0, 0.0, 6.0]
datum: [35.9095, -79.0530, 150.0]

camera_defaults:
  image_size_px: [640, 480]
  max_hfov_deg: 90.0
  zoom_limits: [1.0, 6.0]
  max_pan_speed_deg_s: 120.0
  max_tilt_speed_deg_s: 90.0
  zoom_speed_per_s: 4.0
  pan_limits_deg: [-180.0, 180.0]
  tilt_limits_deg: [-90.0, 10.0]
  frame_rate_hz: 30.0
  pixel_noise_px: 0.8

cameras:
  - {id: cam1, position_m: [0.2, 0.2, 2.9], mount_yaw_toward_m: [5.0, 3.0]}
  - {id: cam2, position_m: [9.8, 0.2, 2.9], mount_yaw_toward_m: [5.0, 3.0]}
  - {id: cam3, position_m: [9.8, 5.8, 2.9], mount_yaw_toward_m: [5.0, 3.0]}
  - {id: cam4, position_m: [0.2, 5.8, 2.9], mount_yaw_toward_m: [5.0, 3.0]}

occluders: []

targets:
  - {id: H1, role: walker, height_m: 1.80, path: [[0.5, 2.4], [9.5, 2.4]], speed_m_s: 0.8, start_t_s: 1.0}
  - {id: H2, role: walker, height_m: 1.70, path: [[9.5, 3.6], [0.5, 3.6]], speed_m_s: 0.75, start_t_s: 1.0}

gps_units: []

entry_zones:
  - {id: west_end, center_m: [0.5, 3.0], radius_m: 1.0}
  - {id: east_end, center_m: [9.5, 3.0], radius_m: 1.0}
