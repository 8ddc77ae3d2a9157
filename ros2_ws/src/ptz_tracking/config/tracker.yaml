# Parameters of ptz_tracking/tracker_node (see the node's docstring and docs/tracker.md).
/**/tracker:
  ros__parameters:
    scenario: exercise            # camera models and datum; "" for none
    camera_ids: [""]              # empty: all of the scenario's cameras
    gps_units: [""]               # empty: the scenario's GPS units
    discover: true                # also subscribe to /<id>/detections and /gps/<unit>/fix that appear
    discovery_period_s: 1.0
    datum: [0.0]                  # [lat_deg, lon_deg, alt_m]; one element: scenario's / first GPS fix
    publish_rate_hz: 10.0
    publish_tentative: false
    marker_sigma: 2.0
    motion_model: PV              # P | PV | PVA (Ilie & Welch 2012, Table I)
    q_horizontal: 1.0             # m^2/s^3 for PV
    q_vertical: 0.001             # m^2/s^3, or m^2/s with vertical_model P
    vertical_model: P             # P: z random walk, vz held at 0 | same: z follows motion_model
    vertical_velocity_sigma_m_s: 0.05
    ground_plane: false
    target_center_height_m: 0.85
    center_height_sigma_m: 0.15
    gate_probability: 0.9973
    gps_gate_probability: 0.9999
    gps_altitude: ground          # east/north only, z held by the ground prior | horizontal | 3d (as reported)
    confirm_hits: 3
    confirm_window: 5
    coast_after_s: 0.5
    delete_after_s: 3.0
    tentative_delete_after_s: 0.5
    max_position_sigma_m: 5.0
    gps_hold_s: 30.0              # a GPS unit's track outlives the receiver's outages this long
    max_lag_s: 0.5
    max_future_s: 0.5
    max_age_s: 5.0
    max_detections_per_frame: 500     # a frame with more is rejected whole (too_many_detections)
    max_births_per_frame: 50
    max_tracks: 200                   # no birth beyond (too_many_tracks): bounds association and merging
    off_image_margin_px: 50.0
    gps_max_distance_m: 5000.0        # fixes farther from the datum are rejected (gps_too_far)
    max_buffered_inputs: 2000         # a new input is refused beyond it (queue_full)
    max_buffered_per_source: 500      # ... or beyond this for one camera / GPS unit (source_queue_full)
    gps_default_sigma_m: 3.0
    birth_from_gps: true
    birth_triangulation: true
    birth_ground_plane: true
    birth_window_s: 0.25
    initial_velocity_sigma_m_s: 1.5
    initial_vertical_velocity_sigma_m_s: 0.2
    ambiguity_likelihood_ratio: 3.0   # delayed commitment of ambiguous camera pairings
    reacquire_likelihood_ratio: 10.0  # the same for a track no camera saw for coast_after_s (re-acquisition)
    clutter_per_frame: 0.02           # false detections per frame: a loose track takes only detections near its prediction
    min_depth_sigmas: 3.0             # a track takes a camera's detections only this many depth sigmas in front
    gps_swap_margin: 6.0              # two units exchange swapped tracks when clearly better (>= 1e9: never)
    camera_noise_dof: 1.0             # Student-t pixel noise: far-off pairings update with inflated R (>= 1e9: Gaussian)
    gps_takeover_min_fixes: 3
    gps_birth_confirm_hits: 2         # a GPS-born track is confirmed at its second hit (fix or camera pairing)
    birth_ground_plane_max_sigma_m: 2.0
    merge_coobserved_window_s: 0.5
