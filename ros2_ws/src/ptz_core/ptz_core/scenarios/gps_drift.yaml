# GPS receivers as real ones behave (issue 16): a park where two pole cameras watch the west lawn and
# three people carry consumer receivers for almost seven minutes. Each receiver's altitude wanders by
# tens of metres over minutes (a Gauss-Markov bias, sigma 15 m, 300 s: a real receiver went from +7 m
# to -26 m while its horizontal track stayed good), its horizontal position by half a metre; multipath
# jumps it now and then (2 m horizontally, 6 m vertically, for seconds), it loses the fix in bursts
# (about every 100 s for 6 s) and at random (2 %), and the covariance it reports ignores all of that
# (1 m horizontally, 2.5 m vertically, jittering fix to fix).
# `jogger` and `sitter` stay east of the cameras' lawn: GPS-only people. `walker` crosses the lawn
# (cameras and GPS) and comes back.
# Frame: local ENU "map" (x east, y north, z up), metres; origin at the datum.
name: gps_drift
description: "issue 16: 3 people with consumer GPS whose altitude drifts tens of metres; 2 cameras, 400 s"
duration_s: 400.0
extent_m: [-5.0, 120.0, -5.0, 80.0]
datum: [47.3769, 8.5417, 410.0]           # lat_deg, lon_deg, alt_m (Zurich; approximate)

camera_defaults:
  image_size_px: [1280, 720]
  max_hfov_deg: 80.0
  zoom_limits: [1.0, 20.0]
  max_pan_speed_deg_s: 90.0
  max_tilt_speed_deg_s: 60.0
  zoom_speed_per_s: 6.0
  frame_rate_hz: 15.0
  pixel_noise_px: 1.0
  pan_limits_deg: [-175, 175]
  tilt_limits_deg: [-90, 20]

cameras:
  # light poles at the lawn's corners, 7 m up
  - {id: cam1, position_m: [0.0, 0.0, 7.0], mount_yaw_toward_m: [25.0, 35.0]}
  - {id: cam2, position_m: [0.0, 75.0, 7.0], mount_yaw_toward_m: [25.0, 40.0]}

occluders:
  - {id: kiosk, center_m: [45.0, 40.0], size_m: [4.0, 3.0], height_m: 3.0}

targets:
  # three laps round the east meadow at a jog, east of anything a camera sees well
  - id: jogger
    role: gps_only
    height_m: 1.80
    path: [[65, 10], [110, 10], [110, 70], [65, 70], [65, 10], [110, 10], [110, 70], [65, 70], [65, 10],
           [110, 10], [110, 70], [65, 70], [65, 10]]
    speed_m_s: 1.7
    start_t_s: 0.0
  # on a bench by the east path, getting up twice
  - id: sitter
    role: gps_only
    height_m: 1.70
    path: [[100, 40, 120], [104, 46, 90], [100, 40, 180], [100, 40]]
    speed_m_s: 0.8
    start_t_s: 0.0
  # across the lawn and back: seen by the cameras in the west
  - id: walker
    role: walker
    height_m: 1.75
    path: [[90, 30], [50, 30], [20, 35, 40], [15, 50], [50, 50], [90, 50, 20], [90, 30]]
    speed_m_s: 1.2
    start_t_s: 5.0

gps_defaults:
  rate_hz: 1.0
  noise_std_m: 1.0
  vertical_noise_std_m: 2.0
  dropout_prob: 0.02
  bias_sigma_m: 0.5
  bias_tau_s: 120.0
  vertical_bias_sigma_m: 15.0
  vertical_bias_tau_s: 300.0
  multipath_rate_hz: 0.005
  multipath_std_m: 2.0
  multipath_vertical_std_m: 6.0
  multipath_duration_s: 6.0
  outage_rate_hz: 0.01
  outage_duration_s: 6.0
  reported_noise_std_m: 1.0
  reported_vertical_noise_std_m: 2.5
  reported_std_jitter: 0.3

gps_units:
  - {id: gps_jogger, target_id: jogger}
  - {id: gps_sitter, target_id: sitter}
  - {id: gps_walker, target_id: walker}

entry_zones:
  - {id: east_path, center_m: [90.0, 30.0], radius_m: 5.0}
