# A large campus (issue 16): 14 PTZ cameras (7 on building walls, 7 on light poles), 100 people walking
# the campus walkways between seven buildings given as polygon footprints extruded to their roof height
# (an octagonal library, an L-shaped science hall, a U-shaped lecture hall round a courtyard, a rotated
# admin block, two dorms, a trapezoidal cafeteria) and three box occluders (a kiosk, a container, a bus
# shelter). The simulator's scale test: person-on-person and building occlusion on every camera.
# People: routes along the walkway graph (grid avenues at x 5/53/108/166, y 4/78/136 and paths to the
# doors, the courtyard and the quad), laid out once at random (seed 16), 0.9-1.6 m/s, lanes +-1.2 m,
# a quarter of the stops with a pause; ten of them (campus security) carry GPS.
# Frame: local ENU "map" (x east, y north, z up), metres.
name: campus
description: "Large campus: 14 cameras, 100 people, 7 polygon buildings + 3 boxes, 120 s"
duration_s: 120.0
extent_m: [-10.0, 180.0, -10.0, 146.0]        # xmin, xmax, ymin, ymax
datum: [35.9049, -79.0469, 150.0]             # lat_deg, lon_deg, alt_m (approximate)

camera_defaults:
  image_size_px: [1280, 720]
  max_hfov_deg: 90.0
  zoom_limits: [1.0, 20.0]
  max_pan_speed_deg_s: 90.0
  max_tilt_speed_deg_s: 60.0
  zoom_speed_per_s: 6.0
  frame_rate_hz: 15.0
  pixel_noise_px: 1.0
  tilt_limits_deg: [-85, 20]

cameras:
  # on building walls (0.5-1.5 m out from the wall, looking away from it)
  - {id: cam_lib, position_m: [30, 87.2, 9.0], mount_yaw_toward_m: [30, 60], pan_limits_deg: [-110, 110], initial_ptz: {pan_deg: 0, tilt_deg: -16.4, zoom: 1.0}}
  - {id: cam_sci, position_m: [101.5, 88.5, 12.0], mount_yaw_toward_m: [110, 60], pan_limits_deg: [-110, 110], initial_ptz: {pan_deg: 0, tilt_deg: -20.3, zoom: 1.0}}
  - {id: cam_lec_sw, position_m: [114.5, 86.5, 10.0], mount_yaw_toward_m: [100, 60], pan_limits_deg: [-110, 110], initial_ptz: {pan_deg: 0, tilt_deg: -16.6, zoom: 1.0}}
  - {id: cam_lec_court, position_m: [136, 127.5, 8.0], mount_yaw_toward_m: [136, 100], pan_limits_deg: [-110, 110], initial_ptz: {pan_deg: 0, tilt_deg: -14.3, zoom: 1.0}}
  - {id: cam_dorm_a, position_m: [83, 35.5, 12.0], mount_yaw_toward_m: [83, 60], pan_limits_deg: [-110, 110], initial_ptz: {pan_deg: 0, tilt_deg: -24.2, zoom: 1.0}}
  - {id: cam_dorm_b, position_m: [115.5, 31.0, 10.0], mount_yaw_toward_m: [95, 10], pan_limits_deg: [-110, 110], initial_ptz: {pan_deg: 0, tilt_deg: -17.0, zoom: 1.0}}
  - {id: cam_caf, position_m: [90, 68.0, 6.5], mount_yaw_toward_m: [90, 80], pan_limits_deg: [-110, 110], initial_ptz: {pan_deg: 0, tilt_deg: -24.6, zoom: 1.0}}
  # light poles, free to pan all round
  - {id: pole_sw, position_m: [0, 0, 8.0], mount_yaw_toward_m: [60, 60], pan_limits_deg: [-175, 175], initial_ptz: {pan_deg: 0, tilt_deg: -4.7, zoom: 1.0}}
  - {id: pole_se, position_m: [171, 0, 8.0], mount_yaw_toward_m: [110, 60], pan_limits_deg: [-175, 175], initial_ptz: {pan_deg: 0, tilt_deg: -4.7, zoom: 1.0}}
  - {id: pole_nw, position_m: [0, 139, 8.0], mount_yaw_toward_m: [60, 80], pan_limits_deg: [-175, 175], initial_ptz: {pan_deg: 0, tilt_deg: -4.8, zoom: 1.0}}
  - {id: pole_ne, position_m: [171, 139, 8.0], mount_yaw_toward_m: [110, 80], pan_limits_deg: [-175, 175], initial_ptz: {pan_deg: 0, tilt_deg: -4.7, zoom: 1.0}}
  - {id: pole_quad, position_m: [53, 50, 8.0], mount_yaw_toward_m: [80, 78], pan_limits_deg: [-175, 175], initial_ptz: {pan_deg: 0, tilt_deg: -10.2, zoom: 1.0}}
  - {id: pole_plaza, position_m: [136, 78, 8.0], mount_yaw_toward_m: [108, 78], pan_limits_deg: [-175, 175], initial_ptz: {pan_deg: 0, tilt_deg: -14.0, zoom: 1.0}}
  - {id: pole_north, position_m: [53, 136, 7.0], mount_yaw_toward_m: [53, 100], pan_limits_deg: [-175, 175], initial_ptz: {pan_deg: 0, tilt_deg: -9.5, zoom: 1.0}}

