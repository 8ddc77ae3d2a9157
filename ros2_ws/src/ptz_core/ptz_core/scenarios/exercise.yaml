# The simulated USMC training exercise of Ilie & Welch 2012, section 6.1.1 (Figures 4 and 5), rebuilt
# from the paper's description (the original site model and GPS tracks are not public):
# a squad of four Marines patrols the street in front of two buildings, crosses the danger zone (the
# alley between the buildings), cordons and searches a civilian in the parking lot, neutralises a
# sniper behind the east container and moves out to secure an area to the east.
# Six PTZ cameras on existing infrastructure: four on the buildings' south walls, two on light poles
# in the parking lot; two shipping containers are the static occluders of the exercise (the buildings
# also occlude). Every participant carries GPS at 1 Hz.
# Frame: local ENU "map" (x east, y north, z up), metres; origin at the datum.
name: exercise
description: "Ilie & Welch 2012 section 6.1.1: 6 cameras, 6 participants, 2 shipping containers, ~170 s"
duration_s: 170.0
extent_m: [-10.0, 90.0, -10.0, 62.0]        # xmin, xmax, ymin, ymax
datum: [40.3494, -74.6051, 30.0]            # lat_deg, lon_deg, alt_m (Princeton, NJ; approximate)

camera_defaults:
  image_size_px: [1280, 720]
  max_hfov_deg: 90.0
  zoom_limits: [1.0, 20.0]
  max_pan_speed_deg_s: 90.0
  max_tilt_speed_deg_s: 60.0
  zoom_speed_per_s: 6.0
  frame_rate_hz: 15.0
  pixel_noise_px: 1.0

cameras:
  # building walls (south faces at y = 40, 6 m up); the mount looks away from the wall (south)
  - {id: cam1, position_m: [5.0, 39.6, 6.0], mount_rpy_deg: [0, 0, -90], pan_limits_deg: [-110, 110], tilt_limits_deg: [-80, 20]}
  - {id: cam2, position_m: [28.0, 39.6, 6.0], mount_rpy_deg: [0, 0, -90], pan_limits_deg: [-110, 110], tilt_limits_deg: [-80, 20]}
  - {id: cam3, position_m: [42.0, 39.6, 6.0], mount_rpy_deg: [0, 0, -90], pan_limits_deg: [-110, 110], tilt_limits_deg: [-80, 20]}
  - {id: cam4, position_m: [66.0, 39.6, 6.0], mount_rpy_deg: [0, 0, -90], pan_limits_deg: [-110, 110], tilt_limits_deg: [-80, 20]}
  # light poles in the parking lot, 8 m up, free to pan all round
  - {id: cam5, position_m: [12.0, 0.0, 8.0], mount_yaw_toward_m: [35.0, 30.0], pan_limits_deg: [-175, 175], tilt_limits_deg: [-90, 20]}
  - {id: cam6, position_m: [72.0, 2.0, 8.0], mount_yaw_toward_m: [40.0, 30.0], pan_limits_deg: [-175, 175], tilt_limits_deg: [-90, 20]}

occluders:
  - {id: building_west, min_m: [0.0, 40.0, 0.0], max_m: [30.0, 56.0, 8.0]}
  - {id: building_east, min_m: [40.0, 40.0, 0.0], max_m: [70.0, 56.0, 8.0]}
  # two 40 ft shipping containers (12.2 x 2.4 x 2.6 m)
  - {id: container1, center_m: [26.0, 20.0], size_m: [12.2, 2.4], height_m: 2.6}
  - {id: container2, center_m: [56.0, 21.0], size_m: [2.4, 12.2], height_m: 2.6}

targets:
  # the squad: patrol east along the street (y ~ 33), run across the danger zone (alley, x 30-40),
  # cordon the civilian at (46, 12), two Marines neutralise the sniper behind the east container, then
  # all move out east to secure the area around (78, 28).
  - id: marine1
    role: marine
    height_m: 1.80
    waypoints: [[0, -6, 33.5], [28, 27, 33.5], [31, 36, 33.5], [36, 42, 30], [52, 46, 15.5], [110, 46, 15.5],
                [117.3, 52, 27.8], [120.5, 58, 28.2], [122, 58.5, 25.5],
                [145, 58.5, 25.5], [160, 70, 30], [170, 78, 32]]   # round the east container's north end
  - id: marine2
    role: marine
    height_m: 1.75
    waypoints: [[2, -6, 32.0], [30, 26, 32.0], [33, 35, 32.0], [38, 41, 28.5], [53, 43, 12], [110, 43, 12],
                [119.8, 58, 13.6], [124, 58.5, 20.0],
                [145, 58.5, 20.0], [160, 70, 27], [170, 78, 28]]   # round the east container's south end
  - id: marine3
    role: marine
    height_m: 1.85
    waypoints: [[4, -6, 34.0], [32, 25, 34.0], [35, 34, 34.0], [40, 40, 31], [54, 49, 12], [120, 49, 12],
                [131, 57.5, 13.5], [150, 66, 26], [170, 80, 25]]   # round the east container's south end
  - id: marine4
    role: marine
    height_m: 1.78
    waypoints: [[6, -6, 32.5], [34, 24, 32.5], [37, 33, 32.5], [42, 38, 30], [55, 46, 8.5], [120, 46, 8.5],
                [132, 56, 12.0], [150, 64, 22], [170, 79, 22]]   # round the east container's south end
  # a civilian walks in from the east, is searched in the lot, then leaves to the south-west
  - id: civilian
    role: civilian
    height_m: 1.70
    waypoints: [[0, 86, 4], [40, 50, 12], [50, 46, 12], [112, 46, 12], [150, 18, -2], [170, 4, -8]]
  # a sniper hiding behind the east container (in its "shadow" for the west cameras), neutralised by
  # marine1/2 and taken along to the secure area
  - id: sniper
    role: sniper
    height_m: 1.75
    waypoints: [[0, 59.5, 23], [146, 59.5, 23], [160, 70, 28.5], [170, 77, 30]]

gps_defaults: {rate_hz: 1.0, noise_std_m: 1.5, vertical_noise_std_m: 3.0, dropout_prob: 0.05}
gps_units:
  - {id: gps_marine1, target_id: marine1}
  - {id: gps_marine2, target_id: marine2}
  - {id: gps_marine3, target_id: marine3}
  - {id: gps_marine4, target_id: marine4}
  - {id: gps_civilian, target_id: civilian}
  - {id: gps_sniper, target_id: sniper}

entry_zones:
  - {id: street_west, center_m: [-6.0, 33.0], radius_m: 4.0}
  - {id: lot_east, center_m: [86.0, 4.0], radius_m: 4.0}
  - {id: alley_north, center_m: [35.0, 58.0], radius_m: 3.0}
