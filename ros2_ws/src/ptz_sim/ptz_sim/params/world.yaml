# Parameters of ptz_sim world_node: each declared once, here; the node declares them from this file
# (ptz_common.params.declare_params; format: ptz_core.parameters). The values the orchestrator
# passes are in config/world.yaml (a test checks that they pass these specs).
world:
  scenario:
    type: string
    read_only: true
    default: "exercise"
    description: >-
      Scenario: built-in name (exercise, lab, hallway), 'generated:cameras=8,targets=30,...' or a
      YAML path.
  seed:
    type: int
    read_only: true
    default: 0
    min: 0
    max: 2147483647
    description: Random seed of GPS noise and dropouts.
  rate:
    type: double
    default: 1.0
    min: 0.01
    max: 100.0
    description: >-
      Sim-time factor with publish_clock (1 = real time); ~/set_rate sets this parameter too.
  publish_clock:
    type: bool
    read_only: true
    default: false
    description: Publish /clock (sim time) for nodes running with use_sim_time.
  clock_rate_hz:
    type: double
    read_only: true
    default: 100.0
    min: 1.0
    max: 1000.0
    description: Wall-clock rate of /clock ticks, Hz.
  clock_start_s:
    type: double
    read_only: true
    default: 0.0
    min: 0.0
    description: ROS time (s) of scenario t = 0 with publish_clock; 0 = the wall-clock time at start.
  start_hold_s:
    type: double
    read_only: true
    default: 0.0
    min: 0.0
    max: 600.0
    description: >-
      With publish_clock: wall seconds to hold /clock at scenario t = 0 before time runs and
      anything else is published (subscribers match; nodes see the clock before any data).
  start_subscribers:
    type: int
    read_only: true
    default: 0
    min: 0
    max: 100
    description: >-
      With publish_clock: the start hold also lasts until every /gps/<unit>/fix publisher has this
      many subscribers (the tracker, a recorder), at most 30 s (wall) more.
  start_clock_subscribers:
    type: int
    read_only: true
    default: 0
    min: 0
    max: 1000
    description: >-
      With publish_clock: the start hold also lasts until /clock has this many subscribers (every
      node on use_sim_time, so that each one, a recorder too, reads scenario t = 0 before anything
      is stamped later), at most 30 s (wall) more.
  ground_truth_rate_hz:
    type: double
    read_only: true
    default: 30.0
    min: 1.0
    max: 200.0
    description: Rate of /ground_truth, Hz.
  loop:
    type: bool
    read_only: true
    default: false
    description: Restart the scenario when it ends.
  visibility_threshold:
    type: double
    default: 0.75
    min: 0.0
    max: 1.0
    description: Surrogate visibility to list a camera in visible_from.
  visible_from_rate_hz:
    type: double
    default: 5.0
    min: 0.1
    max: 200.0
    description: Rate of recomputing visible_from (reused in between), Hz.
  lockstep:
    type: bool
    read_only: true
    default: false
    description: >-
      With publish_clock: ground truth on its exact time grid and the clock held at every planning
      cycle until its /plan is in (module doc).
  cycle_s:
    type: double
    read_only: true
    default: 1.0
    min: 0.1
    max: 10.0
    description: >-
      Lockstep: the planner's cycle_period_s, s.
  barrier_lead_s:
    type: double
    read_only: true
    default: 0.02
    min: 0.0
    max: 1.0
    description: >-
      Lockstep: how far past a cycle the clock runs before it waits for that cycle's /plan, s (the
      tracker must reach the cycle's stamp).
  barrier_timeout_s:
    type: double
    read_only: true
    default: 10.0
    min: 0.1
    max: 600.0
    description: >-
      Lockstep: longest wait for a cycle's /plan, wall s.
  pace_lead_s:
    type: double
    read_only: true
    default: 0.15
    min: 0.02
    max: 10.0
    description: >-
      Lockstep: the clock runs at most this far ahead of the newest /tracks and ptz/state stamps, s.
      More than the tracker's and the drivers' state periods, and at most the tracker's
      input_delay_s (0.3) - the drivers' frame_delay_s (0.1) - a margin, so that every frame is out
      before the tracker applies its stamp.
  start_timeout_s:
    type: double
    read_only: true
    default: 120.0
    min: 1.0
    max: 3600.0
    description: >-
      Lockstep: longest start hold waiting for the first /plan (every node up and on the clock),
      wall s; the clock then starts anyway (counted start_timeout: the run is no longer
      deterministic).
  sensor_qos_reliability:
    type: string
    default: "best_effort"
    choices: ["best_effort", "reliable"]
    read_only: true
    description: >-
      Subscription reliability of the cameras' ptz/state (not in lockstep, whose inputs are latched):
      best_effort matches best-effort (sensor-data) and reliable publishers alike but may drop under
      load; reliable loses nothing a reliable publisher sends and matches no best-effort one (the
      orchestrator's sim and replay).
  resume_file:
    type: string
    read_only: true
    default: ""
    description: >-
      Resume state of a restarted world (ptz_sim.world_resume): written there atomically at most
      every 0.2 s; when the file exists at start, the world continues its clock origin, rate and
      scenario time from it (no /clock jump, people where they were) instead of scenario t = 0.
      Empty = off. The orchestrator sets it in the run directory.