occluders:
  # buildings: footprint polygons [x_m, y_m] extruded from the ground to height_m
  - {id: library, height_m: 14.0, footprint_m: [[42.93, 107.36], [35.36, 114.93], [24.64, 114.93], [17.07, 107.36], [17.07, 96.64], [24.64, 89.07], [35.36, 89.07], [42.93, 96.64]]}
  - {id: science_hall, height_m: 16.0, footprint_m: [[60, 90], [100, 90], [100, 102], [76, 102], [76, 125], [60, 125]]}
  - {id: lecture_hall, height_m: 12.0, footprint_m: [[116, 88], [156, 88], [156, 125], [143, 125], [143, 100], [129, 100], [129, 125], [116, 125]]}
  - {id: admin, height_m: 10.0, footprint_m: [[17.07, 27.1], [43.38, 36.68], [38.93, 48.9], [12.62, 39.32]]}
  - {id: dorm_a, height_m: 20.0, footprint_m: [[68, 20], [98, 20], [98, 34], [68, 34]]}
  - {id: dorm_b, height_m: 18.0, footprint_m: [[120, 14], [150, 14], [157, 33], [136, 45], [117, 33]]}
  - {id: cafeteria, height_m: 7.0, footprint_m: [[76, 52], [104, 52], [99, 67], [81, 67]]}
  # boxes
  - {id: kiosk, center_m: [64, 72], size_m: [4, 3], height_m: 3.0}
  - {id: container, center_m: [128, 64], size_m: [12.2, 2.4], height_m: 2.6}
  - {id: bus_shelter, center_m: [150, 74], size_m: [6, 1.8], height_m: 2.8}

