# The UNC laboratory experiment of Ilie & Welch 2012, section 6.2 (Figures 12-13): a 7.5 m x 9 m room
# with part of a street (south, y < 3.5) and an alley between two buildings (north). The building walls
# were cloth on waist-high posts (Fig. 13): here 2 m boxes, tall enough to hide a person behind them from
# the far side, low enough that the 7 m ceiling cameras see over them (6.5 m walls hid the street from
# the four cameras over the buildings: they detected nobody, docs/tracker.md "Tracking without GPS").
# Eight Axis 233D PTZ cameras on the 7 m ceiling round the room, fixed ones aimed at the centre of the
# tracked area (the taped street and alley, scene_center_m), not the room's. Four Marines patrol the
# street, cross the danger zone at the alley's mouth and cordon (about a metre apart) and search a
# civilian who comes down the alley to join two waiting civilians; then the Marines leave down the street
# the way they came (after the search nobody passes closer than 0.6 m). The OptiTrack positions served as 3D
# "GPS" in the paper: here GPS units with 5 cm noise on the Marines and the first civilian; the two
# waiting civilians are tracked by the cameras alone.
name: lab
description: "Ilie & Welch 2012 section 6.2: 8 ceiling cameras (7 m) over a 7.5 m x 9 m room, 7 participants"
duration_s: 90.0
extent_m: [0.0, 7.5, 0.0, 9.0]
# the tracked area's centre (street 7.5 x 3.5 m and alley 1.5 x 5.5 m, area-weighted): where static aims
scene_center_m: [3.75, 2.83]
datum: [35.9095, -79.0530, 150.0]           # Chapel Hill, NC (approximate)

camera_defaults:
  # Axis 233D: 4CIF images, 35x optical zoom (55.8 deg wide), pan/tilt up to 450 deg/s
  image_size_px: [704, 480]
  max_hfov_deg: 55.8
  zoom_limits: [1.0, 35.0]
  max_pan_speed_deg_s: 450.0
  max_tilt_speed_deg_s: 450.0
  zoom_speed_per_s: 12.0
  tilt_limits_deg: [-90.0, 0.0]
  pan_limits_deg: [-180.0, 180.0]
  frame_rate_hz: 15.0
  pixel_noise_px: 1.0
  # a person detector sees a steep view's head and shoulders (top_width_m), people hide each other as
  # 0.5 m bodies, not as the surrogate's 1 m cubes (ptz_core.measurement.detection.apparent_size_px)
  detection: {min_height_px: 10.0, full_height_px: 30.0, top_width_m: 0.5, occluder_width_m: 0.5}

cameras:
  - {id: cam1, position_m: [0.3, 0.3, 7.0], mount_yaw_toward_m: [3.75, 4.5]}
  - {id: cam2, position_m: [3.75, 0.3, 7.0], mount_yaw_toward_m: [3.75, 4.5]}
  - {id: cam3, position_m: [7.2, 0.3, 7.0], mount_yaw_toward_m: [3.75, 4.5]}
  - {id: cam4, position_m: [7.2, 4.5, 7.0], mount_yaw_toward_m: [3.75, 4.5]}
  - {id: cam5, position_m: [7.2, 8.7, 7.0], mount_yaw_toward_m: [3.75, 4.5]}
  - {id: cam6, position_m: [3.75, 8.7, 7.0], mount_yaw_toward_m: [3.75, 4.5]}
  - {id: cam7, position_m: [0.3, 8.7, 7.0], mount_yaw_toward_m: [3.75, 4.5]}
  - {id: cam8, position_m: [0.3, 4.5, 7.0], mount_yaw_toward_m: [3.75, 4.5]}

occluders:
  # the two building walls along the alley (x 3.0-4.5), from the street's edge to the north wall
  - {id: wall_west, min_m: [2.9, 3.5, 0.0], max_m: [3.0, 9.0, 2.0]}
  - {id: wall_east, min_m: [4.5, 3.5, 0.0], max_m: [4.6, 9.0, 2.0]}
  # the buildings' street-side faces
  - {id: front_west, min_m: [0.0, 3.5, 0.0], max_m: [2.9, 3.6, 2.0]}
  - {id: front_east, min_m: [4.6, 3.5, 0.0], max_m: [7.5, 3.6, 2.0]}

targets:
  - {id: marine1, role: marine, height_m: 1.80, waypoints: [[0, 0.4, 1.6], [12, 2.6, 1.6], [14, 4.9, 1.6], [22, 6.2, 1.0], [60, 6.2, 1.0], [75, 0.4, 0.6]]}
  - {id: marine2, role: marine, height_m: 1.75, waypoints: [[2, 0.4, 2.4], [14, 2.6, 2.4], [16, 4.9, 2.4], [24, 5.4, 3.1], [60, 5.4, 3.1], [77, 0.4, 3.2]]}
  - {id: marine3, role: marine, height_m: 1.85, waypoints: [[4, 0.4, 1.2], [16, 2.6, 1.2], [18, 4.9, 1.2], [26, 6.3, 3.3], [60, 6.3, 3.3], [79, 0.4, 2.4]]}
  - {id: marine4, role: marine, height_m: 1.78, waypoints: [[6, 0.4, 2.0], [18, 2.6, 2.0], [20, 4.9, 2.0], [28, 5.6, 1.4], [60, 5.6, 1.4], [81, 0.4, 2.0]]}
  # the civilian comes down the alley and heads for the two waiting civilians; searched at (6.2, 2.3)
  - {id: civilian1, role: civilian, height_m: 1.70, waypoints: [[0, 3.75, 8.8], [14, 3.75, 3.2], [20, 6.2, 2.3], [62, 6.2, 2.3], [72, 6.4, 1.6], [90, 6.4, 1.6]]}
  - {id: civilian2, role: civilian, height_m: 1.65, waypoints: [[0, 6.8, 2.9], [90, 6.8, 2.9]], leaves_at_end: false}
  - {id: civilian3, role: civilian, height_m: 1.72, waypoints: [[0, 7.1, 1.9], [90, 7.1, 1.9]], leaves_at_end: false}

gps_defaults: {rate_hz: 2.0, noise_std_m: 0.05, vertical_noise_std_m: 0.05, dropout_prob: 0.0}
gps_units:
  - {id: gps_marine1, target_id: marine1}
  - {id: gps_marine2, target_id: marine2}
  - {id: gps_marine3, target_id: marine3}
  - {id: gps_marine4, target_id: marine4}
  - {id: gps_civilian1, target_id: civilian1}

entry_zones:
  - {id: street_west, center_m: [0.4, 1.8], radius_m: 1.0}
  - {id: alley_north, center_m: [3.75, 8.6], radius_m: 0.7}
