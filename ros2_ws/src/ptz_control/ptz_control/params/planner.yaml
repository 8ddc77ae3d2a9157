# Parameters of ptz_control planner_node: each declared once, here; the node declares them from this file
# (ptz_common.params.declare_params; format: ptz_core.parameters). The values the orchestrator
# passes are in config/planner.yaml (a test checks that they pass these specs).
planner:
  scenario:
    type: string
    default: "exercise"
    description: >-
      Scenario name or YAML path: camera models, occluders, entry zones.
  policy:
    type: string
    default: "ilie_welch"
    dynamic_choices: true  # the node passes ptz_control.registry.policy_names()
    description: Planning policy.
  cycle_period_s:
    type: double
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
    default: false
    description: >-
      Plan once per TrackArray stamped on the cycle grid, with the camera states stamped then
      (lockstep; no cycle timer).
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