targets:
  - {id: p001, height_m: 1.71, start_t_s: 0.0, speed_m_s: 1.2, leaves_at_end: false, path: [[87.64, 84.29], [90.85, 70.91, 11], [87.24, 84.47], [109.1, 79.16], [107.19, 135.75], [165.52, 136.15]]}
  - {id: p002, height_m: 1.55, start_t_s: 0.0, speed_m_s: 1.0, leaves_at_end: false, path: [[108.65, 3.79], [106.98, 30.55], [108.72, 45.16], [83.88, 40.97], [53.29, 45.69], [53.32, 4.36]]}
  - {id: p003, height_m: 1.86, start_t_s: 0.0, speed_m_s: 1.56, leaves_at_end: false, path: [[3.97, 79.17], [5.64, 136.73], [52.64, 135.57], [107.15, 135.28], [108.27, 78.01]]}
  - {id: p004, height_m: 1.89, start_t_s: 0.0, speed_m_s: 1.57, leaves_at_end: false, path: [[52.19, 78.62], [106.98, 77.14], [107.84, 45.1], [83.09, 40.18, 3], [52.52, 47.18, 9], [53.52, 78.31], [107.57, 78.09, 10]]}
  - {id: p005, height_m: 1.79, start_t_s: 0.0, speed_m_s: 1.37, leaves_at_end: false, path: [[137.17, 112.72], [136.59, 129.53], [107.53, 135.58], [52.94, 135.47], [52.94, 78.47], [54.17, 3.58]]}
  - {id: p006, height_m: 1.58, start_t_s: 0.0, speed_m_s: 1.13, leaves_at_end: false, path: [[136.05, 131.04], [135.89, 112.51, 8], [134.86, 130.83], [166.55, 137.09], [107.59, 137.19], [136.49, 129.99]]}
  - {id: p007, height_m: 1.73, start_t_s: 0.0, speed_m_s: 0.94, leaves_at_end: false, path: [[165.85, 78.36], [167, 2.97], [166.91, 50.44], [166.54, 78.03, 8]]}
  - {id: p008, height_m: 1.66, start_t_s: 0.0, speed_m_s: 1.02, leaves_at_end: false, path: [[107.94, 45.76], [107.17, 28.85], [106.99, 3.23], [165.7, 3.17, 11], [165.21, 49.87]]}
  - {id: p009, height_m: 1.68, start_t_s: 0.0, speed_m_s: 1.47, leaves_at_end: false, path: [[165.48, 50.36], [165.42, 76.81, 11], [135.25, 78.36, 3], [107.89, 76.94], [52.14, 77.77], [52.02, 44.89]]}
  - {id: p010, height_m: 1.55, start_t_s: 0.0, speed_m_s: 1.25, leaves_at_end: false, path: [[4.28, 135.01], [52.04, 135.13, 4], [106.96, 134.98], [164.91, 135.99]]}
  - {id: p011, height_m: 1.91, start_t_s: 0.0, speed_m_s: 1.07, leaves_at_end: false, path: [[165.42, 78.95], [166.26, 49.39], [165.25, 4.05], [165.67, 77.95]]}
  - {id: p012, height_m: 1.69, start_t_s: 0.0, speed_m_s: 1.5, leaves_at_end: false, path: [[82.83, 39.25], [51.95, 45], [53.38, 77.54], [30.77, 78.09, 12], [29.73, 84.03], [29.73, 77.58], [52.96, 78.96], [5.44, 79.03], [4.77, 45.05]]}
  - {id: p013, height_m: 1.76, start_t_s: 0.0, speed_m_s: 1.33, leaves_at_end: false, path: [[136.33, 112.41], [136.47, 131.16], [164.89, 136.75], [108.9, 136.85], [136.14, 129.87], [166.13, 136.78], [107.95, 136.76]]}
  - {id: p014, height_m: 1.91, start_t_s: 0.0, speed_m_s: 1.05, leaves_at_end: false, path: [[135.46, 77.8], [167.03, 76.97], [167.05, 135.32], [136.7, 130.56, 10], [108.45, 136.49, 9]]}
  - {id: p015, height_m: 1.87, start_t_s: 0.0, speed_m_s: 0.92, leaves_at_end: false, path: [[136.13, 77.21], [108.68, 78.62, 10], [166.71, 77.41], [166.33, 50.12]]}
  - {id: p016, height_m: 1.63, start_t_s: 0.0, speed_m_s: 1.08, leaves_at_end: false, path: [[30.12, 84.84], [29.07, 79.14], [52.25, 78.14], [87.33, 82.87], [90.32, 71.19], [87.7, 84.64], [52.95, 78.6, 6], [5.75, 77.14, 7]]}
  - {id: p017, height_m: 1.6, start_t_s: 0.0, speed_m_s: 0.93, leaves_at_end: false, path: [[166.51, 136.48], [136.33, 130.97], [135.05, 113.14], [136.41, 130.72], [164.84, 135.52], [107.09, 135.08]]}
  - {id: p018, height_m: 1.91, start_t_s: 0.0, speed_m_s: 1.47, leaves_at_end: false, path: [[107.15, 45.53], [108.11, 77.2], [109.17, 4.78], [52.95, 3.41], [52.21, 46.98]]}
  - {id: p019, height_m: 1.66, start_t_s: 0.0, speed_m_s: 1.54, leaves_at_end: false, path: [[165.88, 49.76], [166.43, 3.91, 2], [107.89, 4.68], [107.83, 30.76], [108.53, 44.98], [107.85, 77.04], [108.45, 4.48]]}
  - {id: p020, height_m: 1.71, start_t_s: 0.0, speed_m_s: 1.21, leaves_at_end: false, path: [[135.64, 130.48], [165.14, 135.48], [167.08, 78.64, 9], [165.15, 2.81, 9]]}
  - {id: p021, height_m: 1.81, start_t_s: 0.0, speed_m_s: 1.59, leaves_at_end: false, path: [[53.47, 3.15], [53.05, 76.84], [87.92, 85.08], [108.8, 78.71], [108.58, 3.06], [164.8, 4.38]]}
  - {id: p022, height_m: 1.89, start_t_s: 0.0, speed_m_s: 1.25, leaves_at_end: false, path: [[88.3, 84.04], [89.93, 71.51], [89.05, 84.69], [106.93, 76.99], [108.21, 3.49, 10], [108.2, 31.05], [106.85, 46.03, 8]]}
  - {id: p023, height_m: 1.89, start_t_s: 0.0, speed_m_s: 1.06, leaves_at_end: false, path: [[89.77, 72.95], [87.34, 82.95], [108.45, 77.41], [166.59, 77.79], [136.04, 78.38], [107.56, 78.74]]}
  - {id: p024, height_m: 1.65, start_t_s: 0.0, speed_m_s: 1.22, leaves_at_end: false, path: [[164.88, 77.49], [165.97, 136.93], [107, 136.75], [52.31, 136.8]]}
  - {id: p025, height_m: 1.87, start_t_s: 0.0, speed_m_s: 1.37, leaves_at_end: false, path: [[108.91, 29.35], [106.94, 3.06, 7], [53.3, 4.4], [53.52, 79.06, 8], [106.8, 77.4]]}
  - {id: p026, height_m: 1.77, start_t_s: 0.0, speed_m_s: 1.55, leaves_at_end: false, path: [[54.17, 3.57], [52.22, 77.32, 12], [52.5, 135.33], [4.5, 135.82], [5.5, 77.71]]}
  - {id: p027, height_m: 1.84, start_t_s: 0.0, speed_m_s: 1.22, leaves_at_end: false, path: [[107.14, 77.8], [106.94, 44.86, 9], [83.16, 40.07, 5], [52.75, 46.23, 3], [52.62, 3.83], [54.03, 78.32, 7]]}
  - {id: p028, height_m: 1.57, start_t_s: 0.0, speed_m_s: 0.92, leaves_at_end: false, path: [[165.16, 50.14], [165.74, 3.65, 5], [109.11, 4.14, 4], [108.39, 29.29]]}
  - {id: p029, height_m: 1.92, start_t_s: 0.0, speed_m_s: 1.51, leaves_at_end: false, path: [[108.53, 29.3], [108.69, 3.13], [165.2, 4.2], [167.01, 77.81, 7], [164.94, 50.3, 7]]}
  - {id: p030, height_m: 1.82, start_t_s: 0.0, speed_m_s: 1.17, leaves_at_end: false, path: [[166.96, 78.66], [166.96, 4.26], [166.33, 51.16, 12], [166.67, 79.2]]}
  - {id: p031, height_m: 1.66, start_t_s: 0.0, speed_m_s: 1.55, leaves_at_end: false, path: [[107.83, 45.77], [107.99, 76.92], [106.94, 3.81], [108.82, 29.01], [108.57, 47.18], [82.44, 38.96], [53.73, 46.43]]}
  - {id: p032, height_m: 1.83, start_t_s: 0.0, speed_m_s: 1.46, leaves_at_end: false, path: [[89.04, 70.97], [87.46, 83.44], [107.93, 77.52], [107.07, 4.18], [167.05, 5.11], [166.85, 49.66]]}
  - {id: p033, height_m: 1.91, start_t_s: 0.0, speed_m_s: 1.0, leaves_at_end: false, path: [[54.07, 78.73], [28.9, 76.95, 11], [5.14, 78.68], [5.82, 3.88]]}
  - {id: p034, height_m: 1.9, start_t_s: 0.0, speed_m_s: 0.94, leaves_at_end: false, path: [[108.29, 136.04], [53.78, 135.58], [53.26, 77.28, 10]]}
  - {id: p035, height_m: 1.88, start_t_s: 0.0, speed_m_s: 1.23, leaves_at_end: false, path: [[29.44, 77.58], [29.12, 84.08], [30.81, 77.38], [54.11, 79.09], [108, 76.98, 8], [108.92, 3.1]]}
  - {id: p036, height_m: 1.64, start_t_s: 0.0, speed_m_s: 1.57, leaves_at_end: false, path: [[166.83, 136.64], [108.83, 137.12], [107.13, 77.84], [167.03, 78.37], [135.08, 78.65], [107.53, 77.19]]}
  - {id: p037, height_m: 1.76, start_t_s: 0.0, speed_m_s: 1.55, leaves_at_end: false, path: [[30.51, 84.47], [30.74, 78.68], [52.31, 77.92, 4], [4.68, 77.27], [29.75, 78.02], [52.89, 77.22], [107.07, 78.8], [134.84, 77.01]]}
  - {id: p038, height_m: 1.92, start_t_s: 0.0, speed_m_s: 1.18, leaves_at_end: false, path: [[84.19, 40.54], [53.26, 46.29, 9], [52.04, 77.22], [87.06, 83.15], [90.53, 71.08, 9], [88.21, 84.52, 7], [108.9, 77.23]]}
  - {id: p039, height_m: 1.59, start_t_s: 0.0, speed_m_s: 1.2, leaves_at_end: false, path: [[107.96, 77.39], [53.88, 77.69], [52.42, 135.42], [107.09, 135.72]]}
  - {id: p040, height_m: 1.78, start_t_s: 0.0, speed_m_s: 1.48, leaves_at_end: false, path: [[135.51, 78.77], [165.62, 78.98], [164.98, 49.66], [167.11, 4.64], [166.56, 78.51], [106.96, 78.59]]}
  - {id: p041, height_m: 1.87, start_t_s: 0.0, speed_m_s: 1.59, leaves_at_end: false, path: [[137.07, 130.41], [166.79, 137.04], [165.01, 77.47], [165.71, 5.13], [166.25, 48.92]]}
  - {id: p042, height_m: 1.66, start_t_s: 0.0, speed_m_s: 1.6, leaves_at_end: false, path: [[135.33, 111.88], [136.23, 129.99], [166.6, 136.23], [166.16, 77.45, 11], [109.09, 77.06], [108.61, 4.48]]}
  - {id: p043, height_m: 1.65, start_t_s: 0.0, speed_m_s: 1.14, leaves_at_end: false, path: [[135.04, 130.79], [135.14, 110.86], [136.5, 129.93, 8], [108.65, 136.35, 10], [164.93, 135.8], [135.73, 130.19]]}
  - {id: p044, height_m: 1.78, start_t_s: 0.0, speed_m_s: 0.9, leaves_at_end: false, path: [[30.39, 83.2], [30.93, 77.59, 10], [4.24, 76.92], [51.87, 78.61], [54.13, 136.51, 8]]}
  - {id: p045, height_m: 1.57, start_t_s: 0.0, speed_m_s: 1.05, leaves_at_end: false, path: [[135.48, 130.73], [135.49, 111.52, 6], [136.1, 130.49], [164.91, 136.78, 11], [166.94, 77.55]]}
  - {id: p046, height_m: 1.76, start_t_s: 0.0, speed_m_s: 1.09, leaves_at_end: false, path: [[88.89, 71.59], [88.37, 84.97], [53.48, 79.04], [3.9, 78.5], [30.95, 78.92, 11], [52.58, 78.21]]}
  - {id: p047, height_m: 1.58, start_t_s: 0.0, speed_m_s: 1.45, leaves_at_end: false, path: [[106.85, 30.79], [107.6, 3.22], [107.44, 78.41], [167.03, 76.9], [135.8, 78.86], [107.24, 77.76]]}
  - {id: p048, height_m: 1.71, start_t_s: 0.0, speed_m_s: 0.92, leaves_at_end: false, path: [[165.17, 3.84], [108.93, 4.24, 4], [107.57, 78.09]]}
  - {id: p049, height_m: 1.89, start_t_s: 0.0, speed_m_s: 1.46, leaves_at_end: false, path: [[135.66, 111.39], [135.04, 129.95], [107.8, 136.06], [107.64, 79.16], [109.08, 45.69, 6], [108.99, 30.23, 9], [108.81, 4.22]]}
  - {id: p050, height_m: 1.74, start_t_s: 0.0, speed_m_s: 1.33, leaves_at_end: false, path: [[52.29, 2.89], [54.04, 76.87], [108.22, 77.33], [136.87, 78.12, 3], [165.5, 77.69]]}
  - {id: p051, height_m: 1.59, start_t_s: 0.0, speed_m_s: 1.36, leaves_at_end: false, path: [[165.66, 2.81], [166.8, 49.34], [166.85, 76.83], [136.36, 79.15], [108.21, 78.72], [87.97, 83.68], [90.18, 72.19], [86.8, 84.05]]}
  - {id: p052, height_m: 1.72, start_t_s: 0.0, speed_m_s: 1.02, leaves_at_end: false, path: [[165.09, 50.81], [165.3, 78.78], [164.84, 4.01, 3], [108.8, 3.54]]}
  - {id: p053, height_m: 1.55, start_t_s: 0.0, speed_m_s: 1.56, leaves_at_end: false, path: [[135.98, 112.47], [135.57, 131.19], [108.01, 136, 7], [166.47, 136.55, 5], [167.16, 77.13], [165.35, 50.11]]}
  - {id: p054, height_m: 1.56, start_t_s: 0.0, speed_m_s: 1.55, leaves_at_end: false, path: [[52.73, 77.06], [52.39, 46.82], [52, 3.34], [5.35, 4.8], [5.38, 78.58], [30.84, 77.1]]}
  - {id: p055, height_m: 1.66, start_t_s: 0.0, speed_m_s: 1.07, leaves_at_end: false, path: [[31.15, 78.51], [30.26, 84.76], [31.08, 77.01, 4], [51.81, 78.22], [53.81, 46.5, 12], [53.76, 3.19, 9], [53.43, 77.78]]}
  - {id: p056, height_m: 1.69, start_t_s: 0.0, speed_m_s: 1.37, leaves_at_end: false, path: [[53.29, 77.9], [5.03, 76.95, 3], [5.09, 136.43, 12], [52.71, 136.24, 11]]}
  - {id: p057, height_m: 1.78, start_t_s: 0.0, speed_m_s: 1.06, leaves_at_end: false, path: [[30.48, 78.54], [53.99, 78.9], [108.04, 77.82], [137.04, 78.71], [165.15, 79.07], [166.89, 50.71]]}
  - {id: p058, height_m: 1.62, start_t_s: 0.0, speed_m_s: 1.3, leaves_at_end: false, path: [[107.01, 3.32], [166.64, 3.06], [166.83, 76.99], [167.06, 136.09]]}
  - {id: p059, height_m: 1.77, start_t_s: 0.0, speed_m_s: 0.94, leaves_at_end: false, path: [[106.85, 45.82], [107.77, 78.32, 3], [107.2, 135.91], [165.1, 135.62]]}
  - {id: p060, height_m: 1.79, start_t_s: 0.0, speed_m_s: 1.25, leaves_at_end: false, path: [[107.64, 30.57], [107.79, 45.19], [108.67, 78.9], [166.26, 77.15], [166.48, 2.98, 11]]}
  - {id: p061, height_m: 1.73, start_t_s: 0.0, speed_m_s: 1.05, leaves_at_end: false, path: [[166.51, 48.95], [166.43, 4.11], [165.54, 76.84, 4], [108.71, 77.66, 5]]}
  - {id: p062, height_m: 1.94, start_t_s: 0.0, speed_m_s: 1.2, leaves_at_end: false, path: [[83, 41.08], [52.25, 45.23], [52.53, 77], [29.85, 78.89], [4.68, 77.05, 11], [5.54, 136.83, 6]]}
  - {id: p063, height_m: 1.72, start_t_s: 0.0, speed_m_s: 1.54, leaves_at_end: false, path: [[136.59, 130.34], [107.5, 136.28, 8], [108.36, 77.96], [166.59, 78.17, 8], [167.15, 50.5, 9]]}
  - {id: p064, height_m: 1.88, start_t_s: 0.0, speed_m_s: 0.91, leaves_at_end: false, path: [[29.99, 79.07], [4.04, 78.06], [5.51, 2.87], [53.63, 4.76]]}
  - {id: p065, height_m: 1.66, start_t_s: 0.0, speed_m_s: 1.05, leaves_at_end: false, path: [[52.5, 77.81], [53.15, 136.44], [109.05, 135.75], [164.93, 136.94, 6]]}
  - {id: p066, height_m: 1.59, start_t_s: 0.0, speed_m_s: 1.53, leaves_at_end: false, path: [[90.85, 71.62], [87.85, 83.32], [109.13, 77.77], [107.84, 136.45], [136.39, 128.82], [135.8, 111.14, 4], [136.88, 128.98], [166.04, 135.65], [107.91, 136.96, 3]]}
  - {id: p067, height_m: 1.89, start_t_s: 0.0, speed_m_s: 0.93, leaves_at_end: false, path: [[108.06, 28.91], [108.12, 3.95], [165.09, 4.67], [166.16, 77.98]]}
  - {id: p068, height_m: 1.55, start_t_s: 0.0, speed_m_s: 1.32, leaves_at_end: false, path: [[107.76, 135.28], [53.95, 136.59, 7], [5.43, 135.58], [5.99, 78.31], [4.49, 44.87, 6]]}
  - {id: p069, height_m: 1.8, start_t_s: 0.0, speed_m_s: 1.21, leaves_at_end: false, path: [[108.86, 47.06], [108.57, 30.65], [108.32, 4.58], [52.94, 3.58], [5.21, 5.04], [4.66, 78.02]]}
  - {id: p070, height_m: 1.64, start_t_s: 0.0, speed_m_s: 1.23, leaves_at_end: false, path: [[5.65, 45.58], [5.65, 4.94], [5.65, 78.79], [29.02, 78.29, 10], [52.03, 77.74, 10]]}
  - {id: p071, height_m: 1.72, start_t_s: 0.0, speed_m_s: 1.1, leaves_at_end: false, path: [[52.44, 77.2], [5.51, 77.69, 3], [5.11, 4.05], [52.38, 5.02]]}
  - {id: p072, height_m: 1.59, start_t_s: 0.0, speed_m_s: 1.42, leaves_at_end: false, path: [[88.5, 84.41], [53.74, 77.22], [52.15, 3.38, 7], [109.06, 3.07], [108.72, 29.8]]}
  - {id: p073, height_m: 1.74, start_t_s: 0.0, speed_m_s: 0.96, leaves_at_end: false, path: [[107.17, 135.6], [165.57, 136.47], [167.05, 77.77, 12]]}
  - {id: p074, height_m: 1.87, start_t_s: 0.0, speed_m_s: 1.16, leaves_at_end: false, path: [[82.52, 40.3], [108.56, 44.97, 7], [108.85, 78.9, 4], [52.03, 76.95], [29.27, 78.31, 8]]}
  - {id: p075, height_m: 1.71, start_t_s: 0.0, speed_m_s: 1.27, leaves_at_end: false, path: [[106.97, 30.76], [107.84, 46.3], [83.65, 39.21, 3], [52.43, 46.18, 2], [52.89, 2.97], [5.49, 3.37, 5]]}
  - {id: p076, height_m: 1.89, start_t_s: 0.0, speed_m_s: 1.08, leaves_at_end: false, path: [[53.79, 46.9], [53.98, 77.34, 5], [30.74, 78.55], [4.23, 78.79], [4.2, 45.87, 2], [5.33, 3.8, 4]]}
  - {id: p077, height_m: 1.74, start_t_s: 0.0, speed_m_s: 1.09, leaves_at_end: false, path: [[89.57, 72.54], [89.16, 85.02], [53.8, 78.18], [54.09, 46.3], [82.63, 40.29], [107.44, 46.7], [107.14, 29.41, 9]]}
  - {id: p078, height_m: 1.73, start_t_s: 0.0, speed_m_s: 1.13, leaves_at_end: false, path: [[108.36, 29.34], [108.84, 45.52], [83.01, 39.44], [52.53, 45.49], [52.7, 79.11], [107.82, 78.47, 5]]}
  - {id: p079, height_m: 1.8, start_t_s: 0.0, speed_m_s: 1.5, leaves_at_end: false, path: [[82.56, 39.38], [51.99, 47.13], [53.84, 79.17, 9], [29.44, 76.91], [4.98, 77.62, 6], [5.37, 137.11], [52.03, 135.86]]}
  - {id: p080, height_m: 1.86, start_t_s: 0.0, speed_m_s: 1.3, leaves_at_end: false, path: [[5.07, 45.23], [6.14, 76.85], [29.99, 77.7], [30.28, 84.56], [29.36, 78.41], [5.62, 79.05], [3.87, 4.34]]}
  - {id: p081, height_m: 1.82, start_t_s: 0.0, speed_m_s: 1.55, leaves_at_end: false, path: [[108.75, 29.33], [108.34, 3.85], [107.91, 76.91], [87.09, 83.2, 10], [90.31, 72.67], [88.86, 84.79, 12], [108.32, 77.43], [108.14, 4.61]]}
  - {id: p082, height_m: 1.93, start_t_s: 0.0, speed_m_s: 1.56, leaves_at_end: false, path: [[166.07, 136.94], [107.03, 135.49], [52.56, 136.29], [52.5, 77.83], [87.14, 82.88]]}
  - {id: p083, height_m: 1.77, start_t_s: 0.0, speed_m_s: 1.48, leaves_at_end: false, path: [[135.97, 131.02], [135.75, 113.01], [136.94, 130.26], [107.95, 136.12, 4], [52.07, 136.54], [52.59, 77.92, 9]]}
  - {id: p084, height_m: 1.56, start_t_s: 0.0, speed_m_s: 1.16, leaves_at_end: false, path: [[4.83, 78.16], [5.89, 4.68], [52.09, 3.99, 10], [53.99, 78.12, 9]]}
  - {id: p085, height_m: 1.72, start_t_s: 0.0, speed_m_s: 1.1, leaves_at_end: false, path: [[53.98, 78.44], [4.03, 78.78], [29.01, 77.26], [52.87, 76.9], [4.02, 77.52, 3]]}
  - {id: p086, height_m: 1.65, start_t_s: 0.0, speed_m_s: 1.19, leaves_at_end: false, path: [[87.28, 84.65], [88.86, 71.64], [88.57, 83.38], [108.15, 77.82, 5], [136.08, 78.06], [165.17, 77.47], [166.31, 49.62, 12], [166.88, 3.73, 6]]}
  - {id: p087, height_m: 1.68, start_t_s: 0.0, speed_m_s: 1.07, leaves_at_end: false, path: [[6.16, 44.87], [5.26, 3.74], [52.41, 2.95], [54.13, 45.22], [82.33, 41.07]]}
  - {id: p088, height_m: 1.94, start_t_s: 0.0, speed_m_s: 1.08, leaves_at_end: false, path: [[135.09, 111.12], [135.51, 130.4], [108.28, 135.7], [167.02, 135.67], [137.11, 129.66], [135.69, 111.69, 3]]}
  - {id: p089, height_m: 1.68, start_t_s: 0.0, speed_m_s: 1.11, leaves_at_end: false, path: [[84.19, 39.62], [108.38, 44.89], [107.93, 78.3, 9], [136.35, 78.33], [165.64, 78.93], [165.02, 4.86]]}
  - {id: p090, height_m: 1.69, start_t_s: 0.0, speed_m_s: 0.97, leaves_at_end: false, path: [[4.28, 45.85], [4.69, 4.84], [52.35, 3.12], [107.16, 4.37, 9]]}
  - {id: p091, height_m: 1.59, start_t_s: 0.0, speed_m_s: 1.22, leaves_at_end: false, path: [[107.66, 77.93], [107.77, 4], [109.18, 30.55], [107.34, 46.98, 5], [108.87, 77.88], [107.11, 3.82]]}
  - {id: p092, height_m: 1.83, start_t_s: 0.0, speed_m_s: 1.22, leaves_at_end: false, path: [[30.01, 78.81], [51.98, 78.38], [53.81, 136.2], [5.21, 136.85], [3.81, 77.43]]}
  - {id: p093, height_m: 1.55, start_t_s: 0.0, speed_m_s: 1.31, leaves_at_end: false, path: [[108.59, 30.74], [108.49, 45.2], [83.15, 40.19], [53.48, 45.14, 8], [53.55, 78.52, 12], [88.96, 83.16], [108.8, 77.56, 2]]}
  - {id: p094, height_m: 1.72, start_t_s: 0.0, speed_m_s: 1.4, leaves_at_end: false, path: [[166.27, 137.15], [134.87, 129.01], [108.12, 135.08], [52.4, 135.55, 7], [53.38, 78.38, 3]]}
  - {id: p095, height_m: 1.68, start_t_s: 0.0, speed_m_s: 1.41, leaves_at_end: false, path: [[108.56, 31.03], [107.56, 5, 9], [108.36, 78.37, 8], [108.43, 134.83, 5]]}
  - {id: p096, height_m: 1.88, start_t_s: 0.0, speed_m_s: 1.09, leaves_at_end: false, path: [[135.62, 130.12], [135.5, 112.3, 5], [136.07, 129.72], [166.61, 137.11], [166.25, 78.41], [166.11, 49.67]]}
  - {id: p097, height_m: 1.69, start_t_s: 0.0, speed_m_s: 1.52, leaves_at_end: false, path: [[166.42, 51.16], [166.71, 78.59], [165.21, 4.59], [165.66, 49.25, 11], [165.64, 77.81], [166.77, 4.39]]}
  - {id: p098, height_m: 1.68, start_t_s: 0.0, speed_m_s: 1.14, leaves_at_end: false, path: [[29.44, 84.09], [29.21, 78.46], [53.97, 78.88], [107.52, 78.36], [108.27, 135.59], [136.33, 129.13]]}
  - {id: p099, height_m: 1.76, start_t_s: 0.0, speed_m_s: 0.96, leaves_at_end: false, path: [[165.45, 4.78], [165.5, 78.16, 12], [108.72, 77.19]]}
  - {id: p100, height_m: 1.87, start_t_s: 0.0, speed_m_s: 1.43, leaves_at_end: false, path: [[30.76, 85], [31.14, 78.61, 5], [53.77, 77.43], [53.71, 135.06], [5.82, 136.12], [5.36, 77.43]]}

gps_defaults: {rate_hz: 1.0, noise_std_m: 1.5, vertical_noise_std_m: 3.0}
gps_units:
  - {id: gps_p001, target_id: p001}
  - {id: gps_p011, target_id: p011}
  - {id: gps_p021, target_id: p021}
  - {id: gps_p031, target_id: p031}
  - {id: gps_p041, target_id: p041}
  - {id: gps_p051, target_id: p051}
  - {id: gps_p061, target_id: p061}
  - {id: gps_p071, target_id: p071}
  - {id: gps_p081, target_id: p081}
  - {id: gps_p091, target_id: p091}

entry_zones:
  - {id: gate_west, center_m: [-5, 78], radius_m: 5.0}
  - {id: gate_east, center_m: [175, 78], radius_m: 5.0}
  - {id: gate_south, center_m: [108, -5], radius_m: 5.0}
  - {id: gate_north, center_m: [108, 141], radius_m: 5.0}
