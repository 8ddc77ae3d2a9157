# Parameters of ptz_control planner_node: each declared once, here; the node declares them from this file
# (ptz_common.params.declare_params; format: ptz_core.parameters). The values the orchestrator
# passes are in config/planner.yaml (a test checks that they pass these specs).
planner:
  scenario:
    type: string
    read_only: true
    default: "exercise"
    description: >-
      Scenario name or YAML path: camera models, occluders, entry zones.
  policy:
    type: string
    read_only: true
    default: "ilie_welch"
    dynamic_choices: ptz_control.registry:policy_names
    description: Planning policy.
  cycle_period_s:
    type: double
    read_only: true
    default: 1.0
    min: 0.1
    max: 10.0
    description: Planning cycle (tick) period, s.
  horizon_steps:
    type: int
    default: 20
    min: 2
    max: 60
    description: Planning horizon H in cycles.
  min_dwell_steps:
    type: int
    default: 2
    min: 1
    max: 30
    description: Uninterruptible dwell, cycles.
  max_dwell_steps:
    type: int
    default: 10
    min: 1
    max: 60
    description: Longest capture explored, cycles.
  frames_per_cycle:
    type: int
    default: 1
    min: 1
    max: 1000
    description: >-
      Camera frames per planning cycle the metric counts (1: the paper's one measurement per cycle;
      frame rate x cycle for every frame, each detected with ms).
  occlusion_threshold:
    type: double
    default: 0.75
    min: 0.0
    max: 1.0
    description: Visibility below which a surrogate cube is occluded.
  cluster_diameter_m:
    type: double
    default: 60.0
    min: 0.5
    max: 500.0
    description: Agency diameter D, m.
  cluster_hysteresis:
    type: double
    default: 0.25
    min: 0.0
    max: 2.0
    description: Split only beyond D (1 + this).
  search_mode:
    type: string
    default: "selective"
    choices: ["heuristic", "selective", "exhaustive"]
    description: Local planning exploration.
  selective_choices:
    type: int
    default: 10
    min: 1
    max: 1000
    description: >-
      Selective search: first-step end choices per camera (a spread subset).
  selective_keeps:
    type: int
    default: 3
    min: 0
    max: 1000
    description: >-
      Selective search: lengths of keeping the current settings tried (a spread subset).
  selective_rounds:
    type: int
    default: 3
    min: 1
    max: 100
    description: >-
      Selective search: coordinate-descent rounds (it stops early when a round gains nothing).
  selective_seed_choices:
    type: int
    default: 5
    min: 1
    max: 100
    description: >-
      Selective search: first-step choices per camera whose combinations are all tried (Algorithm
      6's backtracking over a small set) before the coordinate descent.
  selective_seed_plans:
    type: int
    default: 32
    min: 1
    max: 100000
    description: >-
      Selective search: at most this many seed combinations per agency.
  max_exhaustive_plans:
    type: int
    default: 20000
    min: 1
    max: 100000000
    description: Exhaustive search falls back to selective for an agency with more combinations.
  lazy:
    type: bool
    default: true
    description: >-
      Lazy local planning (section 4.3): a camera's keep-or-transition decision is made at the first
      cycle of its planning step and left in place until the step or its capture ends; false
      re-decides every available camera every cycle.
  budget_s:
    type: double
    default: 0.8
    min: 0.01
    max: 60.0
    description: Compute budget per cycle, s (cheaper mode beyond).
  global_period_cycles:
    type: int
    default: 1
    min: 1
    max: 100
    description: Global assignment every N cycles.
  max_range_m:
    type: double
    default: 120.0
    min: 1.0
    max: 10000.0
    description: IsClose range, m.
  gps_period_steps:
    type: int
    default: 1
    min: 0
    max: 100
    description: >-
      Expected GPS fix period per ROI in cycles for the metric's prediction (0: no GPS).
  gps_sigma_m:
    type: double
    default: 1.5
    min: 0.01
    max: 100.0
    description: Expected GPS noise sigma, m.
  state_timeout_s:
    type: double
    default: 2.0
    min: 0.1
    max: 60.0
    description: A camera whose ptz/state is older is not planned.
  track_timeout_s:
    type: double
    default: 3.0
    min: 0.1
    max: 60.0
    description: Ignore a /tracks message older than this, s.
  entry_zones:
    type: bool
    default: true
    description: Survey the scenario's entry zones as static ROIs (section 5.4).
  follow_track_id:
    type: string
    default: ""
    description: >-
      Track id to follow (importance follow_importance); empty: none.
  follow_importance:
    type: double
    default: 10.0
    min: 1.0
    max: 1000.0
    description: Importance of the followed track.
  entry_zone_importance:
    type: double
    default: 0.3
    min: 0.0
    max: 100.0
    description: Importance of entry-zone ROIs.
  cycle_on_tracks:
    type: bool
    read_only: true
    default: false
    description: >-
      Plan once per TrackArray stamped on the cycle grid, with the camera states stamped then
      (lockstep; no cycle timer).
  global_budget_fraction:
    type: double
    default: 0.5
    min: 0.0
    max: 1.0
    description: Share of budget_s the global assignment may use.
  switch_margin:
    type: double
    default: 0.01
    min: 0.0
    max: 10.0
    description: >-
      A camera changes agency only for a relative gain above this (global assignment hysteresis).
  max_agencies_per_camera:
    type: int
    default: 4
    min: 1
    max: 1000
    description: Only the nearest this many agencies are tried per camera (IsClose()).
  person_height_m:
    type: double
    default: 1.8
    min: 0.1
    max: 5.0
    description: A person's height in the metric's detection probability (apparent height), m.
  fov_margin:
    type: double
    default: 0.1
    min: 0.0
    max: 1.0
    description: Fractional field-of-view margin of ComputeSettings (Algorithm 8).
  motion_q:
    type: double
    default: 1.0
    min: 0.0
    max: 1000.0
    description: >-
      Process noise density of the metric's PV motion model (the tracks' state), every axis, m^2/s^3.
  detection_p_detect_max:
    type: double
    default: 0.95
    min: 0.0
    max: 1.0
    description: The metric's detection probability of a large, unoccluded person (ms ramp top).
  detection_min_height_px:
    type: double
    default: 12.0
    min: 0.0
    max: 10000.0
    description: Apparent height below which the metric's detection probability is 0, px.
  detection_full_height_px:
    type: double
    default: 40.0
    min: 0.0
    max: 10000.0
    description: >-
      Apparent height from which it is detection_p_detect_max, px (above detection_min_height_px).
  detection_base_noise_px:
    type: double
    default: 1.0
    min: 0.0
    max: 1000.0
    description: Detector localisation noise R0 of the metric's measurement model, px (std).
  detection_distance_noise_px2_per_m2:
    type: double
    default: 0.0025
    min: 0.0
    max: 1000.0
    description: Distance factor R1 = k D^2 cos(incidence) of the metric's measurement noise, px^2/m^2.
  chunk_plans:
    type: int
    default: 512
    min: 1
    max: 1000000
    description: Candidate plans scored per vectorised metric batch (memory against overhead).
  sensor_qos_reliability:
    type: string
    default: "best_effort"
    choices: ["best_effort", "reliable"]
    read_only: true
    description: >-
      Subscription reliability of the cameras' ptz/state (not in cycle_on_tracks, whose inputs are
      latched): best_effort matches best-effort (sensor-data) and reliable publishers alike but may
      drop under load; reliable loses nothing a reliable publisher sends and matches no best-effort
      one (the orchestrator's sim and replay).
