# Ilie-Welch 2012 planner (ptz_control planner_node):
#   ros2 run ptz_control planner_node --ros-args --params-file config/planner.yaml
/**/planner:
  ros__parameters:
    scenario: exercise          # camera models, occluders, entry zones
    policy: ilie_welch          # ilie_welch | static | random
    search_mode: selective      # heuristic | selective | exhaustive
    lazy: true                  # decide a camera's step at its first cycle only (section 4.3)
    cycle_period_s: 1.0         # planning cycle (tick), s
    horizon_steps: 20           # H, cycles (paper: 10-28)
    min_dwell_steps: 2          # uninterruptible dwell, cycles
    max_dwell_steps: 10         # longest capture explored, cycles
    frames_per_cycle: 1         # frames per cycle the metric counts (1: paper; e.g. 15 for 15 Hz cameras)
    occlusion_threshold: 0.75   # section 6.1.1
    cluster_diameter_m: 60.0    # agency diameter D (Algorithm 2), m
    cluster_hysteresis: 0.25
    global_period_cycles: 1     # global assignment every N cycles
    budget_s: 0.8               # per-cycle compute budget, s
    max_range_m: 120.0          # IsClose range
    gps_period_steps: 1         # expected GPS fixes (cycles) in the metric's prediction; 0 = none
    gps_sigma_m: 1.5
    state_timeout_s: 2.0        # cameras silent longer are dropped until they report again
    track_timeout_s: 3.0
    entry_zones: true           # survey the scenario's entry zones (section 5.4)
    entry_zone_importance: 0.3
    follow_track_id: ""         # following task: this track gets follow_importance
    follow_importance: 10.0
