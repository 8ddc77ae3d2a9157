# Parameters of ptz_tracking tracker_node: each declared once, here; the node declares them from this file
# (ptz_common.params.declare_params; format: ptz_core.parameters). The values the orchestrator
# passes are in config/tracker.yaml (a test checks that they pass these specs).
tracker:
  scenario:
    type: string
    read_only: true
    default: "exercise"
    description: Scenario name or YAML path giving camera models and the datum; empty for none.
  camera_ids:
    type: string_array
    read_only: true
    default: [""]
    description: >-
      Camera ids to subscribe to (empty: all of the scenario's).
  discover:
    type: bool
    read_only: true
    default: true
    description: >-
      Also subscribe to /<id>/detections and /gps/<unit>/fix topics that appear (checked every
      discovery_period_s).
  discovery_period_s:
    type: double
    read_only: true
    default: 1.0
    min: 0.1
    max: 60.0
    description: Topic discovery period, s.
  gps_units:
    type: string_array
    read_only: true
    default: [""]
    description: >-
      GPS unit ids to subscribe to (empty: the scenario's).
  datum:
    type: double_array
    read_only: true
    default: [0.0]
    description: >-
      Map datum [lat_deg, lon_deg, alt_m]; one element: the scenario's, else the first good GPS fix.
  publish_rate_hz:
    type: double
    default: 10.0
    min: 0.5
    max: 200.0
    description: Rate of /tracks and /tracks/markers, Hz.
  publish_tentative:
    type: bool
    default: false
    description: Also publish tentative tracks.
  marker_sigma:
    type: double
    default: 2.0
    min: 0.5
    max: 5.0
    description: Covariance ellipsoid size in standard deviations.
  input_delay_s:
    type: double
    default: 0.3
    min: 0.0
    max: 10.0
    description: >-
      Inputs are applied in stamp order once the clock is this far past their stamp; the TrackArray
      stamped t_k uses the inputs stamped <= t_k - input_delay_s (node clock, s).
  seed:
    type: int
    read_only: true
    default: -1
    min: -1
    max: 2147483647
    description: >-
      Track UUID seed (mixed with the stamp of the first input: the same inputs give the same ids);
      -1 = OS entropy.
  motion_model:
    type: string
    read_only: true
    default: "PV"
    choices: ["P", "PV", "PVA"]
    description: Motion model (Ilie-Welch 2012 Table I).
  q_horizontal:
    type: double
    read_only: true
    default: 1.0
    min: 0.0
    max: 1000.0
    description: >-
      Process noise density of the highest derivative in x, y (PV: m^2/s^3).
  q_vertical:
    type: double
    read_only: true
    default: 0.001
    min: 0.0
    max: 1000.0
    description: Process noise density in z.
  ground_plane:
    type: bool
    read_only: true
    default: false
    description: Fix z at target_center_height_m (no z state).
  vertical_model:
    type: string
    read_only: true
    default: "P"
    choices: ["P", "same"]
    description: >-
      P: z is a random walk (density q_vertical, m^2/s) and vz is held at 0; same: z follows
      motion_model like x and y.
  vertical_velocity_sigma_m_s:
    type: double
    read_only: true
    default: 0.05
    min: 0.0001
    max: 10.0
    description: Constant sigma of the held vz with vertical_model P, m/s.
  target_center_height_m:
    type: double
    read_only: true
    default: 0.85
    min: 0.0
    max: 10.0
    description: Height of a person's reference point (centre) above ground, m.
  center_height_sigma_m:
    type: double
    read_only: true
    default: 0.15
    min: 0.001
    max: 5.0
    description: Spread of that height, m (ground-plane birth).
  gate_probability:
    type: double
    default: 0.9973
    min: 0.5
    max: 0.999999
    description: Chi-square gate of camera innovations.
  gps_gate_probability:
    type: double
    default: 0.9999
    min: 0.5
    max: 0.9999999
    description: >-
      Chi-square gate of GPS association (2 dof east/north, 3 with the altitude: gps_altitude 3d).
  gps_altitude:
    type: string
    default: "ground"
    choices: ["ground", "horizontal", "3d"]
    description: >-
      What a GPS fix's altitude does. ground: nothing - the fix is gated, scored and applied on
      east/north alone (a receiver's altitude wanders tens of metres) and z is held by the
      ground-plane prior (z variance brought back to center_height_sigma_m^2 about
      target_center_height_m when it grew beyond); horizontal: east/north only, z left to the
      cameras and the motion model; 3d: the altitude as reported, gated in 3D.
  confirm_hits:
    type: int
    default: 3
    min: 1
    max: 100
    description: M of M-of-N confirmation.
  confirm_window:
    type: int
    default: 5
    min: 1
    max: 100
    description: N of M-of-N confirmation.
  coast_after_s:
    type: double
    default: 0.5
    min: 0.0
    max: 60.0
    description: Confirmed -> coasting after this silence, s.
  delete_after_s:
    type: double
    default: 3.0
    min: 0.1
    max: 600.0
    description: Delete a track after this silence, s.
  tentative_delete_after_s:
    type: double
    default: 0.5
    min: 0.05
    max: 60.0
    description: Delete a tentative track after this silence, s.
  max_position_sigma_m:
    type: double
    default: 5.0
    min: 0.1
    max: 10000.0
    description: Delete a track whose position sigma (sqrt max diagonal) exceeds this, m.
  gps_hold_s:
    type: double
    default: 30.0
    min: 0.1
    max: 600.0
    description: >-
      A track a GPS unit is bound to outlives that receiver's outages: it is deleted only after this
      long without any update, and not for its position sigma meanwhile, s (at most delete_after_s:
      no hold, such a track is deleted as any other).
  max_lag_s:
    type: double
    default: 0.5
    min: 0.0
    max: 10.0
    description: >-
      Out-of-order window: older input is replayed in time order within it, dropped beyond it, s.
  max_future_s:
    type: double
    default: 0.5
    min: 0.0
    max: 60.0
    description: Reject stamps further ahead of the clock, s.
  max_age_s:
    type: double
    default: 5.0
    min: 0.1
    max: 3600.0
    description: Reject stamps older than the clock by this, s.
  max_detections_per_frame:
    type: int
    default: 500
    min: 1
    max: 100000
    description: >-
      A camera frame with more detections is rejected whole (too_many_detections): a frame's work
      grows with its size, and a real frame holds a few dozen at most.
  max_births_per_frame:
    type: int
    default: 50
    min: 1
    max: 10000
    description: >-
      At most this many of one frame's unexplained detections may start a track or wait for a
      triangulation partner; the rest are dropped and counted (too_many_births).
  max_tracks:
    type: int
    default: 200
    min: 1
    max: 100000
    description: >-
      No birth while this many tracks exist (too_many_tracks): bounds the per-input association and
      duplicate checks.
  off_image_margin_px:
    type: double
    default: 50.0
    min: 0.0
    max: 100000.0
    description: >-
      A detection farther than this outside its camera's image is rejected (off_image), px.
  gps_max_distance_m:
    type: double
    default: 5000.0
    min: 1.0
    max: 20000000.0
    description: >-
      A GPS fix farther than this from the datum is rejected (gps_too_far), m.
  max_buffered_inputs:
    type: int
    default: 2000
    min: 1
    max: 1000000
    description: >-
      Inputs waiting for their grid stamp, all sources together; beyond it a new input is refused
      (queue_full), the buffered ones kept.
  max_buffered_per_source:
    type: int
    default: 500
    min: 1
    max: 1000000
    description: >-
      Inputs of one camera or GPS unit waiting for their grid stamp; beyond it that source's new
      input is refused (source_queue_full), so a flooding source cannot crowd out the others.
  gps_default_sigma_m:
    type: double
    default: 3.0
    min: 0.01
    max: 1000.0
    description: GPS sigma when a fix states no covariance, m.
  birth_from_gps:
    type: bool
    default: true
    description: Start tracks from unassociated GPS fixes.
  birth_triangulation:
    type: bool
    default: true
    description: Start tracks by triangulating unexplained detections of two cameras.
  birth_ground_plane:
    type: bool
    default: true
    description: Start tracks from one camera's detection on the ground-plane assumption.
  birth_window_s:
    type: double
    default: 0.25
    min: 0.0
    max: 5.0
    description: Max time between the two detections of a triangulation birth, s.
  initial_velocity_sigma_m_s:
    type: double
    default: 1.5
    min: 0.01
    max: 100.0
    description: Velocity sigma of a new track, m/s.
  initial_vertical_velocity_sigma_m_s:
    type: double
    default: 0.2
    min: 0.0
    max: 5.0
    description: Vertical velocity sigma of a new track, m/s (people keep their height).
  ambiguity_likelihood_ratio:
    type: double
    default: 3.0
    min: 0.0
    max: 1000.0
    description: >-
      Delayed commitment: a camera pairing is applied only when this many times likelier than the
      best one-step alternative (<= 1: off).
  reacquire_likelihood_ratio:
    type: double
    default: 10.0
    min: 0.0
    max: 1000.0
    description: >-
      Delayed commitment for a track no camera updated for coast_after_s: a camera pairing is
      applied only when this many times likelier than the best one-step alternative (re-acquisition
      after a mutual occlusion); below ambiguity_likelihood_ratio acts as that ratio.
  gps_takeover_min_fixes:
    type: int
    default: 3
    min: 1
    max: 20
    description: Fixes a GPS unit needs before it may take a track bound to another unit.
  gps_birth_confirm_hits:
    type: int
    default: 2
    min: 1
    max: 20
    description: >-
      A track born from a GPS fix is confirmed at this many hits (the birth fix, camera pairings,
      later fixes); until then it is tentative but kept like a confirmed track (1: confirmed at
      birth).
  birth_ground_plane_max_sigma_m:
    type: double
    default: 2.0
    min: 0.1
    max: 100.0
    description: No one-camera birth whose horizontal position sigma exceeds this (far, grazing views), m.
  merge_coobserved_window_s:
    type: double
    default: 0.5
    min: 0.0
    max: 5.0
    description: Never merge two tracks one frame saw separately within this window, s.
  clutter_per_frame:
    type: double
    default: 0.02
    min: 0.0
    max: 10.0
    description: >-
      Expected false detections per camera frame, spread over the image: a detection updates a track
      only where the track's predicted pixel density exceeds that clutter density (a loose track
      seen through a zoomed lens takes only detections near its prediction); 0 = off.
  min_depth_sigmas:
    type: double
    default: 3.0
    min: 0.0
    max: 10.0
    description: >-
      A track takes a camera's detections only when it is this many depth sigmas in front of the
      camera (0: only depth > 0.1 m).
  gps_swap_margin:
    type: double
    default: 6.0
    min: 0.0
    max: 1000000000.0
    description: >-
      Two seasoned GPS units exchange their tracks when the exchanged pairing's average GPS cost is
      lower by this much; >= 1e9 = never.
  camera_noise_dof:
    type: double
    default: 1.0
    min: 0.0
    max: 1000000000.0
    description: >-
      Degrees of freedom of the Student-t camera pixel noise: a pairing with squared Mahalanobis
      innovation d2 updates with R scaled by max(1, (dof + d2) / (dof + 2)) (a far-off detection in
      a crowd is often someone else's); >= 1e9 = Gaussian.
  birth_suppress_probability:
    type: double
    default: 0.99999
    min: 0.5
    max: 0.99999999
    description: A detection inside this chi-square gate of a track never starts a new one.
  merge_gate_probability:
    type: double
    default: 0.99
    min: 0.5
    max: 0.99999999
    description: Chi-square gate (3 dof) within which two tracks may merge.
  merge_max_distance_m:
    type: double
    default: 2.0
    min: 0.0
    max: 1000.0
    description: Confirmed tracks merge only when this close (and inside the merge gate), m.
  housekeeping_period_s:
    type: double
    default: 0.05
    min: 0.0
    max: 10.0
    description: Coasting, deletion and duplicate checks at most this often, s.
  snapshot_period_s:
    type: double
    default: 0.1
    min: 0.001
    max: 10.0
    description: Out-of-order replay keeps a state snapshot this often (within max_lag_s), s.
  gps_birth_confirmed:
    type: bool
    default: true
    description: >-
      A track born from a GPS fix is confirmed after gps_birth_confirm_hits hits (false: by M-of-N
      like any other).
  gps_score_forgetting:
    type: double
    default: 0.7
    min: 0.0
    max: 1.0
    description: Per-fix forgetting factor of a GPS unit's association score with a track.
  birth_max_ray_gap_m:
    type: double
    default: 0.5
    min: 0.0
    max: 100.0
    description: Largest gap between the two rays of a triangulation birth, m.
  birth_min_depth_m:
    type: double
    default: 0.5
    min: 0.0
    max: 10000.0
    description: Nearest depth of a birth in front of its camera(s), m.
  birth_max_depth_m:
    type: double
    default: 300.0
    min: 0.0
    max: 100000.0
    description: Farthest depth of a birth in front of its camera(s), m (above birth_min_depth_m).
  birth_z_min_m:
    type: double
    default: 0.2
    min: -1000.0
    max: 1000.0
    description: Lowest plausible centre height of a triangulated birth, m.
  birth_z_max_m:
    type: double
    default: 2.5
    min: -1000.0
    max: 1000.0
    description: Highest plausible centre height of a triangulated birth, m (at least birth_z_min_m).
  sensor_qos_reliability:
    type: string
    default: "best_effort"
    choices: ["best_effort", "reliable"]
    read_only: true
    description: >-
      Subscription reliability of detections, camera_info, ptz/state and GPS fixes: best_effort
      matches best-effort (sensor-data) and reliable publishers alike but may drop under load;
      reliable loses nothing a reliable publisher sends and matches no best-effort one (the
      orchestrator's sim and replay).
